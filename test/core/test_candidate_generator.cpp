#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/candidate_generator.h"
#include "trinocular_nbv/core/planning_grid.h"

namespace trinocular_nbv
{
namespace
{

constexpr int8_t kUnseen = -1;
constexpr int8_t kEmpty = 0;
constexpr int8_t kOccupied = 100;
constexpr double kRes = 0.05;
constexpr double kDeg = M_PI / 180.0;

PlanningGrid makeGrid(int w, int h, int8_t value)
{
  PlanningGrid g;
  g.width = w;
  g.height = h;
  g.resolution_m = kRes;
  g.values.assign(static_cast<std::size_t>(w) * h, value);
  return g;
}

// Sets the cells [x0, x1) x [y0, y1).
void fill(PlanningGrid* g, int x0, int y0, int x1, int y1, int8_t value)
{
  for (int iy = y0; iy < y1; ++iy)
    for (int ix = x0; ix < x1; ++ix)
      g->values[g->index(ix, iy)] = value;
}

// An unseen grid holding an empty room [x0, x1) x [y0, y1) closed by one-cell walls.
PlanningGrid room(int w, int h, int x0, int y0, int x1, int y1)
{
  PlanningGrid g = makeGrid(w, h, kUnseen);
  fill(&g, x0 - 1, y0 - 1, x1 + 1, y1 + 1, kOccupied);
  fill(&g, x0, y0, x1, y1, kEmpty);
  return g;
}

std::vector<CandidateView> ofKind(const CandidateSet& set, CandidateKind kind)
{
  std::vector<CandidateView> out;
  for (const CandidateView& c : set.candidates)
    if (c.kind == kind)
      out.push_back(c);
  return out;
}

Pose2D pose(double x, double y, double yaw = 0.0)
{
  Pose2D p;
  p.x_m = x;
  p.y_m = y;
  p.yaw_rad = yaw;
  return p;
}

bool cellEmpty(const PlanningGrid& g, const Pose2D& p)
{
  int ix = 0, iy = 0;
  g.cellOf(p.x_m, p.y_m, &ix, &iy);
  return g.empty(ix, iy);
}

// The line whose midpoint is within tolerance of the given one and whose direction is within 2 deg, or -1.
int findLine(const std::vector<LineFeature>& lines, const Eigen::Vector2d& mid, const Eigen::Vector2d& dir,
             double tolerance_m)
{
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    const Eigen::Vector2d m = 0.5 * (lines[i].start_m + lines[i].end_m);
    if ((m - mid).norm() <= tolerance_m &&
        std::acos(std::min(1.0, std::abs(lines[i].direction.dot(dir)))) <= 2.0 * kDeg)
      return static_cast<int>(i);
  }
  return -1;
}

TEST(LineOfSight, StopsAtOccupiedAndBlocksDiagonalChinks)
{
  PlanningGrid g = makeGrid(20, 20, kEmpty);
  // Free: reaches the end, starts at the start, steps between 4-neighbours only.
  const auto free_walk = lineOfSight(g, 2, 3, 15, 9);
  ASSERT_FALSE(free_walk.empty());
  EXPECT_EQ(free_walk.front(), std::make_pair(2, 3));
  EXPECT_EQ(free_walk.back(), std::make_pair(15, 9));
  for (std::size_t i = 1; i < free_walk.size(); ++i)
    EXPECT_EQ(
        std::abs(free_walk[i].first - free_walk[i - 1].first) + std::abs(free_walk[i].second - free_walk[i - 1].second),
        1);
  // A wall across the path stops the walk on the wall.
  fill(&g, 8, 0, 9, 20, kOccupied);
  const auto blocked = lineOfSight(g, 2, 3, 15, 9);
  EXPECT_EQ(blocked.back().first, 8);
  // An 8-connected diagonal wall (cells touching at corners only) is not crossed on its exact diagonal.
  PlanningGrid d = makeGrid(20, 20, kEmpty);
  for (int i = 0; i < 20; ++i)
    d.values[d.index(i, 19 - i)] = kOccupied;
  const auto diagonal = lineOfSight(d, 2, 2, 15, 15);
  EXPECT_TRUE(d.occupied(diagonal.back().first, diagonal.back().second));
  EXPECT_NE(diagonal.back(), std::make_pair(15, 15));
}

TEST(CandidateGenerator, InvalidConfigRefused)
{
  CandidateGeneratorConfig c;
  EXPECT_TRUE(c.validate().empty());
  c.min_segment_cells = 0;
  EXPECT_FALSE(c.validate().empty());
  EXPECT_THROW(CandidateGenerator{c}, std::invalid_argument);
  c = CandidateGeneratorConfig();
  c.standoff_distances_m = {1.0, -0.5};
  EXPECT_THROW(CandidateGenerator{c}, std::invalid_argument);
  c = CandidateGeneratorConfig();
  c.fov_rad = 7.0;
  EXPECT_THROW(CandidateGenerator{c}, std::invalid_argument);
  c.fov_rad = 1e-9;  // found by fuzz_planner_config: its headings overflowed an int
  EXPECT_THROW(CandidateGenerator{c}, std::invalid_argument);
  c = CandidateGeneratorConfig();
  c.min_line_angle_rad = 0.0;
  EXPECT_THROW(CandidateGenerator{c}, std::invalid_argument);
  c = CandidateGeneratorConfig();
  c.max_range_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(CandidateGenerator{c}, std::invalid_argument);
}

TEST(CandidateGenerator, MalformedGridOrPoseRefused)
{
  const CandidateGenerator generator;
  PlanningGrid g = makeGrid(10, 10, kEmpty);
  g.values.pop_back();
  EXPECT_THROW(generator.generate(g, pose(0.1, 0.1)), std::invalid_argument);
  g = makeGrid(10, 10, kEmpty);
  g.resolution_m = 0.0;
  EXPECT_THROW(generator.extractSegments(g), std::invalid_argument);
  EXPECT_THROW(generator.generate(makeGrid(10, 10, kEmpty), pose(std::nan(""), 0.0)), std::invalid_argument);
}

// Room [10, 40) x [10, 50), walls left, right and below, open above: one straight boundary row y = 49.
PlanningGrid openTopRoom()
{
  PlanningGrid g = room(60, 80, 10, 10, 40, 50);
  fill(&g, 10, 50, 40, 51, kUnseen);
  return g;
}

TEST(CandidateGenerator, StraightBoundaryGivesCandidatesOnItsFreeSideFacingIt)
{
  const PlanningGrid g = openTopRoom();
  const CandidateGenerator generator;
  const CandidateSet set = generator.generate(g, pose(1.25, 1.0));
  ASSERT_EQ(set.segments.size(), 1u);
  const BoundarySegment& s = set.segments[0];
  EXPECT_EQ(s.cells.size(), 30u);
  EXPECT_NEAR(s.extent_m, 1.5, 1e-9);
  EXPECT_NEAR(std::abs(s.direction.x()), 1.0, 1e-9);
  EXPECT_NEAR(s.unseen_side.y(), 1.0, 1e-9);
  EXPECT_NEAR(s.centroid_m.x(), 1.25, 1e-9);
  EXPECT_NEAR(s.centroid_m.y(), g.centreY(49), 1e-9);

  const std::vector<CandidateView> expansion = ofKind(set, CandidateKind::kMapExpansion);
  ASSERT_EQ(expansion.size(), 6u);  // three standoffs for the segment, three for the nearest occlusion point
  std::multiset<long> standoffs_mm;
  for (const CandidateView& c : expansion)
  {
    EXPECT_TRUE(cellEmpty(g, c.pose));
    EXPECT_LT(c.pose.y_m, s.centroid_m.y() - 0.5);    // the free side
    EXPECT_NEAR(c.pose.yaw_rad, M_PI / 2.0, 1e-9);    // facing the boundary and the unseen space
    EXPECT_NEAR(c.pose.x_m, s.centroid_m.x(), kRes);  // in front of the segment
    standoffs_mm.insert(std::lround(1000.0 * (s.centroid_m.y() - c.pose.y_m)));
  }
  // The segment's three (from its anchor) and the nearest point's three (robot below the anchor: same cell).
  EXPECT_EQ(standoffs_mm, (std::multiset<long>{600, 600, 1000, 1000, 1500, 1500}));
}

TEST(CandidateGenerator, ExpansionPoseBehindAnObstacleIsDropped)
{
  PlanningGrid g = openTopRoom();
  // A wall across the room 0.8 m below the boundary hides the 1.0 and 1.5 m standoffs.
  fill(&g, 10, 33, 40, 34, kOccupied);
  const CandidateSet set = CandidateGenerator().generate(g, pose(1.25, 2.2));
  const std::vector<CandidateView> expansion = ofKind(set, CandidateKind::kMapExpansion);
  ASSERT_EQ(expansion.size(), 2u);
  for (const CandidateView& c : expansion)
    EXPECT_NEAR(set.segments[0].centroid_m.y() - c.pose.y_m, 0.6, 1e-9);
}

TEST(CandidateGenerator, BoundaryInANarrowWedgeGetsPosesOnTheRobotsLineOfSight)
{
  // Known space: a 10 deg wedge from the robot, 3 m long, along a wall below it; unseen above and beyond. Standing
  // back from the upper side along its normal always lands below the wall.
  PlanningGrid g = makeGrid(80, 40, kUnseen);
  const Eigen::Vector2d apex(g.centreX(5), g.centreY(10));
  for (int iy = 10; iy < 40; ++iy)
    for (int ix = 5; ix < 80; ++ix)
    {
      const Eigen::Vector2d p = Eigen::Vector2d(g.centreX(ix), g.centreY(iy)) - apex;
      if (p.norm() <= 3.0 && std::atan2(p.y(), p.x()) <= 10.0 * kDeg)
        g.values[g.index(ix, iy)] = kEmpty;
    }
  fill(&g, 4, 9, 67, 10, kOccupied);
  CandidateGeneratorConfig config;
  config.max_segment_extent_m = 1.0;
  const CandidateGenerator generator(config);
  const Pose2D robot = pose(apex.x(), apex.y());
  const CandidateSet set = generator.generate(g, robot);
  ASSERT_GE(set.segments.size(), 3u);
  int far_pieces = 0, replaced = 0;
  for (const BoundarySegment& s : set.segments)
  {
    const Eigen::Vector2d anchor(g.centreX(s.anchor.first), g.centreY(s.anchor.second));
    if ((anchor - apex).norm() < 1.6)
      continue;
    ++far_pieces;
    for (double d : config.standoff_distances_m)
    {
      // Looking at the anchor from d away, give or take the move to a neighbour cell.
      const CandidateView* found = nullptr;
      for (const CandidateView& c : set.candidates)
      {
        const Eigen::Vector2d to_anchor = anchor - Eigen::Vector2d(c.pose.x_m, c.pose.y_m);
        if (std::abs(to_anchor.norm() - d) < 1.5 * kRes &&
            std::abs(std::remainder(std::atan2(to_anchor.y(), to_anchor.x()) - c.pose.yaw_rad, 2.0 * M_PI)) < 1e-9)
          found = &c;
      }
      ASSERT_NE(found, nullptr) << "piece at " << anchor.transpose() << ", standoff " << d;
      EXPECT_TRUE(cellEmpty(g, found->pose));
      if (std::abs(std::remainder(found->pose.yaw_rad - std::atan2(s.unseen_side.y(), s.unseen_side.x()), 2.0 * M_PI)) >
          0.1)
      {
        // Replaced: on (within a cell of) the segment from the robot to the anchor.
        ++replaced;
        const Eigen::Vector2d to_pose = Eigen::Vector2d(found->pose.x_m, found->pose.y_m) - apex;
        const Eigen::Vector2d along = (anchor - apex).normalized();
        EXPECT_LT(std::abs(to_pose.x() * along.y() - to_pose.y() * along.x()), 1.5 * kRes);
        EXPECT_LT(to_pose.dot(along), (anchor - apex).norm());
      }
    }
  }
  EXPECT_GE(far_pieces, 2);
  EXPECT_GE(replaced, 3);
}

TEST(CandidateGenerator, TwoSeparateBoundaryRegionsGiveTwoSegments)
{
  PlanningGrid g = room(70, 70, 10, 10, 50, 50);
  fill(&g, 15, 50, 22, 51, kUnseen);  // two gaps in the top wall
  fill(&g, 35, 50, 45, 51, kUnseen);
  const CandidateSet set = CandidateGenerator().generate(g, pose(1.5, 1.0));
  ASSERT_EQ(set.segments.size(), 2u);
  EXPECT_EQ(set.segments[0].cells.size(), 7u);
  EXPECT_EQ(set.segments[1].cells.size(), 10u);
  EXPECT_EQ(set.segments[0].component, 0);
  EXPECT_EQ(set.segments[1].component, 1);
  EXPECT_NEAR(set.segments[0].centroid_m.x(), g.centreX(18), 1e-9);
  EXPECT_NEAR(set.segments[1].centroid_m.x(), 0.5 * (g.centreX(35) + g.centreX(44)), 1e-9);
  // Each segment has candidates in front of it.
  for (const BoundarySegment& s : set.segments)
  {
    int in_front = 0;
    for (const CandidateView& c : ofKind(set, CandidateKind::kMapExpansion))
      in_front += std::abs(c.pose.x_m - s.centroid_m.x()) < kRes ? 1 : 0;
    EXPECT_GE(in_front, 3);
  }
}

TEST(CandidateGenerator, LongSegmentIsSplitIntoPiecesThatEachGetCandidates)
{
  // A 6 m open side: 120 boundary cells.
  PlanningGrid g = room(140, 60, 10, 10, 130, 50);
  fill(&g, 10, 50, 130, 51, kUnseen);
  const struct
  {
    double max_extent_m;
    std::size_t pieces;
  } table[] = {{7.0, 1}, {2.0, 3}, {1.0, 6}, {2.5, 3}};
  for (const auto& row : table)
  {
    CandidateGeneratorConfig config;
    config.max_segment_extent_m = row.max_extent_m;
    const CandidateSet set = CandidateGenerator(config).generate(g, pose(3.5, 1.0));
    ASSERT_EQ(set.segments.size(), row.pieces) << row.max_extent_m;
    std::set<std::pair<int, int>> all;
    for (const BoundarySegment& s : set.segments)
    {
      EXPECT_EQ(s.component, 0);
      EXPECT_LE(s.extent_m, row.max_extent_m + 1e-9);
      EXPECT_NEAR(s.extent_m, 6.0 / row.pieces, kRes);
      all.insert(s.cells.begin(), s.cells.end());
      int in_front = 0;
      for (const CandidateView& c : ofKind(set, CandidateKind::kMapExpansion))
        in_front += std::abs(c.pose.x_m - s.centroid_m.x()) < kRes && c.pose.y_m < s.centroid_m.y() ? 1 : 0;
      EXPECT_GE(in_front, 3) << row.max_extent_m;
    }
    EXPECT_EQ(all.size(), 120u);
  }
}

TEST(CandidateGenerator, TinySpecksAreDropped)
{
  PlanningGrid g = room(70, 60, 10, 10, 50, 40);
  fill(&g, 20, 40, 30, 41, kUnseen);  // a real opening: 10 boundary cells
  fill(&g, 10, 10, 11, 11, kUnseen);  // an unseen cell in a corner: 2 boundary cells
  fill(&g, 40, 20, 41, 21, kUnseen);  // an unseen cell in the middle: 4 boundary cells
  const CandidateSet set = CandidateGenerator().generate(g, pose(2.0, 1.0));
  ASSERT_EQ(set.segments.size(), 1u);
  EXPECT_EQ(set.segments[0].cells.size(), 10u);
  // The nearest occlusion point ignores the specks even though they are nearer.
  ASSERT_TRUE(set.nearest_boundary_cell.has_value());
  EXPECT_EQ(set.nearest_boundary_cell->second, 39);

  CandidateGeneratorConfig keep_all;
  keep_all.min_segment_cells = 1;
  EXPECT_EQ(CandidateGenerator(keep_all).extractSegments(g).size(), 3u);
}

TEST(CandidateGenerator, NearestOcclusionPointIsTheTrueNearest)
{
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(0, 79);
  std::uniform_int_distribution<int> size(1, 8);
  PlanningGrid g = makeGrid(80, 80, kEmpty);
  for (int blob = 0; blob < 25; ++blob)
  {
    const int x = coord(rng), y = coord(rng);
    fill(&g, x, y, std::min(80, x + size(rng)), std::min(80, y + size(rng)), blob % 3 == 0 ? kOccupied : kUnseen);
  }
  CandidateGeneratorConfig config;
  config.min_segment_cells = 1;
  const CandidateGenerator generator(config);
  const std::vector<BoundarySegment> segments = generator.extractSegments(g);
  std::uniform_real_distribution<double> position(-0.5, 4.5);
  for (int trial = 0; trial < 40; ++trial)
  {
    // Half the trials on a cell edge, where two cells tie.
    const Pose2D robot =
        trial % 2 ? pose(position(rng), position(rng)) : pose(kRes * coord(rng), g.centreY(coord(rng)));
    std::pair<int, int> best{-1, -1};
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int iy = 0; iy < g.height; ++iy)
      for (int ix = 0; ix < g.width; ++ix)
      {
        if (!g.occlusionBoundary(ix, iy))
          continue;
        const double d2 =
            (Eigen::Vector2d(g.centreX(ix), g.centreY(iy)) - Eigen::Vector2d(robot.x_m, robot.y_m)).squaredNorm();
        if (d2 < best_d2)
        {
          best_d2 = d2;
          best = {ix, iy};
        }
      }
    const auto nearest = generator.nearestBoundaryCell(g, segments, robot);
    ASSERT_TRUE(nearest.has_value());
    EXPECT_EQ(*nearest, best) << trial;
    EXPECT_EQ(generator.generate(g, robot).nearest_boundary_cell, nearest);
  }
}

// Unseen grid with a rectangle a x b [m] centred at c, rotated by angle: inside empty, a band of width t
// around it occupied.
PlanningGrid rotatedRoom(int w, int h, const Eigen::Vector2d& c, double a, double b, double angle, double t)
{
  PlanningGrid g = makeGrid(w, h, kUnseen);
  const Eigen::Vector2d u(std::cos(angle), std::sin(angle)), v(-std::sin(angle), std::cos(angle));
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
    {
      const Eigen::Vector2d p = Eigen::Vector2d(g.centreX(ix), g.centreY(iy)) - c;
      const double pu = std::abs(p.dot(u)), pv = std::abs(p.dot(v));
      if (pu < 0.5 * a && pv < 0.5 * b)
        g.values[g.index(ix, iy)] = kEmpty;
      else if (pu < 0.5 * a + t && pv < 0.5 * b + t)
        g.values[g.index(ix, iy)] = kOccupied;
    }
  return g;
}

TEST(CandidateGenerator, LinesAreTheFourWallsOfARectangularRoom)
{
  const double a = 4.0, b = 3.0;
  for (double angle_deg : {0.0, 1.0, 25.0, 45.0, 60.0, 90.0, 137.0})
  {
    const double angle = angle_deg * kDeg;
    const Eigen::Vector2d c(3.0, 3.0);
    const PlanningGrid g = rotatedRoom(120, 120, c, a, b, angle, 0.1);
    const std::vector<LineFeature> lines = CandidateGenerator().extractLines(g);
    ASSERT_EQ(lines.size(), 4u) << angle_deg;
    const Eigen::Vector2d u(std::cos(angle), std::sin(angle)), v(-std::sin(angle), std::cos(angle));
    // The lines run through the face cells' centres, about half a cell beyond the free rectangle; corners snap
    // them to the polygon of those lines, one cell longer than the free rectangle's sides.
    const struct
    {
      Eigen::Vector2d mid, dir;
      double length;
    } walls[] = {{c + (0.5 * b + 0.5 * kRes) * v, u, a},
                 {c - (0.5 * b + 0.5 * kRes) * v, u, a},
                 {c + (0.5 * a + 0.5 * kRes) * u, v, b},
                 {c - (0.5 * a + 0.5 * kRes) * u, v, b}};
    std::set<int> matched;
    for (const auto& wall : walls)
    {
      const int i = findLine(lines, wall.mid, wall.dir, 2.0 * kRes);
      ASSERT_GE(i, 0) << angle_deg;
      matched.insert(i);
      EXPECT_NEAR(lines[i].length_m, wall.length, 2.0 * kRes) << angle_deg;
      EXPECT_NEAR((lines[i].end_m - lines[i].start_m).norm(), lines[i].length_m, 1e-9);
    }
    EXPECT_EQ(matched.size(), 4u);
  }
}

// Line extraction reads the surface cells by blocks along each line: a long wall crossing many of them, mostly along x
// or mostly along y, on a grid that is not square and ends in partial blocks, must come out whole.
TEST(CandidateGenerator, ALongWallAcrossTheGridIsOneLine)
{
  for (const bool tall : {false, true})
    for (double angle_deg : {3.0, 17.0, 44.0})
    {
      const int w = tall ? 170 : 650, h = tall ? 650 : 170;
      const double angle = (tall ? 90.0 - angle_deg : angle_deg) * kDeg;
      const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
      // From near one corner, as long as the grid allows.
      const Eigen::Vector2d from(0.05 * w * kRes, 0.05 * h * kRes);
      const double length = std::min(0.9 * w * kRes / dir.x(), 0.9 * h * kRes / dir.y());
      // The wall's cells: those whose centre lies within half a cell of the segment, all the others empty.
      PlanningGrid g = makeGrid(w, h, kEmpty);
      for (int iy = 0; iy < h; ++iy)
        for (int ix = 0; ix < w; ++ix)
        {
          const Eigen::Vector2d p((ix + 0.5) * kRes, (iy + 0.5) * kRes);
          const double t = (p - from).dot(dir);
          if (t >= 0.0 && t <= length && std::abs((p - from).dot(Eigen::Vector2d(-dir.y(), dir.x()))) <= 0.5 * kRes)
            g.values[g.index(ix, iy)] = kOccupied;
        }
      const std::vector<LineFeature> lines = CandidateGenerator().extractLines(g);
      // A one-cell wall shows both faces: the cells of the wall lie on one line, the ends may add stubs.
      const int i = findLine(lines, from + 0.5 * length * dir, dir, 2.0 * kRes);
      ASSERT_GE(i, 0) << tall << " " << angle_deg;
      EXPECT_NEAR(lines[i].length_m, length, 2.0 * kRes) << tall << " " << angle_deg;
      for (std::size_t k = 0; k < lines.size(); ++k)
        EXPECT_TRUE(static_cast<int>(k) == i || lines[k].length_m < 0.5 * length)
            << tall << " " << angle_deg << ": a second line of " << lines[k].length_m << " m";
    }
}

TEST(CandidateGenerator, CornerGivesLocalizationCandidatesThatSeeBothWalls)
{
  const PlanningGrid g = room(100, 80, 10, 10, 90, 70);  // 4 m x 3 m
  const CandidateGenerator generator;
  const CandidateSet set = generator.generate(g, pose(2.5, 2.0));
  EXPECT_TRUE(ofKind(set, CandidateKind::kMapExpansion).empty());  // closed room: no boundary
  const std::vector<CandidateView> loc = ofKind(set, CandidateKind::kLocalization);
  ASSERT_FALSE(loc.empty());
  EXPECT_LE(static_cast<int>(loc.size()), generator.config().max_localization_candidates);
  for (const CandidateView& c : loc)
  {
    EXPECT_TRUE(cellEmpty(g, c.pose));
    EXPECT_TRUE(generator.keepsFeaturesInView(set.lines, generator.visibleLengths(g, set.lines, c.pose)));
  }
  ASSERT_EQ(set.lines.size(), 4u);
  // Inner faces: x = 0.475 and 4.525, y = 0.475 and 3.525.
  const double xs[] = {0.475, 4.525}, ys[] = {0.475, 3.525};
  for (double cx : xs)
    for (double cy : ys)
    {
      const Eigen::Vector2d corner(cx, cy);
      const Eigen::Vector2d bisector = Eigen::Vector2d(cx < 2.5 ? 1.0 : -1.0, cy < 2.0 ? 1.0 : -1.0).normalized();
      const Eigen::Vector2d expected = corner + 0.8 * bisector;
      const CandidateView* found = nullptr;
      for (const CandidateView& c : loc)
        if ((Eigen::Vector2d(c.pose.x_m, c.pose.y_m) - expected).norm() < 0.02)
          found = &c;
      ASSERT_NE(found, nullptr) << cx << " " << cy;
      EXPECT_NEAR(std::remainder(found->pose.yaw_rad - std::atan2(-bisector.y(), -bisector.x()), 2.0 * M_PI), 0.0,
                  1e-9);
      const std::vector<double> seen = generator.visibleLengths(g, set.lines, found->pose);
      const int horizontal = findLine(set.lines, Eigen::Vector2d(2.5, cy), Eigen::Vector2d::UnitX(), 0.1);
      const int vertical = findLine(set.lines, Eigen::Vector2d(cx, 2.0), Eigen::Vector2d::UnitY(), 0.1);
      ASSERT_GE(horizontal, 0);
      ASSERT_GE(vertical, 0);
      EXPECT_GE(seen[horizontal], 1.5);
      EXPECT_GE(seen[vertical], 1.5);
    }
}

TEST(CandidateGenerator, OneWallOrTwoParallelWallsAreNotLocalizationViews)
{
  const CandidateGenerator generator;
  // One long wall with free space in front of it and unseen space elsewhere.
  PlanningGrid one = makeGrid(100, 60, kUnseen);
  fill(&one, 0, 9, 100, 10, kOccupied);
  fill(&one, 0, 10, 100, 40, kEmpty);
  const CandidateSet one_set = generator.generate(one, pose(2.5, 1.0));
  ASSERT_EQ(one_set.lines.size(), 1u);
  EXPECT_TRUE(ofKind(one_set, CandidateKind::kLocalization).empty());
  EXPECT_FALSE(ofKind(one_set, CandidateKind::kMapExpansion).empty());
  const std::vector<double> one_seen = generator.visibleLengths(one, one_set.lines, pose(2.5, 1.0));
  EXPECT_GE(one_seen[0], 2.0);
  EXPECT_FALSE(generator.keepsFeaturesInView(one_set.lines, one_seen));

  // A corridor: two parallel walls, both well seen, ends unseen.
  PlanningGrid corridor = makeGrid(160, 60, kUnseen);
  fill(&corridor, 0, 9, 160, 10, kOccupied);
  fill(&corridor, 0, 40, 160, 41, kOccupied);
  fill(&corridor, 0, 10, 160, 40, kEmpty);
  const CandidateSet corridor_set = generator.generate(corridor, pose(4.0, 1.25));
  ASSERT_EQ(corridor_set.lines.size(), 2u);
  EXPECT_TRUE(ofKind(corridor_set, CandidateKind::kLocalization).empty());
  const std::vector<double> corridor_seen = generator.visibleLengths(corridor, corridor_set.lines, pose(4.0, 1.25));
  EXPECT_GE(corridor_seen[0], 2.0);
  EXPECT_GE(corridor_seen[1], 2.0);
  EXPECT_FALSE(generator.keepsFeaturesInView(corridor_set.lines, corridor_seen));

  // In an 8 m room, a pose near the middle of one wall has the others out of range; near a corner it sees two.
  const PlanningGrid big = room(180, 180, 10, 10, 170, 170);
  const std::vector<LineFeature> big_lines = generator.extractLines(big);
  ASSERT_EQ(big_lines.size(), 4u);
  EXPECT_FALSE(generator.keepsFeaturesInView(big_lines, generator.visibleLengths(big, big_lines, pose(4.5, 1.0))));
  EXPECT_TRUE(generator.keepsFeaturesInView(big_lines, generator.visibleLengths(big, big_lines, pose(1.5, 1.5))));
}

TEST(CandidateGenerator, OccludedOrOutOfWedgeWallsDoNotCount)
{
  PlanningGrid g = room(100, 80, 10, 10, 90, 70);
  CandidateGeneratorConfig config;
  config.fov_rad = 90.0 * kDeg;
  const CandidateGenerator wedge(config);
  const std::vector<LineFeature> lines = wedge.extractLines(g);
  ASSERT_EQ(lines.size(), 4u);
  // Near the lower-left corner: facing it both walls are in the wedge, facing away neither.
  EXPECT_TRUE(wedge.keepsFeaturesInView(lines, wedge.visibleLengths(g, lines, pose(1.2, 1.2, -135.0 * kDeg))));
  // Facing away only the top wall is in range inside the wedge (the right one is 3.3 m away).
  EXPECT_FALSE(wedge.keepsFeaturesInView(lines, wedge.visibleLengths(g, lines, pose(1.2, 1.2, 45.0 * kDeg))));
  // Every localization candidate of the wedge generator sees two walls within its wedge.
  const CandidateSet set = wedge.generate(g, pose(2.5, 2.0));
  ASSERT_FALSE(ofKind(set, CandidateKind::kLocalization).empty());
  for (const CandidateView& c : ofKind(set, CandidateKind::kLocalization))
    EXPECT_TRUE(wedge.keepsFeaturesInView(set.lines, wedge.visibleLengths(g, set.lines, c.pose)));

  // A screen (a thin occupied bar) between the pose and the left wall hides that wall.
  const CandidateGenerator full;
  const Pose2D p = pose(1.2, 1.0);
  std::vector<double> seen = full.visibleLengths(g, lines, p);
  const int left = findLine(lines, Eigen::Vector2d(0.475, 2.0), Eigen::Vector2d::UnitY(), 0.1);
  ASSERT_GE(left, 0);
  EXPECT_GE(seen[left], 1.0);
  fill(&g, 18, 10, 19, 70, kOccupied);  // x = 0.9 .. 0.95 m, after the lines were extracted
  seen = full.visibleLengths(g, lines, p);
  EXPECT_EQ(seen[left], 0.0);
}

TEST(CandidateGenerator, EmptyInputGivesNoCandidates)
{
  const CandidateGenerator generator;
  const PlanningGrid nothing;
  const CandidateSet a = generator.generate(nothing, pose(0.0, 0.0));
  EXPECT_TRUE(a.candidates.empty());
  EXPECT_TRUE(a.segments.empty());
  EXPECT_TRUE(a.lines.empty());
  EXPECT_FALSE(a.nearest_boundary_cell.has_value());
  const CandidateSet b = generator.generate(makeGrid(50, 40, kUnseen), pose(1.0, 1.0));
  EXPECT_TRUE(b.candidates.empty());
  EXPECT_TRUE(b.segments.empty());
  EXPECT_TRUE(b.lines.empty());
  EXPECT_FALSE(b.nearest_boundary_cell.has_value());
  EXPECT_TRUE(generator.visibleLengths(nothing, {}, pose(0.0, 0.0)).empty());
  EXPECT_FALSE(generator.keepsFeaturesInView({}, {}));
}

TEST(CandidateGenerator, SameInputGivesSameOutput)
{
  PlanningGrid g = room(140, 100, 10, 10, 130, 90);
  fill(&g, 40, 90, 70, 91, kUnseen);    // an opening
  fill(&g, 60, 40, 75, 50, kOccupied);  // an obstacle with its shadow
  fill(&g, 75, 40, 110, 50, kUnseen);
  const Pose2D robot = pose(2.0, 2.0, 0.3);
  const CandidateSet a = CandidateGenerator().generate(g, robot);
  const CandidateSet b = CandidateGenerator().generate(g, robot);
  ASSERT_FALSE(ofKind(a, CandidateKind::kMapExpansion).empty());
  ASSERT_FALSE(ofKind(a, CandidateKind::kLocalization).empty());
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  for (std::size_t i = 0; i < a.candidates.size(); ++i)
  {
    EXPECT_EQ(a.candidates[i].kind, b.candidates[i].kind);
    EXPECT_EQ(a.candidates[i].pose.x_m, b.candidates[i].pose.x_m);
    EXPECT_EQ(a.candidates[i].pose.y_m, b.candidates[i].pose.y_m);
    EXPECT_EQ(a.candidates[i].pose.yaw_rad, b.candidates[i].pose.yaw_rad);
  }
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t i = 0; i < a.segments.size(); ++i)
    EXPECT_EQ(a.segments[i].cells, b.segments[i].cells);
  ASSERT_EQ(a.lines.size(), b.lines.size());
  for (std::size_t i = 0; i < a.lines.size(); ++i)
  {
    EXPECT_EQ(a.lines[i].cells, b.lines[i].cells);
    EXPECT_EQ(a.lines[i].start_m, b.lines[i].start_m);
  }
  EXPECT_EQ(a.nearest_boundary_cell, b.nearest_boundary_cell);
}

}  // namespace
}  // namespace trinocular_nbv
