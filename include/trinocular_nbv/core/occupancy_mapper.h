#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace mrpt
{
namespace maps
{
class COccupancyGridMap2D;
}  // namespace maps
}  // namespace mrpt

namespace trinocular_nbv
{

/// @brief Settings of the occupancy mapper; all lengths in the map frame.
struct OccupancyMapperConfig
{
  double resolution_m = 0.05;           ///< cell edge [m]
  double initial_half_extent_m = 5.0;   ///< the first grid spans [-h, h] x [-h, h] around the map origin [m]
  /// The grid never grows beyond [-h, h] x [-h, h]; frames whose origin is farther out are skipped, so a
  /// wild registration cannot exhaust memory (200 m: at most 8000 x 8000 cells at 0.05 m) [m]
  double max_half_extent_m = 200.0;
  double min_obstacle_height_m = 0.05;  ///< points below are floor: free space only [m]
  double max_obstacle_height_m = 2.0;   ///< points above are ignored [m]
  double max_range_m = 3.0;             ///< planar range beyond which hits give free space only up to this range [m]
  /// Points of one frame whose azimuths (seen from the sensor origin) lie within this width form one ray
  /// (one stripe plane); must be below the stripe spacing (50 deg / 31 = 1.6 deg) [rad]
  double ray_width_rad = 0.007;
  /// Neighbouring rays further apart in azimuth are not connected (a frame's edge, a missing stripe is
  /// bridged: default 3.5 deg, about two stripe spacings) [rad]
  double max_ray_gap_rad = 0.061;
  /// Neighbouring ray ends at most this far apart may be joined into one surface segment [m]
  double join_gap_m = 0.5;
  /// Joining also needs the segment to make at least this angle with the farther ray; smaller angles are
  /// depth discontinuities (an object edge in front of a wall), not one surface [rad]
  double min_join_angle_rad = 0.17;
  /// Points of a frame in a direction in which the map already holds an occupied cell centre nearer than this to
  /// the frame's sensor origin are dropped: the triangulation measures nothing nearer than its min_range_m
  /// (0.4 m), and its stripes on such a surface, matched to wrong stripe planes, give points behind it that
  /// would clear cells inside the obstacle. 0 keeps every point [m]
  double blind_range_m = 0.45;
  double hit_probability = 0.7;    ///< occupancy probability fused per occupied observation of a cell
  double miss_probability = 0.3;   ///< occupancy probability fused per free observation of a cell
  double occupied_threshold = 0.65;  ///< an observed cell is occupied at or above this occupancy probability
  double free_threshold = 0.35;      ///< an observed cell is empty at or below this occupancy probability

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/// @brief One frame of a local map: the sensor origin and the frame's points, both in the map frame.
struct MapFrame
{
  Eigen::Vector3d sensor_origin_map = Eigen::Vector3d::Zero();  ///< where the rays start [m]
  std::vector<Eigen::Vector3f> points_map;                      ///< triangulated points, floor included [m]
};

/// @brief State of one grid cell.
enum class CellState
{
  kUnseen,   ///< never observed
  kEmpty,    ///< observed free
  kOccupied  ///< observed occupied (or observed with conflicting evidence, see OccupancyMapper)
};

/**
 * @brief The 2D working map: an MRPT COccupancyGridMap2D of unseen / empty / occupied cells.
 *
 * Insertion. Every vertical stripe plane projects to one ray in the plane, so a frame samples the plane
 * in about 31 rays, 1.6 deg apart. Points of a frame are split by height: below min_obstacle_height_m
 * they are floor (free space), inside the band obstacle hits, above ignored. Seen from the sensor
 * origin, the points are grouped by azimuth into rays (ray_width_rad). Each ray ends at its nearest hit
 * within max_range_m (occupied end), else at its farthest floor point or at max_range_m (free end);
 * cells before the end are free. Farther hits of the same ray (seen over a low object) are occupied and
 * farther floor points free, each in its own cell only, so no free ray crosses a low object.
 *
 * The gaps between rays are closed by joining, not by beam widening: two neighbouring rays (at most
 * max_ray_gap_rad apart) whose ends are at most join_gap_m apart and whose connecting segment is not
 * nearly parallel to the rays (min_join_angle_rad) lie on one surface; the triangle (origin, end, end)
 * is free and, if both ends are hits, the segment is occupied. Otherwise (a depth discontinuity) the
 * sector between the rays is free up to the nearer end only, leaving the shadow unseen: that is a real
 * occlusion boundary. Joining was preferred to widening because a widened wedge overshoots oblique walls
 * (free cells behind the wall) and still leaves unseen slivers in front of the wall between the wedges.
 *
 * Fusion. Within one insert() call, a cell marked occupied by any ray is not updated as free (walls are
 * not erased by grazing rays); every marked cell then gets one Bayesian log-odds update. An observed cell
 * is occupied at or above occupied_threshold, empty at or below free_threshold and, in between
 * (conflicting evidence), occupied, so it is neither counted as free nor taken for unseen.
 *
 * The grid grows (COccupancyGridMap2D::resizeGrid, with MRPT's margin) when an origin or a point falls
 * outside it; cell indices then shift, so callers keep coordinates, not indices, across insertions.
 *
 * A convex corner between two joined rays is cut by their chord: at most a fraction of a cell at the
 * stripe spacing, never a cell deep.
 *
 * Thread-compatible: const methods may run concurrently; any non-const call needs exclusive access.
 */
class OccupancyMapper
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit OccupancyMapper(const OccupancyMapperConfig& config = OccupancyMapperConfig());
  ~OccupancyMapper();
  OccupancyMapper(const OccupancyMapper& other);
  OccupancyMapper& operator=(const OccupancyMapper& other);
  /// @brief A moved-from mapper may only be assigned to or destroyed.
  OccupancyMapper(OccupancyMapper&& other) noexcept;
  OccupancyMapper& operator=(OccupancyMapper&& other) noexcept;

  /**
   * @brief Drops the points of each frame that lie in a direction in which the map holds an occupied cell within
   * blind_range_m of the frame's sensor origin (aliased stripes, see OccupancyMapperConfig::blind_range_m).
   * Called before insert() and VoxelMapper::insert(), which take every point, so both maps judge one local map
   * by the grid as it was before it.
   * @param[in,out] local_map frames with origins and points in the map frame
   * @return points dropped
   */
  std::size_t dropBlindPoints(std::vector<MapFrame>* local_map) const;

  /**
   * @brief Inserts one registered local map (a sweep of frames), growing the grid as needed. Its blind points
   * go in like any other: drop them first (dropBlindPoints()).
   * @param[in] local_map frames with origins and points in the map frame
   * @return frames inserted; the others had a non-finite origin or one farther than
   * max_half_extent_m - max_range_m from the map origin
   */
  std::size_t insert(const std::vector<MapFrame>& local_map);

  /// @brief State of cell (ix, iy); kUnseen outside the grid.
  CellState state(int ix, int iy) const;
  /// @brief State of the cell containing (x, y) [m, map frame]; kUnseen outside the grid.
  CellState stateAt(double x_m, double y_m) const;
  /**
   * @brief Sets a cell to a definite state (static maps, map loading); kUnseen forgets the cell.
   * @param[in] ix column, in [0, width())
   * @param[in] iy row, in [0, height())
   * @param[in] state the new state
   * @throws std::out_of_range when the cell is outside the grid
   */
  void setState(int ix, int iy, CellState state);

  /**
   * @brief The occlusion boundary (ALGORITHM.md section 2): empty cells with at least one unseen
   * 4-neighbour (left, right, below, above; cells outside the grid count as unseen).
   * @return (ix, iy) pairs in row-major order
   */
  std::vector<std::pair<int, int>> occlusionBoundary() const;

  /// @brief nav_msgs/OccupancyGrid data: -1 unseen, 0 empty, 100 occupied; index iy * width() + ix.
  void toOccupancyValues(std::vector<int8_t>* values) const;

  int width() const;          ///< cells along x
  int height() const;         ///< cells along y
  double resolution() const;  ///< cell edge [m]
  double origin_x() const;    ///< x of the lower-left corner of cell (0, 0) [m, map frame]
  double origin_y() const;    ///< y of the lower-left corner of cell (0, 0) [m, map frame]
  /// @brief Index of the cell containing (x, y) [m]; may lie outside the grid.
  void cellOf(double x_m, double y_m, int* ix, int* iy) const;

  /**
   * @brief Writes basename.pgm and basename.yaml in map_server format (254 free, 0 occupied,
   * 205 unseen; image row 0 is the top row of the map), each through a temporary file and a rename.
   * @param[in] basename path without extension; only [A-Za-z0-9_./-], no ".."
   * @param[out] error the reason on failure (may be null)
   * @return true on success
   */
  bool save(const std::string& basename, std::string* error) const;

  /**
   * @brief Reads a map_server map (P5 PGM, negate 0) into out, replacing its grid and resolution.
   * @param[in] yaml_path the map's YAML file; its image path is relative to the YAML's directory
   * @param[out] out the mapper to fill; unchanged on failure
   * @param[out] error the reason on failure (may be null)
   * @return true on success
   */
  static bool load(const std::string& yaml_path, OccupancyMapper* out, std::string* error);

  /// @brief Forgets every observation and restores the initial grid.
  void reset();

  const OccupancyMapperConfig& config() const { return config_; }

private:
  void growToInclude(double x_min, double x_max, double y_min, double y_max);
  /// Per azimuth bin of the occlusion horizon, 1 where an occupied cell lies within blind_range_m of origin (the
  /// cell's whole width); empty when there is none.
  std::vector<uint8_t> blindDirections(const Eigen::Vector2d& origin) const;
  bool inside(int ix, int iy) const;

  OccupancyMapperConfig config_;
  std::unique_ptr<mrpt::maps::COccupancyGridMap2D> grid_;
  std::vector<uint8_t> observed_;  ///< 1 where a cell was ever observed, row-major like the grid
  /// Our origin minus MRPT's: MRPT rounds its origin to a multiple of the resolution, a loaded map's
  /// origin need not be one [m]
  double offset_x_m_ = 0.0;
  double offset_y_m_ = 0.0;
};

}  // namespace trinocular_nbv
