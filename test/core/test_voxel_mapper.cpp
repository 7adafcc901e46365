#include "trinocular_nbv/core/voxel_mapper.h"

#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace trinocular_nbv
{
namespace
{

// Voxel centres at 0.05 m lie at odd multiples of 0.025 m; test geometry sits on them, away from the
// voxel faces, so float rounding cannot move a point into a neighbouring voxel.
const Eigen::Vector3d kOrigin(0.025, 0.025, 0.025);
constexpr double kWallX = 2.025;

/// A 1 m x 1 m wall of points at x = wall_x, one point per voxel, seen from kOrigin.
MapFrame wallFrame(double wall_x = kWallX)
{
  MapFrame frame;
  frame.sensor_origin_map = kOrigin;
  for (int iy = -10; iy < 10; ++iy)
    for (int iz = -10; iz < 10; ++iz)
      frame.points_map.emplace_back(static_cast<float>(wall_x), static_cast<float>(0.025 + 0.05 * iy),
                                    static_cast<float>(0.025 + 0.05 * iz));
  return frame;
}

/// A fresh directory under /tmp, removed with its files at the end of the test.
class TempDir
{
public:
  TempDir()
  {
    char tmpl[] = "/tmp/test_voxel_mapperXXXXXX";
    const char* dir = ::mkdtemp(tmpl);
    path_ = dir ? dir : "";
  }
  ~TempDir()
  {
    for (const std::string& f : files_)
      std::remove(f.c_str());
    ::rmdir(path_.c_str());
  }
  std::string file(const std::string& name)
  {
    files_.push_back(path_ + "/" + name);
    return files_.back();
  }
  const std::string& path() const { return path_; }

private:
  std::string path_;
  std::vector<std::string> files_;
};

TEST(VoxelMapper, WallIsOccupiedSpaceBeforeItFreeBehindItUnknown)
{
  VoxelMapper mapper;
  const InsertStats stats = mapper.insert({wallFrame()});
  EXPECT_EQ(stats.frames_inserted, 1u);
  EXPECT_EQ(stats.inserted, 400u);
  EXPECT_EQ(stats.skipped_non_finite + stats.skipped_far + stats.skipped_bad_origin, 0u);

  for (const Eigen::Vector3f& p : wallFrame().points_map)
    EXPECT_TRUE(mapper.isOccupied(p.cast<double>())) << p.transpose();
  EXPECT_EQ(mapper.occupiedCount(), 400u);
  EXPECT_EQ(mapper.occupiedVoxelCentres().size(), 400u);

  // Along the axis ray and along an oblique ray to a wall corner: free before the wall.
  const Eigen::Vector3d corner(kWallX, 0.025 + 0.05 * 9, 0.025 + 0.05 * 9);
  for (double t : {0.1, 0.3, 0.5, 0.7, 0.9})
  {
    const Eigen::Vector3d on_axis = kOrigin + t * (Eigen::Vector3d(kWallX, 0.025, 0.025) - kOrigin);
    EXPECT_TRUE(mapper.isKnownFree(on_axis)) << on_axis.transpose();
    EXPECT_FALSE(mapper.isOccupied(on_axis)) << on_axis.transpose();
    const Eigen::Vector3d oblique = kOrigin + t * (corner - kOrigin);
    EXPECT_TRUE(mapper.isKnownFree(oblique)) << oblique.transpose();
  }
  // Behind the wall and off to the side: never observed.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(2.525, 0.025, 0.025), Eigen::Vector3d(2.225, 0.225, 0.025),
                                   Eigen::Vector3d(1.025, 2.025, 0.025), Eigen::Vector3d(-1.025, 0.025, 0.025)})
  {
    EXPECT_FALSE(mapper.isOccupied(p)) << p.transpose();
    EXPECT_FALSE(mapper.isKnownFree(p)) << p.transpose();
  }
  // Every reported centre is a wall voxel centre.
  for (const Eigen::Vector3f& c : mapper.occupiedVoxelCentres())
  {
    EXPECT_NEAR(c.x(), kWallX, 1e-4);
    EXPECT_LT(std::abs(c.y() - 0.0), 0.5 + 1e-4);
    EXPECT_LT(std::abs(c.z() - 0.0), 0.5 + 1e-4);
  }
}

TEST(VoxelMapper, PrunedOccupiedNodesExpandToVoxels)
{
  // A solid 4 x 4 x 4 voxel block observed from the side (all voxels hit directly) prunes into
  // 2 x 2 x 2 voxel nodes; the centres must still be one per voxel.
  VoxelMapper mapper;
  MapFrame frame;
  frame.sensor_origin_map = kOrigin;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        frame.points_map.emplace_back(static_cast<float>(1.025 + 0.05 * i), static_cast<float>(0.025 + 0.05 * j),
                                      static_cast<float>(0.025 + 0.05 * k));
  mapper.insert({frame});
  const std::vector<Eigen::Vector3f> centres = mapper.occupiedVoxelCentres();
  ASSERT_EQ(centres.size(), mapper.occupiedCount());
  // Rays to the far voxels pass the near ones, but hits win within one frame: all 64 are occupied.
  EXPECT_EQ(centres.size(), 64u);
  for (const Eigen::Vector3f& c : centres)
    EXPECT_TRUE(mapper.isOccupied(c.cast<double>())) << c.transpose();
}

TEST(VoxelMapper, NonFiniteAndFarPointsAreSkippedAndCounted)
{
  VoxelMapper mapper;
  mapper.insert({wallFrame()});
  const std::size_t before = mapper.occupiedCount();

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  MapFrame bad;
  bad.sensor_origin_map = kOrigin;
  bad.points_map = {Eigen::Vector3f(nan, 0.f, 0.f), Eigen::Vector3f(0.025f, nan, 0.025f),
                    Eigen::Vector3f(inf, 0.025f, 0.025f), Eigen::Vector3f(0.025f, 1e6f, 0.025f),
                    Eigen::Vector3f(-1e6f, 0.025f, 0.025f)};
  MapFrame far_origin = wallFrame();
  far_origin.sensor_origin_map = Eigen::Vector3d(1e6, 0.0, 0.0);
  MapFrame nan_origin = wallFrame();
  nan_origin.sensor_origin_map.x() = std::numeric_limits<double>::quiet_NaN();

  const InsertStats stats = mapper.insert({bad, far_origin, nan_origin});
  EXPECT_EQ(stats.frames_inserted, 1u);
  EXPECT_EQ(stats.frames_skipped, 2u);
  EXPECT_EQ(stats.inserted, 0u);
  EXPECT_EQ(stats.skipped_non_finite, 3u);
  EXPECT_EQ(stats.skipped_far, 2u);
  EXPECT_EQ(stats.skipped_bad_origin, 800u);

  EXPECT_EQ(mapper.occupiedCount(), before);
  // No ray was cast towards the far points.
  EXPECT_FALSE(mapper.isKnownFree(Eigen::Vector3d(0.025, 1.025, 0.025)));
  EXPECT_FALSE(mapper.isKnownFree(Eigen::Vector3d(-1.025, 0.025, 0.025)));
  // Queries at hostile coordinates answer "unknown".
  EXPECT_FALSE(mapper.isOccupied(Eigen::Vector3d(1e6, 0.0, 0.0)));
  EXPECT_FALSE(mapper.isKnownFree(Eigen::Vector3d(std::nan(""), 0.0, 0.0)));

  // A mapper fed only bad input stays empty.
  VoxelMapper empty;
  empty.insert({bad, far_origin});
  EXPECT_EQ(empty.occupiedCount(), 0u);
  EXPECT_FALSE(empty.isKnownFree(Eigen::Vector3d(0.025, 1.025, 0.025)));
}

TEST(VoxelMapper, HitsBeyondMaxRangeGiveFreeSpaceOnly)
{
  VoxelMapperConfig config;
  config.max_range_m = 3.0;
  VoxelMapper mapper(config);
  const MapFrame frame = wallFrame(4.025);
  const InsertStats stats = mapper.insert({frame});
  EXPECT_EQ(stats.inserted, 400u);  // cast as free rays
  EXPECT_EQ(mapper.occupiedCount(), 0u);
  for (const Eigen::Vector3f& p : frame.points_map)
    EXPECT_FALSE(mapper.isOccupied(p.cast<double>()));
  EXPECT_TRUE(mapper.isKnownFree(Eigen::Vector3d(2.525, 0.025, 0.025)));
  EXPECT_FALSE(mapper.isKnownFree(Eigen::Vector3d(3.525, 0.025, 0.025)));

  // The same wall within range is occupied: the test above can fail.
  VoxelMapperConfig longer = config;
  longer.max_range_m = 5.0;
  VoxelMapper reaching(longer);
  reaching.insert({frame});
  EXPECT_EQ(reaching.occupiedCount(), 400u);
}

TEST(VoxelMapper, SaveAndLoadRoundTrip)
{
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  VoxelMapper mapper;
  mapper.insert({wallFrame()});
  const std::string path = dir.file("voxels.bt");
  std::string error;
  ASSERT_TRUE(mapper.save(path, &error)) << error;
  EXPECT_EQ(::access(path.c_str(), R_OK), 0);

  VoxelMapperConfig other;
  other.resolution_m = 0.1;  // replaced by the file's resolution
  VoxelMapper loaded(other);
  ASSERT_TRUE(VoxelMapper::load(path, &loaded, &error)) << error;
  EXPECT_DOUBLE_EQ(loaded.resolution(), 0.05);
  EXPECT_EQ(loaded.occupiedCount(), mapper.occupiedCount());
  const std::vector<Eigen::Vector3d> probes = {
      Eigen::Vector3d(kWallX, 0.025, 0.025), Eigen::Vector3d(kWallX, -0.425, 0.375),
      Eigen::Vector3d(1.025, 0.025, 0.025),  Eigen::Vector3d(0.525, 0.025, 0.025),
      Eigen::Vector3d(2.525, 0.025, 0.025),  Eigen::Vector3d(-1.025, 0.025, 0.025)};
  for (const Eigen::Vector3d& p : probes)
  {
    EXPECT_EQ(loaded.isOccupied(p), mapper.isOccupied(p)) << p.transpose();
    EXPECT_EQ(loaded.isKnownFree(p), mapper.isKnownFree(p)) << p.transpose();
  }
  // Saving again replaces the file, leaving no temporary file behind.
  ASSERT_TRUE(mapper.save(path, &error)) << error;

  // A file that is not a .bt is refused with a reason and leaves the target unchanged.
  const std::string junk = dir.file("junk.bt");
  std::ofstream(junk) << "not an octree\n";
  error.clear();
  EXPECT_FALSE(VoxelMapper::load(junk, &loaded, &error));
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(loaded.occupiedCount(), mapper.occupiedCount());
  EXPECT_FALSE(VoxelMapper::load(dir.path() + "/missing.bt", &loaded, &error));
  EXPECT_FALSE(VoxelMapper::load(path, nullptr, &error));
}

TEST(VoxelMapper, HostilePathsAreRefused)
{
  VoxelMapper mapper;
  mapper.insert({wallFrame()});
  for (const std::string& path : {std::string("../escape.bt"), std::string("/tmp/a/../b.bt"),
                                  std::string("/tmp/x;rm -rf.bt"), std::string("/tmp/$(id).bt"),
                                  std::string("/tmp/map"), std::string(""), std::string("/tmp/.bt"),
                                  std::string("/tmp/dir/")})
  {
    std::string error;
    EXPECT_FALSE(mapper.save(path, &error)) << path;
    EXPECT_FALSE(error.empty()) << path;
  }
}

TEST(VoxelMapper, ResetClears)
{
  VoxelMapper mapper;
  mapper.insert({wallFrame()});
  ASSERT_GT(mapper.occupiedCount(), 0u);
  mapper.reset();
  EXPECT_EQ(mapper.occupiedCount(), 0u);
  EXPECT_FALSE(mapper.isOccupied(Eigen::Vector3d(kWallX, 0.025, 0.025)));
  EXPECT_FALSE(mapper.isKnownFree(Eigen::Vector3d(1.025, 0.025, 0.025)));
  EXPECT_DOUBLE_EQ(mapper.resolution(), 0.05);
  // Still usable after the reset.
  mapper.insert({wallFrame()});
  EXPECT_EQ(mapper.occupiedCount(), 400u);
}

TEST(VoxelMapper, InvalidConfigRefused)
{
  EXPECT_TRUE(VoxelMapperConfig().validate().empty());
  std::vector<VoxelMapperConfig> bad(10);
  bad[0].resolution_m = 0.0;
  bad[1].resolution_m = std::nan("");
  bad[2].max_range_m = -1.0;
  bad[3].probability_hit = 0.5;
  bad[4].probability_miss = 0.6;
  bad[5].clamping_min_probability = 0.0;
  bad[6].clamping_max_probability = 1.0;
  bad[7].occupancy_threshold = 0.99;
  bad[8].max_coordinate_m = 2000.0;  // beyond OctoMap's 1638 m key range at 0.05 m
  bad[9].max_coordinate_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < bad.size(); ++i)
  {
    EXPECT_FALSE(bad[i].validate().empty()) << i;
    EXPECT_THROW(VoxelMapper mapper(bad[i]), std::invalid_argument) << i;
  }
}

}  // namespace
}  // namespace trinocular_nbv
