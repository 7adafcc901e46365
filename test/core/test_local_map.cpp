#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/local_map.h"

namespace trinocular_nbv
{
namespace
{
TEST(LocalMap, TransformFramesRotatesAboutZAndShifts)
{
  MapFrame frame;
  frame.sensor_origin_map = Eigen::Vector3d(1.0, 0.0, 0.9);
  frame.points_map = {Eigen::Vector3f(2.0f, 1.0f, 0.5f)};
  const std::vector<MapFrame> out = transformFrames({frame}, Pose2D{10.0, 20.0, M_PI / 2});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NEAR(out[0].sensor_origin_map.x(), 10.0, 1e-12);
  EXPECT_NEAR(out[0].sensor_origin_map.y(), 21.0, 1e-12);
  EXPECT_DOUBLE_EQ(out[0].sensor_origin_map.z(), 0.9);
  EXPECT_NEAR(out[0].points_map[0].x(), 9.0f, 1e-5);
  EXPECT_NEAR(out[0].points_map[0].y(), 22.0f, 1e-5);
  EXPECT_FLOAT_EQ(out[0].points_map[0].z(), 0.5f);
}

TEST(LocalMap, ObstaclePointsKeepTheBandAndOnePointPerCell)
{
  MapFrame frame;
  frame.points_map = {
    Eigen::Vector3f(1.00f, 1.00f, 0.5f),   // the first of these three points of one 5 cm cell stands for it
    Eigen::Vector3f(1.01f, 1.02f, 1.5f),
    Eigen::Vector3f(1.04f, 1.01f, 1.0f),
    Eigen::Vector3f(1.06f, 1.00f, 0.5f),   // next cell: kept
    Eigen::Vector3f(-0.01f, -0.01f, 0.5f), // negative cell indices: kept
    Eigen::Vector3f(2.0f, 2.0f, 0.01f),    // floor: dropped
    Eigen::Vector3f(2.0f, 2.0f, 2.5f),     // above the band: dropped
    Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.0f, 1.0f),
  };
  const std::vector<Eigen::Vector2d> points = obstaclePoints2D({frame}, 0.05, 2.0, 0.05);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_NEAR(points[0].x(), 1.00, 1e-6);
  EXPECT_NEAR(points[0].y(), 1.00, 1e-6);
  EXPECT_NEAR(points[1].x(), 1.06, 1e-6);
  EXPECT_NEAR(points[2].x(), -0.01, 1e-6);
  // Only the cell of three points has the support of two or more.
  EXPECT_EQ(obstaclePoints2D({frame}, 0.05, 2.0, 0.05, 2).size(), 1u);
}

TEST(LocalMap, ObstaclePointMapKeepsMeasuredPointsAndCullsSurfacesFacingAway)
{
  // A 10 cm thick wall along y = 0: its south face seen from (0, -2), its north face from (0, 2).
  MapFrame south, north;
  south.sensor_origin_map = Eigen::Vector3d(0.0, -2.0, 0.9);
  north.sensor_origin_map = Eigen::Vector3d(0.0, 2.0, 0.9);
  for (int i = -10; i <= 10; ++i)
  {
    south.points_map.emplace_back(0.1f * i + 0.012f, -0.05f, 1.0f);
    north.points_map.emplace_back(0.1f * i + 0.012f, 0.05f, 1.0f);
  }
  north.points_map.emplace_back(0.112f, 0.07f, 1.2f);  // two more in one north cell: its first point stays
  north.points_map.emplace_back(0.112f, 0.06f, 1.3f);
  north.points_map.emplace_back(0.5f, 0.5f, 0.0f);     // floor: not an obstacle
  north.points_map.emplace_back(std::nanf(""), 0.5f, 1.0f);
  ObstaclePointMap map(0.05);
  map.insert({south, north}, 0.05, 2.0);
  EXPECT_EQ(map.size(), 42u);

  const std::vector<Eigen::Vector2d> from_north = map.pointsFacing(Eigen::Vector2d(0.0, 1.5), 5.0);
  ASSERT_EQ(from_north.size(), 21u);
  for (const Eigen::Vector2d& p : from_north)
    EXPECT_NEAR(p.y(), 0.05, 1e-6);  // measured points of the north face only
  EXPECT_EQ(map.pointsFacing(Eigen::Vector2d(0.0, -1.5), 5.0).size(), 21u);
  EXPECT_EQ(map.pointsFacing(Eigen::Vector2d(0.0, 1.5), 0.5).size(), 0u);  // the wall lies beyond the box
  // Only cells seen by two views: insert the north face once more, as another view.
  EXPECT_EQ(map.pointsFacing(Eigen::Vector2d(0.0, 1.5), 5.0, 2).size(), 0u);
  map.insert({north}, 0.05, 2.0);
  EXPECT_EQ(map.pointsFacing(Eigen::Vector2d(0.0, 1.5), 5.0, 2).size(), 21u);
  EXPECT_EQ(map.size(), 42u);
  // A cell dense in a single view is confirmed at once.
  MapFrame dense;
  dense.sensor_origin_map = Eigen::Vector3d(3.0, 2.0, 0.9);
  for (std::size_t i = 0; i < ObstaclePointMap::kDenseCellPoints; ++i)
    dense.points_map.emplace_back(3.012f, 0.05f, 0.1f + 0.05f * static_cast<float>(i));
  map.insert({dense}, 0.05, 2.0);
  EXPECT_EQ(map.pointsFacing(Eigen::Vector2d(3.0, 0.5), 0.6, 2).size(), 1u);
  map.clear();
  EXPECT_TRUE(map.empty());
  EXPECT_THROW(ObstaclePointMap(0.0), std::invalid_argument);
}

}  // namespace
}  // namespace trinocular_nbv
