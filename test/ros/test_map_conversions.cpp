#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "trinocular_nbv/ros/map_conversions.h"
#include "trinocular_nbv/ros/planner_conversions.h"

namespace trinocular_nbv
{
namespace
{
OccupancyMapper smallMapper()
{
  OccupancyMapperConfig config;
  config.resolution_m = 0.1;
  config.initial_half_extent_m = 1.0;
  return OccupancyMapper(config);
}
}  // namespace

TEST(MapConversions, RegistrationReportValidation)
{
  RegistrationReport report;
  report.header.frame_id = "map";
  report.pose.pose.position.x = 3.0;
  report.pose.pose.orientation.z = std::sin(0.4);
  report.pose.pose.orientation.w = std::cos(0.4);
  EXPECT_EQ(validateRegistrationReport(report, "map"), "");

  RegistrationReport bad = report;
  bad.header.frame_id = "odom";
  EXPECT_NE(validateRegistrationReport(bad, "map").find("frame 'odom'"), std::string::npos);
  bad = report;
  bad.pose.pose.position.y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validateRegistrationReport(bad, "map"), "pose is not finite");
  bad = report;
  bad.pose.pose.orientation.x = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validateRegistrationReport(bad, "map"), "pose is not finite");
  bad = report;
  bad.pose.pose.orientation.w = 0.0;
  bad.pose.pose.orientation.z = 0.5;
  EXPECT_NE(validateRegistrationReport(bad, "map").find("unit quaternion"), std::string::npos);
  // A rejected report is still a valid report: the nodelet logs its reason.
  bad = report;
  bad.accepted = false;
  bad.reason = "too few matches";
  EXPECT_EQ(validateRegistrationReport(bad, "map"), "");
}

TEST(MapConversions, GridCarriesGeometryAndStates)
{
  OccupancyMapper mapper = smallMapper();
  mapper.setState(3, 4, CellState::kEmpty);
  mapper.setState(5, 2, CellState::kOccupied);
  nav_msgs::OccupancyGrid msg;
  toMsg(mapper, &msg);
  EXPECT_EQ(msg.info.width, static_cast<std::uint32_t>(mapper.width()));
  EXPECT_EQ(msg.info.height, static_cast<std::uint32_t>(mapper.height()));
  EXPECT_NEAR(msg.info.resolution, 0.1, 1e-6);
  EXPECT_DOUBLE_EQ(msg.info.origin.position.x, mapper.origin_x());
  EXPECT_DOUBLE_EQ(msg.info.origin.position.y, mapper.origin_y());
  EXPECT_DOUBLE_EQ(msg.info.origin.orientation.w, 1.0);
  ASSERT_EQ(msg.data.size(), static_cast<std::size_t>(mapper.width() * mapper.height()));
  EXPECT_EQ(msg.data[4 * mapper.width() + 3], 0);
  EXPECT_EQ(msg.data[2 * mapper.width() + 5], 100);
  EXPECT_EQ(msg.data[0], -1);
  int unseen = 0;
  for (const int8_t v : msg.data)
    unseen += v == -1;
  EXPECT_EQ(unseen, mapper.width() * mapper.height() - 2);
}

TEST(MapConversions, ChangedCellsIsTheBoundingBoxOfTheChanges)
{
  OccupancyMapper mapper = smallMapper();
  nav_msgs::OccupancyGrid before, after;
  toMsg(mapper, &before);
  mapper.setState(2, 7, CellState::kOccupied);
  mapper.setState(6, 3, CellState::kEmpty);
  toMsg(mapper, &after);
  map_msgs::OccupancyGridUpdate update;
  ASSERT_TRUE(changedCells(before, after, &update));
  EXPECT_EQ(update.x, 2);
  EXPECT_EQ(update.y, 3);
  EXPECT_EQ(update.width, 5u);
  EXPECT_EQ(update.height, 5u);
  ASSERT_EQ(update.data.size(), 25u);
  // Row-major from the lower-left cell of the rectangle.
  EXPECT_EQ(update.data[(7 - 3) * 5 + (2 - 2)], 100);
  EXPECT_EQ(update.data[(3 - 3) * 5 + (6 - 2)], 0);
  EXPECT_EQ(update.data[0], -1);
  // Applying the update to the old grid gives the new one.
  for (std::uint32_t r = 0; r < update.height; ++r)
    for (std::uint32_t c = 0; c < update.width; ++c)
      before.data[(update.y + r) * before.info.width + update.x + c] = update.data[r * update.width + c];
  EXPECT_EQ(before.data, after.data);
}

TEST(MapConversions, NoChangeGivesAnEmptyUpdate)
{
  OccupancyMapper mapper = smallMapper();
  mapper.setState(1, 1, CellState::kEmpty);
  nav_msgs::OccupancyGrid grid;
  toMsg(mapper, &grid);
  map_msgs::OccupancyGridUpdate update;
  ASSERT_TRUE(changedCells(grid, grid, &update));
  EXPECT_EQ(update.width, 0u);
  EXPECT_EQ(update.height, 0u);
  EXPECT_TRUE(update.data.empty());
}

TEST(MapConversions, AGrownGridHasNoUpdate)
{
  OccupancyMapper mapper = smallMapper();
  nav_msgs::OccupancyGrid before, after;
  toMsg(mapper, &before);
  MapFrame far;
  far.sensor_origin_map = Eigen::Vector3d(3.0, 0.0, 0.9);
  far.points_map.emplace_back(3.5f, 0.0f, 1.0f);
  ASSERT_EQ(mapper.insert({far}), 1u);
  toMsg(mapper, &after);
  ASSERT_GT(after.info.width, before.info.width);
  EXPECT_FALSE(sameGeometry(before.info, after.info));
  map_msgs::OccupancyGridUpdate update;
  EXPECT_FALSE(changedCells(before, after, &update));
}

TEST(MapConversions, GridCellsAreCellCentres)
{
  OccupancyMapper mapper = smallMapper();
  nav_msgs::GridCells msg;
  toGridCells(mapper, {{0, 0}, {4, 9}}, &msg);
  EXPECT_NEAR(msg.cell_width, 0.1, 1e-6);
  EXPECT_NEAR(msg.cell_height, 0.1, 1e-6);
  ASSERT_EQ(msg.cells.size(), 2u);
  EXPECT_NEAR(msg.cells[0].x, mapper.origin_x() + 0.05, 1e-6);
  EXPECT_NEAR(msg.cells[0].y, mapper.origin_y() + 0.05, 1e-6);
  EXPECT_NEAR(msg.cells[1].x, mapper.origin_x() + 0.45, 1e-6);
  EXPECT_NEAR(msg.cells[1].y, mapper.origin_y() + 0.95, 1e-6);
  EXPECT_EQ(msg.cells[1].z, 0.0);
  int ix, iy;
  mapper.cellOf(msg.cells[1].x, msg.cells[1].y, &ix, &iy);
  EXPECT_EQ(ix, 4);
  EXPECT_EQ(iy, 9);
}

TEST(MapConversions, PointCloudHoldsThePoints)
{
  const std::vector<Eigen::Vector3f> points = {{1.0f, 2.0f, 3.0f}, {-0.5f, 0.25f, 1e3f}};
  sensor_msgs::PointCloud2 msg;
  toPointCloud2(points, &msg);
  EXPECT_EQ(msg.width, 2u);
  EXPECT_EQ(msg.height, 1u);
  EXPECT_EQ(msg.point_step, 12u);
  EXPECT_EQ(msg.row_step, 24u);
  ASSERT_EQ(msg.fields.size(), 3u);
  EXPECT_EQ(msg.fields[2].name, "z");
  EXPECT_EQ(msg.fields[2].offset, 8u);
  EXPECT_EQ(msg.fields[2].datatype, sensor_msgs::PointField::FLOAT32);
  ASSERT_EQ(msg.data.size(), 24u);
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    Eigen::Vector3f back;
    std::memcpy(back.data(), &msg.data[12 * i], 12);
    EXPECT_EQ(back, points[i]);
  }
  toPointCloud2({}, &msg);
  EXPECT_EQ(msg.width, 0u);
  EXPECT_TRUE(msg.data.empty());
}

TEST(MapConversions, VoxelMarkerIsColouredByHeight)
{
  const std::vector<Eigen::Vector3f> centres = {{0.0f, 0.0f, 0.025f}, {0.0f, 0.0f, 1.025f}, {1.0f, 0.0f, 2.025f}};
  visualization_msgs::Marker marker;
  toVoxelMarker(centres, 0.05, &marker);
  EXPECT_EQ(marker.type, visualization_msgs::Marker::CUBE_LIST);
  EXPECT_EQ(marker.action, visualization_msgs::Marker::ADD);
  EXPECT_DOUBLE_EQ(marker.scale.x, 0.05);
  EXPECT_DOUBLE_EQ(marker.scale.z, 0.05);
  ASSERT_EQ(marker.points.size(), 3u);
  ASSERT_EQ(marker.colors.size(), 3u);
  EXPECT_NEAR(marker.points[2].x, 1.0, 1e-6);
  EXPECT_NEAR(marker.points[2].z, 2.025, 1e-6);
  EXPECT_FLOAT_EQ(marker.colors[0].b, 1.0f);  // lowest: blue
  EXPECT_FLOAT_EQ(marker.colors[0].r, 0.0f);
  EXPECT_FLOAT_EQ(marker.colors[1].g, 1.0f);  // middle: green
  EXPECT_FLOAT_EQ(marker.colors[2].r, 1.0f);  // highest: red
  EXPECT_FLOAT_EQ(marker.colors[2].b, 0.0f);
  for (const auto& c : marker.colors)
    EXPECT_FLOAT_EQ(c.a, 1.0f);

  toVoxelMarker({}, 0.05, &marker);
  EXPECT_EQ(marker.action, visualization_msgs::Marker::DELETE);
  EXPECT_TRUE(marker.points.empty());
}

TEST(MapConversions, CellMarkerHasOneFlatCubePerCell)
{
  nav_msgs::GridCells cells;
  cells.cell_width = cells.cell_height = 0.05f;
  cells.cells.resize(4);
  cells.cells[3].x = 1.5;
  visualization_msgs::Marker marker;
  toCellMarker(cells, &marker);
  EXPECT_EQ(marker.type, visualization_msgs::Marker::CUBE_LIST);
  EXPECT_EQ(marker.action, visualization_msgs::Marker::ADD);
  EXPECT_NEAR(marker.scale.x, 0.05, 1e-6);
  EXPECT_NEAR(marker.scale.y, 0.05, 1e-6);
  EXPECT_LT(marker.scale.z, 0.05);
  ASSERT_EQ(marker.points.size(), 4u);
  EXPECT_DOUBLE_EQ(marker.points[3].x, 1.5);
  EXPECT_GT(marker.color.a, 0.0f);

  cells.cells.clear();
  toCellMarker(cells, &marker);
  EXPECT_EQ(marker.action, visualization_msgs::Marker::DELETE);
}

TEST(PlannerConversions, AnUpdateMakesANewGridAndLeavesTheSnapshot)
{
  auto current = std::make_shared<PlanningGrid>();
  current->width = 4;
  current->height = 3;
  current->resolution_m = 0.05;
  current->values.assign(12, -1);
  const std::shared_ptr<const PlanningGrid> snapshot = current;
  map_msgs::OccupancyGridUpdate update;
  update.header.frame_id = "map";
  update.x = 1;
  update.y = 2;
  update.width = 2;
  update.height = 1;
  update.data = { 0, 100 };
  std::string error;
  const std::shared_ptr<PlanningGrid> updated = planningGridFromUpdate(snapshot, update, "map", &error);
  ASSERT_TRUE(updated) << error;
  EXPECT_EQ(updated->values[updated->index(1, 2)], 0);
  EXPECT_EQ(updated->values[updated->index(2, 2)], 100);
  EXPECT_EQ(snapshot->values[snapshot->index(1, 2)], -1) << "copy on write";

  update.header.frame_id = "odom";
  EXPECT_FALSE(planningGridFromUpdate(snapshot, update, "map", &error));
  EXPECT_TRUE(error.empty()) << "another frame's patch is not for this grid, not an error";
  EXPECT_FALSE(planningGridFromUpdate(nullptr, update, "odom", &error));
  update.header.frame_id = "map";
  update.x = 3;  // two cells from x = 3 overrun the 4-cell row
  EXPECT_FALSE(planningGridFromUpdate(snapshot, update, "map", &error));
  EXPECT_FALSE(error.empty());
}

}  // namespace trinocular_nbv
