#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/planning_grid.h"
#include "trinocular_nbv/core/candidate_view.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// Narrowest predicted view a CandidateGeneratorConfig accepts: 1 deg [rad].
constexpr double kMinFovRad = M_PI / 180.0;

/// @brief Settings of the candidate generator (ALGORITHM.md section 4, step 1); lengths in the map frame.
struct CandidateGeneratorConfig
{
  // Occlusion-boundary segments.
  /// Smaller connected boundary regions are noise and dropped; 5 drops the ring of 4 cells around a single unseen
  /// cell in free space [cells]
  int min_segment_cells = 5;
  double max_segment_extent_m = 2.0;  ///< longer segments are split into pieces no longer than this [m]
  // Map-expansion candidates S_m.
  /// Distances at which a pose stands back from a boundary piece (one candidate each) [m]
  std::vector<double> standoff_distances_m = {0.6, 1.0, 1.5};
  // Line features.
  double min_line_length_m = 0.5;  ///< shorter wall runs are not features [m]
  /// Cells this close to a line belong to it; a digitised straight face spreads one cell across, a ragged one
  /// more [cells]
  double line_inlier_distance_cells = 1.2;
  double line_max_gap_m = 0.15;                ///< a larger gap between consecutive cells along a line splits it [m]
  double hough_angle_step_rad = M_PI / 180.0;  ///< angular bin of the Hough transform [rad]
  // Localization candidates S_l.
  double min_line_angle_rad = M_PI / 6.0;  ///< two lines at least this far from parallel are non-parallel [rad]
  double max_range_m = 3.0;                ///< predicted view: line points farther away are not seen [m]
  /// Predicted view: a wedge of this width centred on the heading, from kMinFovRad (1 deg) to 2 pi (the
  /// default, the full circle the head covers by panning +-2.7 rad) [rad]
  double fov_rad = 2.0 * M_PI;
  double min_visible_length_m = 0.4;  ///< a line counts as in view when at least this much of it is seen [m]
  double corner_max_gap_m = 0.3;      ///< two lines form a corner when their intersection is this near both [m]
  /// Distances at which a pose stands back from a corner along its bisectors (one candidate each) [m]
  std::vector<double> corner_standoff_distances_m = {0.8, 1.5};
  double lattice_spacing_m = 1.0;           ///< spacing of the lattice of extra localization poses [m]
  double lattice_radius_m = 3.0;            ///< lattice poses lie within this distance of the robot [m]
  int max_localization_candidates = 24;     ///< at most this many localization candidates
  double min_candidate_separation_m = 0.3;  ///< a localization pose nearer than this to a kept one is dropped [m]

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/// @brief A connected piece of the occlusion boundary (a whole 8-connected region, or a part of a long one).
struct BoundarySegment
{
  std::vector<std::pair<int, int>> cells;                ///< (ix, iy) of its boundary cells, row-major order
  Eigen::Vector2d centroid_m = Eigen::Vector2d::Zero();  ///< mean of the cell centres [m, map frame]
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< principal direction (PCA), unit, x > 0 or x == 0, y > 0
  double extent_m = 0.0;                                 ///< span of the cell centres along direction plus one cell [m]
  /// Mean direction from its cells to their unseen 4-neighbours, unit; zero when they (nearly) cancel, as along a
  /// one-cell free strip or around a small unseen island
  Eigen::Vector2d unseen_side = Eigen::Vector2d::Zero();
  std::pair<int, int> anchor{0, 0};  ///< the cell nearest the centroid: where its candidates look
  int component = 0;  ///< index of its kept connected region (regions in row-major order of their first cell)
};

/// @brief A straight wall run fitted to occupied surface cells.
struct LineFeature
{
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();     ///< first end [m, map frame]
  Eigen::Vector2d end_m = Eigen::Vector2d::Zero();       ///< second end, start_m + length_m * direction [m]
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  ///< unit, x > 0 or x == 0, y > 0
  double length_m = 0.0;                                 ///< [m]
  std::vector<std::pair<int, int>> cells;                ///< (ix, iy) of the cells it was fitted to, in order along it
};

/// @brief Everything one generation produced; the segments, lines and nearest point are kept for display.
struct CandidateSet
{
  std::vector<CandidateView> candidates;                     ///< S_m (kMapExpansion) first, then S_l (kLocalization)
  std::vector<BoundarySegment> segments;                     ///< boundary pieces, after dropping specks and splitting
  std::vector<LineFeature> lines;                            ///< mapped line features
  std::optional<std::pair<int, int>> nearest_boundary_cell;  ///< (ix, iy) of the occlusion point nearest the robot
};

/**
 * @brief Generates the candidate views S = S_m U S_l of ALGORITHM.md section 4 step 1. The paper defers the rules
 * to its references; these are ours. Everything is deterministic: the same grid and robot pose give the same
 * candidates in the same order. Candidates stand in known-empty cells; footprint, reachability, gain and distance
 * are left to the later steps.
 *
 * Occlusion-boundary segments. The boundary cells (PlanningGrid::occlusionBoundary) are grouped into 8-connected
 * regions; regions of fewer than min_segment_cells cells are dropped as noise. A region whose extent (span of its
 * cell centres along its principal axis, plus one cell) exceeds max_segment_extent_m is cut across that axis into
 * k = ceil(extent / max) parts of equal extent, first at the fraction floor(k / 2) / k; each part is refitted and
 * cut again while still too long, so a straight run gives k equal pieces and a bent one follows its bends. Each
 * piece gets its centroid, direction, extent, unseen side and anchor (its cell nearest the centroid).
 *
 * Map-expansion candidates S_m. For each piece, in order, and each standoff d in standoff_distances_m: the pose
 * anchor - d * unseen_side, heading along unseen_side (looking at the anchor and past it into the unseen space).
 * When the unseen side is zero, both normals of the piece's direction are tried. Then the same poses for the
 * occlusion point nearest the robot: the boundary cell (of a kept piece) nearest the robot position, ties broken
 * in row-major order, standing back along its piece's unseen side. A pose whose cell is not empty moves to the
 * centre of the nearest empty one of the 8 neighbour cells (edges of known space are rasterized by cell centre),
 * heading at the anchor. It is valid if it then stands in an empty cell other than the anchor's and the segment
 * from it to the anchor crosses no occupied cell (lineOfSight). An invalid pose is replaced by the pose at
 * the same distance from the anchor towards the robot (looking at the anchor), if that distance is shorter than
 * the robot's and that pose is valid; else it is dropped. (A boundary seen through a door lies in a narrow wedge
 * of known space, which the normal leaves and the robot's line of sight does not.)
 *
 * Line features. Surface cells (occupied cells with an empty 4-neighbour: the faces that were seen) vote in a
 * Hough transform (hough_angle_step_rad by one cell). Peaks are taken strongest first: the cells within
 * line_inlier_distance_cells (plus half a bin) of the peak's line are refitted twice by total least squares,
 * re-taking the cells within line_inlier_distance_cells; they are ordered along the line and cut where consecutive
 * cells are more than line_max_gap_m apart. Every run at least min_line_length_m long (span plus one cell) is
 * refitted and becomes a feature reaching half a cell's width past its outermost cell centres; its cells stop
 * voting. A peak that gives no feature is retired. Finally each end within corner_max_gap_m of its intersection with
 * a non-parallel line (an intersection itself within corner_max_gap_m of that line) moves onto the nearest such
 * intersection, so walls meeting at a corner end at the same point whichever took the cells they share: a room's
 * walls then run between the corners of the polygon through their face cells' centres, one cell longer than the
 * free space between them.
 *
 * Predicted view of a line from a pose. Sample points one per cell length along the line count as seen when they
 * lie within max_range_m and inside the fov_rad wedge around the heading, and the walk from the pose's cell to the
 * sample's cell stops at an occupied cell at most one cell (Chebyshev) from the sample's cell: the line's own
 * cell, not a nearer obstacle. The seen length is the seen fraction of the samples times the line length. A pose
 * keeps features in view when two lines seen for at least min_visible_length_m differ in direction by at least
 * min_line_angle_rad.
 *
 * Localization candidates S_l. (1) Corners: every pair of non-parallel lines whose intersection lies within
 * corner_max_gap_m of both segments; from the intersection each line has one or two arms (directions along which
 * it extends by at least min_visible_length_m); for every pair of arms, poses on the bisector and on its
 * opposite (the inside and the outside of the corner) at each distance of corner_standoff_distances_m, heading
 * at the corner. (2) A lattice of lattice_spacing_m in the map frame (points at integer multiples) within
 * lattice_radius_m of the robot; heading, for the full circle, at the seen-length-weighted mean of the seen
 * samples of the counting lines, for a wedge the best (largest seen length) of ceil(4 pi / fov_rad) evenly
 * spaced headings. Each group is ordered by distance from the robot (stable), corners first; a proposal is kept
 * when its cell is empty, it is at least min_candidate_separation_m from every kept one and it keeps features in
 * view, until max_localization_candidates are kept.
 *
 * Thread-compatible: const methods may run concurrently.
 */
class CandidateGenerator
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit CandidateGenerator(const CandidateGeneratorConfig& config = CandidateGeneratorConfig());

  /**
   * @brief Segments, line features and both candidate sets.
   * @param[in] grid the current map
   * @param[in] robot the robot pose [m, rad, map frame]
   * @throws std::invalid_argument when the grid is malformed (size, resolution) or the pose is not finite
   */
  CandidateSet generate(const PlanningGrid& grid, const Pose2D& robot) const;

  /// @brief The occlusion-boundary pieces, specks dropped and long regions split, in region then axis order.
  /// @throws std::invalid_argument when the grid is malformed
  std::vector<BoundarySegment> extractSegments(const PlanningGrid& grid) const;

  /// @brief The line features of the occupied surface cells, strongest first.
  /// @throws std::invalid_argument when the grid is malformed
  std::vector<LineFeature> extractLines(const PlanningGrid& grid) const;

  /**
   * @brief The occlusion point nearest the robot: the cell of the pieces nearest its position, ties in row-major
   * order.
   * @param[in] grid the map the pieces came from
   * @param[in] segments pieces from extractSegments()
   * @param[in] robot the robot pose [m, map frame]; the heading is ignored
   * @return (ix, iy), or nothing when there are no pieces
   */
  std::optional<std::pair<int, int>> nearestBoundaryCell(const PlanningGrid& grid,
                                                         const std::vector<BoundarySegment>& segments,
                                                         const Pose2D& robot) const;

  /**
   * @brief Predicted seen length of each line from a pose (see the class comment).
   * @param[in] grid the map
   * @param[in] lines line features of that map
   * @param[in] pose viewpoint and sensor heading [m, rad, map frame]
   * @return one length per line [m]
   * @throws std::invalid_argument when the grid is malformed or the pose is not finite
   */
  std::vector<double> visibleLengths(const PlanningGrid& grid, const std::vector<LineFeature>& lines,
                                     const Pose2D& pose) const;

  /**
   * @brief True when two lines seen for at least min_visible_length_m differ in direction by at least
   * min_line_angle_rad.
   * @param[in] lines line features
   * @param[in] visible_lengths_m their seen lengths, as from visibleLengths() [m]
   * @throws std::invalid_argument when there is not one length per line
   */
  bool keepsFeaturesInView(const std::vector<LineFeature>& lines, const std::vector<double>& visible_lengths_m) const;

  /// @brief The config as constructed.
  const CandidateGeneratorConfig& config() const { return config_; }

private:
  CandidateGeneratorConfig config_;
};

}  // namespace trinocular_nbv
