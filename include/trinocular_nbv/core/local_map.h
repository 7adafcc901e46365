#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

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
 * registers. Points outside [min_height_m, max_height_m] and non-finite points are dropped; of the points
 * falling into one cell of cell_m edge the first one stands for the cell, in the order the cells are first
 * met. A measured point, not a mean or median: in the corner cells of door jambs, often the only features
 * along a corridor, any aggregate lies off both surfaces. Cells with fewer than min_points points are
 * dropped: a surface puts dozens of points into a cell, a wrong stereo match scatters single ones.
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
 * cell of cell_m edge (as obstaclePoints2D, from the first local map that saw the cell), each with
 * the direction from which it was seen.
 *
 * Measured points, not the centres of occupied grid cells: a wall face lies anywhere within its cells, and
 * centres would shift it by up to half a cell, a bias ICP would copy into the pose. The viewing
 * direction lets a query leave out surfaces that face away from the robot: the two faces of a thin wall
 * lie 10 cm apart, within any correspondence distance, and a robot that sees one face for the first time
 * must not be pulled onto the other. The count of views that saw a cell tells surfaces from wrong stereo
 * matches: a wall seen from two views or stops is real, while wrong matches (about 1 % of the points, but
 * 5-9 % of the cells of oblique views) rarely repeat.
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
   * kDenseCellPoints or more); a new cell
   * takes the view's first point there and its direction toward the view's sensor origin. Cells already
   * present keep their point, so a later registration error cannot move known walls. Non-finite points
   * are skipped.
   */
  void insert(const std::vector<MapFrame>& frames_map, double min_height_m, double max_height_m,
              std::size_t min_points = 1);
  /**
   * @brief The points within the box centre +- half_width, seen by at least min_views views, from the side
   * of their surface where `centre` lies (the angle between the viewing direction and the direction to the
   * centre below 90 degrees).
   */
  std::vector<Eigen::Vector2d> pointsFacing(const Eigen::Vector2d& centre, double half_width_m,
                                            int min_views = 1) const;
  /// Points of one view in one cell that count as two views (see insert())
  static constexpr std::size_t kDenseCellPoints = 20;

  std::size_t size() const { return cells_.size(); }
  bool empty() const { return cells_.empty(); }
  void clear() { cells_.clear(); }

private:
  struct Sample
  {
    Eigen::Vector2d point;
    Eigen::Vector2d toward_sensor;  ///< unit vector from the point to the origin that saw it
    int views;                      ///< views that saw the cell
  };
  double cell_m_;
  std::unordered_map<std::uint64_t, Sample> cells_;
};

}  // namespace trinocular_nbv
