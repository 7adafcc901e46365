#pragma once

#include <memory>
#include <string>

#include <map_msgs/OccupancyGridUpdate.h>
#include <nav_msgs/OccupancyGrid.h>
#include <visualization_msgs/MarkerArray.h>

#include "trinocular_nbv/ViewCandidateArray.h"
#include "trinocular_nbv/core/next_view_planner.h"
#include "trinocular_nbv/core/planning_grid.h"

namespace trinocular_nbv
{

/**
 * @brief Copies a map into the planner's grid after checking it: a positive finite resolution, an origin
 * without rotation, data of exactly width * height cells (in 64 bits), at most max_cells cells.
 * @return empty on success, else the reason (grid unchanged)
 */
std::string fromMsg(const nav_msgs::OccupancyGrid& msg, std::size_t max_cells, PlanningGrid* grid);

/**
 * @brief A new planning grid from a map in map_frame (fromMsg's checks, and the frame).
 * @return null with the reason in error when the map is refused
 */
std::shared_ptr<PlanningGrid> planningGridFromMsg(const nav_msgs::OccupancyGrid& msg, const std::string& map_frame,
                                                  std::size_t max_cells, std::string* error);

/**
 * @brief Writes a map_updates patch into the grid.
 * @return empty on success, else the reason (the patch does not fit the grid; grid unchanged)
 */
std::string applyUpdate(const map_msgs::OccupancyGridUpdate& update, PlanningGrid* grid);

/**
 * @brief A new planning grid: `current` with a map_updates patch in map_frame written into it. Copy on write:
 * whoever holds `current` (a running plan) keeps its snapshot unchanged.
 * @return null when there is no current grid or the patch is in another frame (error left empty: not for
 * this grid), or with the reason in error when the patch does not fit
 */
std::shared_ptr<PlanningGrid> planningGridFromUpdate(const std::shared_ptr<const PlanningGrid>& current,
                                                     const map_msgs::OccupancyGridUpdate& update,
                                                     const std::string& map_frame, std::string* error);

/// @brief One candidate as a message.
void toMsg(const CandidateView& candidate, trinocular_nbv::ViewCandidate* msg);

/// @brief A plan's candidates, choice, status and timings; the caller sets the header, strategy and weights.
void toMsg(const ViewPlan& plan, ViewCandidateArray* msg);

/**
 * @brief Markers of a plan in namespace-separated groups, preceded by a DELETEALL so nothing stale stays:
 * candidate arrows coloured by score (red low, green high; rejected grey), the chosen view larger with its
 * predicted view wedge (sensor range, fov widened by the pan range), the occlusion-boundary segments, and
 * the path. At most max_candidates arrows (the best scores first).
 */
void toMarkers(const ViewPlan& plan, const ViewPredictorConfig& sensor, const std_msgs::Header& header,
               std::size_t max_candidates, visualization_msgs::MarkerArray* markers);

}  // namespace trinocular_nbv
