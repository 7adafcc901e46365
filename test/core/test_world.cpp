#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{
namespace
{

TEST(World, ShippedWorldsLoad)
{
  struct Expected
  {
    std::string path;
    std::string name;
    std::size_t walls, obstacles, solids;
    Pose2D start;
    Eigen::Vector2d target;
  };
  const std::vector<Expected> table = {
    { "worlds/simple_room.yaml", "simple_room", 1, 4, 4 + 4, { 0.7, 0.6, 0.785 }, { 5.3, 4.4 } },
    { "worlds/office.yaml", "office", 11, 10, 14 + 10, { 1.0, 4.25, 0.0 }, { 13.0, 6.5 } },
    { "worlds/clutter.yaml", "clutter", 1, 10, 4 + 10, { 1.0, 1.0, 0.785 }, { 9.0, 9.2 } },
  };
  for (const Expected& e : table)
  {
    SCOPED_TRACE(e.path);
    const World world = loadWorld(e.path);
    EXPECT_EQ(world.name, e.name);
    EXPECT_EQ(world.walls.size(), e.walls);
    EXPECT_EQ(world.obstacles.size(), e.obstacles);
    EXPECT_EQ(world.solids().size(), e.solids);
    EXPECT_DOUBLE_EQ(world.start.x_m, e.start.x_m);
    EXPECT_DOUBLE_EQ(world.start.y_m, e.start.y_m);
    EXPECT_DOUBLE_EQ(world.start.yaw_rad, e.start.yaw_rad);
    ASSERT_TRUE(world.target.has_value());
    EXPECT_TRUE(world.target->isApprox(e.target));
  }
}

TEST(World, DefaultsAndHeights)
{
  const World office = loadWorld("worlds/office.yaml");
  EXPECT_DOUBLE_EQ(office.wall_height_m, 2.4);
  EXPECT_DOUBLE_EQ(office.walls[0].thickness_m, 0.12);
  EXPECT_DOUBLE_EQ(office.walls[0].height_m, 2.4);
  EXPECT_DOUBLE_EQ(office.obstacles[0].height_m, 0.75);
  EXPECT_DOUBLE_EQ(office.obstacles.back().height_m, 2.4);  // the pillar gives no height

  const World minimal = parseWorld("format: 1\nwalls:\n  - points: [[0, 0], [4, 0]]\nstart: [1, 1, 0]\n");
  EXPECT_DOUBLE_EQ(minimal.wall_height_m, 2.0);
  EXPECT_DOUBLE_EQ(minimal.walls[0].thickness_m, 0.1);
  EXPECT_DOUBLE_EQ(minimal.walls[0].height_m, 2.0);
  EXPECT_FALSE(minimal.target.has_value());
  EXPECT_TRUE(minimal.name.empty());
}

TEST(World, MalformedFilesAreRefusedWithTheirKey)
{
  const std::string start = "start: [1, 1, 0]\n";
  struct Case
  {
    std::string what;
    std::string yaml;
    std::string key;
  };
  const std::vector<Case> table = {
    { "format missing", start, "format" },
    { "format 2", "format: 2\n" + start, "format" },
    { "format not an integer", "format: one\n" + start, "format" },
    { "start missing", "format: 1\n", "start" },
    { "start too short", "format: 1\nstart: [1, 1]\n", "start" },
    { "start not a number", "format: 1\nstart: [1, x, 0]\n", "start[1]" },
    { "start inside an obstacle",
      "format: 1\nobstacles:\n  - points: [[0, 0], [2, 0], [2, 2], [0, 2]]\n" + start, "start" },
    { "start too close to an obstacle",
      "format: 1\nobstacles:\n  - points: [[1.1, 0], [2, 0], [2, 2], [1.1, 2]]\n" + start, "start" },
    { "target inside a wall", "format: 1\nwalls:\n  - points: [[0, 3], [4, 3]]\n" + start + "target: [2, 3.01]\n",
      "target" },
    { "target not two numbers", "format: 1\n" + start + "target: [2, 3, 4]\n", "target" },
    { "wall with one point", "format: 1\nwalls:\n  - points: [[0, 0], [4, 0]]\n  - points: [[0, 0]]\n" + start,
      "walls[1].points" },
    { "wall without points", "format: 1\nwalls:\n  - thickness: 0.1\n" + start, "walls[0].points" },
    { "wall with a repeated point", "format: 1\nwalls:\n  - points: [[0, 0], [4, 0], [4, 0]]\n" + start,
      "walls[0].points[2]" },
    { "negative thickness", "format: 1\nwalls:\n  - points: [[0, 0], [4, 0]]\n    thickness: -0.1\n" + start,
      "walls[0].thickness" },
    { "zero wall height", "format: 1\nwalls:\n  - points: [[0, 0], [4, 0]]\n    height: 0\n" + start,
      "walls[0].height" },
    { "negative wall_height", "format: 1\nwall_height: -2\n" + start, "wall_height" },
    { "polygon with two points", "format: 1\nobstacles:\n  - points: [[3, 3], [4, 4]]\n" + start,
      "obstacles[0].points" },
    { "non-number coordinate", "format: 1\nobstacles:\n  - points: [[3, 3], [4, abc], [4, 4]]\n" + start,
      "obstacles[0].points[1][1]" },
    { "point with three numbers", "format: 1\nobstacles:\n  - points: [[3, 3], [4, 3, 1], [4, 4]]\n" + start,
      "obstacles[0].points[1]" },
    { "infinite coordinate", "format: 1\nobstacles:\n  - points: [[3, 3], [4, .inf], [4, 4]]\n" + start,
      "obstacles[0].points[1][1]" },
    { "zero-area polygon", "format: 1\nobstacles:\n  - points: [[3, 3], [4, 4], [5, 5]]\n" + start,
      "obstacles[0].points" },
    { "self-intersecting polygon", "format: 1\nobstacles:\n  - points: [[3, 3], [5, 4], [5, 3], [3, 4.5]]\n" + start,
      "obstacles[0].points" },
    { "closed polygon", "format: 1\nobstacles:\n  - points: [[3, 3], [4, 3], [4, 4], [3, 3]]\n" + start,
      "obstacles[0].points[3]" },
    { "negative obstacle height",
      "format: 1\nobstacles:\n  - points: [[3, 3], [4, 3], [4, 4]]\n    height: -1\n" + start,
      "obstacles[0].height" },
    { "unknown key", "format: 1\nobstacle: []\n" + start, "obstacle" },
    { "unknown wall key", "format: 1\nwalls:\n  - points: [[0, 0], [4, 0]]\n    thikness: 0.1\n" + start,
      "walls[0].thikness" },
    { "walls not a list", "format: 1\nwalls: 3\n" + start, "walls" },
    { "not a mapping", "- 1\n- 2\n", "yaml" },
    { "syntax error", "format: [1\n", "yaml" },
  };
  for (const Case& c : table)
  {
    SCOPED_TRACE(c.what);
    try
    {
      parseWorld(c.yaml);
      ADD_FAILURE() << "accepted";
    }
    catch (const WorldFileError& e)
    {
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("world file: " + c.key + ": ", 0), 0u) << e.what();
    }
  }
}

TEST(World, MessageReadsKeyThenReason)
{
  try
  {
    parseWorld("format: 1\nwalls:\n  - points: [[0, 0], [4, 0]]\n  - points: [[0, 0], [4, 0]]\n"
               "  - points: [[1, 1]]\nstart: [1, 2, 0]\n");
    FAIL() << "accepted";
  }
  catch (const WorldFileError& e)
  {
    EXPECT_STREQ(e.what(), "world file: walls[2].points: needs at least two points");
  }
}

TEST(World, UnreadableFileIsRefused)
{
  try
  {
    loadWorld("worlds/no_such_world.yaml");
    FAIL() << "accepted";
  }
  catch (const WorldFileError& e)
  {
    EXPECT_EQ(e.key(), "file");
  }
}

TEST(World, ClearanceIsAParameter)
{
  const std::string yaml =
      "format: 1\nobstacles:\n  - points: [[1.3, 0], [2, 0], [2, 2], [1.3, 2]]\nstart: [1, 1, 0]\n";
  EXPECT_NO_THROW(parseWorld(yaml));  // 0.3 m of the default 0.2 m
  EXPECT_THROW(parseWorld(yaml, 0.5), WorldFileError);
  EXPECT_THROW(parseWorld(yaml, -1.0), std::invalid_argument);
}

TEST(World, ObstaclesAreMadeCounterClockwise)
{
  const World world =
      parseWorld("format: 1\nobstacles:\n  - points: [[3, 3], [3, 4], [4, 4], [4, 3]]\nstart: [1, 1, 0]\n");
  const std::vector<Eigen::Vector2d>& p = world.obstacles[0].footprint;
  ASSERT_EQ(p.size(), 4u);
  double twice_area = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    const Eigen::Vector2d& a = p[i];
    const Eigen::Vector2d& b = p[(i + 1) % p.size()];
    twice_area += a.x() * b.y() - a.y() * b.x();
  }
  EXPECT_DOUBLE_EQ(twice_area, 2.0);
}

TEST(World, WallSegmentBecomesExtendedRectangle)
{
  const World world =
      parseWorld("format: 1\nwall_height: 2.5\nwalls:\n  - points: [[1, 2], [5, 2]]\n    thickness: 0.2\n"
                 "start: [3, 4, 0]\n");
  const std::vector<Prism> solids = world.solids();
  ASSERT_EQ(solids.size(), 1u);
  EXPECT_DOUBLE_EQ(solids[0].height_m, 2.5);
  const std::vector<Eigen::Vector2d> expected = { { 0.9, 1.9 }, { 5.1, 1.9 }, { 5.1, 2.1 }, { 0.9, 2.1 } };
  ASSERT_EQ(solids[0].footprint.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
  {
    EXPECT_NEAR((solids[0].footprint[i] - expected[i]).norm(), 0.0, 1e-12) << "corner " << i;
  }

  Eigen::Vector2d lo, hi;
  world.bounds(&lo, &hi);
  EXPECT_NEAR((lo - Eigen::Vector2d(0.9, 1.9)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((hi - Eigen::Vector2d(5.1, 2.1)).norm(), 0.0, 1e-12);
}

TEST(World, DiagonalWallSegmentBox)
{
  const World world =
      parseWorld("format: 1\nwalls:\n  - points: [[0, 0], [3, 4]]\n    thickness: 0.2\nstart: [3, 0, 0]\n");
  const Prism box = world.solids().at(0);
  const Eigen::Vector2d along(0.06, 0.08), across(-0.08, 0.06);  // 0.1 m each way
  const std::vector<Eigen::Vector2d> expected = { -along - across, Eigen::Vector2d(3, 4) + along - across,
                                                  Eigen::Vector2d(3, 4) + along + across, -along + across };
  for (std::size_t i = 0; i < expected.size(); ++i)
  {
    EXPECT_NEAR((box.footprint[i] - expected[i]).norm(), 0.0, 1e-12) << "corner " << i;
  }
}

TEST(World, PointInPolygon)
{
  // An L shape, counter-clockwise.
  const std::vector<Eigen::Vector2d> l_shape = { { 0, 0 }, { 2, 0 }, { 2, 1 }, { 1, 1 }, { 1, 2 }, { 0, 2 } };
  struct Case
  {
    Eigen::Vector2d point;
    bool inside;
  };
  const std::vector<Case> table = {
    { { 0.5, 0.5 }, true },  { { 1.5, 0.5 }, true },  { { 0.5, 1.5 }, true },  { { 1.5, 1.5 }, false },
    { { -0.1, 0.5 }, false }, { { 2.5, 0.5 }, false }, { { 0.5, 2.5 }, false }, { { 0.0, 0.5 }, false },
    { { 1.0, 1.5 }, false }, { { 1.5, 1.0 }, false },
  };
  for (const Case& c : table)
  {
    EXPECT_EQ(pointInPolygon(l_shape, c.point), c.inside) << c.point.transpose();
  }
}

}  // namespace
}  // namespace trinocular_nbv
