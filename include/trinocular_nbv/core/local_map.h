#pragma once

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/local_map_registration.h"
#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/**
 * @brief The frames of a local map moved by a planar pose: every point and origin is rotated about z by
 * pose.yaw_rad and shifted by (pose.x_m, pose.y_m); z is unchanged.
 * @param[in] frames frames in the local frame
 * @param[in] pose pose of the local frame in the target frame (e.g. the map frame)
 */
std::vector<MapFrame> transformFrames(const std::vector<MapFrame>& frames, const Pose2D& pose);

/**
 * @brief The obstacle points of a local map projected to the plane, one per cell: the 2D scan that ICP
 * registers. Points outside [min_height_m, max_height_m] and non-finite points are dropped; each cell of
 * cell_m edge holding points stands for them by one point, in the order the cells are first met: from the
 * point nearest their centroid, a mean shift over the points around it (in a window of 0.3 cell_m, across
 * the cell's border, widened up to cell_m where the surface's noise, the minor scatter axis of the 3 x 3
 * cells around, exceeds it: a surface seen from afar). Not the centroid: in the corner cells of door jambs,
 * often the only features along a corridor, it lies off both surfaces, while the window stays on one. Not
 * the cell's mean either: of a surface lying on a cell border, each cell holds half its noise, whose mean
 * lies 0.8 sigma off the surface (1.4 cm for a wall seen at 3 m). Cells with fewer than min_points points are dropped: a surface
 * puts dozens of points into a cell, a wrong stereo match scatters single ones.
 * @param[in] frames frames of one local map (any frame)
 * @param[in] min_height_m lowest z of an obstacle point [m]
 * @param[in] max_height_m highest z of an obstacle point [m]
 * @param[in] cell_m edge of the thinning cells [m], > 0
 * @param[in] min_points least points of a cell that counts
 */
std::vector<Eigen::Vector2d> obstaclePoints2D(const std::vector<MapFrame>& frames, double min_height_m,
                                              double max_height_m, double cell_m, std::size_t min_points = 1);

/**
 * @brief The global map as ICP needs it: the obstacle points of the registered local maps, one point per
 * cell of cell_m edge (as obstaclePoints2D, from the first local map that saw the cell), each with its
 * surface normal where the cell's points lie along a line and the side from which it was seen.
 *
 * Measured points, not the centres of occupied grid cells: a wall face lies anywhere within its cells, and
 * centres would shift it by up to half a cell, a bias ICP would copy into the pose. The normals come from
 * the dense points of the local map, not from the thinned map's neighbours (see
 * LocalMapRegistrationConfig::normal_radius_m). The side lets a query leave out surfaces that face away
 * from the robot: the two faces of a thin wall lie 10 cm apart, within any correspondence distance, and a
 * robot that sees one face for the first time must not be pulled onto the other. The count of views that
 * saw a cell tells surfaces from wrong stereo matches: a wall seen from two views or stops is real, while
 * wrong matches (about 0.1 % of the points, near depth discontinuities) rarely repeat.
 * Not thread-safe.
 */
class ObstaclePointMap
{
public:
  /// @param[in] cell_m edge of the thinning cells [m]
  /// @throws std::invalid_argument unless cell_m is positive and finite
  explicit ObstaclePointMap(double cell_m);

  /**
   * @brief Adds the obstacle points (z within [min_height_m, max_height_m]) of one local map in the map
   * frame, view by view: a cell where a view has at least min_points points counts that view (twice with
   * kDenseCellPoints or more). A new cell takes the local map's point there (see obstaclePoints2D()), the
   * normal of the local map's points in the cell where they lie along a line, and the side the view saw it
   * from: the surface normal of the cell or of its 3 x 3 (else 5 x 5) neighbourhood turned toward the view's
   * sensor origin, else (a corner, a lone stripe seen at a grazing angle) the viewing direction. Cells
   * already present keep all that, so a later registration error cannot move known walls, unless the local
   * map sees the cell from the same side (facing within 90 degrees) and nearer, below kRefineRangeRatio of
   * the range of the view that set it: stereo depth noise grows steeply with range (cell points seen from
   * 3 m lie 1 to 3 cm off their surface, from 1.5 m 1 to 2 mm), and a door jamb glimpsed from afar, often
   * the only feature along a corridor, must not keep its far error. Non-finite points are skipped.
   */
  void insert(const std::vector<MapFrame>& frames_map, double min_height_m, double max_height_m,
              std::size_t min_points = 1);
  /**
   * @brief The points within the box centre +- half_width, seen by at least min_views views, from the side
   * of their surface where `centre` lies (in front of the surface normal; for a cell without one, within
   * kMaxViewAngleRad of the direction it was seen from), with their normals (zero where the cell's points
   * did not lie along a line); is_free is left empty.
   */
  RegistrationReference referenceFacing(const Eigen::Vector2d& centre, double half_width_m, int min_views = 1) const;
  /// Points of one view in one cell that count as two views (see insert())
  static constexpr std::size_t kDenseCellPoints = 20;
  /// A local map that sees a known cell from the same side at below this fraction of the planar range it was
  /// seen from (from the nearest sensor origin of the local map that set it) replaces its point, normal and
  /// side (see insert())
  static constexpr double kRefineRangeRatio = 0.8;
  /// Largest angle between the viewing direction of a cell without a surface normal and the direction to
  /// the query centre (see pointsFacing()) [rad]
  static constexpr double kMaxViewAngleRad = M_PI / 4.0;

  std::size_t size() const { return cells_.size(); }
  bool empty() const { return cells_.empty(); }
  void clear() { cells_.clear(); }

private:
  struct Sample
  {
    Eigen::Vector2d point;
    Eigen::Vector2d normal;  ///< unit surface normal from the cell's own points, zero where they are no line
    Eigen::Vector2d facing;  ///< unit vector to the side its surface was seen from (see insert())
    bool facing_is_normal;   ///< facing is a surface normal, not the viewing direction
    int views;               ///< views that saw the cell
    double range_m;          ///< planar range of the local map's nearest view of the cell when it set the point [m]
  };
  double cell_m_;
  std::unordered_map<std::uint64_t, Sample> cells_;
};

}  // namespace trinocular_nbv
