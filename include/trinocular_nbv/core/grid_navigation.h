#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/planning_grid.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief Settings of the grid navigator: the robot's footprint and the positioning search.
struct GridNavigatorConfig
{
  double robot_radius_m = 0.18;  ///< circular footprint, as the base cylinder of urdf/trinocular_robot.urdf [m]
  /// Extra distance kept from occupied cells beyond the footprint; it also absorbs the cell-centre
  /// discretisation (an occupied cell's face is half a cell nearer than its centre) [m]
  double clearance_m = 0.05;
  /// The footprint must lie on known-empty cells; false lets it overhang unseen cells (the centre cell must
  /// still be known-empty and the clearance from occupied cells still holds)
  bool unseen_is_obstacle = true;
  /// Positioning (not path planning) prefers positions whose cells this far around (centre to centre) are all
  /// known-empty, taking the first valid one only when there is none within max_shift_m; at most robot_radius_m +
  /// clearance_m (the default, 0) turns the preference off. The planner keeps its views this far from surfaces,
  /// known or possible (NextViewPlannerConfig::navigation) [m]
  double view_clearance_m = 0.0;
  double max_shift_m = 0.5;    ///< positioning may move a candidate by at most this distance [m]
  double shift_step_m = 0.05;  ///< spacing of the rings, and of the positions along a ring, tried by positioning [m]
  /// When the start cell is not valid, a search may leave the start through the non-occupied cells whose
  /// centres lie within this distance of the start (see GridNavigator); the default, robot_radius_m +
  /// clearance_m, frees a robot whose centre touches a wall; at most 2 * robot_radius_m [m]
  double start_escape_radius_m = 0.23;

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/// @brief Outcome of the positioning check of one candidate pose (ALGORITHM.md section 4, step 2).
struct Positioning
{
  bool accepted = false;  ///< a valid position reachable from the robot was found
  Pose2D pose;            ///< the candidate, or the shifted position with the candidate's heading [m, rad, map frame]
  double shift_m = 0.0;   ///< distance from the candidate to pose [m]
  /// Length of the simplified path from the robot to pose; infinite when rejected [m]
  double path_length_m = std::numeric_limits<double>::infinity();
  std::string rejection;  ///< "no valid position within <max_shift_m> m" or "unreachable"; empty when accepted
  /// Every cell within view_clearance_m of pose known-empty (true when the preference is off)
  bool preferred_clearance = false;
};

/**
 * @brief Where a round robot can stand and how it gets there, on a PlanningGrid.
 *
 * Valid cells. Distances are between cell centres and exact (integer cell units, no approximation). A cell
 * is valid when every cell whose centre lies within robot_radius_m of its centre is known-empty (cells
 * outside the grid count as unseen) and the nearest occupied cell is farther than robot_radius_m +
 * clearance_m. A round footprint does not depend on heading, so validity is per cell. Only the bounding box
 * of the known-empty cells can hold valid cells, so setMap() works there alone: per column the distance to
 * the nearest feature capped just beyond the radius, then per row a test of the disc's columns. The full
 * distance fields (squared Euclidean distance transform, Felzenszwalb & Huttenlocher) are computed on the
 * first distanceToNonEmptyM() or distanceToOccupiedM() call, or by setMap() when robot_radius_m +
 * clearance_m spans more than 32 cells.
 *
 * Searches run over the 8-connected valid cells with octile costs (a cell edge straight, sqrt(2) edges
 * diagonally) and no corner cutting (a diagonal step needs both cells beside it traversable). setRobot()'s
 * Dijkstra pass uses buckets of half a cell edge (Dial), which settles cells in an order that cannot change
 * their lengths: the same, to the bit, as a priority queue; its path tree, ties broken by (length, cell index)
 * as a priority queue settles them, follows from the lengths. Only the bounding box of the traversable cells
 * is searched.
 *
 * Start rule. Right after a scan the robot's own footprint is partly unseen (the sensor does not see the
 * floor under the base), and odometry may put it near a wall, so its start cell is often not valid. When it
 * is not, searches from that start (and only those) also use, near the start:
 *  - the start footprint: unseen cells whose centres lie within robot_radius_m of the start position count
 *    as known-empty (the robot stands on them); cells thereby valid are valid positions for this start;
 *  - escape cells: cells that are not occupied (unseen allowed) with centres within start_escape_radius_m
 *    of the start position, and the start cell itself, are traversable but are not valid positions.
 * So the robot may drive off its own footprint and back away from a wall, but never through an occupied
 * cell, and it never counts on unseen space beyond its footprint. A valid start changes nothing.
 *
 * Paths are cell paths turned into polylines (start position, cell centres, goal position) and simplified
 * by greedy line of sight: a segment is kept only if every cell it touches (both cells where it passes
 * exactly through a corner) is traversable, so the simplified path never crosses a non-traversable cell.
 * A segment is first proven clear from boxes of traversable cells around it (a summed-area table), and
 * walked cell by cell only when that fails. What the simplification keeps up to a cell depends on the path
 * up to it alone, so checkPositioning() remembers it for the cells of the robot's path tree: the paths to
 * many candidates share their beginnings.
 *
 * Use: setMap() once per map (validity), setRobot() once per robot pose (one Dijkstra pass to every cell
 * reachable), then any number of checkPositioning() and planPath() queries; a planPath() from the robot's
 * position reuses setRobot()'s cells.
 *
 * Thread-compatible: const methods may run concurrently (checkPositioning() fills its memory of the paths
 * under a lock); setMap() and setRobot() need exclusive access. Copies share that memory and the distance
 * fields, which depend on the map and the robot position alone; setRobot() reuses the memory of the paths when no
 * copy shares it.
 */
class GridNavigator
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit GridNavigator(const GridNavigatorConfig& config = GridNavigatorConfig());

  /**
   * @brief Takes a new map: computes the valid cells; forgets the robot.
   * @param[in] grid the map (copied)
   * @throws std::invalid_argument when values.size() != width * height, a side is negative or above 32767
   * cells, or the resolution is not positive and finite
   */
  void setMap(const PlanningGrid& grid);

  /**
   * @brief Sets the robot position and computes the path length from it to every cell (one Dijkstra pass).
   * @param[in] position_m robot position [m, map frame]
   * @return false (nothing reachable) when the position lies outside the grid or is not finite
   */
  bool setRobot(const Eigen::Vector2d& position_m);

  /// @brief True when cell (ix, iy) is a valid robot position; false outside the grid.
  bool validCell(int ix, int iy) const;
  /// @brief True when the cell containing (x, y) is valid [m, map frame].
  bool validAt(double x_m, double y_m) const;
  /// @brief Distance from the centre of cell (ix, iy) inside the grid to the nearest non-empty cell centre
  /// (occupied, unseen or outside the grid) [m]; 0 for a non-empty cell. The first call on a map computes
  /// both distance fields over the whole grid.
  double distanceToNonEmptyM(int ix, int iy) const;
  /// @brief Distance from the centre of cell (ix, iy) inside the grid to the nearest occupied cell centre
  /// [m]; infinite when the map has no occupied cell.
  double distanceToOccupiedM(int ix, int iy) const;
  /// @brief Octile length of the shortest cell path from the robot's cell to cell (ix, iy) [m]; infinite
  /// when unreachable, outside the grid or before setRobot(). Up to 8 % above the simplified path's length.
  double gridPathLengthM(int ix, int iy) const;

  /**
   * @brief The positioning check: keeps the candidate when its cell is valid (for the robot's start, see the
   * start rule) and reachable from the robot,
   * else tries positions on rings of radius shift_step_m, 2 * shift_step_m, ... up to max_shift_m, each
   * ring sampled every shift_step_m of arc starting behind the candidate (heading + pi) and alternating
   * sides towards the front, and keeps the first valid, reachable one. Stepping back first keeps what
   * the candidate looks at in view. With a view_clearance_m, the first position with only known-empty cells that
   * far around wins, else the first valid one.
   * @param[in] candidate the candidate pose [m, rad, map frame]
   * @throws std::logic_error before setRobot() has succeeded on the current map
   */
  Positioning checkPositioning(const Pose2D& candidate) const;

  /**
   * @brief Plans a path by A* (same cells and start rule as setRobot()), simplified by line of sight.
   * @param[in] start_m start position [m, map frame]
   * @param[in] goal_m goal position; its cell must be valid (for this start) [m, map frame]
   * @param[out] waypoints_m the polyline, start_m first and goal_m last [m, map frame]
   * @param[out] length_m its length [m]
   * @param[out] error the reason on failure (may be null)
   * @return true when a path was found; the outputs are left unchanged otherwise
   */
  bool planPath(const Eigen::Vector2d& start_m, const Eigen::Vector2d& goal_m,
                std::vector<Eigen::Vector2d>* waypoints_m, double* length_m, std::string* error) const;

  const GridNavigatorConfig& config() const { return config_; }
  const PlanningGrid& grid() const { return grid_; }

private:
  /// A rectangle of cells, stored row-major; empty when width or height is 0.
  struct CellWindow
  {
    int x0 = 0;  ///< lower-left cell
    int y0 = 0;
    int width = 0;   ///< [cells]
    int height = 0;  ///< [cells]

    bool contains(int ix, int iy) const { return ix >= x0 && iy >= y0 && ix < x0 + width && iy < y0 + height; }
    std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy - y0) * width + (ix - x0); }
  };

  /// The cells the start rule adds for searches from one start, in a window around it.
  struct StartZone
  {
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
    int ix = 0;  ///< start cell
    int iy = 0;
    int x0 = 0;  ///< window lower-left cell
    int y0 = 0;
    int size = 0;                ///< window side [cells]; 0 when the start cell is valid
    std::vector<uint8_t> cells;  ///< kTraversable / kStandable flags, row-major over the window
  };

  /// What the searches from one start may use: the valid cells with its start zone merged in, over a window
  /// with a border of non-traversable cells around every traversable one (neighbours need no bounds check).
  struct SearchSpace
  {
    StartZone zone;
    CellWindow window;           ///< may reach one cell beyond the grid
    std::vector<uint8_t> cells;  ///< kTraversable / kStandable flags
    /// Summed-area table of the non-traversable cells modulo 2^16, (width + 1) x (height + 1)
    std::vector<uint16_t> blocked_sum;
    int32_t start = -1;  ///< window index of the start cell; -1 when it lies outside the grid
  };

  /// Exact squared distances in cells^2 (kFar: no such cell), computed at most once per map.
  struct DistanceFields
  {
    std::once_flag computed;
    std::vector<int32_t> d2_non_empty;  ///< to the nearest non-empty cell
    std::vector<int32_t> d2_occupied;   ///< to the nearest occupied cell
  };

  /// For the cells on the robot's paths, the last point the greedy string pulling of tracePath() keeps before
  /// the cell: it depends on the path up to the cell only, so the paths to all candidates share it. Filled in as
  /// checkPositioning() meets new cells, under the lock.
  struct PathMemo
  {
    std::mutex mutex;
    std::vector<uint64_t> known;        ///< bit set where anchor is filled in, over robot_space_.window
    std::unique_ptr<int32_t[]> anchor;  ///< the point kept last: a window index, -1 for the robot's position
    std::size_t anchor_size = 0;        ///< entries anchor holds, kept for the next robot pose
  };

  const DistanceFields& distanceFields() const;
  /// No occupied cell centre within robot_radius_m + clearance_m of the centre of cell (ix, iy).
  bool clearOfOccupied(int ix, int iy) const;
  /// Valid cell (ix, iy) has only known-empty cells within view_clearance_m (true when that is off).
  bool preferredClear(int ix, int iy) const;
  StartZone makeStartZone(const Eigen::Vector2d& position_m) const;
  void makeSearchSpace(const Eigen::Vector2d& start_m, SearchSpace* space) const;
  /// A valid position for searches from this start: valid, or valid thanks to the start footprint.
  bool standable(int ix, int iy, const SearchSpace& space) const;
  /// Octile path length from the start to every cell of the space [m]; infinite where unreachable.
  static void dijkstra(double resolution_m, const SearchSpace& space, std::vector<double>* cost_m);
  /// A* from the space's start to goal (window indices), stopping there.
  static void aStar(double resolution_m, const SearchSpace& space, int32_t goal, std::vector<double>* cost_m,
                    std::vector<int32_t>* parent);
  /// The previous cell on the robot's shortest path to cell i (window indices); -1 at the start.
  int32_t robotParent(int32_t i) const;
  /// True when every cell the segment touches is traversable (the exact cell walk).
  bool segmentClear(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m, const SearchSpace& space) const;
  /// segmentClear(), first trying to prove it from traversable boxes around parts of the segment.
  bool segmentClearFast(const Eigen::Vector2d& a_m, const Eigen::Vector2d& b_m, const SearchSpace& space) const;
  /// tracePath()'s length along the robot's path to goal (a window index), without the polyline.
  double robotPathLength(int32_t goal, const Eigen::Vector2d& goal_m) const;
  /// The simplified polyline from the start along cells (window indices, goal side first) to goal_m.
  double tracePath(const SearchSpace& space, const std::vector<int32_t>& cells, const Eigen::Vector2d& goal_m,
                   std::vector<Eigen::Vector2d>* waypoints_m) const;

  GridNavigatorConfig config_;
  PlanningGrid grid_;
  CellWindow flag_window_;      ///< bounding box of the known-empty cells: no cell outside it is valid
  std::vector<uint8_t> flags_;  ///< kValid / kClearOfOccupied over flag_window_
  bool view_clearance_ = false;  ///< view_clearance_m exceeds robot_radius_m + clearance_m
  /// The view clearance disc, as clearance_half_heights_ (of any width)
  std::vector<int> view_clearance_half_heights_;
  CellWindow column_window_;  ///< valid_box_ and the view clearance around it, inside the grid; empty when off
  /// Per column of column_window_, the non-empty cells below each of its height + 1 row boundaries, modulo 2^16
  /// (a run's count is a difference of two)
  std::vector<uint16_t> non_empty_below_;
  CellWindow valid_box_;        ///< bounding box of the valid cells
  /// The disc of robot_radius_m + clearance_m: per |dx| = 0, 1, ... the largest |dy| within it [cells]; empty
  /// when it spans more than 32 cells (the distance fields decide then)
  std::vector<int> clearance_half_heights_;
  std::shared_ptr<DistanceFields> fields_;  ///< of grid_, shared by copies (it only ever holds this map's fields)
  bool has_robot_ = false;
  SearchSpace robot_space_;
  std::vector<double> robot_cost_m_;       ///< octile path length from the robot over robot_space_.window [m]
  std::shared_ptr<PathMemo> robot_paths_;  ///< of the robot's paths, shared by copies like fields_
};

/**
 * @brief The way out after the base touched something: the heading from the centre of the nearest cell that is not
 * known-empty (occupied or unseen, so an obstacle the map has not seen counts) within search_m of position_m to
 * position_m [rad, map frame]; none when there is none, or position_m lies on that centre. Cells outside the grid
 * count as unseen. Nearest occupied cells alone could send the base back into an unseen face it had just touched.
 */
std::optional<double> headingAwayFromObstacle(const PlanningGrid& grid, const Eigen::Vector2d& position_m,
                                              double search_m);

}  // namespace trinocular_nbv
