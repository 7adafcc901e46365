#include "trinocular_nbv/core/cloud_filter.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <pcl/common/transforms.h>
#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
// VoxelGrid and its base are instantiated for our own point type here.
#include <pcl/filters/impl/voxel_grid.hpp>
#include <pcl/impl/pcl_base.hpp>

namespace trinocular_nbv
{

std::string CloudFilterConfig::validate() const
{
  if (height_band_enabled && !(std::isfinite(min_height_m) && std::isfinite(max_height_m) && min_height_m < max_height_m))
    return "height band needs finite min_height_m < max_height_m";
  if (voxel_enabled && !(std::isfinite(voxel_leaf_m) && voxel_leaf_m >= 1e-3))
    return "voxel_leaf_m must be at least 0.001 m";
  if (outlier_enabled && !(std::isfinite(outlier_radius_m) && outlier_radius_m > 0.0))
    return "outlier_radius_m must be positive";
  if (outlier_enabled && outlier_min_neighbours < 1)
    return "outlier_min_neighbours must be at least 1";
  return "";
}

CloudFilter::CloudFilter(const CloudFilterConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("cloud filter: " + error);
}

void CloudFilter::filter(const pcl::PointCloud<StripePointXYZ>& cloud_source, const Eigen::Isometry3f& T_target_source,
                         pcl::PointCloud<StripePointXYZ>* cloud_target, CloudFilterStats* stats) const
{
  CloudFilterStats counts;
  counts.input = cloud_source.size();

  // Transform and height band in one pass, dropping non-finite points on the way.
  auto banded = std::make_shared<pcl::PointCloud<StripePointXYZ>>();
  banded->reserve(cloud_source.size());
  for (const StripePointXYZ& p : cloud_source)
  {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
    {
      ++counts.non_finite;
      continue;
    }
    StripePointXYZ q = p;
    q.getVector3fMap() = T_target_source * p.getVector3fMap();
    if (config_.height_band_enabled && (q.z < config_.min_height_m || q.z > config_.max_height_m))
      continue;
    banded->push_back(q);
  }
  counts.height_band = banded->size();

  pcl::PointCloud<StripePointXYZ>::Ptr voxelized = banded;
  if (config_.voxel_enabled && !banded->empty())
  {
    voxelized = std::make_shared<pcl::PointCloud<StripePointXYZ>>();
    pcl::VoxelGrid<StripePointXYZ> grid;
    const float leaf = static_cast<float>(config_.voxel_leaf_m);
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setInputCloud(banded);
    grid.filter(*voxelized);
  }
  counts.voxel = voxelized->size();

  cloud_target->clear();
  if (config_.outlier_enabled && !voxelized->empty())
  {
    // The neighbour search runs on a plain XYZ copy of the (already small) cloud so that PCL's
    // precompiled kd-tree serves; the kept indices then select the full points.
    auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    xyz->resize(voxelized->size());
    for (std::size_t i = 0; i < voxelized->size(); ++i)
      (*xyz)[i].getVector3fMap() = (*voxelized)[i].getVector3fMap();
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> outliers;
    outliers.setRadiusSearch(config_.outlier_radius_m);
    outliers.setMinNeighborsInRadius(config_.outlier_min_neighbours);
    outliers.setInputCloud(xyz);
    pcl::Indices kept;
    outliers.filter(kept);
    cloud_target->reserve(kept.size());
    for (const auto i : kept)
      cloud_target->push_back((*voxelized)[i]);
  }
  else
  {
    cloud_target->swap(*voxelized);
  }
  cloud_target->width = static_cast<std::uint32_t>(cloud_target->size());
  cloud_target->height = 1;
  cloud_target->is_dense = true;
  counts.output = cloud_target->size();
  if (stats)
    *stats = counts;
}

}  // namespace trinocular_nbv
