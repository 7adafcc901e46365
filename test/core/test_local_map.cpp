#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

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
    Eigen::Vector3f(1.00f, 1.00f, 0.5f),   // of these three points of one 5 cm cell, the one nearest their
    Eigen::Vector3f(1.01f, 1.02f, 1.5f),   // centroid (1.017, 1.010) stands for it: no other lies in its window
    Eigen::Vector3f(1.04f, 1.01f, 1.0f),
    Eigen::Vector3f(1.06f, 1.00f, 0.5f),   // next cell: kept
    Eigen::Vector3f(-0.01f, -0.01f, 0.5f), // negative cell indices: kept
    Eigen::Vector3f(2.0f, 2.0f, 0.01f),    // floor: dropped
    Eigen::Vector3f(2.0f, 2.0f, 2.5f),     // above the band: dropped
    Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0.0f, 1.0f),
  };
  const std::vector<Eigen::Vector2d> points = obstaclePoints2D({frame}, 0.05, 2.0, 0.05);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_NEAR(points[0].x(), 1.01, 1e-6);
  EXPECT_NEAR(points[0].y(), 1.02, 1e-6);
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
  // Two more in one north cell, either side of its point: the point nearest the centroid stays.
  north.points_map.emplace_back(0.100f, 0.06f, 1.2f);
  north.points_map.emplace_back(0.124f, 0.06f, 1.3f);
  north.points_map.emplace_back(0.5f, 0.5f, 0.0f);     // floor: not an obstacle
  north.points_map.emplace_back(std::nanf(""), 0.5f, 1.0f);
  ObstaclePointMap map(0.05);
  map.insert({south, north}, 0.05, 2.0);
  EXPECT_EQ(map.size(), 42u);

  const std::vector<Eigen::Vector2d> from_north = map.referenceFacing(Eigen::Vector2d(0.0, 1.5), 5.0).points_map;
  ASSERT_EQ(from_north.size(), 21u);
  for (const Eigen::Vector2d& p : from_north)
    EXPECT_NEAR(p.y(), 0.05, 1e-6);  // measured points of the north face only
  EXPECT_EQ(map.referenceFacing(Eigen::Vector2d(0.0, -1.5), 5.0).points_map.size(), 21u);
  EXPECT_EQ(map.referenceFacing(Eigen::Vector2d(0.0, 1.5), 0.5).points_map.size(), 0u);  // the wall lies beyond the box
  // Only cells seen by two views: insert the north face once more, as another view.
  EXPECT_EQ(map.referenceFacing(Eigen::Vector2d(0.0, 1.5), 5.0, 2).points_map.size(), 0u);
  map.insert({north}, 0.05, 2.0);
  EXPECT_EQ(map.referenceFacing(Eigen::Vector2d(0.0, 1.5), 5.0, 2).points_map.size(), 21u);
  EXPECT_EQ(map.size(), 42u);
  // A cell dense in a single view is confirmed at once.
  MapFrame dense;
  dense.sensor_origin_map = Eigen::Vector3d(3.0, 2.0, 0.9);
  for (std::size_t i = 0; i < ObstaclePointMap::kDenseCellPoints; ++i)
    dense.points_map.emplace_back(3.012f, 0.05f, 0.1f + 0.05f * static_cast<float>(i));
  map.insert({dense}, 0.05, 2.0);
  EXPECT_EQ(map.referenceFacing(Eigen::Vector2d(3.0, 0.5), 0.6, 2).points_map.size(), 1u);
  map.clear();
  EXPECT_TRUE(map.empty());
  EXPECT_THROW(ObstaclePointMap(0.0), std::invalid_argument);
}

TEST(LocalMap, ObstaclePointsOfASurfaceOnACellBorderLieOnIt)
{
  // A wall face at x = 1 (a border of 5 cm cells) seen at 3 m: 1 cm of noise across it. Each cell holds half
  // of that noise; its mean, or the point nearest it, lies 8 mm off the face.
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::uniform_real_distribution<float> along(0.0f, 1.0f);
  MapFrame frame;
  frame.sensor_origin_map = Eigen::Vector3d(4.0, 0.5, 0.9);
  for (int i = 0; i < 4000; ++i)
    frame.points_map.emplace_back(1.0f + noise(rng), along(rng), 1.0f);
  const std::vector<Eigen::Vector2d> points = obstaclePoints2D({frame}, 0.05, 2.0, 0.05, 3);
  ASSERT_EQ(points.size(), 40u);  // 20 cells either side of the border
  double mean_offset_m = 0.0;
  for (const Eigen::Vector2d& p : points)
  {
    EXPECT_NEAR(p.x(), 1.0, 0.008);
    mean_offset_m += std::abs(p.x() - 1.0) / static_cast<double>(points.size());
  }
  std::printf("cell border: mean |x - 1| of the cells' points %.2f mm\n", 1e3 * mean_offset_m);
  EXPECT_LT(mean_offset_m, 0.005);
}

TEST(LocalMap, ObstaclePointsOfAFarNoisySurfaceLieOnIt)
{
  // A door jamb's face at x = 1 (a border of 5 cm cells) seen from 3 m: 2 cm of depth noise across it. A
  // window of 0.3 cell (1.5 cm) stops on bumps of that noise, its points 11 mm off on average and up to 16 mm;
  // widened to the noise, it finds the face.
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  std::uniform_real_distribution<float> along(0.0f, 0.5f);
  MapFrame frame;
  frame.sensor_origin_map = Eigen::Vector3d(4.0, 0.25, 0.9);
  for (int i = 0; i < 2000; ++i)
    frame.points_map.emplace_back(1.0f + noise(rng), along(rng), 1.0f);
  // The points of the face (those beyond half a cell stand for the tails of the noise).
  std::vector<Eigen::Vector2d> points;
  for (const Eigen::Vector2d& p : obstaclePoints2D({frame}, 0.05, 2.0, 0.05, 3))
    if (std::abs(p.x() - 1.0) < 0.025)
      points.push_back(p);
  ASSERT_GE(points.size(), 10u);
  double mean_offset_m = 0.0, worst_offset_m = 0.0;
  for (const Eigen::Vector2d& p : points)
  {
    mean_offset_m += std::abs(p.x() - 1.0) / static_cast<double>(points.size());
    worst_offset_m = std::max(worst_offset_m, std::abs(p.x() - 1.0));
  }
  std::printf("noisy face: mean |x - 1| %.2f mm, worst %.2f mm over %zu cells\n", 1e3 * mean_offset_m,
              1e3 * worst_offset_m, points.size());
  EXPECT_LT(mean_offset_m, 0.005);
  EXPECT_LT(worst_offset_m, 0.012);
}

TEST(LocalMap, ObstaclePointMapRefinesACellFromANearerViewOfTheSameSide)
{
  // The south face (y = 0) of a wall along x, first seen from 3 m with a 2 cm error, as a far stereo view
  // gives; then from farther (2.5 m is not nearer than 0.8 of 3 m), from its other side, and from 1 m.
  const auto face = [](double origin_y_m, float face_y_m)
  {
    MapFrame frame;
    frame.sensor_origin_map = Eigen::Vector3d(0.5, origin_y_m, 0.9);
    for (int i = 0; i < 100; ++i)
      for (float z : {0.5f, 1.0f})
        frame.points_map.emplace_back(0.0025f + 0.01f * static_cast<float>(i), face_y_m, z);
    return frame;
  };
  const auto faceY = [](const ObstaclePointMap& map, double centre_y_m)
  {
    const std::vector<Eigen::Vector2d> points = map.referenceFacing(Eigen::Vector2d(0.5, centre_y_m), 5.0).points_map;
    double y_m = 0.0;
    for (const Eigen::Vector2d& p : points)
      y_m += p.y() / static_cast<double>(points.size());
    return points.empty() ? std::numeric_limits<double>::quiet_NaN() : y_m;
  };
  ObstaclePointMap map(0.05);
  map.insert({face(-3.0, 0.02f)}, 0.05, 2.0);
  ASSERT_EQ(map.size(), 20u);
  EXPECT_NEAR(faceY(map, -1.0), 0.02, 1e-6);
  map.insert({face(-2.5, 0.01f)}, 0.05, 2.0);  // not near enough: kept
  EXPECT_NEAR(faceY(map, -1.0), 0.02, 1e-6);
  map.insert({face(1.0, 0.04f)}, 0.05, 2.0);  // nearer, but the other side: kept, and still facing south
  EXPECT_NEAR(faceY(map, -1.0), 0.02, 1e-6);
  EXPECT_TRUE(std::isnan(faceY(map, 1.0)));
  map.insert({face(-1.0, 0.001f)}, 0.05, 2.0);  // nearer, same side: replaces
  EXPECT_NEAR(faceY(map, -1.0), 0.001, 1e-6);
  EXPECT_EQ(map.size(), 20u);
  // Every view counted, replaced or not.
  EXPECT_EQ(map.referenceFacing(Eigen::Vector2d(0.5, -1.0), 5.0, 4).points_map.size(), 20u);
  map.insert({face(-3.0, 0.03f)}, 0.05, 2.0);  // farther again: kept
  EXPECT_NEAR(faceY(map, -1.0), 0.001, 1e-6);
}

TEST(LocalMap, ObstaclePointMapTellsTheSideOfAnObliquelySeenFace)
{
  // The north face (y = 0.05) of a 10 cm wall along x, seen at 20 to 40 degrees from (-2.5, 1.5). From
  // (-1, -0.5), south of the wall, that viewing direction still points toward the query, so a test on it
  // alone would hand the north face to a robot that sees the south one; the face's normal does not.
  MapFrame north;
  north.sensor_origin_map = Eigen::Vector3d(-2.5, 1.5, 0.9);
  for (int i = 0; i <= 200; ++i)
    for (float z : {0.3f, 0.8f, 1.3f})
      north.points_map.emplace_back(-0.5f + 0.01f * static_cast<float>(i), 0.05f + 0.001f * static_cast<float>(i % 3),
                                    z);
  // And a corner: a 10 cm stub along y from (2, 0.05), whose corner cell holds two faces and gets no normal.
  for (int i = 0; i <= 10; ++i)
    for (float z : {0.3f, 0.8f, 1.3f})
      north.points_map.emplace_back(2.0f + 0.01f * static_cast<float>(i % 5 == 0 ? 0 : i),
                                    0.05f + 0.01f * static_cast<float>(i), z);
  ObstaclePointMap map(0.05);
  map.insert({north}, 0.05, 2.0);
  // From the south only the stub's cells without a normal, within 45 degrees of the direction they were seen from.
  for (const Eigen::Vector2d& p : map.referenceFacing(Eigen::Vector2d(-1.0, -0.5), 5.0).points_map)
    EXPECT_GT(p.x(), 1.95) << "north face handed to the south at " << p.transpose();
  const RegistrationReference from_north = map.referenceFacing(Eigen::Vector2d(-1.0, 1.0), 5.0);
  ASSERT_GE(from_north.points_map.size(), 39u);
  ASSERT_EQ(from_north.normals_map.size(), from_north.points_map.size());
  int with_normal = 0;
  for (std::size_t i = 0; i < from_north.points_map.size(); ++i)
  {
    const Eigen::Vector2d& p = from_north.points_map[i];
    const Eigen::Vector2d& n = from_north.normals_map[i];
    if (p.x() < 1.45)  // the cells of the face, but its last one, which holds a single column of points
    {
      EXPECT_GT(n.y(), 0.99) << "at " << p.transpose();  // the face's normal, toward the sensor's side
      ++with_normal;
    }
    else if (p.x() > 1.95 && p.x() < 2.05 && p.y() < 0.1)
    {
      EXPECT_EQ(n.norm(), 0.0) << "corner cell at " << p.transpose();
    }
  }
  EXPECT_EQ(with_normal, 39);  // the cells from x = -0.5 to 1.45
}

}  // namespace
}  // namespace trinocular_nbv
