#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief Settings of the path follower: speed limits, pure pursuit, turning in place and the goal tolerances.
struct PathFollowerConfig
{
  double max_linear_mps = 0.3;   ///< forward speed limit; the follower never reverses [m/s]
  double max_angular_rps = 1.0;  ///< turn rate limit, either way [rad/s]
  /// Distance along the path from the robot's projection on it to the point the robot steers to; shorter
  /// follows corners more closely, longer steers more smoothly [m]
  double lookahead_m = 0.3;
  /// The position is reached within this distance of the path's end, once the end is no longer ahead of
  /// the robot (or within a fifth of it): the robot stops abeam the goal, not on the tolerance circle [m]
  double goal_tolerance_m = 0.05;
  double yaw_tolerance_rad = 0.05; ///< at the end the robot turns in place to the goal heading within this [rad]
  /// The robot stops and turns in place while the lookahead point lies more than this off its heading, until
  /// it is within half of it (hysteresis) [rad]
  double turn_in_place_rad = 0.8;
  double angular_gain_per_s = 2.0;  ///< turn rate per radian of heading error when turning in place [1/s]
  /// Within this distance of the path's end the forward speed falls linearly to min_linear_mps [m]
  double slowdown_distance_m = 0.5;
  /// Lowest forward speed while driving, so the last centimetres do not take forever [m/s]
  double min_linear_mps = 0.03;
  /// A waypoint where the path turns by more than this is a corner: the robot slows down to it, steers to it
  /// rather than past it, and turns in place there onto the next leg, so it cuts no corner (the obstacle that
  /// made the corner lies on its inside); pi: no corners [rad]
  double corner_angle_rad = 0.3;
  /// The robot is at a corner once its projection on the path is within this of it; about how far it cuts a
  /// corner [m]
  double corner_tolerance_m = 0.02;
  /// At the start of a path and at each corner the robot turns in place until the lookahead point lies within
  /// this of its heading (elsewhere turn_in_place_rad applies) [rad]
  double leg_heading_tolerance_rad = 0.1;

  /// @brief Empty when valid, else the reason naming the field.
  std::string validate() const;
};

/// @brief What the follower is doing.
enum class FollowerState
{
  kIdle,       ///< no path: the command is zero
  kFollowing,  ///< driving along the path (pure pursuit)
  kTurning,    ///< turning in place towards the path (the lookahead point is too far off the heading)
  kAligning,   ///< at the goal position, turning in place to the goal heading
  kReached,    ///< at the goal position and heading: the command is zero
};

/// @brief "idle", "following", "turning", "aligning" or "reached".
std::string toString(FollowerState state);

/// @brief One velocity command and the follower's view of the situation.
struct FollowerCommand
{
  double linear_mps = 0.0;   ///< forward speed, within [0, max_linear_mps] [m/s]
  double angular_rps = 0.0;  ///< turn rate, counter-clockwise positive, within +-max_angular_rps [rad/s]
  FollowerState state = FollowerState::kIdle;
  double distance_to_goal_m = 0.0;   ///< straight-line distance from the robot to the path's end [m]
  double remaining_path_m = 0.0;     ///< path length from the robot's projection on the path to its end [m]
  double cross_track_m = 0.0;        ///< distance from the robot to the path (left positive) [m]
  double heading_error_rad = 0.0;    ///< to the lookahead point, or to the goal heading when aligning [rad]
};

/**
 * @brief Follows a polyline with a differential-drive (unicycle) robot by pure pursuit (Coulter, CMU-RI-TR-92-01).
 *
 * Each command() projects the robot onto the path (searching forward from the previous projection, so a path
 * that passes near itself is not short-cut), takes the point lookahead_m further along it (the path's end at
 * most) and steers on the circular arc through it: curvature 2 y / d^2, y the point's lateral offset and d its
 * distance in the robot's frame. The forward speed is max_linear_mps, falling linearly within
 * slowdown_distance_m of the end (not below min_linear_mps), and lowered where the arc's turn rate would
 * exceed max_angular_rps, so the robot keeps to the arc. When the lookahead point is more than
 * turn_in_place_rad off the heading (a goal behind the robot, a sharp corner) the robot turns in place first.
 * Within goal_tolerance_m of the end, once the end is abeam or behind (or within a fifth of the tolerance),
 * it turns in place to the goal heading and then reports kReached. It
 * never drives backwards: a round robot can always turn in place, and the sensor looks forward.
 *
 * Corners. Plain pure pursuit cuts a corner toward its inside, where the obstacle that made the corner is: with
 * a lookahead of 0.3 m on a base like the simulated one, by 1.6 cm at a 0.3 rad bend, 2.5 cm at 0.5 rad and
 * 6 cm at a right angle (more than the planner's clearance). So the lookahead point stops at the next corner
 * (a waypoint turning by more than corner_angle_rad) and the speed falls towards it as towards the end;
 * within corner_tolerance_m of it the point moves on and the robot turns in place onto the next leg, within
 * leg_heading_tolerance_rad, as it does at the start of a path.
 *
 * Stateful (the projection and the hysteresis of turning and aligning); not thread-safe.
 */
class PathFollower
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit PathFollower(const PathFollowerConfig& config = PathFollowerConfig());

  /**
   * @brief Starts following a new path, e.g. a replanned one.
   *
   * When the new path ends within goal_tolerance_m of the previous one's end and the robot was already
   * aligning there (or had reached it), it keeps doing so: a replan at the goal does not send it round again.
   * @param[in] waypoints_m the polyline, at least one point (one point: straight to it) [m, map frame]
   * @param[in] goal_yaw_rad heading to turn to at the end [rad, map frame]
   * @throws std::invalid_argument when empty or a value is not finite (the old path is kept)
   */
  void setPath(const std::vector<Eigen::Vector2d>& waypoints_m, double goal_yaw_rad);

  /// @brief Forgets the path: command() then returns zero and kIdle.
  void clear();

  /**
   * @brief The command for the robot at pose.
   * @param[in] pose the robot's pose [m, rad, same frame as the path]
   * @throws std::invalid_argument when the pose is not finite
   */
  FollowerCommand command(const Pose2D& pose);

  bool hasPath() const { return !path_.empty(); }
  const std::vector<Eigen::Vector2d>& path() const { return path_; }  ///< [m]
  double goalYaw() const { return goal_yaw_rad_; }                    ///< [rad]
  const PathFollowerConfig& config() const { return config_; }

private:
  /// Point at arc length s_m along the path (clamped to its ends).
  Eigen::Vector2d pointAt(double s_m) const;

  PathFollowerConfig config_;
  std::vector<Eigen::Vector2d> path_;
  std::vector<double> arc_m_;  ///< arc length at each waypoint [m]
  std::vector<double> corner_arcs_m_;  ///< arc lengths of the corners, increasing [m]
  double goal_yaw_rad_ = 0.0;
  std::size_t segment_ = 0;    ///< segment of the last projection
  double progress_m_ = 0.0;    ///< arc length of the last projection [m]
  std::size_t next_corner_ = 0;  ///< index into corner_arcs_m_ of the next corner not yet reached
  bool turning_ = false;       ///< turning in place towards the path
  bool onto_leg_ = false;      ///< at the start or a corner: turning in place until within leg_heading_tolerance_rad
  bool aligning_ = false;      ///< at the goal position
  bool reached_ = false;
};

}  // namespace trinocular_nbv
