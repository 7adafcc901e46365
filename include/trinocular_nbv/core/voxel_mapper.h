#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <octomap/octomap.h>
#include <octomap/OcTree.h>

#include "trinocular_nbv/core/occupancy_mapper.h"

namespace trinocular_nbv
{

/// @brief Settings of the 3D voxel mapper; all lengths in the map frame.
struct VoxelMapperConfig
{
  double resolution_m = 0.05;  ///< voxel edge [m]
  /// Hits farther from their sensor origin are inserted as free rays up to this range only (OctoMap's
  /// maxrange) [m]
  double max_range_m = 3.0;
  double probability_hit = 0.7;    ///< occupancy probability fused per hit of a voxel, in (0.5, 1)
  double probability_miss = 0.4;   ///< occupancy probability fused per free pass of a voxel, in (0, 0.5)
  double clamping_min_probability = 0.1192;  ///< occupancy probabilities are clamped below at this value
  double clamping_max_probability = 0.971;   ///< occupancy probabilities are clamped above at this value
  double occupancy_threshold = 0.5;  ///< a known voxel is occupied above this probability, else free
  /// Points and sensor origins farther than this from the map origin are skipped and counted, so a wild
  /// point (1e6 m) or registration never reaches OctoMap; must be below OctoMap's key range,
  /// 32767 * resolution_m (1638 m at 0.05 m) [m]
  double max_coordinate_m = 1000.0;

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/// @brief Counts of one VoxelMapper::insert() call.
struct InsertStats
{
  std::size_t frames_inserted = 0;     ///< frames whose points were ray cast
  std::size_t frames_skipped = 0;      ///< frames with a non-finite or far sensor origin
  std::size_t inserted = 0;            ///< points ray cast (hits beyond max_range_m included, as free rays)
  std::size_t skipped_non_finite = 0;  ///< points with a NaN or infinite coordinate
  std::size_t skipped_far = 0;         ///< points farther than max_coordinate_m from the map origin
  std::size_t skipped_bad_origin = 0;  ///< points of the skipped frames
};

/**
 * @brief The 3D map: an OctoMap OcTree fed with the registered local maps by ray casting.
 *
 * Each frame goes through OcTree::insertPointCloud(cloud, origin, max_range_m) with discretize on: the
 * points are first reduced to one per voxel, then every voxel on a ray from the sensor origin to a hit is
 * updated as free and the hit voxel as occupied (a voxel both hit and passed in one frame counts as hit
 * only, so walls are not eaten by grazing rays). Hits beyond max_range_m give a free ray up to the range.
 * Non-finite points and points or origins beyond max_coordinate_m are skipped before OctoMap sees them
 * (OctoMap's keys cover only +-32768 voxels and it logs, not throws, on points outside).
 *
 * Voxel queries report the max-likelihood state; OctoMap prunes eight equal children into one node, and
 * occupiedVoxelCentres() / occupiedCount() expand such nodes back into voxels of resolution() edge, so
 * every returned centre stands for one voxel of one size (one marker scale, one cloud point per voxel).
 *
 * Thread-compatible: const methods may run concurrently; any non-const call needs exclusive access.
 */
class VoxelMapper
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit VoxelMapper(const VoxelMapperConfig& config = VoxelMapperConfig());
  ~VoxelMapper();
  VoxelMapper(const VoxelMapper&) = delete;
  VoxelMapper& operator=(const VoxelMapper&) = delete;
  /// @brief A moved-from mapper may only be assigned to or destroyed.
  VoxelMapper(VoxelMapper&& other) noexcept;
  VoxelMapper& operator=(VoxelMapper&& other) noexcept;

  /**
   * @brief Ray casts every frame of one registered local map into the tree.
   * @param[in] frames sensor origins and points in the map frame
   * @return counts of inserted and skipped frames and points
   */
  InsertStats insert(const std::vector<MapFrame>& frames);

  /// @brief True when the voxel containing point_map [m, map frame] is known and occupied.
  bool isOccupied(const Eigen::Vector3d& point_map) const;
  /// @brief True when the voxel containing point_map [m, map frame] is known and free.
  bool isKnownFree(const Eigen::Vector3d& point_map) const;

  /// @brief Centres of all occupied voxels [m, map frame], pruned nodes expanded to resolution() voxels.
  std::vector<Eigen::Vector3f> occupiedVoxelCentres() const;
  /// @brief Number of occupied voxels of resolution() edge (the size of occupiedVoxelCentres()).
  std::size_t occupiedCount() const;

  /**
   * @brief Writes the tree as an OctoMap binary file (.bt, max-likelihood occupied / free bits) through a
   * temporary file in the same directory and a rename, so readers never see a partial file.
   * @param[in] path file path ending in ".bt"; only [A-Za-z0-9_./-], no ".." (isSafeMapBasename)
   * @param[out] error the reason on failure (may be null)
   * @return true on success
   */
  bool save(const std::string& path, std::string* error) const;

  /**
   * @brief Reads a .bt file into out, replacing its tree and resolution; out keeps its other settings.
   * Known voxels come back at the clamping probabilities (the .bt holds no probabilities).
   * @param[in] path the .bt file
   * @param[out] out the mapper to fill; unchanged on failure
   * @param[out] error the reason on failure (may be null)
   * @return true on success
   */
  static bool load(const std::string& path, VoxelMapper* out, std::string* error);

  /// @brief Forgets every observation.
  void reset();

  double resolution() const;  ///< voxel edge [m]
  const VoxelMapperConfig& config() const { return config_; }

private:
  std::unique_ptr<octomap::OcTree> makeTree(double resolution_m) const;
  const octomap::OcTreeNode* nodeAt(const Eigen::Vector3d& point_map) const;

  VoxelMapperConfig config_;
  std::unique_ptr<octomap::OcTree> tree_;
};

}  // namespace trinocular_nbv
