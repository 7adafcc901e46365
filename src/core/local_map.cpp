#include "trinocular_nbv/core/local_map.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Eigenvalues>

namespace trinocular_nbv
{

namespace
{
// Cells of +-2^31 * cell_m cover any finite map; the key packs the two signed indices.
std::uint64_t cellKey(std::int64_t ix, std::int64_t iy)
{
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) | static_cast<std::uint32_t>(iy);
}

std::int64_t cellIndex(double coordinate_m, double cell_m)
{
  return static_cast<std::int64_t>(std::floor(coordinate_m / cell_m));
}

std::uint64_t cellKey(double x_m, double y_m, double cell_m)
{
  return cellKey(cellIndex(x_m, cell_m), cellIndex(y_m, cell_m));
}
}  // namespace

std::vector<MapFrame> transformFrames(const std::vector<MapFrame>& frames, const Pose2D& pose)
{
  const double cd = std::cos(pose.yaw_rad), sd = std::sin(pose.yaw_rad);
  const float c = static_cast<float>(cd), s = static_cast<float>(sd);
  const float tx = static_cast<float>(pose.x_m), ty = static_cast<float>(pose.y_m);
  std::vector<MapFrame> out(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f)
  {
    const Eigen::Vector3d& o = frames[f].sensor_origin_map;
    out[f].sensor_origin_map = Eigen::Vector3d(cd * o.x() - sd * o.y() + pose.x_m, sd * o.x() + cd * o.y() + pose.y_m, o.z());
    out[f].points_map.reserve(frames[f].points_map.size());
    for (const Eigen::Vector3f& p : frames[f].points_map)
      out[f].points_map.emplace_back(c * p.x() - s * p.y() + tx, s * p.x() + c * p.y() + ty, p.z());
  }
  return out;
}

namespace
{
/// The in-band obstacle points of frames per cell: the point that stands for the cell (see cellsOf()), the sum of
/// the unit vectors toward the sensor origins that saw it, the count, and the sums of the points and of their
/// outer products (for a scatter); in the order the cells were first met.
struct Cell
{
  std::uint64_t key;
  Eigen::Vector2d point;  ///< with find_points, else the cell's first point
  Eigen::Vector2d toward;
  std::size_t count;
  Eigen::Vector2d sum;
  Eigen::Matrix2d sum_outer;
  double range_m;  ///< planar distance of the cell's nearest point from the sensor origin that saw it
};

// Radius of the window of the mean shift that finds a cell's point, as a fraction of the cell edge, at least and
// at most, in multiples of the noise of the cell's surface in between, and its steps (see cellsOf()).
constexpr double kModeRadiusFraction = 0.3;
constexpr double kModeMaxRadiusFraction = 1.0;
constexpr double kModeNoiseFactor = 1.5;
constexpr int kModeSteps = 3;

std::vector<Cell> cellsOf(const std::vector<MapFrame>& frames, double min_height_m, double max_height_m, double cell_m,
                          bool find_points = true)
{
  std::vector<Cell> cells;
  std::unordered_map<std::uint64_t, std::size_t> index;
  std::vector<Eigen::Vector2d> points;
  std::vector<std::size_t> cell_of;
  for (const MapFrame& frame : frames)
  {
    const Eigen::Vector2d origin = frame.sensor_origin_map.head<2>();
    for (const Eigen::Vector3f& p : frame.points_map)
    {
      if (!(p.allFinite() && p.z() >= min_height_m && p.z() <= max_height_m))
        continue;
      const Eigen::Vector2d point = p.head<2>().cast<double>();
      const double range_m = (origin - point).norm();
      const Eigen::Vector2d toward =
          range_m > 0.0 ? Eigen::Vector2d((origin - point) / range_m) : Eigen::Vector2d::Zero();
      const auto inserted = index.emplace(cellKey(point.x(), point.y(), cell_m), cells.size());
      if (inserted.second)
        cells.push_back(Cell{inserted.first->first, point, Eigen::Vector2d::Zero(), 0, Eigen::Vector2d::Zero(),
                             Eigen::Matrix2d::Zero(), range_m});
      Cell& cell = cells[inserted.first->second];
      cell.range_m = std::min(cell.range_m, range_m);
      cell.toward += toward;
      ++cell.count;
      cell.sum += point;
      cell.sum_outer += point * point.transpose();
      points.push_back(point);
      cell_of.push_back(inserted.first->second);
    }
  }
  if (!find_points)
    return cells;
  // The points of each cell, contiguous (a counting sort by cell).
  std::vector<std::size_t> begin(cells.size() + 1, 0);
  for (std::size_t c : cell_of)
    ++begin[c + 1];
  for (std::size_t c = 0; c < cells.size(); ++c)
    begin[c + 1] += begin[c];
  std::vector<Eigen::Vector2d> sorted(points.size());
  std::vector<std::size_t> next(begin.begin(), begin.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i)
    sorted[next[cell_of[i]]++] = points[i];

  // A cell's point: from its measured point nearest the centroid, a few steps of a mean shift over the points
  // of its 3 x 3 neighbourhood within a window of kModeRadiusFraction of a cell. The mean of a window averages
  // out the noise of single points (1 cm across a wall seen at 2 m), and the window, unlike the cell, does not
  // cut the noise of a surface lying on a cell boundary in two (each half's mean lies 0.8 sigma off the
  // surface), while in a corner cell it stays on the face it started on (the centroid lies off both). Where
  // the surface is noisier than the window (stereo depth noise grows steeply with range: a door jamb seen
  // from 3 m scatters 2 cm along the ray), the window widens to kModeNoiseFactor times that noise, the minor
  // scatter axis of the neighbourhood, up to kModeMaxRadiusFraction of a cell: a narrow window would stop on
  // a local bump of the noise, and its 5 cm reference cells lay 1 to 3 cm off the jamb.
  const double min_radius_sqr_m2 = kModeRadiusFraction * kModeRadiusFraction * cell_m * cell_m;
  const double max_radius_sqr_m2 = kModeMaxRadiusFraction * kModeMaxRadiusFraction * cell_m * cell_m;
  const auto neighbourhoodNoiseSqr = [&](std::int64_t ix, std::int64_t iy)
  {
    double n = 0.0;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    Eigen::Matrix2d sum_outer = Eigen::Matrix2d::Zero();
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
      {
        const auto it = index.find(cellKey(ix + dx, iy + dy));
        if (it == index.end())
          continue;
        n += static_cast<double>(cells[it->second].count);
        sum += cells[it->second].sum;
        sum_outer += cells[it->second].sum_outer;
      }
    const Eigen::Vector2d mean = sum / n;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(sum_outer / n - mean * mean.transpose());
    return std::max(solver.eigenvalues()(0), 0.0);
  };
  for (std::size_t c = 0; c < cells.size(); ++c)
  {
    Cell& cell = cells[c];
    const Eigen::Vector2d centroid = cell.sum / static_cast<double>(cell.count);
    double nearest_sq_m2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = begin[c]; i < begin[c + 1]; ++i)
      if ((sorted[i] - centroid).squaredNorm() < nearest_sq_m2)
      {
        nearest_sq_m2 = (sorted[i] - centroid).squaredNorm();
        cell.point = sorted[i];
      }
    const std::int64_t ix = cellIndex(cell.point.x(), cell_m), iy = cellIndex(cell.point.y(), cell_m);
    const double radius_sqr_m2 =
        std::min(std::max(min_radius_sqr_m2, kModeNoiseFactor * kModeNoiseFactor * neighbourhoodNoiseSqr(ix, iy)),
                 max_radius_sqr_m2);
    for (int step = 0; step < kModeSteps; ++step)
    {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      std::size_t n = 0;
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
        {
          const auto it = index.find(cellKey(ix + dx, iy + dy));
          if (it == index.end())
            continue;
          for (std::size_t i = begin[it->second]; i < begin[it->second + 1]; ++i)
            if ((sorted[i] - cell.point).squaredNorm() <= radius_sqr_m2)
            {
              sum += sorted[i];
              ++n;
            }
        }
      if (n == 0)
        break;
      cell.point = sum / static_cast<double>(n);
    }
  }
  return cells;
}

/// The surface of one view's cell (see surfacesOf()).
struct Surface
{
  Eigen::Vector2d normal;  ///< unit normal toward the sensor from the cell's own points, else zero
  Eigen::Vector2d facing;  ///< unit vector: the normal of the cell or of its neighbourhood, else the viewing direction
  bool facing_is_normal;
};

/// The minor scatter axis of the points summed over the cells within `reach` cells of (ix, iy), where they lie
/// along a line (the minor variance at most max_ratio times the major one, the major one at least
/// min_major_variance_m2); else zero.
Eigen::Vector2d lineNormal(const std::unordered_map<std::uint64_t, std::size_t>& index, const std::vector<Cell>& cells,
                           std::int64_t ix, std::int64_t iy, std::int64_t reach, double max_ratio,
                           double min_major_variance_m2)
{
  double n = 0.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sum_outer = Eigen::Matrix2d::Zero();
  for (std::int64_t dx = -reach; dx <= reach; ++dx)
    for (std::int64_t dy = -reach; dy <= reach; ++dy)
    {
      const auto it = index.find(cellKey(ix + dx, iy + dy));
      if (it == index.end())
        continue;
      const Cell& cell = cells[it->second];
      n += static_cast<double>(cell.count);
      sum += cell.sum;
      sum_outer += cell.sum_outer;
    }
  if (n < 3.0)
    return Eigen::Vector2d::Zero();
  const Eigen::Vector2d mean = sum / n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(sum_outer / n - mean * mean.transpose());
  const Eigen::Vector2d variances = solver.eigenvalues();
  if (variances(1) < min_major_variance_m2 || variances(0) > max_ratio * variances(1))
    return Eigen::Vector2d::Zero();
  return solver.eigenvectors().col(0).normalized();
}

/**
 * The surface of each of `cells` (one view's), from the points of `scatter_cells` (the whole local map: its
 * views' stripes interleave, where one view's lie 6 cm apart at 2 m).
 *
 * The normal, for point-to-line matching, comes from the cell's own points only, where they lie along a line
 * (a minor scatter axis below 5 % of the major one): a door jamb's 10 cm end face is two cells, and any
 * wider neighbourhood would turn the normal of a wall cell next to it, whose wall face continues to the
 * corner, into the normal of the corner.
 *
 * The facing tells the side of the surface a query may see it from: that normal, else the normal of the 3 x 3
 * (else 5 x 5) cell neighbourhood (a looser line, minor axis below 30 %: a wall with 1.5 cm of noise across
 * 15 cm gives 10 %), turned toward the view's sensor; else (a corner, a lone stripe seen at a grazing angle)
 * the viewing direction. The viewing direction alone does not tell the side of a surface seen obliquely:
 * from a corridor, the corridor face of a thin wall is seen at 30 to 60 degrees, its viewing direction
 * points as much along the corridor as away from the wall, and a robot in the room behind would find that
 * face facing it and match its own room face 10 cm away to it.
 */
std::vector<Surface> surfacesOf(const std::vector<Cell>& cells, const std::vector<Cell>& scatter_cells, double cell_m)
{
  constexpr double kMaxNormalRatio = 0.05;
  constexpr double kMaxFacingRatio = 0.3;
  // Points over at least half the cell's edge (variance of a uniform segment: length^2 / 12).
  const double min_cell_variance_m2 = cell_m * cell_m / 48.0;
  std::unordered_map<std::uint64_t, std::size_t> index;
  for (std::size_t c = 0; c < scatter_cells.size(); ++c)
    index.emplace(scatter_cells[c].key, c);
  std::vector<Surface> surfaces(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c)
  {
    const Cell& cell = cells[c];
    const Eigen::Vector2d toward = cell.toward.normalized();
    Surface& surface = surfaces[c];
    surface = Surface{Eigen::Vector2d::Zero(), toward, false};
    if (!(toward.norm() > 0.0))
      continue;
    const auto towardSensor = [&](const Eigen::Vector2d& n) { return n.dot(toward) >= 0.0 ? n : Eigen::Vector2d(-n); };
    const std::int64_t ix = cellIndex(cell.point.x(), cell_m), iy = cellIndex(cell.point.y(), cell_m);
    const Eigen::Vector2d own = lineNormal(index, scatter_cells, ix, iy, 0, kMaxNormalRatio, min_cell_variance_m2);
    if (own.norm() > 0.0)
    {
      surface = Surface{towardSensor(own), towardSensor(own), true};
      continue;
    }
    for (std::int64_t reach = 1; reach <= 2 && !surface.facing_is_normal; ++reach)
    {
      const Eigen::Vector2d wide =
          lineNormal(index, scatter_cells, ix, iy, reach, kMaxFacingRatio, cell_m * cell_m / 12.0);
      if (wide.norm() > 0.0)
        surface = Surface{Eigen::Vector2d::Zero(), towardSensor(wide), true};
    }
  }
  return surfaces;
}
}  // namespace

std::vector<Eigen::Vector2d> obstaclePoints2D(const std::vector<MapFrame>& frames, double min_height_m,
                                              double max_height_m, double cell_m, std::size_t min_points)
{
  std::vector<Eigen::Vector2d> points;
  for (const Cell& cell : cellsOf(frames, min_height_m, max_height_m, cell_m))
    if (cell.count >= min_points)
      points.push_back(cell.point);
  return points;
}

ObstaclePointMap::ObstaclePointMap(double cell_m) : cell_m_(cell_m)
{
  if (!(std::isfinite(cell_m) && cell_m > 0.0))
    throw std::invalid_argument("ObstaclePointMap: the cell edge must be positive");
}

void ObstaclePointMap::insert(const std::vector<MapFrame>& frames_map, double min_height_m, double max_height_m,
                              std::size_t min_points)
{
  // Points and surfaces from all views together, whose stripes interleave; views count per view.
  const std::vector<Cell> all_cells = cellsOf(frames_map, min_height_m, max_height_m, cell_m_);
  std::unordered_map<std::uint64_t, std::size_t> all_index;
  for (std::size_t c = 0; c < all_cells.size(); ++c)
    all_index.emplace(all_cells[c].key, c);
  for (const MapFrame& frame : frames_map)
  {
    const std::vector<Cell> cells = cellsOf({frame}, min_height_m, max_height_m, cell_m_, false);
    const std::vector<Surface> surfaces = surfacesOf(cells, all_cells, cell_m_);
    for (std::size_t c = 0; c < cells.size(); ++c)
    {
      const Cell& cell = cells[c];
      const Surface& surface = surfaces[c];
      if (cell.count < min_points || !(surface.facing.norm() > 0.0))
        continue;
      // A cell dense in one view (a surface seen closely, a jamb) counts as confirmed at once: wrong
      // stereo matches scatter, they do not pile up.
      const int views = cell.count >= kDenseCellPoints ? 2 : 1;
      const Cell& all = all_cells[all_index.at(cell.key)];
      const Sample sample{all.point, surface.normal, surface.facing, surface.facing_is_normal, views, all.range_m};
      const auto inserted = cells_.emplace(cell.key, sample);
      if (inserted.second)
        continue;
      Sample& kept = inserted.first->second;
      kept.views += views;
      // Stereo depth noise grows steeply with range (a cell point seen from 3 m lies 1 to 3 cm off its
      // surface, from 1.5 m 1 to 2 mm): a nearer view of the same side replaces it, so that a door jamb
      // glimpsed from afar, often the only feature along a corridor, does not keep its far error.
      if (sample.range_m < kRefineRangeRatio * kept.range_m && sample.facing.dot(kept.facing) > 0.0)
      {
        const int total_views = kept.views;
        kept = sample;
        kept.views = total_views;
      }
    }
  }
}

RegistrationReference ObstaclePointMap::referenceFacing(const Eigen::Vector2d& centre, double half_width_m,
                                                        int min_views) const
{
  RegistrationReference reference;
  for (const auto& cell : cells_)
  {
    const Sample& s = cell.second;
    if (s.views < min_views || !((s.point - centre).array().abs() <= half_width_m).all())
      continue;
    // In front of the surface; without a normal, within kMaxViewAngleRad of the direction it was seen from.
    const Eigen::Vector2d to_centre = centre - s.point;
    if (s.facing.dot(to_centre) <= (s.facing_is_normal ? 0.0 : std::cos(kMaxViewAngleRad) * to_centre.norm()))
      continue;
    reference.points_map.push_back(s.point);
    reference.normals_map.push_back(s.normal);
  }
  return reference;
}

}  // namespace trinocular_nbv
