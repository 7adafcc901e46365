#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace trinocular_nbv
{

/// @brief A planar pose in the world frame.
struct Pose2D
{
  double x_m = 0.0;    ///< position x [m]
  double y_m = 0.0;    ///< position y [m]
  double yaw_rad = 0.0;  ///< heading [rad]
};

/// @brief A vertical prism: a simple polygon footprint (counter-clockwise) extruded from z = 0 to its height.
struct Prism
{
  std::vector<Eigen::Vector2d> footprint;  ///< polygon vertices, counter-clockwise, first not repeated [m]
  double height_m = 0.0;                  ///< top of the prism above the floor [m]
};

/// @brief A wall of a world file: a thick polyline.
struct Wall
{
  std::vector<Eigen::Vector2d> points;  ///< polyline vertices [m]
  double thickness_m = 0.1;             ///< full thickness, centred on the polyline [m]
  double height_m = 0.0;                ///< height [m]
};

/**
 * @brief An indoor world of vertical prisms (world file format 1, see worlds/README.md).
 *
 * The map frame of the running system coincides with the world frame.
 */
struct World
{
  std::string name;                        ///< optional name
  double wall_height_m = 2.0;              ///< default height of walls and obstacles
  std::vector<Wall> walls;                 ///< walls as given
  std::vector<Prism> obstacles;            ///< obstacles as given (made counter-clockwise)
  Pose2D start;                            ///< robot start pose
  std::optional<Eigen::Vector2d> target;   ///< optional target E [m]

  /// @brief Every solid of the world as prisms: one box per wall segment (extended by half the
  /// thickness at both ends so corners close) followed by the obstacles.
  std::vector<Prism> solids() const;
  /// @brief Axis-aligned bounds of all solids: min and max corner [m].
  void bounds(Eigen::Vector2d* min_corner, Eigen::Vector2d* max_corner) const;
};

/// @brief A world file that cannot be used; what() names the offending key and the reason.
class WorldFileError : public std::runtime_error
{
public:
  /// @param[in] key the offending key as a path, e.g. "walls[2].points" ("file" for an unreadable file)
  /// @param[in] reason what is wrong with it
  WorldFileError(const std::string& key, const std::string& reason);
  /// @brief The offending key as a path, e.g. "walls[2].points".
  const std::string& key() const { return key_; }

private:
  std::string key_;
};

/// Free space required around the start and the target by default [m].
constexpr double kDefaultWorldClearanceM = 0.2;

/**
 * @brief Parses a world from YAML text; throws WorldFileError.
 * @param[in] yaml_text the world file's contents
 * @param[in] min_clearance_m distance the start and target must keep from every solid [m]
 * @throws std::invalid_argument when min_clearance_m is negative or not finite
 */
World parseWorld(const std::string& yaml_text, double min_clearance_m = kDefaultWorldClearanceM);
/// @brief Loads a world file; throws WorldFileError (key "file" when it cannot be read).
/// @param[in] path the world file
/// @param[in] min_clearance_m as for parseWorld() [m]
World loadWorld(const std::string& path, double min_clearance_m = kDefaultWorldClearanceM);

/// @brief True when the point lies strictly inside the simple polygon (even-odd rule).
bool pointInPolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point);

}  // namespace trinocular_nbv
