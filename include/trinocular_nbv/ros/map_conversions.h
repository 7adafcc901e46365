#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <map_msgs/OccupancyGridUpdate.h>
#include <nav_msgs/GridCells.h>
#include <nav_msgs/OccupancyGrid.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/Marker.h>

#include "trinocular_nbv/RegistrationReport.h"
#include "trinocular_nbv/core/occupancy_mapper.h"

namespace trinocular_nbv
{

/**
 * @brief Checks a RegistrationReport before its pose places a local map: header frame equal to map_frame,
 * a finite pose with a unit quaternion (the verdict and reason are not checked).
 * @return empty when usable, else the reason
 */
std::string validateRegistrationReport(const RegistrationReport& report, const std::string& map_frame);

/**
 * @brief The mapper's grid as a nav_msgs/OccupancyGrid: info (resolution, size, origin of cell (0, 0) with
 * identity orientation) and data (-1 unseen, 0 empty, 100 occupied, row-major from the lower-left cell).
 * The caller sets the header and info.map_load_time.
 */
void toMsg(const OccupancyMapper& mapper, nav_msgs::OccupancyGrid* msg);

/// @brief True when two grids have the same size, resolution and origin (cell indices mean the same places).
bool sameGeometry(const nav_msgs::MapMetaData& a, const nav_msgs::MapMetaData& b);

/**
 * @brief The smallest rectangle holding every cell that differs between two grids of the same geometry, as
 * a map_msgs/OccupancyGridUpdate (x, y: its lower-left cell; data: the new values, row-major).
 * @param[in] before the previously published grid
 * @param[in] after the current grid
 * @param[out] update the rectangle (width 0 when no cell changed); the caller sets the header
 * @return false when the geometries differ (the grid grew or was replaced): no update can express that,
 *         subscribers need the full grid
 */
bool changedCells(const nav_msgs::OccupancyGrid& before, const nav_msgs::OccupancyGrid& after,
                  map_msgs::OccupancyGridUpdate* update);

/**
 * @brief Cells of the mapper's grid as nav_msgs/GridCells: cell edge as width and height, cell centres at
 * z = 0 [m, map frame]. The caller sets the header.
 * @param[in] cells (ix, iy) indices, e.g. OccupancyMapper::occlusionBoundary()
 */
void toGridCells(const OccupancyMapper& mapper, const std::vector<std::pair<int, int>>& cells,
                 nav_msgs::GridCells* msg);

/// @brief A dense PointCloud2 of float32 x, y, z (point_step 12, one row); the caller sets the header.
void toPointCloud2(const std::vector<Eigen::Vector3f>& points, sensor_msgs::PointCloud2* msg);

/**
 * @brief A CUBE_LIST marker of voxel centres, each cube coloured by its height from blue (lowest) to red
 * (highest voxel); with no centres the action is DELETE (RViz warns on an empty list). The caller sets
 * header, ns and id.
 * @param[in] centres voxel centres [m]
 * @param[in] edge_m voxel edge [m]
 */
void toVoxelMarker(const std::vector<Eigen::Vector3f>& centres, double edge_m, visualization_msgs::Marker* marker);

/**
 * @brief A CUBE_LIST marker of flat orange cells (one cell edge wide, 1 cm high) at the cells' centres; with no
 * cells the action is DELETE. The caller sets header, ns and id.
 */
void toCellMarker(const nav_msgs::GridCells& cells, visualization_msgs::Marker* marker);

}  // namespace trinocular_nbv
