#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/view_predictor.h"

namespace trinocular_nbv
{
namespace
{

constexpr double kDeg = M_PI / 180.0;
constexpr double kRes = 0.05;
constexpr int8_t kUnseen = -1;
constexpr int8_t kEmpty = 0;
constexpr int8_t kOccupied = 100;

using Cells = std::vector<std::pair<int, int>>;
using CellSet = std::set<std::pair<int, int>>;

PlanningGrid uniformGrid(int width, int height, int8_t value, double origin_x_m = 0.0, double origin_y_m = 0.0)
{
  PlanningGrid g;
  g.width = width;
  g.height = height;
  g.resolution_m = kRes;
  g.origin_x_m = origin_x_m;
  g.origin_y_m = origin_y_m;
  g.values.assign(static_cast<std::size_t>(width) * height, value);
  return g;
}

void set(PlanningGrid* g, int ix, int iy, int8_t value)
{
  if (g->inside(ix, iy))
    g->values[g->index(ix, iy)] = value;
}

bool inU(const PlanningGrid& g, int ix, int iy)
{
  return g.unseen(ix, iy) || g.occlusionBoundary(ix, iy);
}

// A pose in the given map cell, (fx, fy) cells from its lower-left corner; at 0.375 no cell centre lies
// exactly at 3 m or on a boundary bearing, so the expected sets are unambiguous.
Pose2D poseIn(const PlanningGrid& g, int ix, int iy, double yaw_rad, double fx = 0.375, double fy = 0.375)
{
  return {g.origin_x_m + (ix + fx) * g.resolution_m, g.origin_y_m + (iy + fy) * g.resolution_m, yaw_rad};
}

ViewPredictorConfig fullCircle()
{
  ViewPredictorConfig c;
  c.pan_half_range_rad = M_PI;
  return c;
}

/// Every map cell whose centre lies within range and wedge of the pose (the sensor's own cell always).
CellSet discCells(const PlanningGrid& g, const ViewPredictorConfig& c, const Pose2D& p)
{
  CellSet cells;
  int sx, sy;
  g.cellOf(p.x_m, p.y_m, &sx, &sy);
  const double half = 0.5 * c.fov_rad + c.pan_half_range_rad;
  const int reach = static_cast<int>(std::ceil(c.max_range_m / g.resolution_m)) + 2;
  for (int iy = sy - reach; iy <= sy + reach; ++iy)
    for (int ix = sx - reach; ix <= sx + reach; ++ix)
    {
      const double dx = g.centreX(ix) - p.x_m, dy = g.centreY(iy) - p.y_m;
      const double d = std::hypot(dx, dy);
      if (d > c.max_range_m || d < c.min_range_m)
        continue;
      const bool own = ix == sx && iy == sy;
      if (!own && 2.0 * half < 2.0 * M_PI &&
          std::abs(std::remainder(std::atan2(dy, dx) - p.yaw_rad, 2.0 * M_PI)) > half)
        continue;
      cells.insert({ix, iy});
    }
  return cells;
}

/**
 * The brute-force oracle: a cell of discCells() is visible when no sample of the segment from the sensor to
 * its centre, every resolution / 20, lies in an occupied cell other than the target and the sensor's own.
 */
CellSet oracleVisible(const PlanningGrid& g, const ViewPredictorConfig& c, const Pose2D& p)
{
  int sx, sy;
  g.cellOf(p.x_m, p.y_m, &sx, &sy);
  CellSet visible;
  for (const auto& cell : discCells(g, c, p))
  {
    const double tx = g.centreX(cell.first), ty = g.centreY(cell.second);
    const int steps =
        std::max(1, static_cast<int>(std::ceil(std::hypot(tx - p.x_m, ty - p.y_m) / (g.resolution_m / 20.0))));
    bool blocked = false;
    for (int k = 1; k < steps && !blocked; ++k)
    {
      const double t = static_cast<double>(k) / steps;
      int ix, iy;
      g.cellOf(p.x_m + t * (tx - p.x_m), p.y_m + t * (ty - p.y_m), &ix, &iy);
      blocked = g.occupied(ix, iy) && !(ix == cell.first && iy == cell.second) && !(ix == sx && iy == sy);
    }
    if (!blocked)
      visible.insert(cell);
  }
  return visible;
}

int countU(const PlanningGrid& g, const CellSet& cells)
{
  return static_cast<int>(
      std::count_if(cells.begin(), cells.end(), [&](const auto& c) { return inU(g, c.first, c.second); }));
}

CellSet visibleSet(const ViewPredictor& predictor, const PredictionGrid& prepared, const Pose2D& p)
{
  Cells cells;
  predictor.visibleCells(prepared, p, &cells);
  CellSet set(cells.begin(), cells.end());
  EXPECT_EQ(set.size(), cells.size()) << "a cell listed twice";
  return set;
}

void setDisc(PlanningGrid* g, int cx, int cy, int r, int8_t value)
{
  for (int iy = cy - r; iy <= cy + r; ++iy)
    for (int ix = cx - r; ix <= cx + r; ++ix)
      if ((ix - cx) * (ix - cx) + (iy - cy) * (iy - cy) <= r * r)
        set(g, ix, iy, value);
}

void fillRect(PlanningGrid* g, int x0, int y0, int x1, int y1, int8_t value)
{
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix)
      set(g, ix, iy, value);
}

/**
 * A random indoor map of 8 m x 8 m: rooms divided by walls with doors, boxes, oblique walls drawn as the
 * mapper draws them (quarter-cell samples), single-cell clutter, and unseen blobs (walls in them unknown too).
 */
constexpr std::size_t kMinCellsForWorstPose = 50;

PlanningGrid randomMap(std::mt19937* rng)
{
  const int n = 160;
  PlanningGrid g = uniformGrid(n, n, kEmpty, -3.7, 2.15);
  std::uniform_int_distribution<int> pos(0, n - 1), door(12, 24), count(2, 4);
  for (int k = count(*rng); k > 0; --k)
  {
    const int x = pos(*rng), gap = pos(*rng), width = door(*rng);
    for (int iy = 0; iy < n; ++iy)
      if (iy < gap || iy >= gap + width)
        set(&g, x, iy, kOccupied);
  }
  for (int k = count(*rng); k > 0; --k)
  {
    const int y = pos(*rng), gap = pos(*rng), width = door(*rng);
    for (int ix = 0; ix < n; ++ix)
      if (ix < gap || ix >= gap + width)
        set(&g, ix, y, kOccupied);
  }
  std::uniform_int_distribution<int> box(3, 18);
  for (int k = count(*rng) + 2; k > 0; --k)
  {
    const int x = pos(*rng), y = pos(*rng);
    fillRect(&g, x, y, x + box(*rng), y + box(*rng), kOccupied);
  }
  std::uniform_real_distribution<double> coord(0.0, n);
  for (int k = count(*rng) - 1; k > 0; --k)
  {
    const double x0 = coord(*rng), y0 = coord(*rng), x1 = coord(*rng), y1 = coord(*rng);
    const int steps = static_cast<int>(4.0 * std::hypot(x1 - x0, y1 - y0)) + 1;
    for (int s = 0; s <= steps; ++s)
      set(&g, static_cast<int>(x0 + (x1 - x0) * s / steps), static_cast<int>(y0 + (y1 - y0) * s / steps), kOccupied);
  }
  for (int k = 0; k < 25; ++k)
    set(&g, pos(*rng), pos(*rng), kOccupied);
  std::uniform_int_distribution<int> blob(8, 35);
  for (int k = count(*rng) + 1; k > 0; --k)
  {
    const int cx = pos(*rng), cy = pos(*rng), r = blob(*rng);  // in this order: the seeds' maps stay the same
    setDisc(&g, cx, cy, r, kUnseen);
  }
  return g;
}

Pose2D randomEmptyPose(const PlanningGrid& g, std::mt19937* rng)
{
  std::uniform_int_distribution<int> x(0, g.width - 1), y(0, g.height - 1);
  std::uniform_real_distribution<double> frac(0.0, 1.0), yaw(-M_PI, M_PI);
  for (;;)
  {
    const int ix = x(*rng), iy = y(*rng);
    if (g.empty(ix, iy))
      return poseIn(g, ix, iy, yaw(*rng), frac(*rng), frac(*rng));
  }
}

TEST(ViewPredictorConfig, RefusesImpossibleSettings)
{
  EXPECT_EQ(ViewPredictorConfig().validate(), "");
  const auto refused = [](void (*change)(ViewPredictorConfig*))
  {
    ViewPredictorConfig c;
    change(&c);
    EXPECT_THROW(ViewPredictor(c, kRes), std::invalid_argument);
    return !c.validate().empty();
  };
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->max_range_m = 0.0; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->max_range_m = -3.0; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->max_range_m = std::numeric_limits<double>::quiet_NaN(); }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->fov_rad = 0.0; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->fov_rad = -0.5; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->pan_half_range_rad = -0.1; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->min_range_m = 3.5; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->min_range_m = -0.1; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->coarsening = 0; }));
  EXPECT_TRUE(refused([](ViewPredictorConfig* c) { c->coarsening = 12; }));
  ViewPredictorConfig c;
  c.pan_half_range_rad = 0.0;
  c.min_range_m = c.max_range_m;
  EXPECT_EQ(c.validate(), "") << "no panning and a ring of zero width are odd, not impossible";
}

TEST(ViewPredictor, RefusesBadResolutionRangeAndInputs)
{
  EXPECT_THROW(ViewPredictor(ViewPredictorConfig(), 0.0), std::invalid_argument);
  EXPECT_THROW(ViewPredictor(ViewPredictorConfig(), -0.05), std::invalid_argument);
  ViewPredictorConfig far;
  far.max_range_m = 60.0;  // 1200 cells of 5 cm: grids with margins of 1200 cells
  EXPECT_THROW(ViewPredictor(far, kRes), std::invalid_argument);
  far.coarsening = 2;
  EXPECT_NO_THROW(ViewPredictor(far, kRes));

  const ViewPredictor predictor(ViewPredictorConfig(), kRes);
  PlanningGrid g = uniformGrid(20, 20, kEmpty);
  g.resolution_m = 0.1;
  EXPECT_THROW(predictor.prepare(g), std::invalid_argument);
  g = uniformGrid(20, 20, kEmpty);
  g.values.pop_back();
  EXPECT_THROW(predictor.prepare(g), std::invalid_argument);
  g = uniformGrid(20, 20, kEmpty);
  const PredictionGrid prepared = predictor.prepare(g);
  EXPECT_THROW(predictor.gain(prepared, {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(predictor.gain(prepared, {0.0, 0.0, INFINITY}), std::invalid_argument);
  EXPECT_THROW(predictor.gain(prepared, {1e12, 0.0, 0.0}), std::invalid_argument);
  ViewPredictorConfig coarse;
  coarse.coarsening = 2;
  EXPECT_THROW(ViewPredictor(coarse, kRes).gain(prepared, {0.5, 0.5, 0.0}), std::invalid_argument);
}

TEST(ViewPredictor, EmptyMapInsideTheGridGivesNothing)
{
  const PlanningGrid g = uniformGrid(200, 200, kEmpty, -5.0, -5.0);
  const Pose2D p = poseIn(g, 100, 100, 0.3);
  for (const ViewPredictorConfig& c : {ViewPredictorConfig(), fullCircle()})
  {
    const ViewPredictor predictor(c, kRes);
    EXPECT_EQ(predictor.gain(g, p), 0.0);
    // Nothing blocks, so the sensor sees exactly its disc.
    EXPECT_EQ(visibleSet(predictor, predictor.prepare(g), p), discCells(g, c, p));
  }
  ViewPredictorConfig coarse;
  coarse.coarsening = 2;
  EXPECT_EQ(ViewPredictor(coarse, kRes).gain(g, p), 0.0);
}

TEST(ViewPredictor, AllUnseenMapCountsTheDisc)
{
  const PlanningGrid g = uniformGrid(300, 300, kUnseen);
  const double disc_cells = M_PI * 3.0 * 3.0 / (kRes * kRes);
  for (const ViewPredictorConfig& c : {ViewPredictorConfig(), fullCircle()})
  {
    const ViewPredictor predictor(c, kRes);
    const PredictionGrid prepared = predictor.prepare(g);
    const Pose2D snapped = poseIn(g, 150, 150, 1.0);
    EXPECT_EQ(predictor.gain(prepared, snapped), static_cast<double>(discCells(g, c, snapped).size()));
    const Pose2D anywhere = poseIn(g, 150, 150, -2.0, 0.93, 0.07);
    EXPECT_NEAR(predictor.gain(prepared, anywhere), disc_cells, 0.02 * disc_cells);
  }
}

TEST(ViewPredictor, WallHidesTheCellsBehindIt)
{
  // Sensor at cell (150, 150), its disc inside the grid; a wall at ix = 170 over iy 120..180; an unseen
  // patch behind it, well inside its shadow.
  PlanningGrid g = uniformGrid(300, 300, kEmpty);
  fillRect(&g, 180, 140, 200, 160, kUnseen);
  const ViewPredictor predictor(ViewPredictorConfig(), kRes);
  const Pose2D p = poseIn(g, 150, 150, 0.0);
  EXPECT_EQ(predictor.gain(g, p), static_cast<double>(21 * 21 + 4 * 21)) << "the patch and its boundary ring";

  fillRect(&g, 170, 120, 170, 180, kOccupied);
  EXPECT_EQ(predictor.gain(g, p), 0.0);
  const CellSet visible = visibleSet(predictor, predictor.prepare(g), p);
  for (int iy = 120; iy <= 180; ++iy)
  {
    // The wall's face, but not the cells seen so obliquely that the line enters the wall a row nearer.
    if (std::abs(iy - 150) <= 15)
    {
      EXPECT_TRUE(visible.count({170, iy})) << "wall cell " << iy;
    }
    EXPECT_FALSE(visible.count({171, iy})) << "behind the wall " << iy;
  }
  EXPECT_TRUE(visible.count({169, 150}));
  EXPECT_TRUE(visible.count({175, 195})) << "past the wall's end";
  EXPECT_FALSE(visible.count({190, 170})) << "in its shadow";
}

TEST(ViewPredictor, OccupiedCellIsVisibleAndHidesItsShadow)
{
  PlanningGrid g = uniformGrid(200, 200, kUnseen);
  set(&g, 120, 100, kOccupied);
  const ViewPredictor predictor(fullCircle(), kRes);
  const Pose2D p = poseIn(g, 100, 100, 0.0, 0.5, 0.5);  // on the wall cell's axis
  const CellSet visible = visibleSet(predictor, predictor.prepare(g), p);
  EXPECT_TRUE(visible.count({119, 100}));
  EXPECT_TRUE(visible.count({120, 100}));
  for (int ix = 121; ix <= 160; ++ix)
    EXPECT_FALSE(visible.count({ix, 100})) << ix;
  // The shadow of one cell widens only to one cell: the rows beside the axis stay visible far behind it.
  EXPECT_TRUE(visible.count({150, 102}));
  EXPECT_TRUE(visible.count({150, 98}));
  EXPECT_EQ(predictor.gain(g, p), static_cast<double>(countU(g, visible)));
}

TEST(ViewPredictor, WedgeLimitsTheViewToTheHeading)
{
  ViewPredictorConfig c;
  c.fov_rad = 60.0 * kDeg;
  c.pan_half_range_rad = 0.0;
  const ViewPredictor predictor(c, kRes);
  const PlanningGrid g = uniformGrid(300, 300, kUnseen);
  const PredictionGrid prepared = predictor.prepare(g);
  const double sixth = M_PI * 3.0 * 3.0 / (kRes * kRes) / 6.0;
  for (double yaw : {0.0, M_PI, 0.5 * M_PI, -0.5 * M_PI, 2.0 * M_PI + 0.1, -M_PI + 0.1, 3.0})
  {
    const Pose2D p = poseIn(g, 150, 150, yaw);
    EXPECT_NEAR(predictor.gain(prepared, p), sixth, 0.03 * sixth) << yaw;
    const CellSet visible = visibleSet(predictor, prepared, p);
    EXPECT_EQ(visible, discCells(g, c, p)) << yaw;
    for (const auto& cell : visible)
    {
      const double dx = g.centreX(cell.first) - p.x_m, dy = g.centreY(cell.second) - p.y_m;
      if (cell != std::make_pair(150, 150))
      {
        EXPECT_LE(std::abs(std::remainder(std::atan2(dy, dx) - yaw, 2.0 * M_PI)), 30.0 * kDeg + 1e-3);
      }
      EXPECT_GT(dx * std::cos(yaw) + dy * std::sin(yaw), -kRes) << "behind the sensor, yaw " << yaw;
    }
  }
}

TEST(ViewPredictor, DefaultWedgeLeavesASliverBehind)
{
  // 2 * 2.7 + 50 deg falls 0.6 deg short of a full circle: cells right behind the sensor, far out, are not seen.
  const ViewPredictor predictor(ViewPredictorConfig(), kRes);
  const PlanningGrid g = uniformGrid(300, 300, kUnseen);
  const CellSet visible = visibleSet(predictor, predictor.prepare(g), poseIn(g, 150, 150, 0.0, 0.5, 0.5));
  EXPECT_FALSE(visible.count({150 - 55, 150}));
  EXPECT_TRUE(visible.count({150 - 55, 152}));
  EXPECT_TRUE(visible.count({150 + 55, 150}));
}

TEST(ViewPredictor, MinRangeRingIsNotCounted)
{
  ViewPredictorConfig c = fullCircle();
  c.min_range_m = 1.0;
  const ViewPredictor predictor(c, kRes);
  const PlanningGrid g = uniformGrid(300, 300, kUnseen);
  const Pose2D p = poseIn(g, 150, 150, 0.0);
  EXPECT_EQ(visibleSet(predictor, predictor.prepare(g), p), discCells(g, c, p));
  const double ring = M_PI * (9.0 - 1.0) / (kRes * kRes);
  EXPECT_NEAR(predictor.gain(g, p), ring, 0.02 * ring);

  // Nearer cells still block: a ring wall at 0.5 m hides everything.
  PlanningGrid walled = g;
  for (int iy = 0; iy < 300; ++iy)
    for (int ix = 0; ix < 300; ++ix)
      if (std::abs(std::hypot(ix - 150.0, iy - 150.0) - 10.0) < 1.0)
        set(&walled, ix, iy, kOccupied);
  EXPECT_EQ(predictor.gain(walled, p), 0.0);
}

TEST(ViewPredictor, OutsideTheGridCountsAsUnseen)
{
  // An all-empty 100 x 100 grid: near a corner, U = the disc cells off the grid plus the grid's edge cells
  // (empty with an unseen neighbour outside).
  const PlanningGrid g = uniformGrid(100, 100, kEmpty, 1.0, -2.0);
  const ViewPredictorConfig c = fullCircle();
  const ViewPredictor predictor(c, kRes);
  const PredictionGrid prepared = predictor.prepare(g);
  for (const auto& cell :
       {std::make_pair(10, 10), std::make_pair(95, 50), std::make_pair(0, 99), std::make_pair(50, 50)})
  {
    const Pose2D p = poseIn(g, cell.first, cell.second, 0.0);
    const CellSet disc = discCells(g, c, p);
    EXPECT_EQ(visibleSet(predictor, prepared, p), disc);
    EXPECT_EQ(predictor.gain(prepared, p), static_cast<double>(countU(g, disc)));
    EXPECT_GT(predictor.gain(prepared, p), 0.0);
  }
  // A sensor off the grid altogether sees a disc of unseen cells.
  for (const auto& cell :
       {std::make_pair(-100, 50), std::make_pair(50, 170), std::make_pair(-30, -30), std::make_pair(-1000000, 7)})
  {
    const Pose2D p = poseIn(g, cell.first, cell.second, 0.0);
    EXPECT_EQ(predictor.gain(prepared, p), static_cast<double>(countU(g, discCells(g, c, p)))) << cell.first;
  }
}

TEST(ViewPredictor, GridEdgeMatchesALargerUnseenGrid)
{
  // The same map embedded in a larger grid of unseen cells: identical predictions near and beyond the edge.
  // Odd sizes leave partial blocks at the small grid's edge when coarsened.
  std::mt19937 rng(7);
  const PlanningGrid map = randomMap(&rng);
  PlanningGrid small = uniformGrid(map.width - 3, map.height - 9, kEmpty, map.origin_x_m, map.origin_y_m);
  for (int iy = 0; iy < small.height; ++iy)
    for (int ix = 0; ix < small.width; ++ix)
      set(&small, ix, iy, map.values[map.index(ix, iy)]);
  const int pad = 70;  // even, so the blocks of both grids line up
  PlanningGrid large = uniformGrid(small.width + 2 * pad, small.height + 2 * pad, kUnseen,
                                   small.origin_x_m - pad * kRes, small.origin_y_m - pad * kRes);
  for (int iy = 0; iy < small.height; ++iy)
    for (int ix = 0; ix < small.width; ++ix)
      set(&large, ix + pad, iy + pad, small.values[small.index(ix, iy)]);
  std::uniform_real_distribution<double> x(small.origin_x_m - 2.0, small.origin_x_m + small.width * kRes + 2.0);
  std::uniform_real_distribution<double> y(small.origin_y_m - 2.0, small.origin_y_m + small.height * kRes + 2.0);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  for (int coarsening : {1, 2})
  {
    ViewPredictorConfig c;
    c.coarsening = coarsening;
    const ViewPredictor predictor(c, kRes);
    const PredictionGrid a = predictor.prepare(small), b = predictor.prepare(large);
    for (int k = 0; k < 200; ++k)
    {
      const Pose2D p{x(rng), y(rng), yaw(rng)};
      ASSERT_EQ(predictor.gain(a, p), predictor.gain(b, p)) << coarsening << ": " << p.x_m << ", " << p.y_m;
    }
  }
}

/// Agreement of the prediction with the oracle over many random maps and poses.
struct Agreement
{
  double union_cells = 0.0;
  double common_cells = 0.0;
  double worst_pose = 1.0;  // smallest per-pose |V intersect V_oracle| / |V union V_oracle|, views of 50 cells or more
  double worst_gain_error = 0.0;  // largest |A - A_oracle| / A_oracle over poses with A_oracle >= 200
  int poses = 0;
  int unexplained = 0;  // disagreements that are not the oracle missing a clipped corner
};

/// Length of the segment p -> q inside the square [x0, x1] x [y0, y1] (Liang-Barsky clipping) [m].
double chordInSquare(double px, double py, double qx, double qy, double x0, double y0, double x1, double y1)
{
  double t0 = 0.0, t1 = 1.0;
  const double dx = qx - px, dy = qy - py;
  const auto clip = [&](double den, double num) {  // keeps the part where den * t <= num
    if (den == 0.0)
      return num >= 0.0;
    const double t = num / den;
    if (den < 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    return t0 <= t1;
  };
  if (!clip(-dx, px - x0) || !clip(dx, x1 - px) || !clip(-dy, py - y0) || !clip(dy, y1 - py))
    return 0.0;
  return (t1 - t0) * std::hypot(dx, dy);
}

/// Longest chord of the segment from the sensor to the cell's centre through a blocking cell other than the
/// cell and the sensor's own [cells].
double deepestChord(const PlanningGrid& g, const Pose2D& p, const std::pair<int, int>& cell)
{
  int sx, sy;
  g.cellOf(p.x_m, p.y_m, &sx, &sy);
  const double tx = g.centreX(cell.first), ty = g.centreY(cell.second);
  double deepest = 0.0;
  for (int iy = std::min(sy, cell.second); iy <= std::max(sy, cell.second); ++iy)
    for (int ix = std::min(sx, cell.first); ix <= std::max(sx, cell.first); ++ix)
      if (g.occupied(ix, iy) && std::make_pair(ix, iy) != cell && !(ix == sx && iy == sy))
      {
        const double x0 = g.origin_x_m + ix * g.resolution_m, y0 = g.origin_y_m + iy * g.resolution_m;
        deepest =
            std::max(deepest, chordInSquare(p.x_m, p.y_m, tx, ty, x0, y0, x0 + g.resolution_m, y0 + g.resolution_m) /
                                  g.resolution_m);
      }
  return deepest;
}

Agreement compareWithOracle(const ViewPredictorConfig& c, unsigned seed, int maps, int poses_per_map)
{
  const ViewPredictor predictor(c, kRes);
  std::mt19937 rng(seed);
  Agreement a;
  for (int m = 0; m < maps; ++m)
  {
    const PlanningGrid g = randomMap(&rng);
    const PredictionGrid prepared = predictor.prepare(g);
    for (int k = 0; k < poses_per_map; ++k)
    {
      const Pose2D p = randomEmptyPose(g, &rng);
      const CellSet fast = visibleSet(predictor, prepared, p);
      const CellSet oracle = oracleVisible(g, c, p);
      CellSet both;
      std::set_union(fast.begin(), fast.end(), oracle.begin(), oracle.end(), std::inserter(both, both.end()));
      const double common = static_cast<double>(fast.size() + oracle.size() - both.size());
      // The oracle steps 1/20 cell, so it misses a blocking corner the line clips by less than that; any
      // other disagreement is an error of the prediction.
      for (const auto& cell : both)
        if (fast.count(cell) != oracle.count(cell) && (fast.count(cell) || deepestChord(g, p, cell) > 0.05 + 1e-9))
          ++a.unexplained;
      a.union_cells += static_cast<double>(both.size());
      a.common_cells += common;
      // A view of a few cells (a wall just beyond min_range_m) swings its ratio by a quarter per clipped corner.
      if (both.size() >= kMinCellsForWorstPose)
        a.worst_pose = std::min(a.worst_pose, common / static_cast<double>(both.size()));
      const double gain = predictor.gain(prepared, p);
      EXPECT_EQ(gain, static_cast<double>(countU(g, fast))) << "gain must count the U cells it lists";
      const double oracle_gain = countU(g, oracle);
      if (oracle_gain >= 200.0)
        a.worst_gain_error = std::max(a.worst_gain_error, std::abs(gain - oracle_gain) / oracle_gain);
      ++a.poses;
    }
  }
  return a;
}

// Shadow casting is exact: the prediction may differ from the sampling oracle only where the oracle's
// samples step over the corner of a blocking cell that the line clips by less than 1/20 cell (the
// prediction then rightly hides the cell). Such corners are rare, so the agreement is nearly 1 even so.
TEST(ViewPredictor, AgreesWithBruteForceOracleOnRandomMaps)
{
  const Agreement a = compareWithOracle(ViewPredictorConfig(), 2024, 25, 4);
  EXPECT_EQ(a.unexplained, 0);
  EXPECT_GE(a.common_cells / a.union_cells, 0.995);
  EXPECT_GE(a.worst_pose, 0.97);
  EXPECT_LT(a.worst_gain_error, 0.03);
  std::printf("default wedge: %d poses, agreement %.4f (worst pose %.4f), worst gain error %.4f\n", a.poses,
              a.common_cells / a.union_cells, a.worst_pose, a.worst_gain_error);
}

TEST(ViewPredictor, AgreesWithBruteForceOracleInANarrowWedgeWithMinRange)
{
  ViewPredictorConfig c;
  c.fov_rad = 70.0 * kDeg;
  c.pan_half_range_rad = 0.4;
  c.min_range_m = 0.4;
  const Agreement a = compareWithOracle(c, 77, 25, 4);
  EXPECT_EQ(a.unexplained, 0);
  EXPECT_GE(a.common_cells / a.union_cells, 0.995);
  EXPECT_GE(a.worst_pose, 0.95);
  EXPECT_LT(a.worst_gain_error, 0.03);
  std::printf("narrow wedge: %d poses, agreement %.4f (worst pose %.4f), worst gain error %.4f\n", a.poses,
              a.common_cells / a.union_cells, a.worst_pose, a.worst_gain_error);
}

TEST(ViewPredictor, CoarseningApproximatesTheFullResolution)
{
  ViewPredictorConfig coarse_config;
  coarse_config.coarsening = 2;
  const ViewPredictor fine(ViewPredictorConfig(), kRes), coarse(coarse_config, kRes);
  const PlanningGrid unseen = uniformGrid(301, 301, kUnseen);
  const double disc_cells = M_PI * 3.0 * 3.0 / (kRes * kRes);
  EXPECT_NEAR(coarse.gain(unseen, poseIn(unseen, 150, 150, 0.0)), disc_cells, 0.03 * disc_cells);

  // A one-cell wall still blocks (it makes its whole 2 x 2 block blocking).
  PlanningGrid g = uniformGrid(300, 300, kEmpty);
  fillRect(&g, 180, 140, 200, 160, kUnseen);
  EXPECT_GT(coarse.gain(g, poseIn(g, 150, 150, 0.0)), 0.0);
  fillRect(&g, 171, 110, 171, 190, kOccupied);
  EXPECT_EQ(coarse.gain(g, poseIn(g, 150, 150, 0.0)), 0.0);

  std::mt19937 rng(5);
  double fine_sum = 0.0, coarse_sum = 0.0;
  for (int m = 0; m < 10; ++m)
  {
    const PlanningGrid map = randomMap(&rng);
    const PredictionGrid f = fine.prepare(map), c = coarse.prepare(map);
    for (int k = 0; k < 10; ++k)
    {
      const Pose2D p = randomEmptyPose(map, &rng);
      fine_sum += fine.gain(f, p);
      const double coarse_gain = coarse.gain(c, p);
      coarse_sum += coarse_gain;
      Cells cells;
      coarse.visibleCells(c, p, &cells);
      const CellSet listed(cells.begin(), cells.end());
      EXPECT_EQ(listed.size(), cells.size());
      EXPECT_EQ(coarse_gain, static_cast<double>(countU(map, listed)));
    }
  }
  // Thickened walls hide a little more; whole blocks at the rim count a little more.
  EXPECT_NEAR(coarse_sum / fine_sum, 1.0, 0.1);
}

/// A mostly explored map, as the planner meets them: known rooms with walls, boxes and doors, unseen space behind
/// some walls and in blobs, so that sweeps leave weightless space and start beyond clear squares.
PlanningGrid exploredMap(std::mt19937* rng)
{
  const int n = 240;
  PlanningGrid g = uniformGrid(n, n, kEmpty, 1.1, -2.3);
  std::uniform_int_distribution<int> line(30, n - 30), door(10, 25), box(2, 12), pos(0, n - 1), blob(5, 25);
  for (int k = 0; k < 3; ++k)
  {
    const int x = line(*rng), y = line(*rng), gap_x = pos(*rng), gap_y = pos(*rng), width = door(*rng);
    for (int t = 0; t < n; ++t)
    {
      if (t < gap_y || t >= gap_y + width)
        fillRect(&g, x, t, x + 1, t, kOccupied);
      if (t < gap_x || t >= gap_x + width)
        fillRect(&g, t, y, t, y + 1, kOccupied);
    }
  }
  for (int k = 0; k < 12; ++k)
  {
    const int x = pos(*rng), y = pos(*rng);
    fillRect(&g, x, y, x + box(*rng), y + box(*rng), kOccupied);
  }
  // Unseen beyond the first vertical wall's far side in one band, and blobs.
  fillRect(&g, 0, 0, 25, n - 1, kUnseen);
  for (int k = 0; k < 4; ++k)
  {
    const int cx = pos(*rng), cy = pos(*rng), r = blob(*rng);
    setDisc(&g, cx, cy, r, kUnseen);
  }
  return g;
}

// The tables a sweep consults to skip space: each entry counts the flagged tiles below and left of it.
TEST(PredictionGrid, TileTablesCountTheTilesWithWeightAndWithBlockingOrWeight)
{
  std::mt19937 rng(11);
  for (int coarsening : {1, 2, 3})
  {
    ViewPredictorConfig c;
    c.coarsening = coarsening;
    const ViewPredictor predictor(c, kRes);
    const PredictionGrid p = predictor.prepare(exploredMap(&rng));
    ASSERT_GT(p.tile, 0);
    ASSERT_EQ(p.tile_columns, (p.width + p.tile - 1) / p.tile);
    ASSERT_EQ(p.tile_rows, (p.height + p.tile - 1) / p.tile);
    const std::size_t stride = static_cast<std::size_t>(p.tile_columns) + 1;
    ASSERT_EQ(p.weighted_tiles.size(), stride * (p.tile_rows + 1));
    ASSERT_EQ(p.marked_tiles.size(), p.weighted_tiles.size());
    std::vector<uint32_t> weighted(p.weighted_tiles.size(), 0), marked(p.marked_tiles.size(), 0);
    int weighted_count = 0, marked_count = 0;
    for (int ty = 0; ty < p.tile_rows; ++ty)
      for (int tx = 0; tx < p.tile_columns; ++tx)
      {
        bool any_weight = false, any_mark = false;
        for (int y = ty * p.tile; y < std::min(p.height, (ty + 1) * p.tile); ++y)
          for (int x = tx * p.tile; x < std::min(p.width, (tx + 1) * p.tile); ++x)
          {
            const uint8_t v = p.cells[static_cast<std::size_t>(y) * p.width + x];
            any_weight |= (v & 0x7f) != 0;
            any_mark |= v != 0;
          }
        weighted_count += any_weight;
        marked_count += any_mark;
        const std::size_t at = (ty + 1) * stride + tx + 1;
        weighted[at] = weighted[at - 1] + weighted[at - stride] - weighted[at - stride - 1] + any_weight;
        marked[at] = marked[at - 1] + marked[at - stride] - marked[at - stride - 1] + any_mark;
      }
    EXPECT_EQ(p.weighted_tiles, weighted) << "coarsening " << coarsening;
    EXPECT_EQ(p.marked_tiles, marked) << "coarsening " << coarsening;
    // The map has both kinds of tiles, and weightless marked ones (walls in explored space).
    EXPECT_GT(weighted_count, 0);
    EXPECT_GT(marked_count, weighted_count);
    EXPECT_LT(marked_count, p.tile_columns * p.tile_rows);
  }
}

TEST(ViewPredictor, PrepareIntoUsedStorageEqualsAFreshPreparation)
{
  std::mt19937 rng(3);
  const ViewPredictor predictor(ViewPredictorConfig(), kRes);
  PredictionGrid reused = predictor.prepare(exploredMap(&rng));  // larger than the next map
  PlanningGrid small = uniformGrid(57, 33, kEmpty, -0.4, 0.9);
  fillRect(&small, 10, 0, 11, 20, kOccupied);
  fillRect(&small, 40, 5, 56, 32, kUnseen);
  predictor.prepare(small, &reused);
  const PredictionGrid fresh = predictor.prepare(small);
  EXPECT_EQ(reused.width, fresh.width);
  EXPECT_EQ(reused.height, fresh.height);
  EXPECT_EQ(reused.margin, fresh.margin);
  EXPECT_EQ(reused.origin_x_m, fresh.origin_x_m);
  EXPECT_EQ(reused.origin_y_m, fresh.origin_y_m);
  EXPECT_EQ(reused.cells, fresh.cells);
  EXPECT_EQ(reused.weighted_tiles, fresh.weighted_tiles);
  EXPECT_EQ(reused.marked_tiles, fresh.marked_tiles);
  const Pose2D p = poseIn(small, 30, 16, 0.3);
  EXPECT_EQ(predictor.gain(reused, p), predictor.gain(fresh, p));
  EXPECT_GT(predictor.gain(fresh, p), 0.0);
}

// gain() skips weightless light and the clear square around the sensor; visibleCells() lists every visible cell
// without skipping. The gain must be exactly the U cells listed, also at the grid's edge and off it.
TEST(ViewPredictor, SkippingWeightlessSpaceKeepsTheGainExact)
{
  ViewPredictorConfig narrow;
  narrow.fov_rad = 60.0 * kDeg;
  narrow.pan_half_range_rad = 0.5;
  narrow.min_range_m = 0.3;
  ViewPredictorConfig coarse;
  coarse.coarsening = 2;
  ViewPredictorConfig short_range;
  short_range.max_range_m = 0.4;
  std::mt19937 rng(99);
  int poses = 0, skipped_space = 0;
  for (const ViewPredictorConfig& c : {ViewPredictorConfig(), narrow, coarse, short_range})
  {
    const ViewPredictor predictor(c, kRes);
    for (int m = 0; m < 4; ++m)
    {
      const PlanningGrid g = exploredMap(&rng);
      const PredictionGrid prepared = predictor.prepare(g);
      std::uniform_real_distribution<double> beyond(-0.5, 0.5);
      for (int k = 0; k < 60; ++k)
      {
        Pose2D p = randomEmptyPose(g, &rng);
        if (k % 10 == 0)  // near or past the grid's edge, where the sweep checks bounds
          p.x_m = g.origin_x_m + (k % 20 == 0 ? beyond(rng) : g.width * kRes + beyond(rng));
        Cells cells;
        predictor.visibleCells(prepared, p, &cells);
        const CellSet listed(cells.begin(), cells.end());
        const int in_u = countU(g, listed);
        EXPECT_EQ(predictor.gain(prepared, p), static_cast<double>(in_u)) << "map " << m << " pose " << k;
        skipped_space += in_u < static_cast<int>(listed.size());
        ++poses;
      }
    }
  }
  EXPECT_GT(skipped_space, poses / 2);  // most views see weightless cells the gain could skip
}

}  // namespace
}  // namespace trinocular_nbv
