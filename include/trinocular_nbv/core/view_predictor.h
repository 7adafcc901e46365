#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "trinocular_nbv/core/planning_grid.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief Settings of the sensor data prediction (ALGORITHM.md section 4, step 3).
struct ViewPredictorConfig
{
  double max_range_m = 3.0;  ///< farthest visible cell centre, the mapper's max_range_m [m]
  double min_range_m = 0.0;  ///< nearer cells are not counted (they still block) [m]
  double fov_rad = 0.8727;   ///< horizontal field of the cameras, 50 deg [rad]
  /// The head pans the field by +-this (the pan joint's limit); with the defaults the wedge is
  /// 2 * 2.7 + 0.8727 = 6.273 rad, 0.6 deg short of a full circle [rad]
  double pan_half_range_rad = 2.7;
  /// A prediction cell is coarsening x coarsening map cells: it blocks if any of them is occupied and
  /// weighs the number of them in U. Off by default: factor 2 is about twice as fast, but thickened walls,
  /// closed gaps and whole-block counting put A_k a median 4 to 11 % off on the test and benchmark maps, a
  /// tenth of the views by a fifth to a third. Meant for long ranges: the cost grows with the visible area in
  /// prediction cells [map cells]
  int coarsening = 1;

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/**
 * @brief A PlanningGrid prepared for prediction by ViewPredictor::prepare(): one byte per prediction cell, with a
 * margin of unseen cells around the grid so most predictions need no bounds
 * checks, and tables of the tiles that matter to a sweep. Rebuild it
 * whenever the grid changes; use it only with the predictor that made it.
 */
struct PredictionGrid
{
  int coarsening = 1;       ///< map cells per prediction cell edge
  double cell_m = 0.05;     ///< prediction cell edge [m]
  double origin_x_m = 0.0;  ///< x of the lower-left corner of map cell (0, 0) [m, map frame]
  double origin_y_m = 0.0;  ///< y of the lower-left corner of map cell (0, 0) [m, map frame]
  int margin = 0;           ///< unseen prediction cells added on each side
  int width = 0;            ///< prediction cells along x, margins included
  int height = 0;           ///< prediction cells along y, margins included
  /// Row-major, (margin, margin) is the cell holding map cell (0, 0): bit 7 set when blocking, bits 0..6 the
  /// number of its map cells that are unseen (outside the grid included) or on the occlusion boundary
  std::vector<uint8_t> cells;
  int tile = 4;          ///< edge of the tiles of weighted_tiles [prediction cells]
  int tile_columns = 0;  ///< tiles along x, the last one possibly partly off the cells
  int tile_rows = 0;     ///< tiles along y
  /// Summed-area table of the tiles holding a cell of nonzero weight, (tile_columns + 1) x (tile_rows + 1), entry
  /// (tx, ty) counting the tiles below ty and left of tx: a sweep drops light whose remaining reach has no weight
  std::vector<uint32_t> weighted_tiles;
  /// The same for the tiles holding a blocking or weighted cell: a sweep starts beyond the clear square around the
  /// sensor
  std::vector<uint32_t> marked_tiles;
};

/**
 * @brief Predicts which map cells a candidate view would see and counts A_k = |U intersect V_k|, U the
 * unseen and occlusion-boundary cells (ALGORITHM.md section 4, step 3).
 *
 * Sensor model. From the candidate (x, y, phi) the sensor sees the cells whose centres lie within
 * [min_range_m, max_range_m] and within phi +- (fov_rad / 2 + pan_half_range_rad) (a full circle when that
 * reaches pi). A cell is visible when the straight line from the sensor to its centre crosses no occupied
 * cell before it: an occupied cell is itself visible and hides what lies behind it. Unseen cells do not
 * block, since they may well be free; the prediction is optimistic there, as a view into unexplored space
 * should be. Cells outside the grid are unseen. The cell holding the sensor is never blocking.
 *
 * Method: shadow casting, exact and from the true sensor position. Each of the eight octants around the sensor is
 * swept column by column away from it (a column: the cells at one distance along the octant's main axis), carrying
 * the directions still lit as intervals of slopes (at most 1, so a line enters a column inside the cell it leads
 * to). A cell of the column is visible when the slope of its centre lies in a lit interval; every blocking cell the
 * lit rays cross removes the slopes of its square (corner to corner) before the next column. So a cell is visible if
 * and only if the open segment to its centre misses every blocking square, up to rounding and to lines through an
 * exact corner (the tests check this against a sampling oracle). The sweep reads only lit cells and the blocking
 * cells that bound them, and leaves an octant as soon as it is dark; each cell is counted once. Its cost grows with
 * the visible area and the number of shadow edges, not with the grid. What cannot change A_k is skipped, exactly:
 * the columns within the square around the sensor that holds no blocking or weighted cell (found per octant in the
 * prepared grid's table of 4 x 4 tiles), and light whose remaining reach holds no weight (its box in the table of
 * weighted tiles, checked every 16 columns); visibleCells() lists every cell and skips nothing. On the maps of
 * bench/planning_bench.cpp at the defaults (3 m, 0.05 m cells), one core: about 11 us per candidate on explored maps
 * (16 without the skipping), 15 on an unknown one, whatever the grid's size; the near-full default wedge costs about
 * 10 % more than a full circle. A visibility tree (each cell visible when its parent
 * towards the sensor is) was tried and dropped: paths through cell centres drift from the true line, and near
 * occluders fan that error out over whole wedges.
 *
 * Thread-safe: immutable after construction.
 */
class ViewPredictor
{
public:
  /**
   * @param[in] config the sensor model
   * @param[in] resolution_m edge of the map cells predicted on [m]
   * @throws std::invalid_argument when the config is invalid, resolution_m is not positive, or the range
   * exceeds 1000 prediction cells (the margin of a PredictionGrid: raise coarsening)
   */
  ViewPredictor(const ViewPredictorConfig& config, double resolution_m);

  /**
   * @brief Classifies the cells of a grid once for any number of predictions on it (O(grid cells)).
   * @param[in] grid the map; its resolution must be the predictor's
   * @throws std::invalid_argument on a resolution mismatch or a values size other than width * height
   */
  PredictionGrid prepare(const PlanningGrid& grid) const;

  /**
   * @brief As prepare(grid), into prepared, reusing its memory: a caller preparing a grid per decision spares the
   * fresh pages' faults.
   * @param[in] grid the map; its resolution must be the predictor's
   * @param[out] prepared replaced (left unspecified when this throws)
   * @throws std::invalid_argument as prepare(grid)
   */
  void prepare(const PlanningGrid& grid, PredictionGrid* prepared) const;

  /**
   * @brief A_k for a sensor at sensor_pose: the number of visible map cells that are unseen (outside the
   * grid included) or on the occlusion boundary.
   * @param[in] grid made by this predictor's prepare()
   * @param[in] sensor_pose sensor position and heading phi [m, rad, map frame]
   * @throws std::invalid_argument when the pose is not finite or absurdly far (1e8 prediction cells) from the
   * grid, or the grid was prepared by another configuration
   */
  double gain(const PredictionGrid& grid, const Pose2D& sensor_pose) const;

  /// @brief As gain(prepare(grid), sensor_pose): prepares the whole grid on every call, so for many
  /// candidates on one grid call prepare() once.
  double gain(const PlanningGrid& grid, const Pose2D& sensor_pose) const;

  /**
   * @brief The map cells predicted visible (V_k), each once: with coarsening, every map cell of each visible
   * prediction cell. gain() is the number of them in U.
   * @param[in] grid made by this predictor's prepare()
   * @param[in] sensor_pose sensor position and heading phi [m, rad, map frame]
   * @param[out] cells (ix, iy) map cell indices, replaced; they may lie outside the grid
   * @throws std::invalid_argument as gain()
   */
  void visibleCells(const PredictionGrid& grid, const Pose2D& sensor_pose,
                    std::vector<std::pair<int, int>>* cells) const;

  const ViewPredictorConfig& config() const { return config_; }
  double resolution_m() const { return resolution_m_; }  ///< map cell edge [m]

private:
  struct Query;

  Query query(const PredictionGrid& grid, const Pose2D& sensor_pose) const;
  /// The weight of the visible cells; with kList, list gets their offsets from the sensor's cell.
  template <bool kList>
  uint64_t sweep(const PredictionGrid& grid, const Query& q, std::vector<std::pair<int, int>>* list) const;

  ViewPredictorConfig config_;
  double resolution_m_;
  double cell_m_;       // prediction cell edge
  double range_cells_;  // max_range_m in prediction cells
  int margin_;          // PredictionGrid::margin
  bool full_circle_;
};

}  // namespace trinocular_nbv
