#pragma once

#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief Where a ray met the world.
struct RayHit
{
  enum class Surface
  {
    kFloor,  ///< the plane z = 0
    kSide,   ///< a vertical face of a prism
    kTop     ///< the horizontal top face of a prism
  };
  double distance_m = 0.0;   ///< distance from the ray origin [m]
  Eigen::Vector3d point;     ///< hit point in the world frame [m]
  Eigen::Vector3d normal;    ///< unit surface normal, facing the ray origin
  Surface surface = Surface::kFloor;
  int solid_index = -1;      ///< index into World::solids(), -1 for the floor
};

/**
 * @brief Casts 3D rays against the extruded world: the floor and every prism's side and top faces.
 *
 * The world is 2.5D, so rays are traversed in the plane over a uniform grid of the prisms' edges
 * and tested in height where they cross one. There is no ceiling. Immutable after construction:
 * cast() and isVisible() are thread-safe.
 */
class WorldRaycaster
{
public:
  /**
   * @brief Many rays from one origin (a camera or projector centre), faster than WorldRaycaster::cast().
   *
   * The edges are binned by their bearing from the origin and sorted by distance, so that a ray tests
   * only the few edges in its direction nearer than its hit. Gives the same hits as WorldRaycaster.
   * Refers to its WorldRaycaster, which must outlive it. Immutable after construction: thread-safe.
   */
  class Fan
  {
  public:
    /// @param[in] caster the world's ray caster
    /// @param[in] origin common origin of all rays, in the world frame [m]
    /// @param[in] bearing_bins number of bearing sectors (more: fewer edges per ray, more memory)
    Fan(const WorldRaycaster& caster, const Eigen::Vector3d& origin, int bearing_bins = 2048);

    /// @brief As WorldRaycaster::cast() from origin().
    bool cast(const Eigen::Vector3d& direction, double max_distance_m, RayHit* hit) const;
    /// @brief As WorldRaycaster::isVisible(origin(), b) [m].
    bool isVisible(const Eigen::Vector3d& b) const;
    /// @brief The rays' origin in the world frame [m].
    const Eigen::Vector3d& origin() const { return origin_; }

  private:
    struct Entry
    {
      double min_distance_m;  // planar distance from the origin to the edge
      int edge;
    };
    bool castRay(const Eigen::Vector3d& direction, double t_min, double t_max, bool any_hit, RayHit* hit) const;

    const WorldRaycaster* caster_;
    Eigen::Vector3d origin_;
    int bins_;
    std::vector<int> inside_solids_;  // solids whose footprint holds the origin
    // Compressed rows: bin b lists entries_[bin_begin_[b] .. bin_begin_[b + 1]), nearest first.
    std::vector<int> bin_begin_;
    std::vector<Entry> entries_;
  };

  /// @param[in] world the world; its solids are copied
  /// @param[in] grid_cell_m cell size of the acceleration grid [m]
  /// @throws std::invalid_argument when grid_cell_m is not positive or gives an absurd number of cells
  explicit WorldRaycaster(const World& world, double grid_cell_m = 0.5);

  /**
   * @brief Nearest hit of the ray origin + t * direction, 0 < t <= max_distance_m.
   * @param[in] origin ray origin in the world frame [m]
   * @param[in] direction unit direction
   * @param[in] max_distance_m longest distance searched [m]
   * @param[out] hit filled when the ray hits something (may be null)
   * @return true on a hit
   */
  bool cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_distance_m,
            RayHit* hit) const;

  /// @brief True when nothing lies between a and b (both ends excluded, with a small tolerance) [m].
  bool isVisible(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

private:
  struct Edge
  {
    Eigen::Vector2d a;   // start vertex [m]
    Eigen::Vector2d ab;  // end minus start [m]
    double height_m;     // height of the edge's solid [m]
    int solid;
  };
  struct Search;  // the state of one ray, shared by the grid walk and Fan

  bool castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min, double t_max,
               bool any_hit, RayHit* hit) const;
  // Floor, and the height above which the ray only meets the sky; false when that settles an any-hit query.
  bool beginSearch(Search* search) const;
  void testEdge(int edge, Search* search) const;
  void testTop(int solid, double t_after, Search* search) const;
  bool finishSearch(const Search& search, RayHit* hit) const;
  int cellIndex(int ix, int iy) const { return iy * cells_x_ + ix; }

  std::vector<Prism> solids_;
  std::vector<Edge> edges_;
  double max_height_m_ = 0.0;
  // Uniform grid over the solids' bounds, in compressed rows: cell c lists cell_edges_[cell_edge_begin_[c] ..
  // cell_edge_begin_[c + 1]) and the solids overlapping it likewise (for rays starting inside a footprint).
  Eigen::Vector2d grid_origin_;
  double cell_m_;
  int cells_x_ = 0, cells_y_ = 0;
  std::vector<int> cell_edge_begin_, cell_edges_;
  std::vector<int> cell_solid_begin_, cell_solids_;
};

}  // namespace trinocular_nbv
