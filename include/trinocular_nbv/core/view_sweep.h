#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/pan_tilt_head.h"
#include "trinocular_nbv/core/stripe_point.h"

namespace trinocular_nbv
{

/// @brief How a head sweep is taken (config/view_acquisition.yaml documents each field).
struct ViewSweepConfig
{
  double pan_min_rad = 0.0;   ///< first pan of the default sweep [rad] (loader default: the joint's lower limit)
  double pan_max_rad = 0.0;   ///< last pan of the default sweep [rad] (loader default: the joint's upper limit)
  double pan_step_rad = 0.6;  ///< largest spacing of the default sweep's pan angles [rad]
  double tilt_rad = 0.35;     ///< tilt of the default sweep, positive down [rad]
  double settle_tolerance_rad = 0.01;  ///< largest position error of a settled joint [rad]
  double settle_time_s = 0.2;          ///< how long the head must stay within the tolerance [s]
  int clouds_per_view = 1;             ///< clouds assembled per view
  double view_timeout_s = 15.0;        ///< longest wait for the head to settle and for each cloud [s]
  /// camera frames stamped after the settle without a cloud that make a view empty (nothing within range);
  /// the chain publishes no cloud for a frame without points, and without frames the wait times out
  int empty_view_frames = 10;
  double tf_timeout_s = 0.5;           ///< longest wait for a transform [s]
  double return_pan_rad = 0.0;         ///< pan after the sweep [rad]
  double max_base_motion_m = 0.02;     ///< largest base displacement from the first view [m]
  double max_base_motion_rad = 0.02;   ///< largest base heading change from the first view [rad]

  /// @brief Empty when valid for a head with these limits, else the reason naming the field.
  std::string validate(const JointLimits& pan, const JointLimits& tilt) const;
};

/**
 * @brief Checks a sweep request against a head's limits: finite values, pan_min_rad <= pan_max_rad,
 * pan_step_rad > 0, the pan range and the tilt within the joint limits.
 * @return empty when valid, else the reason
 */
std::string sweepRangeError(double pan_min_rad, double pan_max_rad, double pan_step_rad, double tilt_rad,
                            const JointLimits& pan, const JointLimits& tilt);

/**
 * @brief Pan angles of a head sweep: from pan_min_rad to pan_max_rad, both included, evenly spaced and
 * at most max_step_rad apart (the fewest views that keep the spacing); one angle when min == max.
 * @param[in] pan_min_rad first angle [rad]
 * @param[in] pan_max_rad last angle [rad], >= pan_min_rad
 * @param[in] max_step_rad largest spacing of neighbouring angles [rad], > 0
 * @throws std::invalid_argument on non-finite values, pan_min_rad > pan_max_rad or max_step_rad <= 0
 */
std::vector<double> panPlan(double pan_min_rad, double pan_max_rad, double max_step_rad);

/// @brief One joint_states reading of the pan and tilt joints.
struct HeadSample
{
  double time_s = 0.0;             ///< stamp, any origin, non-decreasing from sample to sample [s]
  double pan_rad = 0.0;            ///< pan position [rad]
  double tilt_rad = 0.0;           ///< tilt position [rad]
  double pan_speed_rad_s = -1.0;   ///< |pan velocity| [rad/s]; negative when the head reports none
  double tilt_speed_rad_s = -1.0;  ///< |tilt velocity| [rad/s]; negative when the head reports none
};

/**
 * @brief Decides from joint_states when the head has come to rest at its commanded position.
 *
 * The head is settled once its samples have stayed within tolerance_rad of the target on both joints for
 * settle_time_s (from the first to the last sample of the run), with every reported speed below
 * tolerance_rad / settle_time_s (a head moving faster would leave the tolerance within the window). Heads
 * that report no velocity are judged by position alone. A sample outside restarts the window.
 */
class SettleDetector
{
public:
  /**
   * @param[in] pan_target_rad commanded pan [rad]
   * @param[in] tilt_target_rad commanded tilt [rad]
   * @param[in] tolerance_rad largest position error of a settled joint [rad], > 0
   * @param[in] settle_time_s how long the head must stay within the tolerance [s], >= 0
   * @throws std::invalid_argument on a non-positive tolerance or a negative settle time
   */
  SettleDetector(double pan_target_rad, double tilt_target_rad, double tolerance_rad, double settle_time_s);

  /// @brief Feeds the next sample; true when the head is settled at this sample.
  bool add(const HeadSample& sample);

private:
  double pan_target_rad_, tilt_target_rad_, tolerance_rad_, settle_time_s_, max_speed_rad_s_;
  bool in_window_ = false;
  double window_start_s_ = 0.0;
};

/**
 * @brief The end of a wait in ROS time that also ends when the ROS clock stops: expired after timeout_s
 * of ROS time, or after timeout_s of wall time during which ROS time did not advance (a simulator or bag
 * that stopped publishing /clock). Slow simulated time thus stretches a wait, a stopped clock does not
 * make it endless.
 */
class WaitDeadline
{
public:
  /**
   * @param[in] timeout_s length of the wait [s], > 0
   * @param[in] ros_now_s ROS time at the start [s]
   * @param[in] wall_now_s wall time at the start [s]
   */
  WaitDeadline(double timeout_s, double ros_now_s, double wall_now_s);

  /// @brief Whether the wait is over at these times; call with non-decreasing times.
  bool expired(double ros_now_s, double wall_now_s);

private:
  double timeout_s_, ros_start_s_, ros_last_s_, wall_last_advance_s_;
};

/// @brief Planar motion between two base poses: distance in the plane [m] and |yaw change| [rad].
struct PlanarMotion
{
  double distance_m = 0.0;  ///< horizontal distance between the positions [m]
  double yaw_rad = 0.0;     ///< absolute heading change, within [0, pi] [rad]
};

/// @brief Motion from pose a to pose b, both in the same frame (e.g. odom).
PlanarMotion planarMotion(const Eigen::Isometry3d& T_odom_base_a, const Eigen::Isometry3d& T_odom_base_b);

/**
 * @brief Assembles the clouds of one sweep into the frames of a local map, in the local frame (the base
 * frame at the capture pose). Each view is one MapFrame: its sensor origin and the points of its clouds,
 * each cloud moved by its own transform, so a head or base that moved between clouds is compensated.
 * Non-finite points are dropped and counted.
 */
class LocalMapAssembler
{
public:
  /// @param[in] T_odom_local pose of the local frame in the odom frame (the base at capture)
  explicit LocalMapAssembler(const Eigen::Isometry3d& T_odom_local);

  /// @brief Starts a view whose rays start at sensor_origin_odom (odom frame [m]).
  void beginView(const Eigen::Vector3d& sensor_origin_odom);

  /**
   * @brief Adds a cloud to the current view (beginView() must have been called).
   * @param[in] cloud points in the cloud's frame [m]
   * @param[in] T_odom_cloud pose of the cloud's frame in the odom frame at the cloud's stamp
   * @return the points added (finite ones)
   */
  std::size_t addCloud(const pcl::PointCloud<StripePointXYZ>& cloud, const Eigen::Isometry3d& T_odom_cloud);

  /// @brief The views so far, in the local frame.
  const std::vector<MapFrame>& frames() const { return frames_; }
  /// @brief Points of all views.
  std::size_t points() const { return points_; }
  /// @brief Non-finite points dropped so far.
  std::size_t nonFinite() const { return non_finite_; }

private:
  Eigen::Isometry3d T_local_odom_;
  std::vector<MapFrame> frames_;
  std::size_t points_ = 0, non_finite_ = 0;
};

}  // namespace trinocular_nbv
