// The validators at the package's inputs on messages built from arbitrary bytes: images (validateImage,
// toGrey), point clouds (validateCloud, fromMsg), local maps (validateLocalMap, fromMsg) and occupancy grids
// with their updates (fromMsg, applyUpdate). The header fields (sizes, steps, offsets, counts) are taken
// as given and the data is whatever bytes follow, so sizes disagree with the data as a malformed or hostile
// publisher's would. What a validator accepts must convert without reading out of bounds (the sanitizers
// watch) into what the message says.
#include <cmath>
#include <string>
#include <vector>

#include <map_msgs/OccupancyGridUpdate.h>
#include <nav_msgs/OccupancyGrid.h>
#include <opencv2/core.hpp>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>

#include "fuzz_input.h"
#include "trinocular_nbv/LocalMap.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/planner_conversions.h"

namespace trinocular_nbv
{
namespace fuzz
{
namespace
{

constexpr std::size_t kMaxPoints = 1 << 16;
constexpr std::size_t kMaxCells = 1 << 20;
constexpr std::size_t kMaxData = 1 << 20;

const char* const kEncodings[] = { "mono8", "mono16", "bgr8", "rgb8", "8UC1", "bgra8", "", "16UC1" };
const char* const kFieldNames[] = { "x", "y", "z", "intensity", "stripe", "rgb", "", "x" };

void checkImage(FuzzInput* in)
{
  sensor_msgs::Image msg;
  msg.height = in->take<uint32_t>() % 4096;
  msg.width = in->take<uint32_t>();
  msg.step = in->take<uint32_t>();
  msg.encoding = in->pick(kEncodings);
  msg.is_bigendian = in->take<uint8_t>() & 1;
  msg.data = in->bytes(kMaxData);
  if (!validateImage(msg).empty())
    return;
  cv::Mat grey;
  toGrey(msg, &grey);
  require(grey.rows == static_cast<int>(msg.height) && grey.cols == static_cast<int>(msg.width));
  cv::Scalar sum = cv::sum(grey);  // reads every pixel
  require(std::isfinite(sum[0]));
}

void fillCloud(FuzzInput* in, sensor_msgs::PointCloud2* msg)
{
  msg->height = in->take<uint32_t>() % 64;
  msg->width = in->take<uint32_t>();
  const int fields = in->take<uint8_t>() % 8;
  for (int k = 0; k < fields; ++k)
  {
    sensor_msgs::PointField field;
    field.name = in->pick(kFieldNames);
    field.offset = in->take<uint32_t>() % 64;
    field.datatype = in->take<uint8_t>() % 10;
    field.count = in->take<uint8_t>() % 3;
    msg->fields.push_back(field);
  }
  msg->is_bigendian = in->take<uint8_t>() & 1;
  msg->point_step = in->take<uint32_t>();
  msg->row_step = in->take<uint32_t>();
  msg->is_dense = in->take<uint8_t>() & 1;
  msg->data = in->bytes(kMaxData);
}

void checkCloud(FuzzInput* in)
{
  sensor_msgs::PointCloud2 msg;
  fillCloud(in, &msg);
  if (!validateCloud(msg, kMaxPoints).empty())
    return;
  pcl::PointCloud<StripePointXYZ> cloud;
  fromMsg(msg, &cloud);
  require(cloud.size() == static_cast<std::size_t>(msg.width) * msg.height);
}

void checkLocalMap(FuzzInput* in)
{
  LocalMap msg;
  fillCloud(in, &msg.cloud);
  const int views = in->take<uint8_t>() % 6;
  for (int k = 0; k < views; ++k)
  {
    msg.view_offsets.push_back(in->take<uint32_t>());
    geometry_msgs::Point origin;
    origin.x = in->take<double>();
    origin.y = in->take<double>();
    origin.z = in->take<double>();
    msg.view_origins.push_back(origin);
  }
  const bool one_origin_short = in->take<uint8_t>() & 1;
  if (one_origin_short && !msg.view_origins.empty())
    msg.view_origins.pop_back();
  msg.pose.position.x = in->take<double>();
  msg.pose.orientation.w = in->take<uint8_t>() & 1 ? 1.0 : in->take<double>();
  if (!validateLocalMap(msg, kMaxPoints).empty())
    return;
  std::vector<MapFrame> frames;
  std::size_t non_finite = 0;
  fromMsg(msg, &frames, &non_finite);
  require(frames.size() == msg.view_offsets.size());
  std::size_t points = non_finite;
  for (const MapFrame& frame : frames)
    points += frame.points_map.size();
  require(points == static_cast<std::size_t>(msg.cloud.width) * msg.cloud.height);
}

void checkGrid(FuzzInput* in)
{
  nav_msgs::OccupancyGrid msg;
  msg.info.resolution = in->take<float>();
  msg.info.width = in->take<uint32_t>();
  msg.info.height = in->take<uint32_t>();
  msg.info.origin.position.x = in->take<double>();
  msg.info.origin.orientation.w = in->take<uint8_t>() & 1 ? 1.0 : in->take<double>();
  const std::vector<uint8_t> data = in->bytes(kMaxCells + 1);
  msg.data.assign(data.begin(), data.end());
  PlanningGrid grid;
  if (!fromMsg(msg, kMaxCells, &grid).empty())
    return;
  require(grid.values.size() == static_cast<std::size_t>(grid.width) * grid.height);

  map_msgs::OccupancyGridUpdate update;
  update.x = in->take<int32_t>();
  update.y = in->take<int32_t>();
  update.width = in->take<uint32_t>();
  update.height = in->take<uint32_t>();
  const std::vector<uint8_t> patch = in->bytes(kMaxCells);
  update.data.assign(patch.begin(), patch.end());
  const std::vector<int8_t> before = grid.values;
  if (!applyUpdate(update, &grid).empty())
    require(grid.values == before);  // a refused patch leaves the grid unchanged
  require(grid.values.size() == before.size());
}

}  // namespace
}  // namespace fuzz
}  // namespace trinocular_nbv

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
  using namespace trinocular_nbv::fuzz;
  FuzzInput in(data, size);
  switch (in.take<uint8_t>() % 4)
  {
    case 0:
      checkImage(&in);
      break;
    case 1:
      checkCloud(&in);
      break;
    case 2:
      checkLocalMap(&in);
      break;
    default:
      checkGrid(&in);
      break;
  }
  return 0;
}
