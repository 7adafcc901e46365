#include "trinocular_nbv/core/grid_navigation.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace trinocular_nbv
{

namespace
{

constexpr int32_t kFar = std::numeric_limits<int32_t>::max();
constexpr int kMaxSideCells = 32767;  // keeps every squared distance of a grid within int32
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr uint8_t kTraversable = 1;
constexpr uint8_t kStandable = 2;
// A cell centre exactly at a threshold distance counts as within it, despite rounding in radius / resolution.
constexpr double kThresholdSlack = 1e-9;

void setError(std::string* error, const std::string& message)
{
  if (error)
    *error = message;
}

/// Cell of (x, y) when it lies inside the grid (false for non-finite or far-off coordinates).
bool cellInside(const PlanningGrid& grid, double x_m, double y_m, int* ix, int* iy)
{
  const double u = std::floor((x_m - grid.origin_x_m) / grid.resolution_m);
  const double v = std::floor((y_m - grid.origin_y_m) / grid.resolution_m);
  if (!(u >= 0.0 && v >= 0.0 && u < grid.width && v < grid.height))
    return false;
  *ix = static_cast<int>(u);
  *iy = static_cast<int>(v);
  return true;
}

/**
 * Exact squared Euclidean distance transform in cell units (Felzenszwalb & Huttenlocher, Theory of
 * Computing 2012): per column the distance to the nearest feature in that column, then per row the lower
 * envelope of the parabolas (x - q)^2 + g(q)^2 over the columns q that have a feature. kFar where the grid
 * has no feature at all.
 */
void squaredDistanceTransform(int width, int height, const std::vector<uint8_t>& feature, std::vector<int32_t>* d2)
{
  const std::size_t n = static_cast<std::size_t>(width) * height;
  constexpr int kNone = -1;
  std::vector<int> g(n, kNone);
  for (int x = 0; x < width; ++x)
  {
    int last = kNone;
    for (int y = 0; y < height; ++y)
    {
      const std::size_t i = static_cast<std::size_t>(y) * width + x;
      if (feature[i])
        last = y;
      if (last != kNone)
        g[i] = y - last;
    }
    last = kNone;
    for (int y = height - 1; y >= 0; --y)
    {
      const std::size_t i = static_cast<std::size_t>(y) * width + x;
      if (feature[i])
        last = y;
      if (last != kNone && (g[i] == kNone || last - y < g[i]))
        g[i] = last - y;
    }
  }

  d2->assign(n, kFar);
  std::vector<int> site(width);
  std::vector<double> boundary(width + 1);
  for (int y = 0; y < height; ++y)
  {
    const int* row = &g[static_cast<std::size_t>(y) * width];
    const auto f = [row](int q) { return static_cast<int64_t>(row[q]) * row[q]; };
    // Abscissa where the parabolas of sites p < q intersect.
    const auto meet = [&f](int p, int q)
    {
      return static_cast<double>((f(q) + static_cast<int64_t>(q) * q) - (f(p) + static_cast<int64_t>(p) * p)) /
             (2.0 * (q - p));
    };
    int k = -1;
    for (int q = 0; q < width; ++q)
    {
      if (row[q] == kNone)
        continue;
      double s = -kInf;
      while (k >= 0)
      {
        s = meet(site[k], q);
        if (s > boundary[k])
          break;
        --k;
      }
      ++k;
      site[k] = q;
      boundary[k] = k == 0 ? -kInf : s;
      boundary[k + 1] = kInf;
    }
    if (k < 0)
      continue;
    int j = 0;
    int32_t* out = &(*d2)[static_cast<std::size_t>(y) * width];
    for (int x = 0; x < width; ++x)
    {
      while (boundary[j + 1] < x)
        ++j;
      const int64_t dx = x - site[j];
      out[x] = static_cast<int32_t>(dx * dx + f(site[j]));
    }
  }
}

}  // namespace

std::string GridNavigatorConfig::validate() const
{
  if (!(std::isfinite(robot_radius_m) && robot_radius_m > 0.0 && robot_radius_m <= 10.0))
    return "robot_radius_m must be in (0, 10] m";
  if (!(std::isfinite(clearance_m) && clearance_m >= 0.0 && clearance_m <= 10.0))
    return "clearance_m must be in [0, 10] m";
  if (!(std::isfinite(max_shift_m) && max_shift_m >= 0.0))
    return "max_shift_m must be finite and non-negative";
  if (!(std::isfinite(shift_step_m) && shift_step_m >= 1e-3))
    return "shift_step_m must be at least 0.001 m";
  // Bounds the ring search to about pi * 1000^2 positions per candidate.
  if (max_shift_m > 1000.0 * shift_step_m)
    return "max_shift_m must be at most 1000 * shift_step_m";
  // Beyond that, escape cells would let the robot cross unseen space it never stood on.
  if (!(std::isfinite(start_escape_radius_m) && start_escape_radius_m >= 0.0 &&
        start_escape_radius_m <= 2.0 * robot_radius_m))
    return "start_escape_radius_m must be in [0, 2 * robot_radius_m]";
  return "";
}

GridNavigator::GridNavigator(const GridNavigatorConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("grid navigator: " + error);
}

void GridNavigator::setMap(const PlanningGrid& grid)
{
  if (grid.width < 0 || grid.height < 0 || grid.width > kMaxSideCells || grid.height > kMaxSideCells)
    throw std::invalid_argument("grid navigator: grid sides must be in [0, 32767] cells");
  if (grid.values.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw std::invalid_argument("grid navigator: grid values must hold width * height cells");
  if (!(std::isfinite(grid.resolution_m) && grid.resolution_m > 0.0) || !std::isfinite(grid.origin_x_m) ||
      !std::isfinite(grid.origin_y_m))
    throw std::invalid_argument("grid navigator: grid resolution must be positive, origin finite");
  grid_ = grid;
  const int w = grid_.width;
  const int h = grid_.height;
  const std::size_t n = grid_.values.size();

  std::vector<uint8_t> non_empty(n), occupied(n);
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
    {
      const std::size_t i = grid_.index(ix, iy);
      non_empty[i] = !grid_.empty(ix, iy);
      occupied[i] = grid_.occupied(ix, iy);
    }
  squaredDistanceTransform(w, h, non_empty, &d2_non_empty_);
  squaredDistanceTransform(w, h, occupied, &d2_occupied_);
  // The nearest cell outside the grid lies straight across the nearest border.
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
    {
      const int32_t b = std::min(std::min(ix + 1, w - ix), std::min(iy + 1, h - iy));
      int32_t& d2 = d2_non_empty_[grid_.index(ix, iy)];
      d2 = std::min(d2, b * b);
    }

  const double r = config_.robot_radius_m / grid_.resolution_m;
  const double rc = (config_.robot_radius_m + config_.clearance_m) / grid_.resolution_m;
  const double footprint_d2 = r * r * (1.0 + kThresholdSlack);
  const double clearance_d2 = rc * rc * (1.0 + kThresholdSlack);
  valid_.assign(n, 0);
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
    {
      const std::size_t i = grid_.index(ix, iy);
      valid_[i] = grid_.empty(ix, iy) && d2_occupied_[i] > clearance_d2 &&
                  (!config_.unseen_is_obstacle || d2_non_empty_[i] > footprint_d2);
    }

  has_robot_ = false;
  robot_cost_m_.clear();
  robot_parent_.clear();
}

bool GridNavigator::validCell(int ix, int iy) const
{
  return grid_.inside(ix, iy) && valid_[grid_.index(ix, iy)];
}

bool GridNavigator::validAt(double x_m, double y_m) const
{
  int ix = 0, iy = 0;
  return cellInside(grid_, x_m, y_m, &ix, &iy) && valid_[grid_.index(ix, iy)];
}

double GridNavigator::distanceToNonEmptyM(int ix, int iy) const
{
  if (!grid_.inside(ix, iy))
    throw std::out_of_range("grid navigator: cell outside the grid");
  return std::sqrt(static_cast<double>(d2_non_empty_[grid_.index(ix, iy)])) * grid_.resolution_m;
}

double GridNavigator::distanceToOccupiedM(int ix, int iy) const
{
  if (!grid_.inside(ix, iy))
    throw std::out_of_range("grid navigator: cell outside the grid");
  const int32_t d2 = d2_occupied_[grid_.index(ix, iy)];
  return d2 == kFar ? kInf : std::sqrt(static_cast<double>(d2)) * grid_.resolution_m;
}

double GridNavigator::gridPathLengthM(int ix, int iy) const
{
  if (!has_robot_ || !grid_.inside(ix, iy))
    return kInf;
  return robot_cost_m_[grid_.index(ix, iy)];
}

GridNavigator::StartZone GridNavigator::makeStartZone(const Eigen::Vector2d& position_m) const
{
  StartZone zone;
  zone.position_m = position_m;
  if (!cellInside(grid_, position_m.x(), position_m.y(), &zone.ix, &zone.iy) || validCell(zone.ix, zone.iy))
    return zone;

  const double res = grid_.resolution_m;
  const double r = config_.robot_radius_m;
  const double rc = (config_.robot_radius_m + config_.clearance_m) / res;
  const double clearance_d2 = rc * rc * (1.0 + kThresholdSlack);
  const double footprint_m2 = r * r * (1.0 + kThresholdSlack);
  const double escape_m2 = config_.start_escape_radius_m * config_.start_escape_radius_m * (1.0 + kThresholdSlack);
  const auto near_start = [&](int ix, int iy, double limit_m2)
  { return (Eigen::Vector2d(grid_.centreX(ix), grid_.centreY(iy)) - position_m).squaredNorm() <= limit_m2; };
  // Empty, or unseen under the robot: the start footprint only ever turns unseen cells empty.
  const auto free_for_start = [&](int ix, int iy)
  { return grid_.empty(ix, iy) || (!grid_.occupied(ix, iy) && near_start(ix, iy, footprint_m2)); };

  // Cells within the footprint of a start-footprint cell, and the escape cells, lie within this window.
  const int half = static_cast<int>(std::ceil(std::max(2.0 * r, config_.start_escape_radius_m) / res)) + 1;
  const int foot = static_cast<int>(std::ceil(r / res));
  const double foot_cells2 = (r / res) * (r / res) * (1.0 + kThresholdSlack);
  zone.x0 = zone.ix - half;
  zone.y0 = zone.iy - half;
  zone.size = 2 * half + 1;
  zone.cells.assign(static_cast<std::size_t>(zone.size) * zone.size, 0);
  for (int wy = 0; wy < zone.size; ++wy)
    for (int wx = 0; wx < zone.size; ++wx)
    {
      const int ix = zone.x0 + wx;
      const int iy = zone.y0 + wy;
      if (!grid_.inside(ix, iy))
        continue;
      uint8_t flags = 0;
      if ((ix == zone.ix && iy == zone.iy) || (!grid_.occupied(ix, iy) && near_start(ix, iy, escape_m2)))
        flags |= kTraversable;
      const std::size_t i = grid_.index(ix, iy);
      // Only cells within two radii of the start have a footprint that reaches the start footprint.
      if (!valid_[i] && free_for_start(ix, iy) && d2_occupied_[i] > clearance_d2 &&
          near_start(ix, iy, 4.0 * footprint_m2))
      {
        bool standable = true;
        if (config_.unseen_is_obstacle)
          for (int dy = -foot; dy <= foot && standable; ++dy)
            for (int dx = -foot; dx <= foot && standable; ++dx)
              if (dx * dx + dy * dy <= foot_cells2 && !free_for_start(ix + dx, iy + dy))
                standable = false;
        if (standable)
          flags |= kTraversable | kStandable;
      }
      zone.cells[static_cast<std::size_t>(wy) * zone.size + wx] = flags;
    }
  return zone;
}

uint8_t GridNavigator::zoneFlags(int ix, int iy, const StartZone& zone) const
{
  const int wx = ix - zone.x0;
  const int wy = iy - zone.y0;
  if (wx < 0 || wy < 0 || wx >= zone.size || wy >= zone.size)
    return 0;
  return zone.cells[static_cast<std::size_t>(wy) * zone.size + wx];
}

bool GridNavigator::traversable(int ix, int iy, const StartZone& zone) const
{
  return grid_.inside(ix, iy) && (valid_[grid_.index(ix, iy)] || (zoneFlags(ix, iy, zone) & kTraversable));
}

bool GridNavigator::standable(int ix, int iy, const StartZone& zone) const
{
  return grid_.inside(ix, iy) && (valid_[grid_.index(ix, iy)] || (zoneFlags(ix, iy, zone) & kStandable));
}

void GridNavigator::search(const StartZone& zone, int goal_index, std::vector<double>* cost_m,
                           std::vector<int32_t>* parent) const
{
  const int w = grid_.width;
  const std::size_t n = grid_.values.size();
  cost_m->assign(n, kInf);
  parent->assign(n, -1);
  const double res = grid_.resolution_m;
  const double diagonal = std::sqrt(2.0) * res;
  const int gx = goal_index >= 0 ? goal_index % w : 0;
  const int gy = goal_index >= 0 ? goal_index / w : 0;
  // Octile distance: admissible and consistent for these step costs, so A* stays optimal.
  const auto heuristic = [&](int ix, int iy)
  {
    if (goal_index < 0)
      return 0.0;
    const int ax = std::abs(ix - gx), ay = std::abs(iy - gy);
    return res * std::abs(ax - ay) + diagonal * std::min(ax, ay);
  };

  using Entry = std::pair<double, int32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  std::vector<uint8_t> closed(n, 0);
  const int32_t start = static_cast<int32_t>(grid_.index(zone.ix, zone.iy));
  (*cost_m)[start] = 0.0;
  open.emplace(heuristic(zone.ix, zone.iy), start);
  while (!open.empty())
  {
    const int32_t i = open.top().second;
    open.pop();
    if (closed[i])
      continue;
    closed[i] = 1;
    if (i == goal_index)
      return;
    const int ix = i % w, iy = i / w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
      {
        if (dx == 0 && dy == 0)
          continue;
        const int nx = ix + dx, ny = iy + dy;
        if (!traversable(nx, ny, zone))
          continue;
        const bool diagonal_step = dx != 0 && dy != 0;
        if (diagonal_step && (!traversable(ix + dx, iy, zone) || !traversable(ix, iy + dy, zone)))
          continue;
        const int32_t j = static_cast<int32_t>(grid_.index(nx, ny));
        const double c = (*cost_m)[i] + (diagonal_step ? diagonal : res);
        if (c < (*cost_m)[j])
        {
          (*cost_m)[j] = c;
          (*parent)[j] = i;
          open.emplace(c + heuristic(nx, ny), j);
        }
      }
  }
}

bool GridNavigator::setRobot(const Eigen::Vector2d& position_m)
{
  has_robot_ = true;
  robot_zone_ = makeStartZone(position_m);
  int ix = 0, iy = 0;
  if (!cellInside(grid_, position_m.x(), position_m.y(), &ix, &iy))
  {
    robot_cost_m_.assign(grid_.values.size(), kInf);
    robot_parent_.assign(grid_.values.size(), -1);
    return false;
  }
  search(robot_zone_, -1, &robot_cost_m_, &robot_parent_);
  return true;
}

bool GridNavigator::segmentClear(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m, const StartZone& zone) const
{
  // Grid traversal (Amanatides & Woo) in cell units, taking both side cells where it passes a corner.
  const double res = grid_.resolution_m;
  const double ax = (a_m.x() - grid_.origin_x_m) / res, ay = (a_m.y() - grid_.origin_y_m) / res;
  const double bx = (b_m.x() - grid_.origin_x_m) / res, by = (b_m.y() - grid_.origin_y_m) / res;
  int ix = static_cast<int>(std::floor(ax)), iy = static_cast<int>(std::floor(ay));
  const int jx = static_cast<int>(std::floor(bx)), jy = static_cast<int>(std::floor(by));
  if (!traversable(ix, iy, zone))
    return false;
  const double dx = bx - ax, dy = by - ay;
  const int sx = dx > 0.0 ? 1 : -1, sy = dy > 0.0 ? 1 : -1;
  const double step_tx = dx != 0.0 ? 1.0 / std::abs(dx) : kInf;
  const double step_ty = dy != 0.0 ? 1.0 / std::abs(dy) : kInf;
  double tx = dx > 0.0 ? (ix + 1 - ax) * step_tx : dx < 0.0 ? (ax - ix) * step_tx : kInf;
  double ty = dy > 0.0 ? (iy + 1 - ay) * step_ty : dy < 0.0 ? (ay - iy) * step_ty : kInf;
  // Each move changes one coordinate by one (a corner move both), so this bounds the loop despite rounding.
  int moves = std::abs(jx - ix) + std::abs(jy - iy);
  while ((ix != jx || iy != jy) && moves > 0)
  {
    if (std::abs(tx - ty) < 1e-9)
    {
      if (!traversable(ix + sx, iy, zone) || !traversable(ix, iy + sy, zone))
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
    if (!traversable(ix, iy, zone))
      return false;
  }
  return true;
}

double GridNavigator::tracePath(const StartZone& zone, const std::vector<int32_t>& parent, int goal_index,
                                const Eigen::Vector2d& goal_m, std::vector<Eigen::Vector2d>* waypoints_m) const
{
  const int w = grid_.width;
  std::vector<Eigen::Vector2d> points;
  for (int32_t i = parent[goal_index]; i >= 0 && parent[i] >= 0; i = parent[i])
    points.emplace_back(grid_.centreX(i % w), grid_.centreY(i / w));
  points.push_back(zone.position_m);
  std::reverse(points.begin(), points.end());
  points.push_back(goal_m);

  // Greedy string pulling: consecutive points are always in line of sight (8-neighbour cells, no corner
  // cutting), so each point is kept only when the segment from the last kept one to its successor is not.
  waypoints_m->clear();
  waypoints_m->push_back(points.front());
  for (std::size_t k = 1; k + 1 < points.size(); ++k)
    if (!segmentClear(waypoints_m->back(), points[k + 1], zone))
      waypoints_m->push_back(points[k]);
  waypoints_m->push_back(points.back());

  double length_m = 0.0;
  for (std::size_t k = 1; k < waypoints_m->size(); ++k)
    length_m += ((*waypoints_m)[k] - (*waypoints_m)[k - 1]).norm();
  return length_m;
}

Positioning GridNavigator::checkPositioning(const Pose2D& candidate) const
{
  if (!has_robot_)
    throw std::logic_error("grid navigator: checkPositioning() needs setRobot() on the current map");
  Positioning result;
  result.pose = candidate;
  std::ostringstream no_valid;
  no_valid << "no valid position within " << config_.max_shift_m << " m";
  if (!std::isfinite(candidate.x_m) || !std::isfinite(candidate.y_m) || !std::isfinite(candidate.yaw_rad))
  {
    result.rejection = no_valid.str();
    return result;
  }

  bool any_valid = false;
  // True (and result filled) when the position is valid and reachable.
  const auto accept = [&](const Eigen::Vector2d& p, double shift_m)
  {
    int ix = 0, iy = 0;
    if (!cellInside(grid_, p.x(), p.y(), &ix, &iy) || !standable(ix, iy, robot_zone_))
      return false;
    any_valid = true;
    const int32_t i = static_cast<int32_t>(grid_.index(ix, iy));
    if (!std::isfinite(robot_cost_m_[i]))
      return false;
    std::vector<Eigen::Vector2d> waypoints;
    result.accepted = true;
    result.pose.x_m = p.x();
    result.pose.y_m = p.y();
    result.shift_m = shift_m;
    result.path_length_m = tracePath(robot_zone_, robot_parent_, i, p, &waypoints);
    return true;
  };

  const Eigen::Vector2d centre(candidate.x_m, candidate.y_m);
  if (accept(centre, 0.0))
    return result;
  const int rings = static_cast<int>(std::floor(config_.max_shift_m / config_.shift_step_m + 1e-9));
  for (int k = 1; k <= rings; ++k)
  {
    const double radius_m = k * config_.shift_step_m;
    const int count = std::max(8, static_cast<int>(std::ceil(2.0 * M_PI * radius_m / config_.shift_step_m)));
    const double step_rad = 2.0 * M_PI / count;
    for (int j = 0; j < count; ++j)
    {
      // 0, +1, -1, +2, -2, ... steps from straight behind.
      const int m = (j + 1) / 2 * (j % 2 == 1 ? 1 : -1);
      const double a = candidate.yaw_rad + M_PI + m * step_rad;
      if (accept(centre + radius_m * Eigen::Vector2d(std::cos(a), std::sin(a)), radius_m))
        return result;
    }
  }
  result.rejection = any_valid ? "unreachable" : no_valid.str();
  return result;
}

bool GridNavigator::planPath(const Eigen::Vector2d& start_m, const Eigen::Vector2d& goal_m,
                             std::vector<Eigen::Vector2d>* waypoints_m, double* length_m, std::string* error) const
{
  int sx = 0, sy = 0, gx = 0, gy = 0;
  if (!cellInside(grid_, start_m.x(), start_m.y(), &sx, &sy))
  {
    setError(error, "start outside the map");
    return false;
  }
  if (!cellInside(grid_, goal_m.x(), goal_m.y(), &gx, &gy))
  {
    setError(error, "goal outside the map");
    return false;
  }
  const StartZone zone = makeStartZone(start_m);
  if (!standable(gx, gy, zone))
  {
    setError(error, "goal is not a valid robot position (too close to an obstacle or not known to be empty)");
    return false;
  }
  std::vector<double> cost_m;
  std::vector<int32_t> parent;
  const int goal_index = static_cast<int>(grid_.index(gx, gy));
  search(zone, goal_index, &cost_m, &parent);
  if (!std::isfinite(cost_m[goal_index]))
  {
    setError(error, "goal unreachable");
    return false;
  }
  std::vector<Eigen::Vector2d> waypoints;
  const double length = tracePath(zone, parent, goal_index, goal_m, &waypoints);
  if (waypoints_m)
    *waypoints_m = std::move(waypoints);
  if (length_m)
    *length_m = length;
  return true;
}

}  // namespace trinocular_nbv
