#include "trinocular_nbv/core/grid_navigation.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace trinocular_nbv
{
namespace
{

constexpr double kRes = 0.05;
constexpr int8_t kEmpty = 0;
constexpr int8_t kOccupied = 100;
constexpr int8_t kUnseen = -1;

PlanningGrid makeGrid(int width, int height, int8_t value, double resolution_m = kRes)
{
  PlanningGrid grid;
  grid.width = width;
  grid.height = height;
  grid.resolution_m = resolution_m;
  grid.values.assign(static_cast<std::size_t>(width) * height, value);
  return grid;
}

/// Sets cells [ix0, ix1) x [iy0, iy1), clipped to the grid.
void fillCells(PlanningGrid* grid, int ix0, int iy0, int ix1, int iy1, int8_t value)
{
  for (int iy = std::max(0, iy0); iy < std::min(grid->height, iy1); ++iy)
    for (int ix = std::max(0, ix0); ix < std::min(grid->width, ix1); ++ix)
      grid->values[grid->index(ix, iy)] = value;
}

/// Sets every cell whose centre lies within radius_m of centre_m and passes the filter.
void fillDisc(PlanningGrid* grid, const Eigen::Vector2d& centre_m, double radius_m, int8_t value,
              const std::function<bool(const Eigen::Vector2d&)>& filter = nullptr)
{
  for (int iy = 0; iy < grid->height; ++iy)
    for (int ix = 0; ix < grid->width; ++ix)
    {
      const Eigen::Vector2d c(grid->centreX(ix), grid->centreY(iy));
      if ((c - centre_m).norm() <= radius_m && (!filter || filter(c)))
        grid->values[grid->index(ix, iy)] = value;
    }
}

/// An empty room of width x height cells with a one-cell occupied border.
PlanningGrid room(int width, int height)
{
  PlanningGrid grid = makeGrid(width, height, kOccupied);
  fillCells(&grid, 1, 1, width - 1, height - 1, kEmpty);
  return grid;
}

/// The hand-made grids below are laid out for a robot 0.5 m across (0.25 m radius, 0.05 m clearance), not
/// for whatever the package's default robot is.
GridNavigatorConfig testConfig()
{
  GridNavigatorConfig config;
  config.robot_radius_m = 0.25;
  config.clearance_m = 0.05;
  config.start_escape_radius_m = 0.30;
  return config;
}

GridNavigator navigatorOn(const PlanningGrid& grid, const GridNavigatorConfig& config = testConfig())
{
  GridNavigator nav(config);
  nav.setMap(grid);
  return nav;
}

Pose2D pose(double x_m, double y_m, double yaw_rad = 0.0)
{
  Pose2D p;
  p.x_m = x_m;
  p.y_m = y_m;
  p.yaw_rad = yaw_rad;
  return p;
}

/// Every point sampled every 1/20 cell along every segment satisfies ok(x, y).
::testing::AssertionResult segmentsSatisfy(const std::vector<Eigen::Vector2d>& waypoints,
                                           const std::function<bool(double, double)>& ok)
{
  for (std::size_t k = 1; k < waypoints.size(); ++k)
  {
    const Eigen::Vector2d a = waypoints[k - 1], b = waypoints[k];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / (kRes / 20.0))));
    for (int s = 0; s <= steps; ++s)
    {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(s) / steps);
      if (!ok(p.x(), p.y()))
        return ::testing::AssertionFailure()
               << "segment " << k << " leaves the allowed cells at (" << p.x() << ", " << p.y() << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

double polylineLength(const std::vector<Eigen::Vector2d>& waypoints)
{
  double length = 0.0;
  for (std::size_t k = 1; k < waypoints.size(); ++k)
    length += (waypoints[k] - waypoints[k - 1]).norm();
  return length;
}

TEST(GridNavigator, InvalidConfigRefused)
{
  GridNavigatorConfig c;
  EXPECT_TRUE(c.validate().empty());
  const std::vector<std::function<void(GridNavigatorConfig*)>> breakers = {
      [](GridNavigatorConfig* k) { k->robot_radius_m = 0.0; },
      [](GridNavigatorConfig* k) { k->robot_radius_m = std::nan(""); },
      [](GridNavigatorConfig* k) { k->clearance_m = -0.01; },
      [](GridNavigatorConfig* k) { k->max_shift_m = -1.0; },
      [](GridNavigatorConfig* k) { k->max_shift_m = std::numeric_limits<double>::infinity(); },
      [](GridNavigatorConfig* k) { k->shift_step_m = 0.0; },
      [](GridNavigatorConfig* k)
      {
        k->shift_step_m = 0.001;
        k->max_shift_m = 2.0;
      },
      [](GridNavigatorConfig* k) { k->start_escape_radius_m = -0.1; },
      [](GridNavigatorConfig* k) { k->start_escape_radius_m = 0.51; },
  };
  for (std::size_t i = 0; i < breakers.size(); ++i)
  {
    GridNavigatorConfig bad;
    breakers[i](&bad);
    EXPECT_FALSE(bad.validate().empty()) << "breaker " << i;
    EXPECT_THROW(GridNavigator{bad}, std::invalid_argument) << "breaker " << i;
  }
}

TEST(GridNavigator, MalformedGridRefused)
{
  GridNavigator nav;
  PlanningGrid g = makeGrid(4, 3, kEmpty);
  g.values.pop_back();
  EXPECT_THROW(nav.setMap(g), std::invalid_argument);
  g = makeGrid(4, 3, kEmpty);
  g.resolution_m = 0.0;
  EXPECT_THROW(nav.setMap(g), std::invalid_argument);
  g = makeGrid(4, 3, kEmpty);
  g.width = -4;
  EXPECT_THROW(nav.setMap(g), std::invalid_argument);
  EXPECT_NO_THROW(nav.setMap(makeGrid(0, 0, kEmpty)));
  EXPECT_FALSE(nav.validCell(0, 0));
  EXPECT_THROW(nav.distanceToOccupiedM(0, 0), std::out_of_range);
}

// Both fields exactly equal a brute force over all cells, and validity follows its definition.
TEST(GridNavigator, DistanceTransformMatchesBruteForce)
{
  struct Case
  {
    int width, height;
    double p_occupied, p_unseen, resolution_m;
  };
  const std::vector<Case> cases = {
      {1, 1, 0.0, 0.0, 0.05},      {1, 9, 0.2, 0.0, 0.05},     {9, 1, 0.0, 0.2, 0.05},     {17, 23, 0.0, 0.0, 0.05},
      {17, 23, 0.01, 0.0, 0.05},   {40, 31, 0.02, 0.02, 0.05}, {40, 31, 0.3, 0.3, 0.05},   {31, 40, 0.9, 0.05, 0.05},
      {64, 48, 0.005, 0.01, 0.05}, {64, 48, 0.01, 0.005, 0.1}, {50, 50, 0.003, 0.0, 0.02},
  };
  std::mt19937 rng(7);
  for (const Case& c : cases)
  {
    PlanningGrid g = makeGrid(c.width, c.height, kEmpty, c.resolution_m);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int8_t& v : g.values)
    {
      const double x = u(rng);
      // Also values other than 0 / 100 / -1, which the grid reads by threshold.
      v = x < c.p_occupied                ? (x < 0.5 * c.p_occupied ? kOccupied : 70)
          : x < c.p_occupied + c.p_unseen ? kUnseen
                                          : (x < 0.9 ? kEmpty : 30);
    }
    GridNavigator nav = navigatorOn(g);
    const GridNavigatorConfig& k = nav.config();
    const double r2 = k.robot_radius_m * k.robot_radius_m + 1e-12;
    const double rc2 = (k.robot_radius_m + k.clearance_m) * (k.robot_radius_m + k.clearance_m) + 1e-12;
    for (int iy = 0; iy < g.height; ++iy)
      for (int ix = 0; ix < g.width; ++ix)
      {
        // Outside the grid counts as non-empty; no cell is farther than this from the outside.
        const int pad = std::max(g.width, g.height) / 2 + 2;
        int64_t best_non_empty = std::numeric_limits<int64_t>::max();
        int64_t best_occupied = std::numeric_limits<int64_t>::max();
        bool footprint_clear = true, clearance_kept = true;
        for (int qy = -pad; qy < g.height + pad; ++qy)
          for (int qx = -pad; qx < g.width + pad; ++qx)
          {
            const int64_t d2 = static_cast<int64_t>(qx - ix) * (qx - ix) + static_cast<int64_t>(qy - iy) * (qy - iy);
            const double d2_m = d2 * c.resolution_m * c.resolution_m;
            if (!g.empty(qx, qy))
            {
              best_non_empty = std::min(best_non_empty, d2);
              if (d2_m <= r2)
                footprint_clear = false;
            }
            if (g.occupied(qx, qy))
            {
              best_occupied = std::min(best_occupied, d2);
              if (d2_m <= rc2)
                clearance_kept = false;
            }
          }
        const double want_non_empty = std::sqrt(static_cast<double>(best_non_empty)) * c.resolution_m;
        const double want_occupied = best_occupied == std::numeric_limits<int64_t>::max()
                                         ? std::numeric_limits<double>::infinity()
                                         : std::sqrt(static_cast<double>(best_occupied)) * c.resolution_m;
        ASSERT_DOUBLE_EQ(nav.distanceToNonEmptyM(ix, iy), want_non_empty)
            << c.width << "x" << c.height << " cell " << ix << "," << iy;
        ASSERT_EQ(nav.distanceToOccupiedM(ix, iy), want_occupied)
            << c.width << "x" << c.height << " cell " << ix << "," << iy;
        ASSERT_EQ(nav.validCell(ix, iy), g.empty(ix, iy) && footprint_clear && clearance_kept)
            << c.width << "x" << c.height << " cell " << ix << "," << iy;
      }
  }
}

// A 4 m x 3 m room split at x = 2 m by a wall 0.1 m thick with a door centred on y = 1.5 m.
TEST(GridNavigator, DoorNarrowerThanRobotIsRefused)
{
  struct Case
  {
    double door_m;
    bool passes;
  };
  // Robot 0.5 m across plus 0.05 m clearance each side: needs more than 0.6 m between wall cell centres.
  for (const Case& c : std::vector<Case>{{0.40, false}, {0.50, false}, {0.70, true}, {0.90, true}})
  {
    PlanningGrid g = room(80, 60);
    const int n = static_cast<int>(std::lround(c.door_m / kRes));
    fillCells(&g, 40, 0, 42, 60, kOccupied);
    fillCells(&g, 40, 30 - n / 2, 42, 30 - n / 2 + n, kEmpty);
    GridNavigator nav = navigatorOn(g);
    const Eigen::Vector2d robot(1.0, 1.5), goal(3.0, 1.5);
    ASSERT_TRUE(nav.setRobot(robot));
    ASSERT_TRUE(nav.validAt(goal.x(), goal.y()));
    const Positioning p = nav.checkPositioning(pose(goal.x(), goal.y()));
    std::vector<Eigen::Vector2d> waypoints;
    double length = 0.0;
    std::string error;
    const bool planned = nav.planPath(robot, goal, &waypoints, &length, &error);
    EXPECT_EQ(p.accepted, c.passes) << c.door_m;
    EXPECT_EQ(planned, c.passes) << c.door_m;
    if (c.passes)
    {
      EXPECT_EQ(p.shift_m, 0.0);
      EXPECT_NEAR(p.path_length_m, 2.0, kRes) << c.door_m;
      EXPECT_NEAR(length, 2.0, kRes) << c.door_m;
      EXPECT_TRUE(segmentsSatisfy(waypoints, [&](double x, double y) { return nav.validAt(x, y); }));
    }
    else
    {
      EXPECT_EQ(p.rejection, "unreachable") << c.door_m;
      EXPECT_EQ(error, "goal unreachable") << c.door_m;
      int ix = 0, iy = 0;
      g.cellOf(goal.x(), goal.y(), &ix, &iy);
      EXPECT_TRUE(std::isinf(nav.gridPathLengthM(ix, iy)));
    }
  }
}

TEST(GridNavigator, PoseTooCloseToWallIsShifted)
{
  const PlanningGrid g = room(80, 60);  // the right wall's face is at x = 3.95 m
  GridNavigator nav = navigatorOn(g);
  ASSERT_TRUE(nav.setRobot(Eigen::Vector2d(1.0, 1.5)));
  ASSERT_FALSE(nav.validAt(3.85, 1.5));

  // Facing the wall: stepping straight back is tried first; the valid cells end at x = 3.65 m.
  const Positioning back = nav.checkPositioning(pose(3.85, 1.5, 0.0));
  ASSERT_TRUE(back.accepted) << back.rejection;
  EXPECT_TRUE(nav.validAt(back.pose.x_m, back.pose.y_m));
  EXPECT_NEAR(back.pose.y_m, 1.5, 1e-9);
  EXPECT_GE(back.shift_m, 0.2);
  EXPECT_LE(back.shift_m, 0.25 + 1e-9);
  EXPECT_EQ(back.pose.yaw_rad, 0.0);
  EXPECT_NEAR(std::hypot(back.pose.x_m - 3.85, back.pose.y_m - 1.5), back.shift_m, 1e-9);
  EXPECT_NEAR(back.path_length_m, std::hypot(back.pose.x_m - 1.0, back.pose.y_m - 1.5), kRes);

  // Facing along the wall: the ring search still finds the nearest valid side within one ring step.
  const Positioning side = nav.checkPositioning(pose(3.85, 1.5, M_PI / 2));
  ASSERT_TRUE(side.accepted) << side.rejection;
  EXPECT_TRUE(nav.validAt(side.pose.x_m, side.pose.y_m));
  EXPECT_LE(side.shift_m, 0.30 + 1e-9);
  EXPECT_EQ(side.pose.yaw_rad, M_PI / 2);

  // Inside a solid block deeper than max_shift_m: nothing to shift to.
  PlanningGrid block = room(80, 60);
  fillCells(&block, 20, 10, 60, 50, kOccupied);
  GridNavigator nav2 = navigatorOn(block);
  ASSERT_TRUE(nav2.setRobot(Eigen::Vector2d(0.5, 0.4)));
  const Positioning buried = nav2.checkPositioning(pose(2.0, 1.5));
  EXPECT_FALSE(buried.accepted);
  EXPECT_EQ(buried.rejection, "no valid position within 0.5 m");
  EXPECT_TRUE(std::isinf(buried.path_length_m));
}

/// Every cell whose centre lies within distance_m of the centre of the cell holding (x, y) is in the grid and
/// known-empty, by brute force.
bool knownEmptyAroundByDefinition(const PlanningGrid& g, double x_m, double y_m, double distance_m)
{
  const int cx = static_cast<int>(std::floor((x_m - g.origin_x_m) / g.resolution_m));
  const int cy = static_cast<int>(std::floor((y_m - g.origin_y_m) / g.resolution_m));
  const int reach = static_cast<int>(distance_m / g.resolution_m) + 1;
  for (int iy = cy - reach; iy <= cy + reach; ++iy)
    for (int ix = cx - reach; ix <= cx + reach; ++ix)
      if (std::hypot(ix - cx, iy - cy) * g.resolution_m <= distance_m * (1.0 + 1e-9) && !g.empty(ix, iy))
        return false;
  return true;
}

TEST(GridNavigator, ViewClearanceKeepsViewsOffSurfaces)
{
  const PlanningGrid g = room(80, 60);  // the right wall's cell centres at x = 3.975 m
  GridNavigatorConfig config = testConfig();
  GridNavigator plain = navigatorOn(g, config);
  config.view_clearance_m = 0.55;
  GridNavigator keeping = navigatorOn(g, config);
  ASSERT_TRUE(plain.setRobot(Eigen::Vector2d(1.0, 1.5)));
  ASSERT_TRUE(keeping.setRobot(Eigen::Vector2d(1.0, 1.5)));

  // 0.425 m from the wall: valid, so the plain check keeps it where it is.
  const Pose2D near_wall = pose(3.55, 1.5, 0.0);
  const Positioning unmoved = plain.checkPositioning(near_wall);
  ASSERT_TRUE(unmoved.accepted);
  EXPECT_EQ(unmoved.shift_m, 0.0);
  EXPECT_TRUE(unmoved.preferred_clearance);  // no view clearance: trivially kept
  // With the view clearance it steps straight back to the first ring in a cell whose centre lies beyond 0.55 m
  // of the wall's: x = 3.35 m (cell centre 3.375; the one at 3.425 is exactly 0.55 m off).
  const Positioning moved = keeping.checkPositioning(near_wall);
  ASSERT_TRUE(moved.accepted) << moved.rejection;
  EXPECT_TRUE(moved.preferred_clearance);
  EXPECT_NEAR(moved.pose.x_m, 3.35, 1e-9);
  EXPECT_NEAR(moved.pose.y_m, 1.5, 1e-9);
  EXPECT_NEAR(moved.shift_m, 0.20, 1e-9);
  EXPECT_TRUE(knownEmptyAroundByDefinition(g, moved.pose.x_m, moved.pose.y_m, 0.55));
  EXPECT_FALSE(knownEmptyAroundByDefinition(g, 3.40, 1.5, 0.55));
  EXPECT_NEAR(moved.path_length_m, 2.35, kRes);

  // Unseen cells beyond x = 2 m on the floor of an open room: a position next to them is taken only when none
  // with known-empty surroundings lies within max_shift_m.
  PlanningGrid half_seen = room(80, 60);
  fillCells(&half_seen, 40, 1, 79, 59, kUnseen);
  GridNavigator edge = navigatorOn(half_seen, config);
  ASSERT_TRUE(edge.setRobot(Eigen::Vector2d(0.5, 1.5)));
  const Positioning backed = edge.checkPositioning(pose(1.6, 1.5, 0.0));  // 0.4 m from the unseen cells
  ASSERT_TRUE(backed.accepted) << backed.rejection;
  EXPECT_TRUE(backed.preferred_clearance);
  EXPECT_TRUE(knownEmptyAroundByDefinition(half_seen, backed.pose.x_m, backed.pose.y_m, 0.55));
  // Where no position within max_shift_m has only known-empty cells within 0.55 m, the first valid one is taken.
  const auto expectFirstValidTaken = [&](const PlanningGrid& grid, const Eigen::Vector2d& robot, const Pose2D& at)
  {
    GridNavigator nav = navigatorOn(grid, config);
    ASSERT_TRUE(nav.setRobot(robot));
    const Positioning p = nav.checkPositioning(at);
    ASSERT_TRUE(p.accepted) << p.rejection;
    EXPECT_FALSE(p.preferred_clearance);
    EXPECT_EQ(p.shift_m, 0.0);
    EXPECT_FALSE(knownEmptyAroundByDefinition(grid, at.x_m, at.y_m, 0.55));
  };
  // A known-empty band 1 m across between unseen parts, no occupied cell.
  PlanningGrid band = makeGrid(80, 60, kUnseen);
  fillCells(&band, 0, 20, 80, 40, kEmpty);
  expectFirstValidTaken(band, Eigen::Vector2d(0.5, 1.5), pose(2.0, 1.5, 0.0));
  // A corridor 0.8 m across.
  expectFirstValidTaken(room(120, 18), Eigen::Vector2d(0.5, 0.45), pose(4.0, 0.45, 0.0));

  config.view_clearance_m = -0.1;
  EXPECT_THROW(GridNavigator{ config }, std::invalid_argument);
}

TEST(GridNavigator, UnseenOrEnclosedPoseRejectedWithReason)
{
  // Known room x < 3 m (left, bottom and top walls), unseen beyond; a closed chamber inside the room.
  PlanningGrid g = makeGrid(120, 60, kUnseen);
  fillCells(&g, 0, 0, 60, 60, kOccupied);
  fillCells(&g, 1, 1, 60, 59, kEmpty);
  fillCells(&g, 30, 10, 55, 51, kOccupied);
  fillCells(&g, 31, 11, 54, 50, kEmpty);
  GridNavigator nav = navigatorOn(g);
  ASSERT_TRUE(nav.setRobot(Eigen::Vector2d(0.75, 1.5)));

  const Positioning unseen = nav.checkPositioning(pose(4.5, 1.5));
  EXPECT_FALSE(unseen.accepted);
  EXPECT_EQ(unseen.rejection, "no valid position within 0.5 m");

  ASSERT_TRUE(nav.validAt(2.125, 1.525));
  const Positioning enclosed = nav.checkPositioning(pose(2.125, 1.525));
  EXPECT_FALSE(enclosed.accepted);
  EXPECT_EQ(enclosed.rejection, "unreachable");

  // At the edge of the known space, a pose is pulled back onto known-empty floor.
  const Positioning edge = nav.checkPositioning(pose(1.4, 2.75, 0.0));
  ASSERT_TRUE(edge.accepted) << edge.rejection;
  EXPECT_TRUE(nav.validAt(edge.pose.x_m, edge.pose.y_m));
  EXPECT_LE(edge.shift_m, 0.5 + 1e-9);

  // A robot off the map reaches nothing.
  ASSERT_FALSE(nav.setRobot(Eigen::Vector2d(-3.0, 1.5)));
  EXPECT_EQ(nav.checkPositioning(pose(0.75, 1.5)).rejection, "unreachable");
}

TEST(GridNavigator, StraightPathLengthWithinACell)
{
  // A 1 m wide corridor along x.
  PlanningGrid g = makeGrid(140, 30, kOccupied);
  fillCells(&g, 5, 5, 135, 25, kEmpty);
  GridNavigator nav = navigatorOn(g);
  const Eigen::Vector2d robot(0.75, 0.75), goal(6.0, 0.75);
  ASSERT_TRUE(nav.setRobot(robot));
  const Positioning p = nav.checkPositioning(pose(goal.x(), goal.y()));
  ASSERT_TRUE(p.accepted) << p.rejection;
  EXPECT_NEAR(p.path_length_m, 5.25, kRes);
  std::vector<Eigen::Vector2d> waypoints;
  double length = 0.0;
  ASSERT_TRUE(nav.planPath(robot, goal, &waypoints, &length, nullptr));
  EXPECT_NEAR(length, 5.25, kRes);
  EXPECT_EQ(waypoints.size(), 2u);
  EXPECT_EQ(waypoints.front(), robot);
  EXPECT_EQ(waypoints.back(), goal);

  // Obliquely across an open room the cell path is octile (about 6 % long here); the simplified one is not.
  GridNavigator open = navigatorOn(room(100, 80));
  const Eigen::Vector2d a(1.0, 1.0), b(4.0, 3.0);
  ASSERT_TRUE(open.setRobot(a));
  ASSERT_TRUE(open.planPath(a, b, &waypoints, &length, nullptr));
  EXPECT_EQ(waypoints.size(), 2u);
  EXPECT_NEAR(length, std::sqrt(13.0), kRes);
  EXPECT_NEAR(open.checkPositioning(pose(b.x(), b.y())).path_length_m, std::sqrt(13.0), kRes);
  EXPECT_NEAR(open.gridPathLengthM(80, 60), 1.0 + 2.0 * std::sqrt(2.0), 1e-9);
}

TEST(GridNavigator, LShapedRouteLengthWithinThreePercent)
{
  // Corridors 1 m wide: along x from x = 0.5 to 5.5 m at y in [0.5, 1.5), then up x in [4.5, 5.5) to y = 5.5 m.
  PlanningGrid g = makeGrid(120, 120, kOccupied);
  fillCells(&g, 10, 10, 110, 30, kEmpty);
  fillCells(&g, 90, 10, 110, 110, kEmpty);
  GridNavigator nav = navigatorOn(g);
  const Eigen::Vector2d robot(1.0, 1.0), goal(5.0, 5.0);
  ASSERT_TRUE(nav.setRobot(robot));

  // By hand: the taut string around the inner corner, a disc of radius robot + clearance about the centre of
  // the corner's occupied cell: two tangents and the arc between them.
  const Eigen::Vector2d corner(4.475, 1.525);
  const double radius = 0.30;
  const Eigen::Vector2d s = robot - corner, t = goal - corner;
  const double free_side_rad = 2.0 * M_PI - std::acos(s.dot(t) / (s.norm() * t.norm()));
  const double arc_rad = free_side_rad - std::acos(radius / s.norm()) - std::acos(radius / t.norm());
  const double expected =
      std::sqrt(s.squaredNorm() - radius * radius) + std::sqrt(t.squaredNorm() - radius * radius) + radius * arc_rad;
  ASSERT_NEAR(expected, 7.43, 0.01);

  const Positioning p = nav.checkPositioning(pose(goal.x(), goal.y()));
  ASSERT_TRUE(p.accepted) << p.rejection;
  EXPECT_NEAR(p.path_length_m, expected, 0.03 * expected);
  std::vector<Eigen::Vector2d> waypoints;
  double length = 0.0;
  ASSERT_TRUE(nav.planPath(robot, goal, &waypoints, &length, nullptr));
  EXPECT_NEAR(length, expected, 0.03 * expected);
  EXPECT_NEAR(length, polylineLength(waypoints), 1e-9);
  EXPECT_LE(waypoints.size(), 6u);
  EXPECT_TRUE(segmentsSatisfy(waypoints, [&](double x, double y) { return nav.validAt(x, y); }));
}

TEST(GridNavigator, StartWithUnseenFootprintCanLeave)
{
  const Eigen::Vector2d robot(1.0, 1.5), goal(3.0, 1.5);
  const double r = testConfig().robot_radius_m;
  // Within 2 robot radii of the start and not occupied: the most the start rule may use.
  const auto near_start_or_valid = [&](const GridNavigator& nav)
  {
    return [&nav, &robot, r](double x, double y)
    {
      int ix = 0, iy = 0;
      nav.grid().cellOf(x, y, &ix, &iy);
      return nav.validAt(x, y) ||
             (!nav.grid().occupied(ix, iy) &&
              std::hypot(nav.grid().centreX(ix) - robot.x(), nav.grid().centreY(iy) - robot.y()) <= 2.0 * r);
    };
  };

  // The floor under the robot was never seen; the map-valid cells begin 0.5 m away.
  PlanningGrid blind = room(80, 60);
  fillDisc(&blind, robot, r, kUnseen);
  GridNavigator nav = navigatorOn(blind);
  ASSERT_FALSE(nav.validAt(robot.x(), robot.y()));
  ASSERT_FALSE(nav.validAt(robot.x() + 0.45, robot.y()));
  ASSERT_TRUE(nav.setRobot(robot));
  const Positioning p = nav.checkPositioning(pose(goal.x(), goal.y()));
  ASSERT_TRUE(p.accepted) << p.rejection;
  EXPECT_EQ(p.shift_m, 0.0);
  EXPECT_NEAR(p.path_length_m, 2.0, kRes);
  std::vector<Eigen::Vector2d> waypoints;
  double length = 0.0;
  ASSERT_TRUE(nav.planPath(robot, goal, &waypoints, &length, nullptr));
  EXPECT_NEAR(length, 2.0, kRes);
  EXPECT_TRUE(segmentsSatisfy(waypoints, near_start_or_valid(nav)));
  // The footprint counts as seen for searches from this start only.
  std::string error;
  EXPECT_FALSE(nav.planPath(goal, robot, &waypoints, &length, &error));
  EXPECT_NE(error.find("not a valid robot position"), std::string::npos) << error;

  // Partly unseen: a half disc behind the robot, reaching 0.15 m beyond its footprint.
  PlanningGrid behind = room(80, 60);
  fillDisc(&behind, robot, r + 0.15, kUnseen, [&](const Eigen::Vector2d& c) { return c.x() < robot.x(); });
  GridNavigator nav_behind = navigatorOn(behind);
  ASSERT_FALSE(nav_behind.validAt(robot.x(), robot.y()));
  ASSERT_TRUE(nav_behind.setRobot(robot));
  const Positioning q = nav_behind.checkPositioning(pose(goal.x(), goal.y()));
  ASSERT_TRUE(q.accepted) << q.rejection;
  EXPECT_NEAR(q.path_length_m, 2.0, kRes);
  ASSERT_TRUE(nav_behind.planPath(robot, goal, &waypoints, &length, nullptr));
  EXPECT_TRUE(segmentsSatisfy(waypoints, near_start_or_valid(nav_behind)));

  // Unseen well beyond the footprint: the rule does not bridge it.
  PlanningGrid lost = room(80, 60);
  fillDisc(&lost, robot, 0.8, kUnseen);
  GridNavigator nav_lost = navigatorOn(lost);
  ASSERT_TRUE(nav_lost.setRobot(robot));
  EXPECT_EQ(nav_lost.checkPositioning(pose(goal.x(), goal.y())).rejection, "unreachable");
  EXPECT_FALSE(nav_lost.planPath(robot, goal, &waypoints, &length, &error));
  EXPECT_EQ(error, "goal unreachable");
}

TEST(GridNavigator, StartNearWallEscapesButNotThroughIt)
{
  // Two rooms split by a wall one cell thick at x in [2.0, 2.05); the robot's centre is 0.075 m from its face.
  PlanningGrid g = room(80, 60);
  fillCells(&g, 40, 0, 41, 60, kOccupied);
  const Eigen::Vector2d robot(1.925, 1.5);
  GridNavigator nav = navigatorOn(g);
  ASSERT_FALSE(nav.validAt(robot.x(), robot.y()));
  ASSERT_TRUE(nav.setRobot(robot));
  const Positioning own = nav.checkPositioning(pose(1.0, 1.5));
  ASSERT_TRUE(own.accepted) << own.rejection;
  EXPECT_NEAR(own.path_length_m, 0.925, kRes);
  // Escape cells across the wall lie within the escape radius, but no step crosses an occupied cell.
  const Positioning other = nav.checkPositioning(pose(3.0, 1.5));
  EXPECT_FALSE(other.accepted);
  EXPECT_EQ(other.rejection, "unreachable");

  // With a smaller escape radius the robot is stuck: the valid cells begin 0.25 m from it.
  GridNavigatorConfig tight = testConfig();
  tight.start_escape_radius_m = 0.1;
  GridNavigator stuck = navigatorOn(g, tight);
  ASSERT_TRUE(stuck.setRobot(robot));
  EXPECT_EQ(stuck.checkPositioning(pose(1.0, 1.5)).rejection, "unreachable");
}

// Random rooms with obstacles and unseen patches: every plan agrees with the Dijkstra field and crosses valid
// cells only.
TEST(GridNavigator, PlannedPathsCrossOnlyValidCells)
{
  std::mt19937 rng(11);
  int planned = 0, refused = 0;
  for (int trial = 0; trial < 12; ++trial)
  {
    PlanningGrid g = room(90, 80);
    std::uniform_int_distribution<int> x(1, 88), y(1, 78), size(2, 14);
    for (int k = 0; k < 14; ++k)
    {
      const int ix = x(rng), iy = y(rng);
      fillCells(&g, ix, iy, ix + size(rng), iy + size(rng), k % 4 == 0 ? kUnseen : kOccupied);
    }
    GridNavigator nav = navigatorOn(g);
    std::vector<std::pair<int, int>> valid;
    for (int iy = 0; iy < g.height; ++iy)
      for (int ix = 0; ix < g.width; ++ix)
        if (nav.validCell(ix, iy))
          valid.emplace_back(ix, iy);
    ASSERT_GT(valid.size(), 100u);
    std::uniform_int_distribution<std::size_t> pick(0, valid.size() - 1);
    for (int s = 0; s < 3; ++s)
    {
      const auto [sx, sy] = valid[pick(rng)];
      const Eigen::Vector2d start(g.centreX(sx), g.centreY(sy));
      ASSERT_TRUE(nav.setRobot(start));
      for (int q = 0; q < 8; ++q)
      {
        const auto [gx, gy] = valid[pick(rng)];
        const Eigen::Vector2d goal(g.centreX(gx), g.centreY(gy));
        std::vector<Eigen::Vector2d> waypoints;
        double length = -1.0;
        const bool ok = nav.planPath(start, goal, &waypoints, &length, nullptr);
        const double grid_length = nav.gridPathLengthM(gx, gy);
        ASSERT_EQ(ok, std::isfinite(grid_length));
        const Positioning p = nav.checkPositioning(pose(goal.x(), goal.y()));
        if (!ok)
        {
          // Positioning may still shift the goal to a reachable cell nearby.
          EXPECT_TRUE(!p.accepted || p.shift_m > 0.0);
          ++refused;
          continue;
        }
        ASSERT_TRUE(p.accepted);
        ++planned;
        EXPECT_EQ(p.shift_m, 0.0);
        EXPECT_EQ(waypoints.front(), start);
        EXPECT_EQ(waypoints.back(), goal);
        EXPECT_NEAR(length, polylineLength(waypoints), 1e-9);
        EXPECT_LE(length, grid_length + 1e-9);
        EXPECT_GE(length, (goal - start).norm() - 1e-9);
        EXPECT_LE(p.path_length_m, grid_length + 1e-9);
        EXPECT_TRUE(segmentsSatisfy(waypoints, [&](double px, double py) { return nav.validAt(px, py); }))
            << "trial " << trial;
      }
    }
  }
  EXPECT_GT(planned, 100);
  EXPECT_GT(refused, 0);
}

TEST(GridNavigator, PlanPathErrorsLeaveOutputsUnchanged)
{
  PlanningGrid g = room(80, 60);
  fillCells(&g, 40, 0, 42, 60, kOccupied);
  GridNavigator nav = navigatorOn(g);
  std::vector<Eigen::Vector2d> waypoints{Eigen::Vector2d(9.0, 9.0)};
  double length = -1.0;
  std::string error;
  EXPECT_FALSE(nav.planPath(Eigen::Vector2d(-1.0, 1.0), Eigen::Vector2d(1.0, 1.0), &waypoints, &length, &error));
  EXPECT_EQ(error, "start outside the map");
  EXPECT_FALSE(nav.planPath(Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(1.0, 1e30), &waypoints, &length, &error));
  EXPECT_EQ(error, "goal outside the map");
  EXPECT_FALSE(nav.planPath(Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(2.05, 1.0), &waypoints, &length, &error));
  EXPECT_NE(error.find("not a valid robot position"), std::string::npos) << error;
  EXPECT_FALSE(nav.planPath(Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(3.0, 1.0), &waypoints, &length, &error));
  EXPECT_EQ(error, "goal unreachable");
  EXPECT_FALSE(
      nav.planPath(Eigen::Vector2d(1.0, 1.0), Eigen::Vector2d(std::nan(""), 1.0), &waypoints, &length, nullptr));
  ASSERT_EQ(waypoints.size(), 1u);
  EXPECT_EQ(waypoints[0], Eigen::Vector2d(9.0, 9.0));
  EXPECT_EQ(length, -1.0);
  // Start and goal in one cell.
  ASSERT_TRUE(nav.planPath(Eigen::Vector2d(1.01, 1.01), Eigen::Vector2d(1.04, 1.03), &waypoints, &length, &error));
  EXPECT_EQ(waypoints.size(), 2u);
  EXPECT_NEAR(length, std::hypot(0.03, 0.02), 1e-12);
}

TEST(GridNavigator, PositioningNeedsRobotOnCurrentMap)
{
  GridNavigator nav = navigatorOn(room(40, 40));
  EXPECT_THROW(nav.checkPositioning(pose(1.0, 1.0)), std::logic_error);
  ASSERT_TRUE(nav.setRobot(Eigen::Vector2d(1.0, 1.0)));
  EXPECT_TRUE(nav.checkPositioning(pose(1.0, 1.0)).accepted);
  EXPECT_TRUE(std::isfinite(nav.gridPathLengthM(20, 20)));
  nav.setMap(room(40, 40));
  EXPECT_THROW(nav.checkPositioning(pose(1.0, 1.0)), std::logic_error);
  EXPECT_TRUE(std::isinf(nav.gridPathLengthM(20, 20)));
}

TEST(GridNavigator, FootprintMayOverhangUnseenWhenAllowed)
{
  // Known-empty floor x < 2 m, unseen beyond, no walls.
  PlanningGrid g = makeGrid(80, 60, kUnseen);
  fillCells(&g, 0, 0, 40, 60, kEmpty);
  GridNavigatorConfig overhang = testConfig();
  overhang.unseen_is_obstacle = false;
  const GridNavigator strict = navigatorOn(g), lax = navigatorOn(g, overhang);
  EXPECT_FALSE(strict.validAt(1.9, 1.5));
  EXPECT_TRUE(lax.validAt(1.9, 1.5));
  EXPECT_FALSE(lax.validAt(2.1, 1.5));  // the centre itself must be known-empty
  EXPECT_TRUE(strict.validAt(1.7, 1.5));
  // Occupied cells keep their clearance either way.
  g.values[g.index(20, 30)] = kOccupied;
  EXPECT_FALSE(navigatorOn(g, overhang).validAt(1.0 + 0.3, 1.525));
  EXPECT_TRUE(navigatorOn(g, overhang).validAt(1.0 + 0.35, 1.525));
}


/// A room with random boxes (occupied, some of them 70) and unseen patches, one per cells_per_box cells.
PlanningGrid clutteredRoom(int width, int height, double resolution_m, std::mt19937* rng, int cells_per_box = 300)
{
  PlanningGrid g = room(width, height);
  g.resolution_m = resolution_m;
  g.origin_x_m = -0.37;
  g.origin_y_m = 1.21;
  std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1), size(2, std::max(3, width / 7));
  for (int k = 0; k < width * height / cells_per_box + 4; ++k)
  {
    const int ix = x(*rng), iy = y(*rng);
    fillCells(&g, ix, iy, ix + size(*rng), iy + size(*rng), k % 3 == 0 ? kUnseen : (k % 4 == 0 ? 70 : kOccupied));
  }
  return g;
}

/// The middle of the largest open part of the navigator's map: the centre of the cell farthest from any non-empty one.
Eigen::Vector2d mostOpenCentre(const GridNavigator& nav)
{
  const PlanningGrid& g = nav.grid();
  int rx = 0, ry = 0;
  for (int iy = 0; iy < g.height; ++iy)
    for (int ix = 0; ix < g.width; ++ix)
      if (nav.distanceToNonEmptyM(ix, iy) > nav.distanceToNonEmptyM(rx, ry))
      {
        rx = ix;
        ry = iy;
      }
  return Eigen::Vector2d(g.centreX(rx), g.centreY(ry));
}

/// Validity by its definition, over every cell of the disc.
bool validByDefinition(const PlanningGrid& g, const GridNavigatorConfig& c, int ix, int iy)
{
  const double r2 = std::pow(c.robot_radius_m / g.resolution_m, 2) * (1.0 + 1e-9);
  const double rc2 = std::pow((c.robot_radius_m + c.clearance_m) / g.resolution_m, 2) * (1.0 + 1e-9);
  const int reach = static_cast<int>(std::sqrt(rc2)) + 1;
  if (!g.empty(ix, iy))
    return false;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx)
    {
      const double d2 = dx * dx + dy * dy;
      if ((d2 <= rc2 && g.occupied(ix + dx, iy + dy)) ||
          (c.unseen_is_obstacle && d2 <= r2 && !g.empty(ix + dx, iy + dy)))
        return false;
    }
  return true;
}

/// The plain searches over the valid cells from a valid start: a priority queue of (length, index), a cell's
/// parent the first to relax it, then the greedy string pulling with an exact cell walk.
struct ReferenceSearch
{
  const GridNavigator& nav;
  std::vector<double> cost;
  std::vector<int> parent;

  ReferenceSearch(const GridNavigator& navigator, int sx, int sy) : nav(navigator)
  {
    const PlanningGrid& g = nav.grid();
    cost.assign(g.values.size(), std::numeric_limits<double>::infinity());
    parent.assign(g.values.size(), -1);
    std::vector<bool> closed(g.values.size(), false);
    using Entry = std::pair<double, int>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
    const int start = static_cast<int>(g.index(sx, sy));
    cost[start] = 0.0;
    open.emplace(0.0, start);
    while (!open.empty())
    {
      const int i = open.top().second;
      open.pop();
      if (closed[i])
        continue;
      closed[i] = true;
      const int ix = i % g.width, iy = i / g.width;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
        {
          const bool diagonal = dx != 0 && dy != 0;
          if ((dx == 0 && dy == 0) || !nav.validCell(ix + dx, iy + dy) ||
              (diagonal && (!nav.validCell(ix + dx, iy) || !nav.validCell(ix, iy + dy))))
            continue;
          const int j = static_cast<int>(g.index(ix + dx, iy + dy));
          const double c = cost[i] + (diagonal ? std::sqrt(2.0) * g.resolution_m : g.resolution_m);
          if (c < cost[j])
          {
            cost[j] = c;
            parent[j] = i;
            open.emplace(c, j);
          }
        }
    }
  }

  /// Every cell a segment touches is valid (both side cells at an exact corner), by rational crossings.
  bool clear(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m) const
  {
    const PlanningGrid& g = nav.grid();
    const double ax = (a_m.x() - g.origin_x_m) / g.resolution_m, ay = (a_m.y() - g.origin_y_m) / g.resolution_m;
    const double bx = (b_m.x() - g.origin_x_m) / g.resolution_m, by = (b_m.y() - g.origin_y_m) / g.resolution_m;
    int ix = static_cast<int>(std::floor(ax)), iy = static_cast<int>(std::floor(ay));
    const int jx = static_cast<int>(std::floor(bx)), jy = static_cast<int>(std::floor(by));
    const double dx = bx - ax, dy = by - ay;
    const int sx = dx > 0.0 ? 1 : -1, sy = dy > 0.0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double step_tx = dx != 0.0 ? 1.0 / std::abs(dx) : inf, step_ty = dy != 0.0 ? 1.0 / std::abs(dy) : inf;
    double tx = dx > 0.0 ? (ix + 1 - ax) * step_tx : dx < 0.0 ? (ax - ix) * step_tx : inf;
    double ty = dy > 0.0 ? (iy + 1 - ay) * step_ty : dy < 0.0 ? (ay - iy) * step_ty : inf;
    if (!nav.validCell(ix, iy))
      return false;
    for (int moves = std::abs(jx - ix) + std::abs(jy - iy); (ix != jx || iy != jy) && moves > 0;)
    {
      if (std::abs(tx - ty) < 1e-9)
      {
        if (!nav.validCell(ix + sx, iy) || !nav.validCell(ix, iy + sy))
          return false;
        ix += sx;
        iy += sy;
        tx += step_tx;
        ty += step_ty;
        moves -= 2;
      }
      else if (tx < ty)
      {
        ix += sx;
        tx += step_tx;
        --moves;
      }
      else
      {
        iy += sy;
        ty += step_ty;
        --moves;
      }
      if (!nav.validCell(ix, iy))
        return false;
    }
    return true;
  }

  double pathLength(const Eigen::Vector2d& start_m, int goal, const Eigen::Vector2d& goal_m) const
  {
    const PlanningGrid& g = nav.grid();
    std::vector<Eigen::Vector2d> points{ goal_m };
    for (int i = parent[goal]; i >= 0 && parent[i] >= 0; i = parent[i])
      points.emplace_back(g.centreX(i % g.width), g.centreY(i / g.width));
    points.push_back(start_m);
    std::reverse(points.begin(), points.end());
    std::vector<Eigen::Vector2d> kept{ points.front() };
    for (std::size_t k = 1; k + 1 < points.size(); ++k)
      if (!clear(kept.back(), points[k + 1]))
        kept.push_back(points[k]);
    kept.push_back(points.back());
    return polylineLength(kept);
  }
};

// The bounded validity, the bucketed Dijkstra pass, the derived path tree and the shared, box-proven string
// pulling give exactly (to the bit) what the plain definitions and searches give, in any query order.
TEST(GridNavigator, OptimisedSearchesEqualPlainReference)
{
  struct Case
  {
    int width, height;
    double resolution_m;
    bool unseen_is_obstacle;
    double robot_radius_m, clearance_m;
    int cells_per_box;
  };
  const std::vector<Case> cases = {
      {90, 70, 0.05, true, 0.25, 0.05, 300},    {120, 50, 0.05, false, 0.25, 0.05, 300},
      {150, 130, 0.02, true, 0.25, 0.05, 300},  {60, 45, 0.1, true, 0.25, 0.05, 300},
      {70, 90, 0.05, true, 0.2, 0.0, 300},
      {180, 150, 0.004, true, 0.13, 0.0, 4000},  // a disc over 32 cells: validity from the full distance transforms
  };
  std::mt19937 rng(3);
  int compared = 0;
  for (const Case& c : cases)
  {
    const PlanningGrid g = clutteredRoom(c.width, c.height, c.resolution_m, &rng, c.cells_per_box);
    GridNavigatorConfig config;
    config.unseen_is_obstacle = c.unseen_is_obstacle;
    config.robot_radius_m = c.robot_radius_m;
    config.clearance_m = c.clearance_m;
    config.start_escape_radius_m = c.robot_radius_m;
    const GridNavigator nav = navigatorOn(g, config);
    std::vector<std::pair<int, int>> valid;
    for (int iy = 0; iy < g.height; ++iy)
      for (int ix = 0; ix < g.width; ++ix)
      {
        ASSERT_EQ(nav.validCell(ix, iy), validByDefinition(g, config, ix, iy)) << c.width << "x" << c.height;
        if (nav.validCell(ix, iy))
          valid.emplace_back(ix, iy);
      }
    ASSERT_GT(valid.size(), 50u) << c.width << "x" << c.height;
    std::uniform_int_distribution<std::size_t> pick(0, valid.size() - 1);
    std::uniform_real_distribution<double> within(0.0, 1.0);
    for (int s = 0; s < 2; ++s)
    {
      const auto [sx, sy] = valid[pick(rng)];
      // Drawn one by one: the order of a call's arguments is the compiler's.
      const double start_fy = within(rng), start_fx = within(rng);
      const Eigen::Vector2d start((sx + start_fx) * g.resolution_m + g.origin_x_m,
                                  (sy + start_fy) * g.resolution_m + g.origin_y_m);
      GridNavigator forwards = nav, backwards = nav;
      ASSERT_TRUE(forwards.setRobot(start));
      ASSERT_TRUE(backwards.setRobot(start));
      const ReferenceSearch reference(nav, sx, sy);
      for (int iy = 0; iy < g.height; ++iy)
        for (int ix = 0; ix < g.width; ++ix)
          ASSERT_EQ(forwards.gridPathLengthM(ix, iy), reference.cost[g.index(ix, iy)]) << ix << "," << iy;

      std::vector<std::pair<int, Eigen::Vector2d>> goals;
      for (int q = 0; q < 60; ++q)
      {
        const auto [gx, gy] = valid[pick(rng)];
        const double fy = within(rng), fx = within(rng);
        goals.emplace_back(static_cast<int>(g.index(gx, gy)),
                           Eigen::Vector2d((gx + fx) * g.resolution_m + g.origin_x_m,
                                           (gy + fy) * g.resolution_m + g.origin_y_m));
      }
      std::vector<Positioning> forwards_results, backwards_results(goals.size());
      for (const auto& goal : goals)
        forwards_results.push_back(forwards.checkPositioning(pose(goal.second.x(), goal.second.y())));
      for (std::size_t q = goals.size(); q-- > 0;)
        backwards_results[q] = backwards.checkPositioning(pose(goals[q].second.x(), goals[q].second.y()));
      for (std::size_t q = 0; q < goals.size(); ++q)
      {
        const auto& [goal, goal_m] = goals[q];
        const Positioning& f = forwards_results[q];
        const Positioning& b = backwards_results[q];
        if (std::isfinite(reference.cost[goal]))
        {
          const double want = reference.pathLength(start, goal, goal_m);
          EXPECT_EQ(f.path_length_m, want) << c.width << "x" << c.height << " goal " << q;
          EXPECT_EQ(b.path_length_m, want) << c.width << "x" << c.height << " goal " << q;
          ++compared;
          continue;
        }
        // A valid goal cell the robot cannot reach: positioning tries positions around it, the same either way.
        EXPECT_EQ(f.accepted, b.accepted) << c.width << "x" << c.height << " goal " << q;
        EXPECT_EQ(f.path_length_m, b.path_length_m) << c.width << "x" << c.height << " goal " << q;
        if (f.accepted)
        {
          int ix = 0, iy = 0;
          g.cellOf(f.pose.x_m, f.pose.y_m, &ix, &iy);
          EXPECT_GT(f.shift_m, 0.0);
          EXPECT_TRUE(std::isfinite(reference.cost[g.index(ix, iy)])) << "shifted to an unreachable cell";
          EXPECT_EQ(f.path_length_m, reference.pathLength(start, static_cast<int>(g.index(ix, iy)),
                                                          Eigen::Vector2d(f.pose.x_m, f.pose.y_m)));
        }
      }
    }
  }
  EXPECT_GT(compared, 400);

  // Behind a wall cell on the robot's diagonal, the cells on that diagonal are reached around either side at the
  // same length, to the bit: the tree takes the side a priority queue settles first, which a goal off the
  // diagonal tells apart.
  PlanningGrid g = room(90, 90);
  g.values[g.index(35, 35)] = kOccupied;
  GridNavigator nav = navigatorOn(g);
  ASSERT_TRUE(nav.setRobot(Eigen::Vector2d(g.centreX(20), g.centreY(20))));
  const ReferenceSearch reference(nav, 20, 20);
  int sides = 0;
  for (int k = 42; k < 60; ++k)
    for (const Eigen::Vector2d& offset : { Eigen::Vector2d(0.9, 0.2), Eigen::Vector2d(0.2, 0.9) })
    {
      const Eigen::Vector2d goal_m((k + offset.x()) * kRes, (k + offset.y()) * kRes);
      const double want = reference.pathLength(Eigen::Vector2d(g.centreX(20), g.centreY(20)),
                                               static_cast<int>(g.index(k, k)), goal_m);
      EXPECT_EQ(nav.checkPositioning(pose(goal_m.x(), goal_m.y())).path_length_m, want) << k;
      sides += want > (goal_m - Eigen::Vector2d(g.centreX(20), g.centreY(20))).norm() + 1e-6;
    }
  EXPECT_GT(sides, 10);  // the wall's clearance bends those paths
}

// Positioning from several threads at once (it fills a shared memory of the robot's paths) gives what one
// thread gives.
TEST(GridNavigator, ConcurrentPositioningAgrees)
{
  std::mt19937 rng(5);
  const PlanningGrid g = clutteredRoom(160, 140, kRes, &rng, 1000);
  GridNavigator nav = navigatorOn(g), alone = navigatorOn(g);
  const Eigen::Vector2d robot = mostOpenCentre(nav);
  ASSERT_TRUE(nav.setRobot(robot));
  ASSERT_TRUE(alone.setRobot(robot));
  std::vector<Pose2D> candidates;
  std::uniform_real_distribution<double> x(g.origin_x_m, g.origin_x_m + 8.0), y(g.origin_y_m, g.origin_y_m + 7.0);
  for (int k = 0; k < 400; ++k)
    candidates.push_back(pose(x(rng), y(rng), 0.3 * k));
  std::vector<double> want;
  for (const Pose2D& p : candidates)
    want.push_back(alone.checkPositioning(p).path_length_m);
  ASSERT_GT(std::count_if(want.begin(), want.end(), [](double l) { return std::isfinite(l); }), 100);

  std::vector<std::vector<double>> got(4, std::vector<double>(candidates.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back(
        [&, t]
        {
          for (std::size_t k = 0; k < candidates.size(); ++k)
          {
            const std::size_t q = (k * 7 + 101 * t) % candidates.size();
            got[t][q] = nav.checkPositioning(candidates[q]).path_length_m;
          }
        });
  for (std::thread& thread : threads)
    thread.join();
  for (int t = 0; t < 4; ++t)
    EXPECT_EQ(got[t], want) << "thread " << t;
}

// On cluttered rooms, with a narrow disc (5 cm cells, 9 cells) and a wide one (1 cm cells, 34 cells):
// the preference says rightly whether a position has only known-empty cells within the view clearance, the accepted
// candidates are those of the plain check, and a plain position with known-empty surroundings is what it gives.
TEST(GridNavigator, ViewClearanceMatchesBruteForce)
{
  for (const double resolution_m : { kRes, 0.01 })
  {
    std::mt19937 rng(11);
    const bool fine = resolution_m < kRes;
    const PlanningGrid g = clutteredRoom(fine ? 240 : 120, fine ? 200 : 100, resolution_m, &rng, fine ? 3000 : 1500);
    GridNavigatorConfig config = testConfig();
    config.robot_radius_m = 4 * resolution_m;
    config.clearance_m = resolution_m;
    config.start_escape_radius_m = 5 * resolution_m;
    config.max_shift_m = 10 * resolution_m;
    config.shift_step_m = resolution_m;
    GridNavigator plain = navigatorOn(g, config);
    config.view_clearance_m = (fine ? 34 : 9) * resolution_m;
    GridNavigator keeping = navigatorOn(g, config);
    const Eigen::Vector2d robot = mostOpenCentre(plain);
    ASSERT_TRUE(plain.setRobot(robot));
    ASSERT_TRUE(keeping.setRobot(robot));
    std::uniform_real_distribution<double> x(g.origin_x_m, g.origin_x_m + g.width * resolution_m);
    std::uniform_real_distribution<double> y(g.origin_y_m, g.origin_y_m + g.height * resolution_m);
    int kept = 0, fell_back = 0;
    for (int k = 0; k < 300; ++k)
    {
      const Pose2D candidate = pose(x(rng), y(rng), 0.7 * k);
      const Positioning a = plain.checkPositioning(candidate), b = keeping.checkPositioning(candidate);
      const std::string where = "resolution " + std::to_string(resolution_m) + " candidate " + std::to_string(k);
      ASSERT_EQ(a.accepted, b.accepted) << where;
      if (!a.accepted)
        continue;
      EXPECT_TRUE(keeping.validAt(b.pose.x_m, b.pose.y_m)) << where;
      const double d = config.view_clearance_m;
      EXPECT_EQ(b.preferred_clearance, knownEmptyAroundByDefinition(g, b.pose.x_m, b.pose.y_m, d)) << where;
      if (knownEmptyAroundByDefinition(g, a.pose.x_m, a.pose.y_m, d))
      {
        EXPECT_EQ(a.pose.x_m, b.pose.x_m) << where;
        EXPECT_EQ(a.pose.y_m, b.pose.y_m) << where;
      }
      else if (b.preferred_clearance)
        EXPECT_GE(b.shift_m, a.shift_m) << where;
      else
      {
        EXPECT_EQ(a.pose.x_m, b.pose.x_m) << where;  // none keeps it: the first valid position
        EXPECT_EQ(a.pose.y_m, b.pose.y_m) << where;
      }
      (b.preferred_clearance ? kept : fell_back) += 1;
    }
    EXPECT_GE(kept, 20) << "resolution " << resolution_m;
    EXPECT_GT(fell_back, 2) << "resolution " << resolution_m;
  }
}

// setRobot() reuses the memory of the last pose's paths unless a copy shares it: the lengths must be those of a fresh
// navigator, and a copy keeps the lengths of its own pose.
TEST(GridNavigator, ANewRobotPoseGivesWhatAFreshNavigatorGives)
{
  std::mt19937 rng(8);
  const PlanningGrid g = clutteredRoom(160, 140, kRes, &rng, 1000);
  std::vector<Pose2D> candidates;
  std::uniform_real_distribution<double> x(g.origin_x_m, g.origin_x_m + 8.0), y(g.origin_y_m, g.origin_y_m + 7.0);
  for (int k = 0; k < 200; ++k)
    candidates.push_back(pose(x(rng), y(rng), 0.3 * k));
  // Three valid robot positions at least 2 m apart.
  const GridNavigator map_only = navigatorOn(g);
  std::vector<Eigen::Vector2d> robots;
  for (int ix = 0; ix < g.width && robots.size() < 3; ix += 7)
    for (int iy = 0; iy < g.height && robots.size() < 3; iy += 11)
    {
      const Eigen::Vector2d at(g.centreX(ix), g.centreY(iy));
      if (map_only.validCell(ix, iy) && (robots.empty() || (robots.back() - at).norm() > 2.0))
        robots.push_back(at);
    }
  ASSERT_EQ(robots.size(), 3u);
  const auto lengths = [&](const GridNavigator& nav)
  {
    std::vector<double> out;
    for (const Pose2D& c : candidates)
      out.push_back(nav.checkPositioning(c).path_length_m);
    return out;
  };
  const auto fresh = [&](const Eigen::Vector2d& robot)
  {
    GridNavigator nav = navigatorOn(g);
    nav.setRobot(robot);
    return lengths(nav);
  };
  const std::vector<double> want0 = fresh(robots[0]), want1 = fresh(robots[1]), want2 = fresh(robots[2]);
  ASSERT_NE(want0, want1);
  EXPECT_GT(std::count_if(want0.begin(), want0.end(), [](double l) { return std::isfinite(l); }), 50);

  GridNavigator nav = navigatorOn(g);
  nav.setRobot(robots[0]);
  EXPECT_EQ(lengths(nav), want0);
  nav.setRobot(robots[1]);  // the memory of robots[0]'s paths is reused
  EXPECT_EQ(lengths(nav), want1);
  const GridNavigator copy = nav;  // shares that memory
  nav.setRobot(robots[2]);
  EXPECT_EQ(lengths(nav), want2);
  EXPECT_EQ(lengths(copy), want1);
}

// After a contact the base backs away from the nearest cell not known empty: an unseen obstacle face it touched
// counts, although an occupied wall lies in the search radius too.
TEST(HeadingAwayFromObstacle, LeadsAwayFromTheNearestOccupiedOrUnseenCell)
{
  PlanningGrid grid = makeGrid(40, 40, kEmpty);
  const Eigen::Vector2d position(1.01, 1.01);  // in cell (20, 20)
  fillCells(&grid, 26, 0, 27, 40, kOccupied);  // a wall 0.3 m east
  const std::optional<double> from_wall = headingAwayFromObstacle(grid, position, 0.5);
  ASSERT_TRUE(from_wall.has_value());
  EXPECT_LT(std::cos(*from_wall), -0.99);  // west

  fillCells(&grid, 0, 16, 26, 17, kUnseen);  // an unseen face 0.19 m south
  const std::optional<double> from_unseen = headingAwayFromObstacle(grid, position, 0.5);
  ASSERT_TRUE(from_unseen.has_value());
  EXPECT_GT(std::sin(*from_unseen), 0.99);  // north

  EXPECT_FALSE(headingAwayFromObstacle(grid, position, 0.15).has_value());  // nothing that near
  EXPECT_FALSE(headingAwayFromObstacle(grid, Eigen::Vector2d(NAN, 1.0), 0.5).has_value());
  EXPECT_FALSE(headingAwayFromObstacle(grid, position, 0.0).has_value());
  // Beyond the grid's edge counts as unseen.
  const std::optional<double> at_edge =
      headingAwayFromObstacle(makeGrid(40, 40, kEmpty), Eigen::Vector2d(0.06, 1.025), 0.5);
  ASSERT_TRUE(at_edge.has_value());
  EXPECT_GT(std::cos(*at_edge), 0.99);  // east, away from the edge at x = 0
}

}  // namespace
}  // namespace trinocular_nbv
