#include "trinocular_nbv/core/diff_drive_base.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <utility>

namespace trinocular_nbv
{
namespace
{

bool positive(double x) { return std::isfinite(x) && x > 0.0; }
bool nonNegative(double x) { return std::isfinite(x) && x >= 0.0; }

double wrapAngle(double a)
{
  a = std::remainder(a, 2.0 * M_PI);
  return a;
}

// sin(x) / x, with its Taylor series near 0 where the quotient loses precision.
double sinc(double x)
{
  return std::abs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x;
}

struct Ramp
{
  double end = 0.0;       // velocity at the end of the step
  double integral = 0.0;  // distance (or angle) covered during the step
};

// Constant acceleration from v0 toward goal, then constant at goal: exact within the step.
Ramp ramp(double v0, double goal, double max_accel, double dt)
{
  const double dv = goal - v0;
  const double sign = dv >= 0.0 ? 1.0 : -1.0;
  const double t_ramp = std::min(dt, std::abs(dv) / max_accel);
  Ramp r;
  r.end = std::abs(dv) <= max_accel * dt ? goal : v0 + sign * max_accel * dt;
  r.integral = v0 * t_ramp + 0.5 * sign * max_accel * t_ramp * t_ramp + r.end * (dt - t_ramp);
  return r;
}

double segmentDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p)
{
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

std::string DiffDriveBaseConfig::validate() const
{
  if (!positive(max_linear_speed_m_s))
    return "max_linear_speed_m_s must be positive";
  if (!positive(max_angular_speed_rad_s))
    return "max_angular_speed_rad_s must be positive";
  if (!positive(max_linear_accel_m_s2))
    return "max_linear_accel_m_s2 must be positive";
  if (!positive(max_angular_accel_rad_s2))
    return "max_angular_accel_rad_s2 must be positive";
  if (!positive(robot_radius_m))
    return "robot_radius_m must be positive";
  if (!positive(command_timeout_s))
    return "command_timeout_s must be positive";
  if (!(std::isfinite(odom_scale_error) && std::abs(odom_scale_error) < 1.0))
    return "odom_scale_error must lie in (-1, 1)";
  if (!nonNegative(odom_distance_noise))
    return "odom_distance_noise must be finite and non-negative";
  if (!std::isfinite(odom_heading_bias_rad_per_m))
    return "odom_heading_bias_rad_per_m must be finite";
  if (!nonNegative(odom_heading_noise_rad_per_sqrt_m))
    return "odom_heading_noise_rad_per_sqrt_m must be finite and non-negative";
  return "";
}

double footprintClearance(const std::vector<Prism>& solids, double x_m, double y_m, double radius_m, int* nearest)
{
  const Eigen::Vector2d p(x_m, y_m);
  double best = std::numeric_limits<double>::infinity();
  int best_index = -1;
  for (std::size_t i = 0; i < solids.size(); ++i)
  {
    const std::vector<Eigen::Vector2d>& poly = solids[i].footprint;
    if (poly.empty())
      continue;
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < poly.size(); ++j)
      d = std::min(d, segmentDistance(poly[j], poly[(j + 1) % poly.size()], p));
    const double signed_d = (poly.size() >= 3 && pointInPolygon(poly, p)) ? -d : d;
    if (signed_d < best)
    {
      best = signed_d;
      best_index = static_cast<int>(i);
    }
  }
  if (nearest)
    *nearest = best_index;
  return best - radius_m;
}

DiffDriveBase::DiffDriveBase(std::shared_ptr<const World> world, const DiffDriveBaseConfig& config,
                             const Pose2D& start)
  : world_(std::move(world)), config_(config), rng_(config.seed), true_pose_(start)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("diff drive base: " + error);
  if (!world_)
    throw std::invalid_argument("diff drive base: world is null");
  if (!std::isfinite(start.x_m) || !std::isfinite(start.y_m) || !std::isfinite(start.yaw_rad))
    throw std::invalid_argument("diff drive base: start pose must be finite");
  true_pose_.yaw_rad = wrapAngle(start.yaw_rad);
  true_reference_ = true_pose_;
  solids_ = world_->solids();
}

void DiffDriveBase::teleport(const Pose2D& true_pose)
{
  if (!std::isfinite(true_pose.x_m) || !std::isfinite(true_pose.y_m) || !std::isfinite(true_pose.yaw_rad))
    throw std::invalid_argument("diff drive base: teleport needs a finite pose");
  true_pose_ = true_pose;
  true_pose_.yaw_rad = wrapAngle(true_pose.yaw_rad);
  v_m_s_ = w_rad_s_ = 0.0;
  v_goal_m_s_ = w_goal_rad_s_ = 0.0;
  contact_solid_ = -1;
  contact_reason_.clear();
  true_reference_ = true_pose_;
  odom_reference_ = odom_pose_;
}

Pose2D DiffDriveBase::odometryDrift() const
{
  const auto relative = [](const Pose2D& origin, const Pose2D& pose) {
    const double c = std::cos(origin.yaw_rad), s = std::sin(origin.yaw_rad);
    const double dx = pose.x_m - origin.x_m, dy = pose.y_m - origin.y_m;
    return Pose2D{ c * dx + s * dy, -s * dx + c * dy, pose.yaw_rad - origin.yaw_rad };
  };
  const Pose2D odom = relative(odom_reference_, odom_pose_);
  const Pose2D truth = relative(true_reference_, true_pose_);
  return Pose2D{ odom.x_m - truth.x_m, odom.y_m - truth.y_m, wrapAngle(odom.yaw_rad - truth.yaw_rad) };
}

bool DiffDriveBase::command(double v_m_s, double w_rad_s, double now_s)
{
  if (!std::isfinite(v_m_s) || !std::isfinite(w_rad_s) || !std::isfinite(now_s))
    return false;
  v_goal_m_s_ = std::clamp(v_m_s, -config_.max_linear_speed_m_s, config_.max_linear_speed_m_s);
  w_goal_rad_s_ = std::clamp(w_rad_s, -config_.max_angular_speed_rad_s, config_.max_angular_speed_rad_s);
  last_command_s_ = now_s;
  has_command_ = true;
  return v_goal_m_s_ == v_m_s && w_goal_rad_s_ == w_rad_s;
}

Eigen::Matrix3d DiffDriveBase::odometryCovariance() const
{
  const double d = distance_m_;
  const DiffDriveBaseConfig& c = config_;
  const double along = std::pow(c.odom_scale_error * d, 2) + std::pow(c.odom_distance_noise, 2) * d;
  const double across = std::pow(0.5 * c.odom_heading_bias_rad_per_m * d * d, 2) +
                        std::pow(c.odom_heading_noise_rad_per_sqrt_m, 2) * d * d * d / 3.0;
  const double heading = std::pow(c.odom_heading_bias_rad_per_m * d, 2) +
                         std::pow(c.odom_heading_noise_rad_per_sqrt_m, 2) * d;
  return Eigen::Vector3d(along + across, along + across, heading).asDiagonal();
}

double DiffDriveBase::clearance() const
{
  return footprintClearance(solids_, true_pose_.x_m, true_pose_.y_m, config_.robot_radius_m, nullptr);
}

void DiffDriveBase::integrateArc(Pose2D* pose, double ds_m, double dtheta_rad)
{
  // Exact arc: the chord has length ds * sinc(dθ/2) and points along the mean heading.
  const double chord = ds_m * sinc(0.5 * dtheta_rad);
  const double mid = pose->yaw_rad + 0.5 * dtheta_rad;
  pose->x_m += chord * std::cos(mid);
  pose->y_m += chord * std::sin(mid);
  pose->yaw_rad = wrapAngle(pose->yaw_rad + dtheta_rad);
}

void DiffDriveBase::step(double dt_s, double now_s)
{
  if (!std::isfinite(dt_s) || dt_s < 0.0 || !std::isfinite(now_s))
    throw std::invalid_argument("diff drive base: step needs a finite dt_s >= 0 and a finite now_s");

  const bool expired = !has_command_ || now_s - last_command_s_ > config_.command_timeout_s;
  const Ramp v = ramp(v_m_s_, expired ? 0.0 : v_goal_m_s_, config_.max_linear_accel_m_s2, dt_s);
  const Ramp w = ramp(w_rad_s_, expired ? 0.0 : w_goal_rad_s_, config_.max_angular_accel_rad_s2, dt_s);
  const double ds = v.integral;
  const double dtheta = w.integral;

  // Fraction of the step that may run. Samples a quarter radius apart so that no solid is jumped over,
  // then bisection to the contact between the last free and the first refused sample.
  double fraction = 1.0;
  int hit = -1;
  if (ds != 0.0)
  {
    const double c0 = clearance();
    const auto refused = [&](double s, int* nearest) {
      Pose2D p = true_pose_;
      integrateArc(&p, s * ds, s * dtheta);
      const double c = footprintClearance(solids_, p.x_m, p.y_m, config_.robot_radius_m, nearest);
      // Only motion into a solid, or deeper into it, is refused: a base in contact can back away.
      return c < 0.0 && c < c0;
    };
    const int samples = std::max(1, static_cast<int>(std::ceil(std::abs(ds) / (0.25 * config_.robot_radius_m))));
    for (int i = 1; i <= samples; ++i)
    {
      const double s = static_cast<double>(i) / samples;
      if (!refused(s, &hit))
      {
        hit = -1;
        continue;
      }
      double lo = static_cast<double>(i - 1) / samples, hi = s;
      for (int k = 0; k < 60; ++k)
      {
        const double mid = 0.5 * (lo + hi);
        (refused(mid, nullptr) ? hi : lo) = mid;
      }
      fraction = lo;
      break;
    }
  }

  const double ds_run = fraction * ds;
  const double dtheta_run = fraction * dtheta;
  integrateArc(&true_pose_, ds_run, dtheta_run);
  distance_m_ += std::abs(ds_run);

  if (ds_run != 0.0)
  {
    const double root = std::sqrt(std::abs(ds_run));
    const double n1 = normal_(rng_);
    const double n2 = normal_(rng_);
    const double ds_odom = ds_run * (1.0 + config_.odom_scale_error) + config_.odom_distance_noise * root * n1;
    const double dtheta_odom = dtheta_run + config_.odom_heading_bias_rad_per_m * ds_run +
                               config_.odom_heading_noise_rad_per_sqrt_m * root * n2;
    integrateArc(&odom_pose_, ds_odom, dtheta_odom);
  }
  else
  {
    integrateArc(&odom_pose_, 0.0, dtheta_run);
  }

  if (hit >= 0)
  {
    v_m_s_ = w_rad_s_ = 0.0;
    contact_solid_ = hit;
    contact_clearance_m_ = clearance();
    char buffer[96];
    std::snprintf(buffer, sizeof(buffer), "contact with solid %d (clearance %.3f m)", hit, contact_clearance_m_);
    contact_reason_ = buffer;
    return;
  }
  v_m_s_ = v.end;
  w_rad_s_ = w.end;
  // 1 nm above the contact clearance: a real move away, not rounding.
  if (contact_solid_ >= 0 && fraction == 1.0 && clearance() > contact_clearance_m_ + 1e-9)
  {
    contact_solid_ = -1;
    contact_reason_.clear();
  }
}

}  // namespace trinocular_nbv
