#include "trinocular_nbv/core/candidate_generator.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace trinocular_nbv
{

namespace
{

using Cell = std::pair<int, int>;

constexpr double kTwoPi = 2.0 * M_PI;
/// A mean unseen direction shorter than this is taken as cancelled (unseen space on both sides).
constexpr double kMinSideStrength = 0.25;
/// Keeps lengths that are equal on paper (a 40-cell run of 2.0 m against a 2.0 m limit) from tipping over.
constexpr double kLengthEps = 1e-9;
// Side of the blocks line extraction indexes the surface cells by [cells].
constexpr int kBlockCells = 16;
/// Hough votes of a retired peak: far below any threshold, and decrements cannot bring it back.
constexpr int kRetired = std::numeric_limits<int>::min() / 2;

void checkGrid(const PlanningGrid& grid)
{
  if (grid.width < 0 || grid.height < 0 ||
      grid.values.size() != static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height))
    throw std::invalid_argument("PlanningGrid: values.size() must equal width * height");
  if (!(grid.resolution_m > 0.0) || !std::isfinite(grid.resolution_m) || !std::isfinite(grid.origin_x_m) ||
      !std::isfinite(grid.origin_y_m))
    throw std::invalid_argument("PlanningGrid: resolution_m must be positive and finite, the origin finite");
}

void checkPose(const Pose2D& pose)
{
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.yaw_rad))
    throw std::invalid_argument("CandidateGenerator: the pose must be finite");
}

Eigen::Vector2d centreOf(const PlanningGrid& grid, const Cell& c)
{
  return Eigen::Vector2d(grid.centreX(c.first), grid.centreY(c.second));
}

bool rowMajorLess(const Cell& a, const Cell& b)
{
  return a.second != b.second ? a.second < b.second : a.first < b.first;
}

/// Undirected directions get one sign, so equal inputs give equal outputs.
Eigen::Vector2d canonical(const Eigen::Vector2d& d)
{
  return (d.x() < 0.0 || (d.x() == 0.0 && d.y() < 0.0)) ? Eigen::Vector2d(-d) : d;
}

/// Total least squares: centroid and unit principal direction of the points.
void fitLine(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d* centroid, Eigen::Vector2d* direction)
{
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : points)
    c += p;
  c /= static_cast<double>(points.size());
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (const Eigen::Vector2d& p : points)
  {
    const Eigen::Vector2d d = p - c;
    sxx += d.x() * d.x();
    syy += d.y() * d.y();
    sxy += d.x() * d.y();
  }
  // Closed-form principal axis of a 2x2 covariance.
  const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  *centroid = c;
  *direction = canonical(Eigen::Vector2d(std::cos(angle), std::sin(angle)));
}

double lineAngle(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  return std::acos(std::min(1.0, std::abs(a.dot(b))));
}

double distanceToSegment(const Eigen::Vector2d& p, const LineFeature& line)
{
  const double t = std::clamp((p - line.start_m).dot(line.direction), 0.0, line.length_m);
  return (line.start_m + t * line.direction - p).norm();
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  return a.x() * b.y() - a.y() * b.x();
}

/// Intersection of the two (non-parallel) lines' infinite extensions.
Eigen::Vector2d intersection(const LineFeature& a, const LineFeature& b)
{
  return a.start_m + cross(b.start_m - a.start_m, b.direction) / cross(a.direction, b.direction) * a.direction;
}

BoundarySegment describe(const PlanningGrid& grid, std::vector<Cell> cells, int component)
{
  std::sort(cells.begin(), cells.end(), rowMajorLess);
  BoundarySegment s;
  s.component = component;
  std::vector<Eigen::Vector2d> points;
  points.reserve(cells.size());
  for (const Cell& c : cells)
    points.push_back(centreOf(grid, c));
  fitLine(points, &s.centroid_m, &s.direction);
  double t_min = std::numeric_limits<double>::infinity();
  double t_max = -t_min;
  for (const Eigen::Vector2d& p : points)
  {
    const double t = (p - s.centroid_m).dot(s.direction);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  s.extent_m = t_max - t_min + grid.resolution_m;

  constexpr int kNeighbours[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (const Cell& c : cells)
    for (const auto& n : kNeighbours)
      if (grid.unseen(c.first + n[0], c.second + n[1]))
      {
        sum += Eigen::Vector2d(n[0], n[1]);
        ++count;
      }
  if (count > 0 && (sum / count).norm() >= kMinSideStrength)
    s.unseen_side = sum.normalized();

  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    const double d2 = (points[i] - s.centroid_m).squaredNorm();
    if (d2 < best)
    {
      best = d2;
      s.anchor = cells[i];
    }
  }
  s.cells = std::move(cells);
  return s;
}

void splitInto(const PlanningGrid& grid, std::vector<Cell> cells, int component, double max_extent_m,
               std::vector<BoundarySegment>* out)
{
  BoundarySegment s = describe(grid, std::move(cells), component);
  if (s.extent_m > max_extent_m + kLengthEps && s.cells.size() >= 2)
  {
    const int k = static_cast<int>(std::ceil(s.extent_m / max_extent_m - kLengthEps));
    double t_min = std::numeric_limits<double>::infinity();
    for (const Cell& c : s.cells)
      t_min = std::min(t_min, (centreOf(grid, c) - s.centroid_m).dot(s.direction));
    const double cut = t_min - 0.5 * grid.resolution_m + s.extent_m * (k / 2) / k;
    std::vector<Cell> low, high;
    for (const Cell& c : s.cells)
      ((centreOf(grid, c) - s.centroid_m).dot(s.direction) < cut ? low : high).push_back(c);
    if (!low.empty() && !high.empty())
    {
      splitInto(grid, std::move(low), component, max_extent_m, out);
      splitInto(grid, std::move(high), component, max_extent_m, out);
      return;
    }
  }
  out->push_back(std::move(s));
}

/// The nearest cell of the pieces and the index of its piece; piece -1 when there are none.
int nearestPieceCell(const PlanningGrid& grid, const std::vector<BoundarySegment>& segments, const Pose2D& robot,
                     Cell* cell)
{
  const Eigen::Vector2d r(robot.x_m, robot.y_m);
  int piece = -1;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < segments.size(); ++s)
    for (const Cell& c : segments[s].cells)
    {
      const double d2 = (centreOf(grid, c) - r).squaredNorm();
      if (d2 < best || (d2 == best && rowMajorLess(c, *cell)))
      {
        best = d2;
        *cell = c;
        piece = static_cast<int>(s);
      }
    }
  return piece;
}

/// The pose d before the anchor along u, looking at the anchor: in the cell there or, when that is not empty, in
/// the nearest of its 8 neighbours that is (at its centre), provided the anchor is in sight.
bool standBack(const PlanningGrid& grid, const Cell& anchor, const Eigen::Vector2d& u, double d, Pose2D* pose,
               std::vector<Cell>* walk)
{
  const Eigen::Vector2d a = centreOf(grid, anchor);
  Eigen::Vector2d p = a - d * u;
  int px = 0, py = 0;
  grid.cellOf(p.x(), p.y(), &px, &py);
  if (!grid.empty(px, py))
  {
    // Edges of known space are rasterized by cell centre, so a line along one wanders just outside it.
    double best = std::numeric_limits<double>::infinity();
    Cell nearest{px, py};
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
      {
        const Cell n{px + dx, py + dy};
        const double d2 = (centreOf(grid, n) - p).squaredNorm();
        if (grid.empty(n.first, n.second) && d2 < best)
        {
          best = d2;
          nearest = n;
        }
      }
    if (!std::isfinite(best))
      return false;
    px = nearest.first;
    py = nearest.second;
    p = centreOf(grid, nearest);
  }
  lineOfSight(grid, px, py, anchor.first, anchor.second, walk);
  if (walk->back() != anchor || (px == anchor.first && py == anchor.second))
    return false;
  pose->x_m = p.x();
  pose->y_m = p.y();
  pose->yaw_rad = std::atan2(a.y() - p.y(), a.x() - p.x());
  return true;
}

void expansionCandidates(const PlanningGrid& grid, const CandidateGeneratorConfig& config, const BoundarySegment& piece,
                         const Cell& anchor, const Pose2D& robot, std::vector<CandidateView>* out)
{
  std::vector<Eigen::Vector2d> sides;
  if (piece.unseen_side.squaredNorm() > 0.0)
    sides.push_back(piece.unseen_side);
  else
  {
    const Eigen::Vector2d normal(-piece.direction.y(), piece.direction.x());
    sides.push_back(normal);
    sides.push_back(-normal);
  }
  const Eigen::Vector2d from_robot = centreOf(grid, anchor) - Eigen::Vector2d(robot.x_m, robot.y_m);
  const double robot_distance = from_robot.norm();
  std::vector<Cell> walk;
  for (const Eigen::Vector2d& u : sides)
    for (double d : config.standoff_distances_m)
    {
      CandidateView c;
      c.kind = CandidateKind::kMapExpansion;
      // Boundaries seen through a door lie in a narrow wedge of known space, where the pose along the normal is
      // often unseen; the line of sight the robot saw the anchor along usually is not.
      if (standBack(grid, anchor, u, d, &c.pose, &walk) ||
          (d < robot_distance && standBack(grid, anchor, from_robot / robot_distance, d, &c.pose, &walk)))
        out->push_back(c);
    }
}

/// What a pose sees of one line.
struct LineView
{
  double length_m = 0.0;                                 ///< seen length [m]
  Eigen::Vector2d seen_sum_m = Eigen::Vector2d::Zero();  ///< sum of the seen sample points [m]
  int seen_samples = 0;                                  ///< samples seen
};

std::vector<LineView> evaluateView(const PlanningGrid& grid, const CandidateGeneratorConfig& config,
                                   const std::vector<LineFeature>& lines, const Pose2D& pose)
{
  std::vector<LineView> views(lines.size());
  const Eigen::Vector2d p(pose.x_m, pose.y_m);
  int px = 0, py = 0;
  grid.cellOf(p.x(), p.y(), &px, &py);
  const bool full_circle = config.fov_rad >= kTwoPi - 1e-9;
  std::vector<Cell> walk;
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    const LineFeature& line = lines[i];
    if (distanceToSegment(p, line) > config.max_range_m)
      continue;
    const int samples = std::max(1, static_cast<int>(std::lround(line.length_m / grid.resolution_m)));
    const double step = line.length_m / samples;
    for (int s = 0; s < samples; ++s)
    {
      const Eigen::Vector2d q = line.start_m + (s + 0.5) * step * line.direction;
      const Eigen::Vector2d to_q = q - p;
      if (to_q.norm() > config.max_range_m)
        continue;
      if (!full_circle)
      {
        const double bearing = std::remainder(std::atan2(to_q.y(), to_q.x()) - pose.yaw_rad, kTwoPi);
        if (std::abs(bearing) > 0.5 * config.fov_rad)
          continue;
      }
      int qx = 0, qy = 0;
      grid.cellOf(q.x(), q.y(), &qx, &qy);
      lineOfSight(grid, px, py, qx, qy, &walk);
      const Cell& last = walk.back();
      if (grid.occupied(last.first, last.second) && std::abs(last.first - qx) <= 1 && std::abs(last.second - qy) <= 1)
      {
        views[i].seen_sum_m += q;
        ++views[i].seen_samples;
      }
    }
    views[i].length_m = views[i].seen_samples * step;
  }
  return views;
}

std::vector<double> lengthsOf(const std::vector<LineView>& views)
{
  std::vector<double> lengths;
  lengths.reserve(views.size());
  for (const LineView& v : views)
    lengths.push_back(v.length_m);
  return lengths;
}

bool twoNonParallelSeen(const CandidateGeneratorConfig& config, const std::vector<LineFeature>& lines,
                        const std::vector<double>& visible_lengths_m)
{
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    if (visible_lengths_m[i] < config.min_visible_length_m)
      continue;
    for (std::size_t j = i + 1; j < lines.size(); ++j)
      if (visible_lengths_m[j] >= config.min_visible_length_m &&
          lineAngle(lines[i].direction, lines[j].direction) >= config.min_line_angle_rad)
        return true;
  }
  return false;
}

/// Poses on the bisectors of every corner, both sides, each corner standoff; heading at the corner.
std::vector<Pose2D> cornerProposals(const CandidateGeneratorConfig& config, const std::vector<LineFeature>& lines)
{
  std::vector<Pose2D> proposals;
  for (std::size_t i = 0; i < lines.size(); ++i)
    for (std::size_t j = i + 1; j < lines.size(); ++j)
    {
      if (lineAngle(lines[i].direction, lines[j].direction) < config.min_line_angle_rad)
        continue;
      const Eigen::Vector2d x = intersection(lines[i], lines[j]);
      if (distanceToSegment(x, lines[i]) > config.corner_max_gap_m ||
          distanceToSegment(x, lines[j]) > config.corner_max_gap_m)
        continue;
      const auto arms = [&](const LineFeature& line) {
        std::vector<Eigen::Vector2d> out;
        for (double sign : {1.0, -1.0})
        {
          const Eigen::Vector2d u = sign * line.direction;
          if (std::max((line.start_m - x).dot(u), (line.end_m - x).dot(u)) >= config.min_visible_length_m)
            out.push_back(u);
        }
        return out;
      };
      for (const Eigen::Vector2d& u : arms(lines[i]))
        for (const Eigen::Vector2d& v : arms(lines[j]))
        {
          const Eigen::Vector2d bisector = (u + v).normalized();
          for (double side : {1.0, -1.0})
            for (double d : config.corner_standoff_distances_m)
            {
              const Eigen::Vector2d p = x + side * d * bisector;
              Pose2D pose;
              pose.x_m = p.x();
              pose.y_m = p.y();
              pose.yaw_rad = std::atan2(-side * bisector.y(), -side * bisector.x());
              proposals.push_back(pose);
            }
        }
    }
  return proposals;
}

/// Lattice points (integer multiples of the spacing) within the lattice radius of the robot; heading unset.
std::vector<Pose2D> latticeProposals(const CandidateGeneratorConfig& config, const Pose2D& robot)
{
  std::vector<Pose2D> proposals;
  const double s = config.lattice_spacing_m;
  const double radius = config.lattice_radius_m;
  for (long ky = static_cast<long>(std::ceil((robot.y_m - radius) / s)); ky * s <= robot.y_m + radius; ++ky)
    for (long kx = static_cast<long>(std::ceil((robot.x_m - radius) / s)); kx * s <= robot.x_m + radius; ++kx)
    {
      Pose2D pose;
      pose.x_m = kx * s;
      pose.y_m = ky * s;
      if (std::hypot(pose.x_m - robot.x_m, pose.y_m - robot.y_m) <= radius)
        proposals.push_back(pose);
    }
  return proposals;
}

/// The corner then the lattice proposals that keep features in view, each group nearest the robot first.
std::vector<Pose2D> localizationPoses(const PlanningGrid& grid, const CandidateGeneratorConfig& config,
                                      const std::vector<LineFeature>& lines, const Pose2D& robot)
{
  std::vector<Pose2D> corners = cornerProposals(config, lines);
  std::vector<Pose2D> lattice = latticeProposals(config, robot);
  const auto byDistance = [&](const Pose2D& a, const Pose2D& b) {
    return std::hypot(a.x_m - robot.x_m, a.y_m - robot.y_m) < std::hypot(b.x_m - robot.x_m, b.y_m - robot.y_m);
  };
  std::stable_sort(corners.begin(), corners.end(), byDistance);
  std::stable_sort(lattice.begin(), lattice.end(), byDistance);

  const bool full_circle = config.fov_rad >= kTwoPi - 1e-9;
  const int n_headings = full_circle ? 1 : static_cast<int>(std::ceil(2.0 * kTwoPi / config.fov_rad));
  // The seen length of the lines that count (seen for at least min_visible_length_m), or -1 when the view fails.
  const auto score = [&](const Pose2D& pose, Eigen::Vector2d* seen_mean) {
    const std::vector<LineView> views = evaluateView(grid, config, lines, pose);
    if (!twoNonParallelSeen(config, lines, lengthsOf(views)))
      return -1.0;
    double total = 0.0;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int samples = 0;
    for (const LineView& v : views)
      if (v.length_m >= config.min_visible_length_m)
      {
        total += v.length_m;
        sum += v.seen_sum_m;
        samples += v.seen_samples;
      }
    if (seen_mean)
      *seen_mean = sum / samples;
    return total;
  };

  std::vector<Pose2D> kept;
  const auto consider = [&](Pose2D pose, bool choose_heading) {
    if (static_cast<int>(kept.size()) >= config.max_localization_candidates)
      return;
    int ix = 0, iy = 0;
    grid.cellOf(pose.x_m, pose.y_m, &ix, &iy);
    if (!grid.empty(ix, iy))
      return;
    for (const Pose2D& k : kept)
      if (std::hypot(k.x_m - pose.x_m, k.y_m - pose.y_m) < config.min_candidate_separation_m)
        return;
    if (!choose_heading)
    {
      if (score(pose, nullptr) < 0.0)
        return;
    }
    else if (full_circle)
    {
      Eigen::Vector2d seen_mean;
      if (score(pose, &seen_mean) < 0.0)
        return;
      pose.yaw_rad = std::atan2(seen_mean.y() - pose.y_m, seen_mean.x() - pose.x_m);
    }
    else
    {
      double best = -1.0;
      double best_yaw = 0.0;
      for (int h = 0; h < n_headings; ++h)
      {
        pose.yaw_rad = std::remainder(kTwoPi * h / n_headings, kTwoPi);
        const double value = score(pose, nullptr);
        if (value > best)
        {
          best = value;
          best_yaw = pose.yaw_rad;
        }
      }
      if (best < 0.0)
        return;
      pose.yaw_rad = best_yaw;
    }
    kept.push_back(pose);
  };
  for (const Pose2D& pose : corners)
    consider(pose, false);
  for (const Pose2D& pose : lattice)
    consider(pose, true);
  return kept;
}

}  // namespace

std::string CandidateGeneratorConfig::validate() const
{
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto nonNegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (min_segment_cells < 1)
    return "min_segment_cells must be at least 1";
  // Pieces shorter than a centimetre are no segments; splitting into them would make millions.
  if (!(max_segment_extent_m >= 0.01) || !std::isfinite(max_segment_extent_m))
    return "max_segment_extent_m must be at least 0.01 m";
  if (standoff_distances_m.empty())
    return "standoff_distances_m must not be empty";
  for (double d : standoff_distances_m)
    if (!positive(d))
      return "standoff_distances_m must all be positive";
  if (!positive(min_line_length_m))
    return "min_line_length_m must be positive";
  if (!positive(line_inlier_distance_cells))
    return "line_inlier_distance_cells must be positive";
  if (!nonNegative(line_max_gap_m))
    return "line_max_gap_m must not be negative";
  if (!positive(hough_angle_step_rad) || hough_angle_step_rad > M_PI / 4.0)
    return "hough_angle_step_rad must be in (0, pi / 4]";
  if (!positive(min_line_angle_rad) || min_line_angle_rad > M_PI / 2.0)
    return "min_line_angle_rad must be in (0, pi / 2]";
  if (!positive(max_range_m))
    return "max_range_m must be positive";
  // A narrower wedge is no sensor, and its ceil(4 pi / fov_rad) headings per pose would be millions.
  if (!(fov_rad >= kMinFovRad) || fov_rad > kTwoPi + 1e-9)
    return "fov_rad must be in [1 deg, 2 pi]";
  if (!positive(min_visible_length_m))
    return "min_visible_length_m must be positive";
  if (!nonNegative(corner_max_gap_m))
    return "corner_max_gap_m must not be negative";
  for (double d : corner_standoff_distances_m)
    if (!positive(d))
      return "corner_standoff_distances_m must all be positive";
  if (!positive(lattice_spacing_m))
    return "lattice_spacing_m must be positive";
  if (!nonNegative(lattice_radius_m))
    return "lattice_radius_m must not be negative";
  if (lattice_radius_m / lattice_spacing_m > 1000.0)
    return "lattice_radius_m / lattice_spacing_m must be at most 1000";
  if (max_localization_candidates < 0)
    return "max_localization_candidates must not be negative";
  if (!nonNegative(min_candidate_separation_m))
    return "min_candidate_separation_m must not be negative";
  return "";
}

CandidateGenerator::CandidateGenerator(const CandidateGeneratorConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("CandidateGeneratorConfig: " + error);
}

std::vector<BoundarySegment> CandidateGenerator::extractSegments(const PlanningGrid& grid) const
{
  checkGrid(grid);
  const int w = grid.width;
  const int h = grid.height;
  std::vector<uint8_t> todo(grid.values.size(), 0);
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
      todo[grid.index(ix, iy)] = grid.occlusionBoundary(ix, iy) ? 1 : 0;

  std::vector<BoundarySegment> out;
  int component = 0;
  std::vector<Cell> region;
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
    {
      if (!todo[grid.index(ix, iy)])
        continue;
      // Flood fill over 8-neighbours; region doubles as the queue.
      region.clear();
      region.emplace_back(ix, iy);
      todo[grid.index(ix, iy)] = 0;
      for (std::size_t head = 0; head < region.size(); ++head)
      {
        const Cell c = region[head];
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            const int nx = c.first + dx;
            const int ny = c.second + dy;
            if (grid.inside(nx, ny) && todo[grid.index(nx, ny)])
            {
              todo[grid.index(nx, ny)] = 0;
              region.emplace_back(nx, ny);
            }
          }
      }
      if (static_cast<int>(region.size()) < config_.min_segment_cells)
        continue;
      splitInto(grid, region, component, config_.max_segment_extent_m, &out);
      ++component;
    }
  return out;
}

std::optional<std::pair<int, int>> CandidateGenerator::nearestBoundaryCell(const PlanningGrid& grid,
                                                                           const std::vector<BoundarySegment>& segments,
                                                                           const Pose2D& robot) const
{
  Cell cell{0, 0};
  if (nearestPieceCell(grid, segments, robot, &cell) < 0)
    return std::nullopt;
  return cell;
}

std::vector<LineFeature> CandidateGenerator::extractLines(const PlanningGrid& grid) const
{
  checkGrid(grid);
  const int w = grid.width;
  const int h = grid.height;
  // Surface cells, in cell units from the grid origin (cell centres at ix + 0.5).
  std::vector<Cell> cells;
  std::vector<Eigen::Vector2d> points;
  for (int iy = 0; iy < h; ++iy)
    for (int ix = 0; ix < w; ++ix)
      if (grid.occupied(ix, iy) &&
          (grid.empty(ix - 1, iy) || grid.empty(ix + 1, iy) || grid.empty(ix, iy - 1) || grid.empty(ix, iy + 1)))
      {
        cells.emplace_back(ix, iy);
        points.emplace_back(ix + 0.5, iy + 0.5);
      }
  if (cells.empty())
    return {};

  const int n_theta = std::max(1, static_cast<int>(std::lround(M_PI / config_.hough_angle_step_rad)));
  std::vector<double> cos_t(n_theta), sin_t(n_theta);
  for (int k = 0; k < n_theta; ++k)
  {
    cos_t[k] = std::cos(M_PI * k / n_theta);
    sin_t[k] = std::sin(M_PI * k / n_theta);
  }
  // Distances are taken from the grid centre, which halves the reach of an angular quantization error.
  const Eigen::Vector2d centre(0.5 * w, 0.5 * h);
  const int r_half = static_cast<int>(std::ceil(0.5 * std::hypot(w, h))) + 2;
  const int n_rho = 2 * r_half;
  const auto bin = [&](std::size_t i, int k) {
    const Eigen::Vector2d d = points[i] - centre;
    return k * n_rho + static_cast<int>(std::floor(d.x() * cos_t[k] + d.y() * sin_t[k])) + r_half;
  };
  std::vector<int> votes(static_cast<std::size_t>(n_theta) * n_rho, 0);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < n_theta; ++k)
      ++votes[bin(i, k)];

  const double res = grid.resolution_m;
  const double tol = config_.line_inlier_distance_cells;
  const double max_gap = config_.line_max_gap_m / res;
  const double min_length = config_.min_line_length_m / res;
  // A run of min_length cells puts at least half of them into one bin, whatever its slope.
  const int min_votes = std::max(3, static_cast<int>(std::floor(0.5 * min_length)));

  // Strongest bin first, ties to the lower index: a bucket of bins per vote count, each taken in index order. Votes
  // only fall, so a bin whose count fell since it was queued moves to a lower bucket, sorted when it is reached.
  // (A priority queue of (votes, bin) took 1.3 to 1.6 times as long on an office map, most of it comparing pairs.)
  const int max_votes = *std::max_element(votes.begin(), votes.end());
  std::vector<std::vector<int>> buckets(static_cast<std::size_t>(std::max(max_votes, min_votes - 1)) + 1);
  for (std::size_t b = 0; b < votes.size(); ++b)
    if (votes[b] >= min_votes)
      buckets[votes[b]].push_back(static_cast<int>(b));

  std::vector<uint8_t> used(points.size(), 0);
  std::vector<LineFeature> lines;
  std::vector<std::size_t> inliers;
  std::vector<Eigen::Vector2d> subset;
  // The points by blocks of kBlockCells x kBlockCells cells, each block's in index order: collect() reads only the
  // blocks its band crosses. (Reading every point per queued bin made extraction quadratic in the map's size: 7 s
  // on 2000^2 cells.)
  const int block_columns = (w + kBlockCells - 1) / kBlockCells, block_rows = (h + kBlockCells - 1) / kBlockCells;
  const auto blockOf = [&](const Cell& c) {
    return static_cast<std::size_t>(c.second / kBlockCells) * block_columns + c.first / kBlockCells;
  };
  std::vector<std::size_t> block_start(static_cast<std::size_t>(block_columns) * block_rows + 1, 0);
  for (const Cell& c : cells)
    ++block_start[blockOf(c) + 1];
  for (std::size_t b = 1; b < block_start.size(); ++b)
    block_start[b] += block_start[b - 1];
  std::vector<std::size_t> block_points(points.size());
  {
    std::vector<std::size_t> fill(block_start.begin(), block_start.end() - 1);
    for (std::size_t i = 0; i < cells.size(); ++i)
      block_points[fill[blockOf(cells[i])]++] = i;
  }
  // The unused points within distance of the line, in index order.
  const auto collect = [&](const Eigen::Vector2d& on_line, const Eigen::Vector2d& normal, double distance) {
    inliers.clear();
    // Step along the axis the line runs along, a block at a time; across it, the band's extent over the block's
    // width, widened by a cell so that rounding cannot lose a point the exact test keeps.
    const bool along_x = std::abs(normal.y()) >= std::abs(normal.x());
    const int steps = along_x ? block_columns : block_rows, across = along_x ? block_rows : block_columns;
    const double n_along = along_x ? normal.x() : normal.y(), n_across = along_x ? normal.y() : normal.x();
    const double o_along = along_x ? on_line.x() : on_line.y(), o_across = along_x ? on_line.y() : on_line.x();
    const double half = distance / std::abs(n_across) + 1.0;
    const auto mid = [&](double a) { return o_across - (a - o_along) * n_along / n_across; };
    for (int a = 0; a < steps; ++a)
    {
      const double m0 = mid(a * kBlockCells), m1 = mid((a + 1) * kBlockCells);
      const double lo = std::min(m0, m1) - half, hi = std::max(m0, m1) + half;
      if (hi < 0.0 || lo >= across * kBlockCells)
        continue;
      // Clamped before the conversion: a huge inlier distance would overflow an int.
      const int c0 = static_cast<int>(std::max(lo, 0.0)) / kBlockCells;
      const int c1 = std::min(across - 1, static_cast<int>(std::min(hi, across * kBlockCells - 1.0)) / kBlockCells);
      for (int c = c0; c <= c1; ++c)
      {
        const std::size_t b = along_x ? static_cast<std::size_t>(c) * block_columns + a
                                      : static_cast<std::size_t>(a) * block_columns + c;
        for (std::size_t k = block_start[b]; k < block_start[b + 1]; ++k)
        {
          const std::size_t i = block_points[k];
          if (!used[i] && std::abs((points[i] - on_line).dot(normal)) <= distance)
            inliers.push_back(i);
        }
      }
    }
    std::sort(inliers.begin(), inliers.end());
  };
  const auto fitInliers = [&](const std::vector<std::size_t>& index, Eigen::Vector2d* c, Eigen::Vector2d* d) {
    subset.clear();
    for (std::size_t i : index)
      subset.push_back(points[i]);
    fitLine(subset, c, d);
  };

  // Whether bin b's line, refitted, holds runs long enough to be lines; each is taken and its cells stop voting.
  const auto takeLines = [&](int b) {
    const int k = b / n_rho;
    const double rho = (b % n_rho) - r_half + 0.5;
    const Eigen::Vector2d bin_normal(cos_t[k], sin_t[k]);
    collect(centre + rho * bin_normal, bin_normal, tol + 0.5);
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    Eigen::Vector2d d = Eigen::Vector2d::UnitX();
    for (int iteration = 0; iteration < 2 && inliers.size() >= 2; ++iteration)
    {
      fitInliers(inliers, &c, &d);
      collect(c, Eigen::Vector2d(-d.y(), d.x()), tol);
    }
    bool accepted = false;
    if (inliers.size() >= 2)
    {
      fitInliers(inliers, &c, &d);
      std::vector<std::pair<double, std::size_t>> along;
      for (std::size_t i : inliers)
        along.emplace_back((points[i] - c).dot(d), i);
      std::sort(along.begin(), along.end());
      std::size_t first = 0;
      for (std::size_t j = 1; j <= along.size(); ++j)
      {
        if (j < along.size() && along[j].first - along[j - 1].first <= max_gap)
          continue;
        if (along[j - 1].first - along[first].first + 1.0 >= min_length - kLengthEps)
        {
          std::vector<std::size_t> run;
          for (std::size_t r = first; r < j; ++r)
            run.push_back(along[r].second);
          Eigen::Vector2d rc, rd;
          fitInliers(run, &rc, &rd);
          std::vector<std::pair<double, std::size_t>> ordered;
          for (std::size_t i : run)
            ordered.emplace_back((points[i] - rc).dot(rd), i);
          std::sort(ordered.begin(), ordered.end());
          // The face reaches past the outermost cell centres by half a cell's width along the line.
          const double half_cell = 0.5 * (std::abs(rd.x()) + std::abs(rd.y()));
          const Eigen::Vector2d origin(grid.origin_x_m, grid.origin_y_m);
          LineFeature line;
          line.direction = rd;
          line.start_m = origin + res * (rc + (ordered.front().first - half_cell) * rd);
          line.length_m = res * (ordered.back().first - ordered.front().first + 2.0 * half_cell);
          line.end_m = line.start_m + line.length_m * rd;
          for (const auto& [t, i] : ordered)
          {
            line.cells.push_back(cells[i]);
            used[i] = 1;
            for (int kk = 0; kk < n_theta; ++kk)
              --votes[bin(i, kk)];
          }
          lines.push_back(std::move(line));
          accepted = true;
        }
        first = j;
      }
    }
    return accepted;
  };
  for (int level = static_cast<int>(buckets.size()) - 1; level >= min_votes; --level)
  {
    std::vector<int>& bucket = buckets[level];
    std::sort(bucket.begin(), bucket.end());
    // Nothing joins this bucket meanwhile: a bin queued again has fewer votes, or is the bin just taken, still the
    // strongest and lowest, so it is tried again at once.
    for (const int b : bucket)
    {
      while (votes[b] == level && takeLines(b))
        ;
      if (votes[b] == level)
        votes[b] = kRetired;
      else if (votes[b] >= min_votes)
        buckets[votes[b]].push_back(b);
    }
    std::vector<int>().swap(bucket);
  }

  // Corner snapping, from the unsnapped lines so the order of the lines does not matter: which wall took the
  // ambiguous cells where two walls meet would otherwise decide their lengths.
  const std::vector<LineFeature> fitted = lines;
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    const Eigen::Vector2d original[2] = {fitted[i].start_m, fitted[i].end_m};
    Eigen::Vector2d ends[2] = {original[0], original[1]};
    for (int k = 0; k < 2; ++k)
    {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < fitted.size(); ++j)
      {
        if (j == i || lineAngle(fitted[i].direction, fitted[j].direction) < config_.min_line_angle_rad)
          continue;
        const Eigen::Vector2d x = intersection(fitted[i], fitted[j]);
        const double d = (x - original[k]).norm();
        if (d <= config_.corner_max_gap_m && d < best && distanceToSegment(x, fitted[j]) <= config_.corner_max_gap_m)
        {
          best = d;
          ends[k] = x;
        }
      }
    }
    const double length = (ends[1] - ends[0]).dot(fitted[i].direction);
    if (length > 0.0)
    {
      lines[i].start_m = ends[0];
      lines[i].end_m = ends[0] + length * fitted[i].direction;
      lines[i].length_m = length;
    }
  }
  return lines;
}

std::vector<double> CandidateGenerator::visibleLengths(const PlanningGrid& grid, const std::vector<LineFeature>& lines,
                                                       const Pose2D& pose) const
{
  checkGrid(grid);
  checkPose(pose);
  return lengthsOf(evaluateView(grid, config_, lines, pose));
}

bool CandidateGenerator::keepsFeaturesInView(const std::vector<LineFeature>& lines,
                                             const std::vector<double>& visible_lengths_m) const
{
  if (lines.size() != visible_lengths_m.size())
    throw std::invalid_argument("keepsFeaturesInView: one visible length per line expected");
  return twoNonParallelSeen(config_, lines, visible_lengths_m);
}

CandidateSet CandidateGenerator::generate(const PlanningGrid& grid, const Pose2D& robot) const
{
  checkGrid(grid);
  checkPose(robot);
  CandidateSet out;
  out.segments = extractSegments(grid);
  for (const BoundarySegment& piece : out.segments)
    expansionCandidates(grid, config_, piece, piece.anchor, robot, &out.candidates);
  Cell nearest{0, 0};
  const int piece = nearestPieceCell(grid, out.segments, robot, &nearest);
  if (piece >= 0)
  {
    out.nearest_boundary_cell = nearest;
    expansionCandidates(grid, config_, out.segments[piece], nearest, robot, &out.candidates);
  }

  out.lines = extractLines(grid);
  if (out.lines.size() < 2 || config_.max_localization_candidates == 0)
    return out;
  for (const Pose2D& pose : localizationPoses(grid, config_, out.lines, robot))
  {
    CandidateView c;
    c.pose = pose;
    c.kind = CandidateKind::kLocalization;
    out.candidates.push_back(c);
  }
  return out;
}

}  // namespace trinocular_nbv
