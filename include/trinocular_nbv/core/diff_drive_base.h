#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/**
 * @brief Limits, footprint and odometry noise of the simulated differential-drive base.
 *
 * Odometry noise model. For each step the base travels a true signed arc length ds [m] (negative when
 * reversing) and turns by a true dθ [rad]. The odometry measures
 *
 *     ds_odom = ds * (1 + odom_scale_error)            + odom_distance_noise               * sqrt(|ds|) * n1
 *     dθ_odom = dθ + odom_heading_bias_rad_per_m * ds  + odom_heading_noise_rad_per_sqrt_m * sqrt(|ds|) * n2
 *
 * with n1, n2 independent standard normal draws (std::mt19937_64 seeded by `seed`), and integrates
 * (ds_odom, dθ_odom) as an arc in the odom frame. Hence, after a straight drive of distance D [m]:
 * - systematic (the same every run, like a wrong wheel diameter or wheel-base): a distance error of
 *   odom_scale_error * D and a heading drift of odom_heading_bias_rad_per_m * D, both linear in D
 *   and changing sign when reversing;
 * - random (a random walk, independent of the step size): a distance error with standard deviation
 *   odom_distance_noise * sqrt(D) and a heading error with standard deviation
 *   odom_heading_noise_rad_per_sqrt_m * sqrt(D).
 * With the defaults the root-mean-square error after 1 m is sqrt(0.02² + 0.02²) ≈ 2.8 % of the distance
 * and sqrt(0.5² + 1.94²) ≈ 2.0 degrees of heading. Over long drives the systematic part dominates
 * (after 10 m: distance 0.20 ± 0.063 m, heading 5.0 ± 6.1 degrees). The heading error also bends the
 * odometric position. Rotation in place (ds = 0) adds no error: the model is per metre of travel.
 */
struct DiffDriveBaseConfig
{
  double max_linear_speed_m_s = 0.5;       ///< |v| limit [m/s]
  double max_angular_speed_rad_s = 1.5;    ///< |w| limit [rad/s]
  double max_linear_accel_m_s2 = 0.5;      ///< |dv/dt| limit [m/s²]
  double max_angular_accel_rad_s2 = 2.0;   ///< |dw/dt| limit [rad/s²]
  double robot_radius_m = 0.18;            ///< circular footprint, as the base cylinder of urdf/trinocular_robot.urdf [m]
  double command_timeout_s = 0.5;          ///< the base brakes to rest when no command came for this long [s]
  double odom_scale_error = 0.02;          ///< systematic distance error, fraction of the distance travelled [-]
  double odom_distance_noise = 0.02;       ///< random distance error, standard deviation per sqrt(metre) as a fraction [1/sqrt(m) · m]
  double odom_heading_bias_rad_per_m = 0.0087;         ///< systematic heading drift per metre travelled (0.5 deg/m) [rad/m]
  double odom_heading_noise_rad_per_sqrt_m = 0.0338;   ///< random heading error, standard deviation per sqrt(metre) (1.94 deg) [rad/sqrt(m)]
  std::uint64_t seed = 1;                  ///< seed of the odometry noise

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/**
 * @brief Signed clearance of a circular footprint to the nearest solid.
 * @param[in] solids the world's solids (World::solids())
 * @param[in] x_m footprint centre x in the world frame [m]
 * @param[in] y_m footprint centre y in the world frame [m]
 * @param[in] radius_m footprint radius [m]
 * @param[out] nearest index of the nearest solid, -1 when there are none (may be null)
 * @return distance from the circle to the nearest polygon [m]; negative when they overlap (minus the
 *         penetration depth, measured from the centre); +infinity without solids
 */
double footprintClearance(const std::vector<Prism>& solids, double x_m, double y_m, double radius_m, int* nearest);

/**
 * @brief A simulated differential-drive base: velocity commands with limits, contact with the world,
 * and noisy wheel odometry.
 *
 * Ground truth lives in the world frame; the odom frame coincides with the start pose, so odomPose()
 * starts at the identity and drifts by the noise model of DiffDriveBaseConfig (a teleport() moves the
 * truth away from the odometry at once).
 * Not thread-safe: the caller serialises command(), step() and teleport().
 */
class DiffDriveBase
{
public:
  /**
   * @brief Starts at rest at `start` with no command.
   * @param[in] world the world whose solids stop the base (kept alive by the base)
   * @param[in] config limits and noise
   * @param[in] start true start pose in the world frame
   * @throws std::invalid_argument when the config is invalid, the world is null or the start not finite
   */
  DiffDriveBase(std::shared_ptr<const World> world, const DiffDriveBaseConfig& config, const Pose2D& start);

  /**
   * @brief Sets the velocity goal (a cmd_vel message), clamped to the speed limits.
   * @param[in] v_m_s forward speed [m/s]
   * @param[in] w_rad_s turn rate, counter-clockwise positive [rad/s]
   * @param[in] now_s time of the command, for the timeout [s]
   * @return false when the command was clamped or ignored (any value not finite: the old goal stays)
   */
  bool command(double v_m_s, double w_rad_s, double now_s);

  /**
   * @brief Advances the base by dt_s.
   *
   * The velocities ramp toward the goal (zero once the command is older than command_timeout_s at
   * now_s) within the acceleration limits, exactly within the step; the pose moves along the arc of the
   * step's mean velocities, so distance and turn are exact. Motion that would bring the footprint into a
   * solid, or deeper into it, is cut at the contact: the base then rests (velocity 0) and inContact()
   * holds until a step runs in full and leaves more clearance than at the contact.
   * @param[in] dt_s step length [s]
   * @param[in] now_s time at the end of the step [s]
   * @throws std::invalid_argument when dt_s is negative or a value not finite
   */
  void step(double dt_s, double now_s);

  /**
   * @brief Moves the true pose only, as a kidnap: the wheels feel nothing, so odomPose() and
   * distanceTravelled() stay as they are. The base stops (velocities and goal zero), the contact is
   * cleared and odometryDrift() starts again from zero.
   * @param[in] true_pose new true pose in the world frame
   * @throws std::invalid_argument when a value is not finite
   */
  void teleport(const Pose2D& true_pose);

  const Pose2D& truePose() const { return true_pose_; }   ///< true pose in the world frame
  const Pose2D& odomPose() const { return odom_pose_; }   ///< odometric pose in the odom frame
  double linearVelocity() const { return v_m_s_; }        ///< forward speed at the end of the last step [m/s]
  double angularVelocity() const { return w_rad_s_; }     ///< turn rate at the end of the last step [rad/s]
  /// @brief Velocities at the end of the last step: x = v [m/s], y = w [rad/s]; both 0 after a contact.
  Eigen::Vector2d velocity() const { return Eigen::Vector2d(v_m_s_, w_rad_s_); }
  double distanceTravelled() const { return distance_m_; }  ///< true path length, reversing included [m]
  /// @brief True from a step cut short by a solid until the base moved away from it.
  bool inContact() const { return contact_solid_ >= 0; }
  int contactSolid() const { return contact_solid_; }     ///< index into World::solids() of the contact, -1 without
  /// @brief Empty without contact, else e.g. "contact with solid 3 (clearance 0.000 m)".
  const std::string& contactReason() const { return contact_reason_; }
  /**
   * @brief Error of the odometry accumulated since the start or the last teleport(): the odometric motion
   * minus the true motion, both expressed in the frame of the base at that reference.
   * @return x, y: position error [m]; yaw_rad: heading error, wrapped to [-pi, pi] [rad]
   */
  Pose2D odometryDrift() const;
  /**
   * @brief Mean-square error of odomPose() as (x, y, yaw), from the noise model and distanceTravelled() D.
   *
   * Along the path the distance error has (k D)² + σ_d² D, the heading (b D)² + σ_θ² D, and across the
   * path the integrated heading error (b D²/2)² + σ_θ² D³/3 (k = odom_scale_error, σ_d =
   * odom_distance_noise, b = odom_heading_bias_rad_per_m, σ_θ = odom_heading_noise_rad_per_sqrt_m). The
   * systematic parts count as error because a consumer does not know them. The directions along and
   * across the path turn with it, so x and y each get the sum of both (a bound for either direction);
   * cross terms are zero. Rotation in place adds nothing, as in the noise model.
   * @return diagonal 3x3 matrix [m², m², rad²]
   */
  Eigen::Matrix3d odometryCovariance() const;
  /// @brief Signed clearance of the footprint to the nearest solid at the true pose [m].
  double clearance() const;
  const DiffDriveBaseConfig& config() const { return config_; }

private:
  /// Moves `pose` along an arc of length ds_m turning by dtheta_rad.
  static void integrateArc(Pose2D* pose, double ds_m, double dtheta_rad);

  std::shared_ptr<const World> world_;
  std::vector<Prism> solids_;
  DiffDriveBaseConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{ 0.0, 1.0 };
  Pose2D true_pose_;
  Pose2D odom_pose_;
  // Poses at the start or the last teleport, the reference of odometryDrift().
  Pose2D true_reference_;
  Pose2D odom_reference_;
  double v_goal_m_s_ = 0.0, w_goal_rad_s_ = 0.0;
  double last_command_s_ = 0.0;
  bool has_command_ = false;
  double v_m_s_ = 0.0, w_rad_s_ = 0.0;
  double distance_m_ = 0.0;
  int contact_solid_ = -1;
  double contact_clearance_m_ = 0.0;
  std::string contact_reason_;
};

}  // namespace trinocular_nbv
