#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/cloud_filter.h"

namespace trinocular_nbv
{
namespace
{
StripePointXYZ point(float x, float y, float z)
{
  StripePointXYZ p;
  p.x = x;
  p.y = y;
  p.z = z;
  p.intensity = 100.0f;
  p.stripe = 7;
  return p;
}

// A dense vertical wall patch at x = 1.5 m from z = 0 to 2.5 m, 5 mm spacing.
pcl::PointCloud<StripePointXYZ> wall()
{
  pcl::PointCloud<StripePointXYZ> cloud;
  for (float y = -0.3f; y <= 0.3f; y += 0.005f)
    for (float z = 0.0f; z <= 2.5f; z += 0.005f)
      cloud.push_back(point(1.5f, y, z));
  return cloud;
}

CloudFilterConfig allOff()
{
  CloudFilterConfig config;
  config.height_band_enabled = false;
  config.voxel_enabled = false;
  config.outlier_enabled = false;
  return config;
}
}  // namespace

TEST(CloudFilter, TransformsIntoTheTargetFrame)
{
  pcl::PointCloud<StripePointXYZ> cloud;
  cloud.push_back(point(1.0f, 2.0f, 3.0f));
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(float(M_PI / 2), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  T.translation() << 0.5f, 0.0f, 1.0f;
  pcl::PointCloud<StripePointXYZ> out;
  CloudFilter(allOff()).filter(cloud, T, &out, nullptr);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].x, 0.5f - 2.0f, 1e-6);
  EXPECT_NEAR(out[0].y, 1.0f, 1e-6);
  EXPECT_NEAR(out[0].z, 4.0f, 1e-6);
  EXPECT_EQ(out[0].stripe, 7);
  EXPECT_FLOAT_EQ(out[0].intensity, 100.0f);
}

TEST(CloudFilter, HeightBandKeepsTheBandOnly)
{
  CloudFilterConfig config = allOff();
  config.height_band_enabled = true;
  config.min_height_m = 0.5;
  config.max_height_m = 1.0;
  pcl::PointCloud<StripePointXYZ> out;
  CloudFilterStats stats;
  CloudFilter(config).filter(wall(), Eigen::Isometry3f::Identity(), &out, &stats);
  ASSERT_FALSE(out.empty());
  for (const auto& p : out)
  {
    EXPECT_GE(p.z, 0.5f);
    EXPECT_LE(p.z, 1.0f);
  }
  EXPECT_EQ(stats.height_band, out.size());
  EXPECT_LT(out.size(), wall().size() / 4);
}

TEST(CloudFilter, VoxelGridLeavesOnePointPerOccupiedVoxel)
{
  CloudFilterConfig config = allOff();
  config.voxel_enabled = true;
  config.voxel_leaf_m = 0.05;
  pcl::PointCloud<StripePointXYZ> out;
  const auto in = wall();
  CloudFilter(config).filter(in, Eigen::Isometry3f::Identity(), &out, nullptr);
  // The patch spans about 0.6 m x 2.5 m: roughly 12-13 by 50-51 voxels.
  EXPECT_GE(out.size(), 12u * 50u);
  EXPECT_LE(out.size(), 14u * 52u);
  for (const auto& p : out)
    EXPECT_NEAR(p.x, 1.5f, 1e-4);
}

TEST(CloudFilter, OutlierRemovalDropsIsolatedPoints)
{
  CloudFilterConfig config = allOff();
  config.voxel_enabled = true;
  config.outlier_enabled = true;
  auto cloud = wall();
  cloud.push_back(point(0.7f, 0.0f, 1.0f));
  cloud.push_back(point(2.5f, 1.0f, 0.3f));
  pcl::PointCloud<StripePointXYZ> out;
  CloudFilter(config).filter(cloud, Eigen::Isometry3f::Identity(), &out, nullptr);
  ASSERT_FALSE(out.empty());
  for (const auto& p : out)
    EXPECT_NEAR(p.x, 1.5f, 0.02) << "isolated point kept at " << p.x << " " << p.y << " " << p.z;
}

TEST(CloudFilter, NonFinitePointsAreDroppedAndCounted)
{
  auto cloud = wall();
  const std::size_t finite = cloud.size();
  cloud.push_back(point(std::numeric_limits<float>::quiet_NaN(), 0.0f, 1.0f));
  cloud.push_back(point(1.0f, std::numeric_limits<float>::infinity(), 1.0f));
  pcl::PointCloud<StripePointXYZ> out;
  CloudFilterStats stats;
  CloudFilter(allOff()).filter(cloud, Eigen::Isometry3f::Identity(), &out, &stats);
  EXPECT_EQ(stats.non_finite, 2u);
  EXPECT_EQ(out.size(), finite);
}

TEST(CloudFilter, EmptyInputGivesEmptyOutput)
{
  pcl::PointCloud<StripePointXYZ> out;
  CloudFilterStats stats;
  CloudFilter(CloudFilterConfig()).filter(pcl::PointCloud<StripePointXYZ>(), Eigen::Isometry3f::Identity(), &out,
                                          &stats);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(stats.output, 0u);
}

TEST(CloudFilter, InvalidConfigsAreRefused)
{
  const auto refused = [](auto change) {
    CloudFilterConfig config;
    change(&config);
    EXPECT_FALSE(config.validate().empty());
    EXPECT_THROW(CloudFilter{config}, std::invalid_argument);
  };
  refused([](CloudFilterConfig* c) { c->min_height_m = 2.0, c->max_height_m = 1.0; });
  refused([](CloudFilterConfig* c) { c->max_height_m = std::nan(""); });
  refused([](CloudFilterConfig* c) { c->voxel_leaf_m = 0.0; });
  refused([](CloudFilterConfig* c) { c->outlier_radius_m = -1.0; });
  refused([](CloudFilterConfig* c) { c->outlier_min_neighbours = 0; });
  EXPECT_TRUE(CloudFilterConfig().validate().empty());
}

}  // namespace trinocular_nbv
