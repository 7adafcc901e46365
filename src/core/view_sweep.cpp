#include "trinocular_nbv/core/view_sweep.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace trinocular_nbv
{
namespace
{
std::string format(const char* format, double a, double b = 0.0, double c = 0.0, double d = 0.0)
{
  char text[160];
  std::snprintf(text, sizeof(text), format, a, b, c, d);
  return text;
}
}  // namespace

std::string sweepRangeError(double pan_min_rad, double pan_max_rad, double pan_step_rad, double tilt_rad,
                            const JointLimits& pan, const JointLimits& tilt)
{
  if (!std::isfinite(pan_min_rad) || !std::isfinite(pan_max_rad) || !std::isfinite(pan_step_rad) ||
      !std::isfinite(tilt_rad))
    return "values must be finite";
  if (pan_min_rad > pan_max_rad)
    return format("pan_min_rad %.3f > pan_max_rad %.3f", pan_min_rad, pan_max_rad);
  if (!(pan_step_rad > 0.0))
    return format("pan_step_rad %.3f must be positive", pan_step_rad);
  // Slack for limits written with fewer digits than the URDF's.
  constexpr double kSlack = 1e-9;
  if (pan_min_rad < pan.min_rad - kSlack || pan_max_rad > pan.max_rad + kSlack)
    return format("pan range [%.3f, %.3f] rad outside the joint limits [%.3f, %.3f]", pan_min_rad, pan_max_rad,
                  pan.min_rad, pan.max_rad);
  if (tilt_rad < tilt.min_rad - kSlack || tilt_rad > tilt.max_rad + kSlack)
    return format("tilt %.3f rad outside the joint limits [%.3f, %.3f]", tilt_rad, tilt.min_rad, tilt.max_rad);
  return "";
}

std::string ViewSweepConfig::validate(const JointLimits& pan, const JointLimits& tilt) const
{
  const std::string range = sweepRangeError(pan_min_rad, pan_max_rad, pan_step_rad, tilt_rad, pan, tilt);
  if (!range.empty())
    return "pan_min_rad, pan_max_rad, pan_step_rad, tilt_rad: " + range;
  if (!(settle_tolerance_rad > 0.0 && settle_tolerance_rad < 1.0))
    return "settle_tolerance_rad must be within (0, 1)";
  if (!(settle_time_s >= 0.0 && settle_time_s < 60.0))
    return "settle_time_s must be within [0, 60)";
  if (clouds_per_view < 1)
    return "clouds_per_view must be at least 1";
  if (empty_view_frames < 1)
    return "empty_view_frames must be at least 1";
  if (!(view_timeout_s > 0.0) || !std::isfinite(view_timeout_s))
    return "view_timeout_s must be positive and finite";
  if (!(tf_timeout_s > 0.0) || !std::isfinite(tf_timeout_s))
    return "tf_timeout_s must be positive and finite";
  if (!(return_pan_rad >= pan.min_rad && return_pan_rad <= pan.max_rad))
    return "return_pan_rad must lie within the pan joint's limits";
  if (!(max_base_motion_m >= 0.0) || !(max_base_motion_rad >= 0.0))
    return "max_base_motion_m and max_base_motion_rad must be non-negative";
  return "";
}

std::vector<double> panPlan(double pan_min_rad, double pan_max_rad, double max_step_rad)
{
  if (!std::isfinite(pan_min_rad) || !std::isfinite(pan_max_rad) || !std::isfinite(max_step_rad))
    throw std::invalid_argument("pan range and step must be finite");
  if (pan_min_rad > pan_max_rad)
    throw std::invalid_argument("pan_min_rad must not exceed pan_max_rad");
  if (!(max_step_rad > 0.0))
    throw std::invalid_argument("pan step must be positive");
  const double range = pan_max_rad - pan_min_rad;
  // The slack keeps a range that is an exact multiple of the step (up to rounding) from gaining a view.
  const std::size_t intervals = range > 0.0 ? static_cast<std::size_t>(std::ceil(range / max_step_rad - 1e-9)) : 0;
  std::vector<double> plan;
  plan.reserve(intervals + 1);
  for (std::size_t i = 0; i < intervals; ++i)
    plan.push_back(pan_min_rad + range * static_cast<double>(i) / static_cast<double>(intervals));
  plan.push_back(pan_max_rad);
  return plan;
}

SettleDetector::SettleDetector(double pan_target_rad, double tilt_target_rad, double tolerance_rad,
                               double settle_time_s)
    : pan_target_rad_(pan_target_rad),
      tilt_target_rad_(tilt_target_rad),
      tolerance_rad_(tolerance_rad),
      settle_time_s_(settle_time_s)
{
  if (!(tolerance_rad > 0.0) || !std::isfinite(tolerance_rad))
    throw std::invalid_argument("settle tolerance must be positive and finite");
  if (!(settle_time_s >= 0.0) || !std::isfinite(settle_time_s))
    throw std::invalid_argument("settle time must be non-negative and finite");
  max_speed_rad_s_ = settle_time_s > 0.0 ? tolerance_rad / settle_time_s : std::numeric_limits<double>::infinity();
}

bool SettleDetector::add(const HeadSample& s)
{
  const auto still = [this](double speed) { return speed < 0.0 || speed <= max_speed_rad_s_; };
  // NaN positions fail the comparisons and restart the window.
  const bool inside = std::abs(s.pan_rad - pan_target_rad_) <= tolerance_rad_ &&
                      std::abs(s.tilt_rad - tilt_target_rad_) <= tolerance_rad_ && still(s.pan_speed_rad_s) &&
                      still(s.tilt_speed_rad_s);
  if (!inside)
  {
    in_window_ = false;
    return false;
  }
  if (!in_window_)
  {
    in_window_ = true;
    window_start_s_ = s.time_s;
  }
  // A microsecond of slack: stamps a settle time apart must count although their difference rounds below it.
  return s.time_s - window_start_s_ >= settle_time_s_ - 1e-6;
}

WaitDeadline::WaitDeadline(double timeout_s, double ros_now_s, double wall_now_s)
    : timeout_s_(timeout_s), ros_start_s_(ros_now_s), ros_last_s_(ros_now_s), wall_last_advance_s_(wall_now_s)
{
}

bool WaitDeadline::expired(double ros_now_s, double wall_now_s)
{
  if (ros_now_s > ros_last_s_)
  {
    ros_last_s_ = ros_now_s;
    wall_last_advance_s_ = wall_now_s;
  }
  return ros_now_s - ros_start_s_ >= timeout_s_ || wall_now_s - wall_last_advance_s_ >= timeout_s_;
}

PlanarMotion planarMotion(const Eigen::Isometry3d& T_odom_base_a, const Eigen::Isometry3d& T_odom_base_b)
{
  const Eigen::Vector3d d = T_odom_base_b.translation() - T_odom_base_a.translation();
  // Heading of each base's x axis in the odom plane.
  const Eigen::Vector3d xa = T_odom_base_a.linear().col(0), xb = T_odom_base_b.linear().col(0);
  const double yaw = std::atan2(xa.x() * xb.y() - xa.y() * xb.x(), xa.x() * xb.x() + xa.y() * xb.y());
  return PlanarMotion{std::hypot(d.x(), d.y()), std::abs(yaw)};
}

LocalMapAssembler::LocalMapAssembler(const Eigen::Isometry3d& T_odom_local) : T_local_odom_(T_odom_local.inverse()) {}

void LocalMapAssembler::beginView(const Eigen::Vector3d& sensor_origin_odom)
{
  frames_.emplace_back();
  frames_.back().sensor_origin_map = T_local_odom_ * sensor_origin_odom;
}

std::size_t LocalMapAssembler::addCloud(const pcl::PointCloud<StripePointXYZ>& cloud,
                                        const Eigen::Isometry3d& T_odom_cloud)
{
  if (frames_.empty())
    throw std::logic_error("LocalMapAssembler::addCloud before beginView");
  const Eigen::Isometry3f T_local_cloud = (T_local_odom_ * T_odom_cloud).cast<float>();
  std::vector<Eigen::Vector3f>& points = frames_.back().points_map;
  points.reserve(points.size() + cloud.size());
  std::size_t added = 0;
  for (const StripePointXYZ& p : cloud)
  {
    const Eigen::Vector3f point(p.x, p.y, p.z);
    if (!point.allFinite())
    {
      ++non_finite_;
      continue;
    }
    points.push_back(T_local_cloud * point);
    ++added;
  }
  points_ += added;
  return added;
}

}  // namespace trinocular_nbv
