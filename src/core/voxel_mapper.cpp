#include "trinocular_nbv/core/voxel_mapper.h"
#include "trinocular_nbv/core/map_files.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace trinocular_nbv
{

namespace
{

/// OctoMap keys are 16 bit around the tree centre: coordinates in [-32768, 32767] voxels are addressable.
constexpr double kKeyHalfRangeVoxels = 32767.0;
const char kBinaryHeader[] = "# Octomap OcTree binary file";

void setError(std::string* error, const std::string& text)
{
  if (error)
    *error = text;
}

bool finite3(const Eigen::Vector3d& p)
{
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

bool endsWith(const std::string& s, const std::string& suffix)
{
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::string VoxelMapperConfig::validate() const
{
  if (!(std::isfinite(resolution_m) && resolution_m > 0.0))
    return "resolution_m must be positive";
  if (!(std::isfinite(max_range_m) && max_range_m > 0.0))
    return "max_range_m must be positive";
  if (!(probability_hit > 0.5 && probability_hit < 1.0))
    return "probability_hit must lie in (0.5, 1)";
  if (!(probability_miss > 0.0 && probability_miss < 0.5))
    return "probability_miss must lie in (0, 0.5)";
  if (!(clamping_min_probability > 0.0 && clamping_min_probability < 0.5))
    return "clamping_min_probability must lie in (0, 0.5)";
  if (!(clamping_max_probability > 0.5 && clamping_max_probability < 1.0))
    return "clamping_max_probability must lie in (0.5, 1)";
  if (!(occupancy_threshold > clamping_min_probability && occupancy_threshold < clamping_max_probability))
    return "occupancy_threshold must lie between the clamping probabilities";
  if (!(std::isfinite(max_coordinate_m) && max_coordinate_m > 0.0))
    return "max_coordinate_m must be positive";
  if (!(max_coordinate_m < kKeyHalfRangeVoxels * resolution_m))
    return "max_coordinate_m must be below OctoMap's key range, 32767 * resolution_m";
  return std::string();
}

VoxelMapper::VoxelMapper(const VoxelMapperConfig& config) : config_(config)
{
  const std::string reason = config_.validate();
  if (!reason.empty())
    throw std::invalid_argument("VoxelMapperConfig: " + reason);
  tree_ = makeTree(config_.resolution_m);
}

VoxelMapper::~VoxelMapper() = default;
VoxelMapper::VoxelMapper(VoxelMapper&& other) noexcept = default;
VoxelMapper& VoxelMapper::operator=(VoxelMapper&& other) noexcept = default;

std::unique_ptr<octomap::OcTree> VoxelMapper::makeTree(double resolution_m) const
{
  auto tree = std::make_unique<octomap::OcTree>(resolution_m);
  tree->setProbHit(config_.probability_hit);
  tree->setProbMiss(config_.probability_miss);
  tree->setClampingThresMin(config_.clamping_min_probability);
  tree->setClampingThresMax(config_.clamping_max_probability);
  tree->setOccupancyThres(config_.occupancy_threshold);
  return tree;
}

InsertStats VoxelMapper::insert(const std::vector<MapFrame>& frames)
{
  InsertStats stats;
  const double max_sq = config_.max_coordinate_m * config_.max_coordinate_m;
  octomap::Pointcloud cloud;
  for (const MapFrame& frame : frames)
  {
    const Eigen::Vector3d& o = frame.sensor_origin_map;
    if (!finite3(o) || o.squaredNorm() > max_sq)
    {
      ++stats.frames_skipped;
      stats.skipped_bad_origin += frame.points_map.size();
      continue;
    }
    cloud.clear();
    cloud.reserve(frame.points_map.size());
    for (const Eigen::Vector3f& p : frame.points_map)
    {
      const Eigen::Vector3d pd = p.cast<double>();
      if (!finite3(pd))
        ++stats.skipped_non_finite;
      else if (pd.squaredNorm() > max_sq)
        ++stats.skipped_far;
      else
        cloud.push_back(p.x(), p.y(), p.z());
    }
    ++stats.frames_inserted;
    stats.inserted += cloud.size();
    if (cloud.size() > 0)
      tree_->insertPointCloud(cloud, octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()),
                                                      static_cast<float>(o.z())),
                              config_.max_range_m, /*lazy_eval=*/false, /*discretize=*/true);
  }
  return stats;
}

const octomap::OcTreeNode* VoxelMapper::nodeAt(const Eigen::Vector3d& point_map) const
{
  octomap::OcTreeKey key;
  // The checked conversion keeps OctoMap from logging on points outside its key range.
  if (!finite3(point_map) || !tree_->coordToKeyChecked(point_map.x(), point_map.y(), point_map.z(), key))
    return nullptr;
  return tree_->search(key);
}

bool VoxelMapper::isOccupied(const Eigen::Vector3d& point_map) const
{
  const octomap::OcTreeNode* node = nodeAt(point_map);
  return node != nullptr && tree_->isNodeOccupied(node);
}

bool VoxelMapper::isKnownFree(const Eigen::Vector3d& point_map) const
{
  const octomap::OcTreeNode* node = nodeAt(point_map);
  return node != nullptr && !tree_->isNodeOccupied(node);
}

std::vector<Eigen::Vector3f> VoxelMapper::occupiedVoxelCentres() const
{
  std::vector<Eigen::Vector3f> centres;
  const double res = tree_->getResolution();
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it)
  {
    if (!tree_->isNodeOccupied(*it))
      continue;
    const octomap::point3d c = it.getCoordinate();
    const double size = it.getSize();
    const int n = static_cast<int>(std::lround(size / res));  // voxels per edge, a power of two
    const double first = -0.5 * size + 0.5 * res;             // offset of the first voxel centre
    for (int ix = 0; ix < n; ++ix)
      for (int iy = 0; iy < n; ++iy)
        for (int iz = 0; iz < n; ++iz)
          centres.emplace_back(static_cast<float>(c.x() + first + ix * res),
                               static_cast<float>(c.y() + first + iy * res),
                               static_cast<float>(c.z() + first + iz * res));
  }
  return centres;
}

std::size_t VoxelMapper::occupiedCount() const
{
  std::size_t count = 0;
  const double res = tree_->getResolution();
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it)
  {
    if (!tree_->isNodeOccupied(*it))
      continue;
    const std::size_t n = static_cast<std::size_t>(std::lround(it.getSize() / res));
    count += n * n * n;
  }
  return count;
}

bool VoxelMapper::save(const std::string& path, std::string* error) const
{
  if (!isSafeMapBasename(path) || !endsWith(path, ".bt") || path.size() <= 3 || path[path.size() - 4] == '/')
  {
    setError(error, "refused voxel map path '" + path + "': only [A-Za-z0-9_./-] without '..', ending in .bt");
    return false;
  }
  std::ostringstream data;
  if (!tree_->writeBinaryConst(data))
  {
    setError(error, "cannot serialise the voxel map");
    return false;
  }
  return writeFileAtomically(path, data.str(), error);
}

bool VoxelMapper::load(const std::string& path, VoxelMapper* out, std::string* error)
{
  if (out == nullptr || !out->tree_)
  {
    setError(error, "no output mapper");
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in)
  {
    setError(error, "cannot open " + path + ": " + std::strerror(errno));
    return false;
  }
  // Checked here so that a wrong file gives a reason instead of OctoMap's log line.
  std::string first_line;
  std::getline(in, first_line);
  if (first_line.compare(0, sizeof(kBinaryHeader) - 1, kBinaryHeader) != 0)
  {
    setError(error, path + ": not an OctoMap binary (.bt) file");
    return false;
  }
  in.seekg(0);
  // Read into a fresh tree with out's settings; the file sets the resolution.
  std::unique_ptr<octomap::OcTree> tree = out->makeTree(out->config_.resolution_m);
  if (!tree->readBinary(in))
  {
    setError(error, path + ": cannot read the OctoMap binary data");
    return false;
  }
  VoxelMapperConfig config = out->config_;
  config.resolution_m = tree->getResolution();
  const std::string reason = config.validate();
  if (!reason.empty())
  {
    setError(error, path + ": resolution " + std::to_string(config.resolution_m) + " unusable: " + reason);
    return false;
  }
  out->config_ = config;
  out->tree_ = std::move(tree);
  return true;
}

void VoxelMapper::reset()
{
  tree_ = makeTree(config_.resolution_m);
}

double VoxelMapper::resolution() const
{
  return tree_->getResolution();
}

}  // namespace trinocular_nbv
