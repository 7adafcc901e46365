#include "trinocular_nbv/core/local_map.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>

namespace trinocular_nbv
{

namespace
{
// Cells of +-2^31 * cell_m cover any finite map; the key packs the two signed indices.
std::uint64_t cellKey(double x_m, double y_m, double cell_m)
{
  const auto ix = static_cast<std::int64_t>(std::floor(x_m / cell_m));
  const auto iy = static_cast<std::int64_t>(std::floor(y_m / cell_m));
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) | static_cast<std::uint32_t>(iy);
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
/// The in-band obstacle points of frames per cell: the first point, the sum of the unit vectors toward the
/// sensor origins that saw it, and the count; in the order the cells were first met.
struct Cell
{
  std::uint64_t key;
  Eigen::Vector2d first;
  Eigen::Vector2d toward;
  std::size_t count;
};

std::vector<Cell> cellsOf(const std::vector<MapFrame>& frames, double min_height_m, double max_height_m, double cell_m)
{
  std::vector<Cell> cells;
  std::unordered_map<std::uint64_t, std::size_t> index;
  for (const MapFrame& frame : frames)
  {
    const Eigen::Vector2d origin = frame.sensor_origin_map.head<2>();
    for (const Eigen::Vector3f& p : frame.points_map)
    {
      if (!p.allFinite() || p.z() < min_height_m || p.z() > max_height_m)
        continue;
      const Eigen::Vector2d point = p.head<2>().cast<double>();
      const Eigen::Vector2d toward =
          (origin - point).norm() > 0.0 ? Eigen::Vector2d((origin - point).normalized()) : Eigen::Vector2d::Zero();
      const std::uint64_t key = cellKey(point.x(), point.y(), cell_m);
      const auto inserted = index.emplace(key, cells.size());
      if (inserted.second)
      {
        cells.push_back(Cell{key, point, toward, 1});
        continue;
      }
      Cell& cell = cells[inserted.first->second];
      cell.toward += toward;
      ++cell.count;
    }
  }
  return cells;
}
}  // namespace

std::vector<Eigen::Vector2d> obstaclePoints2D(const std::vector<MapFrame>& frames, double min_height_m,
                                              double max_height_m, double cell_m, std::size_t min_points)
{
  std::vector<Eigen::Vector2d> points;
  for (const Cell& cell : cellsOf(frames, min_height_m, max_height_m, cell_m))
    if (cell.count >= min_points)
      points.push_back(cell.first);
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
  for (const MapFrame& frame : frames_map)
    for (const Cell& cell : cellsOf({frame}, min_height_m, max_height_m, cell_m_))
    {
      if (cell.count < min_points || !(cell.toward.norm() > 0.0))
        continue;
      // A cell dense in one view (a surface seen closely, a jamb) counts as confirmed at once: wrong
      // stereo matches scatter, they do not pile up.
      const int views = cell.count >= kDenseCellPoints ? 2 : 1;
      const auto inserted = cells_.emplace(cell.key, Sample{cell.first, cell.toward.normalized(), views});
      if (!inserted.second)
        inserted.first->second.views += views;
    }
}

std::vector<Eigen::Vector2d> ObstaclePointMap::pointsFacing(const Eigen::Vector2d& centre, double half_width_m,
                                                            int min_views) const
{
  std::vector<Eigen::Vector2d> points;
  for (const auto& cell : cells_)
  {
    const Sample& s = cell.second;
    if (s.views >= min_views && ((s.point - centre).array().abs() <= half_width_m).all() &&
        s.toward_sensor.dot(centre - s.point) > 0.0)
      points.push_back(s.point);
  }
  return points;
}

}  // namespace trinocular_nbv
