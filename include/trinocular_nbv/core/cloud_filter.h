#pragma once

#include <string>

#include <Eigen/Geometry>
#include <pcl/point_cloud.h>

#include "trinocular_nbv/core/stripe_point.h"

namespace trinocular_nbv
{

/// @brief Steps of the cloud filter, each optional; see config/cloud_filter.yaml for each key.
struct CloudFilterConfig
{
  bool height_band_enabled = true;  ///< keep points with min_height_m <= z <= max_height_m (target frame)
  double min_height_m = -0.1;       ///< lower edge of the height band [m]; below the floor, which mappers need
  double max_height_m = 2.0;        ///< upper edge of the height band [m]
  bool voxel_enabled = true;        ///< replace the points of each voxel by their centroid
  double voxel_leaf_m = 0.02;       ///< voxel edge [m]
  bool outlier_enabled = true;      ///< drop points with too few neighbours
  double outlier_radius_m = 0.06;   ///< neighbourhood radius of the outlier test [m]
  int outlier_min_neighbours = 2;   ///< fewest neighbours a kept point has within the radius

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/// @brief Counts of one filter run.
struct CloudFilterStats
{
  std::size_t input = 0;        ///< points in
  std::size_t non_finite = 0;   ///< NaN or infinite points dropped
  std::size_t height_band = 0;  ///< points left after the height band
  std::size_t voxel = 0;        ///< points left after the voxel grid
  std::size_t output = 0;       ///< points out
};

/**
 * @brief Transform, height band, voxel grid and radius outlier removal, in that order.
 *
 * The order keeps the stage cheap: the band and the voxel grid are linear and shrink the cloud
 * several-fold before the neighbour search of the outlier test, which is the costly step (PCL's
 * statistical outlier removal on a full frame alone takes tens of milliseconds). The voxel grid also
 * evens the density, so one radius and neighbour count suit near and far points.
 * Immutable after construction: filter() is thread-safe.
 */
class CloudFilter
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit CloudFilter(const CloudFilterConfig& config);

  /**
   * @param[in] cloud_source input points in the source frame
   * @param[in] T_target_source pose of the source frame in the target frame
   * @param[out] cloud_target filtered points in the target frame
   * @param[out] stats counts (may be null)
   */
  void filter(const pcl::PointCloud<StripePointXYZ>& cloud_source, const Eigen::Isometry3f& T_target_source,
              pcl::PointCloud<StripePointXYZ>* cloud_target, CloudFilterStats* stats) const;

  const CloudFilterConfig& config() const { return config_; }

private:
  CloudFilterConfig config_;
};

}  // namespace trinocular_nbv
