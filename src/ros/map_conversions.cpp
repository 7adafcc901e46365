#include "trinocular_nbv/ros/map_conversions.h"
#include "trinocular_nbv/ros/conversions.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace trinocular_nbv
{

std::string validateRegistrationReport(const RegistrationReport& report, const std::string& map_frame)
{
  if (report.header.frame_id != map_frame)
    return "frame '" + report.header.frame_id + "' is not the map frame '" + map_frame + "'";
  return validatePose(report.pose.pose);
}

void toMsg(const OccupancyMapper& mapper, nav_msgs::OccupancyGrid* msg)
{
  msg->info.resolution = static_cast<float>(mapper.resolution());
  msg->info.width = static_cast<std::uint32_t>(mapper.width());
  msg->info.height = static_cast<std::uint32_t>(mapper.height());
  msg->info.origin = geometry_msgs::Pose();
  msg->info.origin.position.x = mapper.origin_x();
  msg->info.origin.position.y = mapper.origin_y();
  msg->info.origin.orientation.w = 1.0;
  mapper.toOccupancyValues(&msg->data);
}

bool sameGeometry(const nav_msgs::MapMetaData& a, const nav_msgs::MapMetaData& b)
{
  return a.width == b.width && a.height == b.height && a.resolution == b.resolution &&
         a.origin.position.x == b.origin.position.x && a.origin.position.y == b.origin.position.y;
}

bool changedCells(const nav_msgs::OccupancyGrid& before, const nav_msgs::OccupancyGrid& after,
                  map_msgs::OccupancyGridUpdate* update)
{
  if (!sameGeometry(before.info, after.info) || before.data.size() != after.data.size())
    return false;
  const int width = static_cast<int>(after.info.width);
  const int height = static_cast<int>(after.info.height);
  int x0 = width, y0 = height, x1 = -1, y1 = -1;
  for (int iy = 0; iy < height; ++iy)
  {
    const std::size_t row = static_cast<std::size_t>(iy) * width;
    for (int ix = 0; ix < width; ++ix)
      if (before.data[row + ix] != after.data[row + ix])
      {
        x0 = std::min(x0, ix);
        x1 = std::max(x1, ix);
        y0 = std::min(y0, iy);
        y1 = std::max(y1, iy);
      }
  }
  update->data.clear();
  if (x1 < 0)
  {
    update->x = update->y = 0;
    update->width = update->height = 0;
    return true;
  }
  update->x = x0;
  update->y = y0;
  update->width = static_cast<std::uint32_t>(x1 - x0 + 1);
  update->height = static_cast<std::uint32_t>(y1 - y0 + 1);
  update->data.reserve(static_cast<std::size_t>(update->width) * update->height);
  for (int iy = y0; iy <= y1; ++iy)
  {
    const auto row = after.data.begin() + static_cast<std::ptrdiff_t>(iy) * width;
    update->data.insert(update->data.end(), row + x0, row + x1 + 1);
  }
  return true;
}

void toGridCells(const OccupancyMapper& mapper, const std::vector<std::pair<int, int>>& cells, nav_msgs::GridCells* msg)
{
  const double res = mapper.resolution();
  msg->cell_width = msg->cell_height = static_cast<float>(res);
  msg->cells.resize(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    msg->cells[i].x = mapper.origin_x() + (cells[i].first + 0.5) * res;
    msg->cells[i].y = mapper.origin_y() + (cells[i].second + 0.5) * res;
    msg->cells[i].z = 0.0;
  }
}

void toPointCloud2(const std::vector<Eigen::Vector3f>& points, sensor_msgs::PointCloud2* msg)
{
  msg->height = 1;
  msg->width = static_cast<std::uint32_t>(points.size());
  msg->fields.resize(3);
  const char* names[] = {"x", "y", "z"};
  for (std::size_t i = 0; i < 3; ++i)
  {
    msg->fields[i].name = names[i];
    msg->fields[i].offset = static_cast<std::uint32_t>(4 * i);
    msg->fields[i].datatype = sensor_msgs::PointField::FLOAT32;
    msg->fields[i].count = 1;
  }
  msg->is_bigendian = false;
  msg->point_step = 12;
  msg->row_step = 12 * msg->width;
  msg->is_dense = true;
  msg->data.resize(static_cast<std::size_t>(msg->row_step));
  for (std::size_t i = 0; i < points.size(); ++i)
    std::memcpy(&msg->data[12 * i], points[i].data(), 12);
}

void toVoxelMarker(const std::vector<Eigen::Vector3f>& centres, double edge_m, visualization_msgs::Marker* marker)
{
  marker->type = visualization_msgs::Marker::CUBE_LIST;
  // RViz refuses an empty CUBE_LIST with a warning; DELETE clears the previous one instead.
  marker->action = centres.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
  marker->pose = geometry_msgs::Pose();
  marker->pose.orientation.w = 1.0;
  marker->scale.x = marker->scale.y = marker->scale.z = edge_m;
  marker->color.r = marker->color.g = marker->color.b = marker->color.a = 1.0f;
  float z_min = 0.0f, z_max = 0.0f;
  if (!centres.empty())
  {
    const auto [lowest, highest] =
        std::minmax_element(centres.begin(), centres.end(),
                            [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a.z() < b.z(); });
    z_min = lowest->z();
    z_max = highest->z();
  }
  const float span = std::max(z_max - z_min, 1e-6f);
  marker->points.resize(centres.size());
  marker->colors.resize(centres.size());
  for (std::size_t i = 0; i < centres.size(); ++i)
  {
    marker->points[i].x = centres[i].x();
    marker->points[i].y = centres[i].y();
    marker->points[i].z = centres[i].z();
    // Blue over green to red: heights read at a glance, and the floor stands apart from the walls' tops.
    const float t = (centres[i].z() - z_min) / span;
    std_msgs::ColorRGBA& c = marker->colors[i];
    c.r = std::clamp(2.0f * t - 1.0f, 0.0f, 1.0f);
    c.g = 1.0f - std::abs(2.0f * t - 1.0f);
    c.b = std::clamp(1.0f - 2.0f * t, 0.0f, 1.0f);
    c.a = 1.0f;
  }
}

void toCellMarker(const nav_msgs::GridCells& cells, visualization_msgs::Marker* marker)
{
  marker->type = visualization_msgs::Marker::CUBE_LIST;
  marker->action = cells.cells.empty() ? visualization_msgs::Marker::DELETE : visualization_msgs::Marker::ADD;
  marker->pose = geometry_msgs::Pose();
  marker->pose.orientation.w = 1.0;
  marker->scale.x = cells.cell_width;
  marker->scale.y = cells.cell_height;
  marker->scale.z = 0.01;
  marker->color.r = 1.0f;
  marker->color.g = 0.5f;
  marker->color.b = 0.0f;
  marker->color.a = 1.0f;
  marker->points = cells.cells;
  marker->colors.clear();
}

}  // namespace trinocular_nbv
