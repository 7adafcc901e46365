#include "trinocular_nbv/core/localizer.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "trinocular_nbv/core/local_map.h"

namespace trinocular_nbv
{

namespace
{

const LocalizerConfig& validated(const LocalizerConfig& config)
{
  const std::string error = config.validate();
  if (!error.empty())
    throw std::invalid_argument("localizer: " + error);
  return config;
}

/// The share of points_local, placed at pose, whose neighbourhood (the point and four points margin_m away) is
/// all free.
double deepInFreeFraction(const std::vector<Eigen::Vector2d>& points_local, const Pose2D& pose,
                          const FreeSpaceQuery& is_free, double margin_m)
{
  if (!is_free || points_local.empty())
    return 0.0;
  const Eigen::Vector2d offsets[] = { { 0.0, 0.0 }, { margin_m, 0.0 }, { -margin_m, 0.0 }, { 0.0, margin_m },
                                      { 0.0, -margin_m } };
  const Eigen::Rotation2Dd rotation(pose.yaw_rad);
  const Eigen::Vector2d translation(pose.x_m, pose.y_m);
  std::size_t deep = 0;
  for (const Eigen::Vector2d& p : points_local)
  {
    const Eigen::Vector2d q = rotation * p + translation;
    deep += std::all_of(std::begin(offsets), std::end(offsets),
                        [&](const Eigen::Vector2d& d) { return is_free(q + d); });
  }
  return static_cast<double>(deep) / static_cast<double>(points_local.size());
}

}  // namespace

Pose2D composePoses(const Pose2D& a_b, const Pose2D& b_c)
{
  const double c = std::cos(a_b.yaw_rad), s = std::sin(a_b.yaw_rad);
  return Pose2D{a_b.x_m + c * b_c.x_m - s * b_c.y_m, a_b.y_m + s * b_c.x_m + c * b_c.y_m,
                std::remainder(a_b.yaw_rad + b_c.yaw_rad, 2.0 * M_PI)};
}

Pose2D invertPose(const Pose2D& a_b)
{
  const double c = std::cos(a_b.yaw_rad), s = std::sin(a_b.yaw_rad);
  return Pose2D{-c * a_b.x_m - s * a_b.y_m, s * a_b.x_m - c * a_b.y_m, std::remainder(-a_b.yaw_rad, 2.0 * M_PI)};
}

std::string LocalizerConfig::validate() const
{
  const std::string registration_error = registration.validate();
  if (!registration_error.empty())
    return registration_error;
  if (!(std::isfinite(min_obstacle_height_m) && std::isfinite(max_obstacle_height_m) &&
        min_obstacle_height_m < max_obstacle_height_m))
    return "need finite min_obstacle_height_m < max_obstacle_height_m";
  if (!(std::isfinite(scan_cell_m) && scan_cell_m > 0.0))
    return "scan_cell_m must be positive";
  if (min_cell_points < 1)
    return "min_cell_points must be at least 1";
  if (!(misfit_min_free_fraction > 0.0 && misfit_min_free_fraction <= 1.0))
    return "misfit_min_free_fraction must be in (0, 1]";
  if (!(std::isfinite(misfit_margin_m) && misfit_margin_m >= 0.0))
    return "misfit_margin_m must be zero or positive";
  if (lost_after_misfits < 0)
    return "lost_after_misfits must be zero or positive";
  return "";
}

Localizer::Localizer(const LocalizerConfig& config) : config_(validated(config)), registration_(config_.registration) {}

void Localizer::setInitialPose(const Pose2D& map_base, const Pose2D& odom_base, const Eigen::Matrix3d& covariance)
{
  std::lock_guard<std::mutex> lock(mutex_);
  initial_map_from_odom_ = composePoses(map_base, invertPose(odom_base));
  map_from_odom_ = initial_map_from_odom_;
  initial_covariance_ = covariance;
  initialized_ = true;
  clearMisfits();
  ++epoch_;
}

void Localizer::reset()
{
  std::lock_guard<std::mutex> lock(mutex_);
  map_from_odom_ = initial_map_from_odom_;
  has_last_stamp_ = false;
  clearMisfits();
  ++epoch_;
}

bool Localizer::checkStamp(double stamp_s, double* last_stamp_s)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const bool backwards = has_last_stamp_ && stamp_s < last_stamp_s_;
  if (backwards)
  {
    if (last_stamp_s)
      *last_stamp_s = last_stamp_s_;
    map_from_odom_ = initial_map_from_odom_;
    clearMisfits();
    ++epoch_;
  }
  has_last_stamp_ = true;
  last_stamp_s_ = stamp_s;
  return backwards;
}

bool Localizer::mapFromOdom(Pose2D* map_from_odom) const
{
  std::lock_guard<std::mutex> lock(mutex_);
  *map_from_odom = map_from_odom_;
  return initialized_;
}

void Localizer::clearMisfits()
{
  consecutive_misfits_ = 0;
  lost_ = false;
}

bool Localizer::lost(int* consecutive_misfits) const
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (consecutive_misfits)
    *consecutive_misfits = consecutive_misfits_;
  return lost_;
}

LocalizationResult Localizer::localize(const std::vector<MapFrame>& frames_local, const Pose2D& odom_base,
                                       const RegistrationReference& reference)
{
  const std::vector<Eigen::Vector2d>& points_map = reference.points_map;
  LocalizationResult result;
  RegistrationResult& r = result.registration;
  bool initialized;
  std::uint64_t epoch;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    initialized = initialized_;
    epoch = epoch_;
    result.map_from_odom = map_from_odom_;
    result.covariance = initial_covariance_;
    result.consecutive_misfits = consecutive_misfits_;
    result.lost = lost_;
  }
  result.guess_map_base = composePoses(result.map_from_odom, odom_base);
  result.pose_map_base = result.guess_map_base;
  r.pose_map = result.guess_map_base;
  const std::vector<Eigen::Vector2d> points_local =
      obstaclePoints2D(frames_local, config_.min_obstacle_height_m, config_.max_obstacle_height_m, config_.scan_cell_m,
                       static_cast<std::size_t>(config_.min_cell_points));
  result.local_points = points_local.size();
  result.map_points = points_map.size();

  const double u = config_.registration.unconstrained_sigma_m;
  const auto reject = [&](std::string reason)
  {
    r.accepted = false;
    r.reason = std::move(reason);
    result.bootstrap = false;
    result.pose_map_base = result.guess_map_base;
    result.covariance = Eigen::Vector3d::Constant(u * u).asDiagonal();
    return result;
  };
  if (!initialized)
    return reject("no initial pose yet (map -> odom unknown)");
  if (points_local.empty())
    return reject("empty local map: no obstacle point between min_obstacle_height_m and max_obstacle_height_m");

  if (points_map.empty())
  {
    // The first local map defines the map: it goes in at the odometry guess, and map -> odom stays.
    const auto min_points = static_cast<std::size_t>(config_.registration.min_matched_points);
    if (points_local.size() < min_points)
      return reject("too few obstacle points for the first local map: " + std::to_string(points_local.size()) +
                    " < min_matched_points " + std::to_string(min_points));
    result.bootstrap = true;
    r.accepted = true;
  }
  else
  {
    r = registration_.registerLocalMap(reference, points_local, result.guess_map_base);
    if (!r.accepted)
    {
      result.free_fraction_at_guess =
          deepInFreeFraction(points_local, result.guess_map_base, reference.is_free, config_.misfit_margin_m);
      result.misfit = result.free_fraction_at_guess >= config_.misfit_min_free_fraction;
      if (result.misfit)
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (epoch == epoch_)
        {
          ++consecutive_misfits_;
          lost_ = lost_ || (config_.lost_after_misfits > 0 && consecutive_misfits_ >= config_.lost_after_misfits);
        }
        result.consecutive_misfits = consecutive_misfits_;
        result.lost = lost_;
      }
      return reject(r.reason);
    }
    result.pose_map_base = r.pose_map;
    result.covariance = r.covariance;
  }

  std::lock_guard<std::mutex> lock(mutex_);
  if (epoch != epoch_)
  {
    result.map_from_odom = map_from_odom_;
    return reject("the estimate was reset or re-initialised during the registration");
  }
  if (!result.bootstrap)
    map_from_odom_ = composePoses(result.pose_map_base, invertPose(odom_base));
  result.map_from_odom = map_from_odom_;
  clearMisfits();
  result.consecutive_misfits = 0;
  result.lost = false;
  return result;
}

}  // namespace trinocular_nbv
