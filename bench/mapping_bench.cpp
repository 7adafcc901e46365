// Cost of the mapping step per local map against the map size and the number of points, one thread:
// ICP registration against the global map, occupancy grid insertion, voxel (OctoMap) insertion, and
// the grid's publication work (occupancy values and occlusion boundary).
//
//   mapping_bench                       # all benchmarks, then a summary per stage with ratios to its smallest case
//   mapping_bench --benchmark_filter=Icp
//
// The world is a square of 5 m rooms (10, 20 or 40 m a side) with a 1 m door in every inner wall and two
// boxes per room. A local map is a head sweep as the sensor gives it: 9 views 40 deg apart, each 31
// vertical stripe planes 1.6 deg apart through the projector centre, each stripe sampled over elevation
// and kept where it meets a wall, a box or the floor between 0.4 and 3 m, with 3 mm noise. The global map
// is made of four sweeps per room at their true poses: a grid, and the ICP reference of the localization
// nodelet (ObstaclePointMap: raw obstacle points, one per 5 cm cell).
// Worlds, sweeps and grown maps are built once per size, outside the timed loops.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "recording_reporter.h"
#include "trinocular_nbv/core/local_map.h"
#include "trinocular_nbv/core/local_map_registration.h"
#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/trinocular_simulator.h"
#include "trinocular_nbv/core/voxel_mapper.h"
#include "trinocular_nbv/core/world.h"
#include "trinocular_nbv/core/world_raycaster.h"

namespace trinocular_nbv
{
namespace
{

constexpr double kDeg = M_PI / 180.0;

// World.
constexpr double kRoomPitchM = 5.0;
constexpr double kDoorWidthM = 1.0;
constexpr double kWallThicknessM = 0.1;
constexpr double kWallHeightM = 2.0;

// Sweep.
constexpr int kViews = 9;
constexpr double kViewStepRad = 40.0 * kDeg;
constexpr int kStripes = 31;
constexpr double kStripeStepRad = 1.6 * kDeg;
constexpr double kMinElevationRad = -55.0 * kDeg;  // the floor at 0.6 m from the 0.9 m high projector
constexpr double kMaxElevationRad = 35.0 * kDeg;   // a 2 m wall top at 1.6 m
constexpr double kMinRangeM = 0.4;
constexpr double kMaxRangeM = 3.0;
constexpr double kNoiseM = 0.003;
constexpr int kMapBuildSamples = 120;  // samples per stripe of the sweeps that build the global map
constexpr int kDefaultSamples = 360;   // the sensor's ~300-400 points per stripe

// Odometry error of the ICP guess.
constexpr double kGuessErrorXM = 0.05;
constexpr double kGuessErrorYM = 0.03;
constexpr double kGuessErrorYawRad = 1.0 * kDeg;

Pose2D inverse(const Pose2D& p)
{
  const double c = std::cos(p.yaw_rad), s = std::sin(p.yaw_rad);
  return {-(c * p.x_m + s * p.y_m), -(-s * p.x_m + c * p.y_m), -p.yaw_rad};
}

Prism box(double x0, double y0, double x1, double y1, double height_m)
{
  return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, height_m};  // counter-clockwise
}

/// One room: its centre, where the global map was swept and where the local map is taken.
struct Room
{
  Eigen::Vector2d centre;
  std::vector<Pose2D> explore;  ///< one sweep in each quarter of the room, so the map holds every wall
  Pose2D local;
};

/// A world of size_m x size_m centred on the origin and its rooms, nearest the centre first.
World roomsWorld(double size_m, std::vector<Room>* rooms)
{
  const int n = static_cast<int>(std::lround(size_m / kRoomPitchM));
  const double h = 0.5 * n * kRoomPitchM;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  World world;
  world.name = "rooms_" + std::to_string(n) + "x" + std::to_string(n);
  world.wall_height_m = kWallHeightM;
  const auto wall = [&](Eigen::Vector2d a, Eigen::Vector2d b) {
    world.walls.push_back({{a, b}, kWallThicknessM, kWallHeightM});
  };
  wall({-h, -h}, {h, -h});
  wall({h, -h}, {h, h});
  wall({h, h}, {-h, h});
  wall({-h, h}, {-h, -h});
  // Inner walls, one piece each side of the door of every room side.
  for (int k = 1; k < n; ++k)
  {
    const double line = -h + k * kRoomPitchM;
    for (int j = 0; j < n; ++j)
    {
      const double lo = -h + j * kRoomPitchM, hi = lo + kRoomPitchM, mid = 0.5 * (lo + hi);
      wall({line, lo}, {line, mid - 0.5 * kDoorWidthM});
      wall({line, mid + 0.5 * kDoorWidthM}, {line, hi});
      wall({lo, line}, {mid - 0.5 * kDoorWidthM, line});
      wall({mid + 0.5 * kDoorWidthM, line}, {hi, line});
    }
  }
  // Two boxes per room in two different corners (away from the doors and from the robot's positions).
  // Each room's draws depend on its place relative to the centre only, so the central rooms (the local
  // maps) are the same in every size and the sizes differ by the rest of the map.
  rooms->clear();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
    {
      std::mt19937 rng(static_cast<std::uint32_t>(1000 * (i - n / 2 + 100) + (j - n / 2 + 100)));
      Room room;
      room.centre = Eigen::Vector2d(-h + (i + 0.5) * kRoomPitchM, -h + (j + 0.5) * kRoomPitchM);
      const int first = static_cast<int>(4 * uniform(rng)) % 4;
      for (int corner : {first, (first + 1 + static_cast<int>(3 * uniform(rng)) % 3) % 4})
      {
        const double sx = (corner & 1) ? 1.0 : -1.0, sy = (corner & 2) ? 1.0 : -1.0;
        const double half_x = 0.15 + 0.2 * uniform(rng), half_y = 0.15 + 0.2 * uniform(rng);
        const Eigen::Vector2d c = room.centre + Eigen::Vector2d(sx * 1.8, sy * 1.8);
        world.obstacles.push_back(
            box(c.x() - half_x, c.y() - half_y, c.x() + half_x, c.y() + half_y, 0.4 + 0.8 * uniform(rng)));
      }
      for (const Eigen::Vector2d& quarter : {Eigen::Vector2d(-1.0, -1.0), Eigen::Vector2d(1.0, -1.0),
                                             Eigen::Vector2d(-1.0, 1.0), Eigen::Vector2d(1.0, 1.0)})
        room.explore.push_back(
            {room.centre.x() + quarter.x(), room.centre.y() + quarter.y(), M_PI * (2.0 * uniform(rng) - 1.0)});
      room.local = {room.centre.x() + 1.6 * (uniform(rng) - 0.5), room.centre.y() + 1.6 * (uniform(rng) - 0.5),
                    M_PI * (2.0 * uniform(rng) - 1.0)};
      rooms->push_back(room);
    }
  std::stable_sort(rooms->begin(), rooms->end(),
                   [](const Room& l, const Room& r) { return l.centre.norm() < r.centre.norm() - 1e-9; });
  return world;
}

/// A head sweep from base pose base_map: one frame per view, points and projector origin in the map frame.
std::vector<MapFrame> sweep(const WorldRaycaster& caster, const Pose2D& base_map, int samples_per_stripe,
                            std::uint32_t seed)
{
  const HeadKinematics head = HeadKinematics::defaults();
  const Eigen::Isometry3d T_map_base =
      Eigen::Translation3d(base_map.x_m, base_map.y_m, 0.0) *
      Eigen::AngleAxisd(base_map.yaw_rad, Eigen::Vector3d::UnitZ());
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kNoiseM);
  std::vector<MapFrame> frames;
  for (int v = 0; v < kViews; ++v)
  {
    const double pan = (v - (kViews - 1) / 2) * kViewStepRad;
    MapFrame frame;
    frame.sensor_origin_map = T_map_base * (head.T_base_tilt(pan, 0.0) * head.T_tilt_projector).translation();
    const WorldRaycaster::Fan fan(caster, frame.sensor_origin_map);
    for (int s = 0; s < kStripes; ++s)
    {
      const double azimuth = base_map.yaw_rad + pan + (s - (kStripes - 1) / 2) * kStripeStepRad;
      for (int k = 0; k < samples_per_stripe; ++k)
      {
        const double elevation =
            kMinElevationRad + (kMaxElevationRad - kMinElevationRad) * (k + 0.5) / samples_per_stripe;
        const Eigen::Vector3d direction(std::cos(elevation) * std::cos(azimuth),
                                        std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
        RayHit hit;
        if (!fan.cast(direction, kMaxRangeM, &hit) || hit.distance_m < kMinRangeM)
          continue;
        const Eigen::Vector3d p = hit.point + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        frame.points_map.push_back(p.cast<float>());
      }
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

std::size_t pointCount(const std::vector<MapFrame>& frames)
{
  std::size_t n = 0;
  for (const MapFrame& f : frames)
    n += f.points_map.size();
  return n;
}

/// Everything about one map size, built on first use.
struct MapData
{
  World world;
  std::unique_ptr<WorldRaycaster> caster;
  std::vector<Room> rooms;  ///< nearest the centre first
  /// The explored map: the explore sweeps of every room inserted at their true poses.
  OccupancyMapper explored;
  ObstaclePointMap reference{0.05};  ///< the explore sweeps' obstacle points, as the localization keeps them
  std::vector<MapFrame> corner_sweeps;  ///< first explore sweeps of the corner rooms (grow a grid to the world)
  std::map<int, std::vector<MapFrame>> local_sweeps;  ///< local sweep of the central room, by samples per stripe

  const std::vector<MapFrame>& localSweep(int samples_per_stripe)
  {
    auto it = local_sweeps.find(samples_per_stripe);
    if (it == local_sweeps.end())
      it = local_sweeps.emplace(samples_per_stripe, sweep(*caster, rooms[0].local, samples_per_stripe, 7)).first;
    return it->second;
  }
};

MapData& mapData(int size_m)
{
  static std::map<int, std::unique_ptr<MapData>> cache;
  std::unique_ptr<MapData>& data = cache[size_m];
  if (!data)
  {
    data = std::make_unique<MapData>();
    data->world = roomsWorld(size_m, &data->rooms);
    data->caster = std::make_unique<WorldRaycaster>(data->world);
    std::uint32_t seed = 100;
    const OccupancyMapperConfig grid_config;
    for (const Room& room : data->rooms)
      for (const Pose2D& p : room.explore)
      {
        const std::vector<MapFrame> frames = sweep(*data->caster, p, kMapBuildSamples, seed++);
        data->explored.insert(frames);
        data->reference.insert(frames, grid_config.min_obstacle_height_m, grid_config.max_obstacle_height_m);
      }
    // The corner rooms are the farthest from the centre; for 2 x 2 rooms every room is one.
    const std::size_t rooms = data->rooms.size();
    for (std::size_t r = rooms >= 4 ? rooms - 4 : 0; r < rooms; ++r)
    {
      const std::vector<MapFrame> corner = sweep(*data->caster, data->rooms[r].explore[0], kMapBuildSamples, seed++);
      data->corner_sweeps.insert(data->corner_sweeps.end(), corner.begin(), corner.end());
    }
  }
  return *data;
}

/**
 * ICP of a local map against the reference, from a guess off by (5 cm, 3 cm, 1 deg). The local map is one
 * sweep (the real case) or, to vary the point count, the local sweeps of the `sweeps` rooms nearest the
 * centre, all in the frame of the first; it is thinned to 5 cm cells as ICP receives it. crop 1 takes the
 * reference as the nodelet does (points facing the guess within 5 m of it), crop 0 every point facing the
 * guess (the cost of ICP against the global map's size). error_mm is the registered position's distance from the truth.
 */
void BM_Icp(benchmark::State& state)
{
  MapData& data = mapData(static_cast<int>(state.range(0)));
  const std::size_t sweeps = static_cast<std::size_t>(state.range(1));
  const OccupancyMapperConfig grid_config;
  const Pose2D truth = data.rooms[0].local;
  std::vector<MapFrame> frames_map;
  for (std::size_t r = 0; r < sweeps; ++r)
  {
    const std::vector<MapFrame> s =
        sweep(*data.caster, data.rooms[r].local, kDefaultSamples, static_cast<std::uint32_t>(r));
    frames_map.insert(frames_map.end(), s.begin(), s.end());
  }
  const std::vector<Eigen::Vector2d> points_local =
      obstaclePoints2D(transformFrames(frames_map, inverse(truth)), grid_config.min_obstacle_height_m,
                       grid_config.max_obstacle_height_m, grid_config.resolution_m);
  const Pose2D guess{truth.x_m + kGuessErrorXM, truth.y_m + kGuessErrorYM, truth.yaw_rad + kGuessErrorYawRad};
  const bool crop = state.range(2) != 0;
  const double whole_m = 1e6;
  const RegistrationReference reference =
      data.reference.referenceFacing(Eigen::Vector2d(guess.x_m, guess.y_m), crop ? 5.0 : whole_m);
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  RegistrationResult result;
  for (auto _ : state)
  {
    result = registration.registerLocalMap(reference, points_local, guess);
    benchmark::DoNotOptimize(result.pose_map.x_m);
  }
  if (!result.accepted)
    std::fprintf(stderr, "BM_Icp map_m %d sweeps %zu: registration rejected: %s\n", static_cast<int>(state.range(0)),
                 sweeps, result.reason.c_str());
  state.counters["points_2d"] = static_cast<double>(points_local.size());
  state.counters["global_points"] = static_cast<double>(reference.points_map.size());
  state.counters["accepted"] = result.accepted ? 1.0 : 0.0;
  state.counters["icp_iterations"] = result.iterations;
  state.counters["matched"] = result.matched_points;
  state.counters["error_mm"] = 1e3 * std::hypot(result.pose_map.x_m - truth.x_m, result.pose_map.y_m - truth.y_m);
}

/**
 * OccupancyMapper::insert of one sweep (in the map frame) into a grid grown to the whole world by the
 * corner sweeps beforehand. Every iteration inserts the same sweep into the same grid: the cost does
 * not depend on the cells' values.
 */
void BM_GridInsert(benchmark::State& state)
{
  MapData& data = mapData(static_cast<int>(state.range(0)));
  const std::vector<MapFrame>& local_map = data.localSweep(static_cast<int>(state.range(1)));
  OccupancyMapper mapper;
  mapper.insert(data.corner_sweeps);
  const int grown_cells = mapper.width() * mapper.height();
  std::size_t frames = 0;
  for (auto _ : state)
  {
    frames = mapper.insert(local_map);
    benchmark::ClobberMemory();
  }
  if (mapper.width() * mapper.height() != grown_cells)
    state.SkipWithError("the timed insertion grew the grid");
  state.counters["points_3d"] = static_cast<double>(pointCount(local_map));
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["grid_cells"] = grown_cells;
  state.counters["grid_width"] = mapper.width();
}

/// VoxelMapper::insert of the same sweep into a tree that already holds the corner sweeps.
void BM_VoxelInsert(benchmark::State& state)
{
  MapData& data = mapData(static_cast<int>(state.range(0)));
  const std::vector<MapFrame>& local_map = data.localSweep(static_cast<int>(state.range(1)));
  VoxelMapper mapper;
  mapper.insert(data.corner_sweeps);
  InsertStats stats;
  for (auto _ : state)
  {
    stats = mapper.insert(local_map);
    benchmark::ClobberMemory();
  }
  state.counters["points_3d"] = static_cast<double>(pointCount(local_map));
  state.counters["frames"] = static_cast<double>(stats.frames_inserted);
  state.counters["occupied_voxels"] = static_cast<double>(mapper.occupiedCount());
}

/// What the mapping nodelet does after each insertion to publish: the nav_msgs/OccupancyGrid values ...
void BM_OccupancyValues(benchmark::State& state)
{
  const OccupancyMapper& mapper = mapData(static_cast<int>(state.range(0))).explored;
  std::vector<int8_t> values;
  for (auto _ : state)
  {
    mapper.toOccupancyValues(&values);
    benchmark::DoNotOptimize(values.data());
  }
  state.counters["grid_cells"] = static_cast<double>(values.size());
}

/// ... and the occlusion boundary, on the explored map.
void BM_OcclusionBoundary(benchmark::State& state)
{
  const OccupancyMapper& mapper = mapData(static_cast<int>(state.range(0))).explored;
  std::size_t boundary = 0;
  for (auto _ : state)
  {
    const std::vector<std::pair<int, int>> cells = mapper.occlusionBoundary();
    boundary = cells.size();
    benchmark::DoNotOptimize(cells.data());
  }
  state.counters["grid_cells"] = mapper.width() * mapper.height();
  state.counters["boundary_cells"] = static_cast<double>(boundary);
}

constexpr int kMapSizesM[] = {10, 20, 40};

void icpCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "sweeps", "crop"});
  for (int crop : {0, 1})
    for (int size : kMapSizesM)
    {
      const int rooms = (size / 5) * (size / 5);
      for (int sweeps : {1, 4, 16, 64})
        if (sweeps <= rooms)
          b->Args({size, sweeps, crop});
    }
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.5);
}

void insertCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "stripe_samples"});
  for (int size : kMapSizesM)
    for (int samples : {120, kDefaultSamples, 1000})
      b->Args({size, samples});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.5);
}

void gridCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m"});
  for (int size : kMapSizesM)
    b->Arg(size);
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
}

BENCHMARK(BM_Icp)->Apply(icpCases);
BENCHMARK(BM_GridInsert)->Apply(insertCases);
BENCHMARK(BM_VoxelInsert)->Apply(insertCases);
BENCHMARK(BM_OccupancyValues)->Apply(gridCases);
BENCHMARK(BM_OcclusionBoundary)->Apply(gridCases);

/// The console output, then a summary of every stage.
class SummaryReporter : public RecordingReporter
{
public:
  /// Per stage: ms per call (real time), the ratio to the stage's first (smallest) case, and the counts; then one
  /// mapping step at 40 m with a one-sweep local map.
  void printSummary() const
  {
    printStage("ICP per local map (guess off by 5 cm, 3 cm, 1 deg)", "BM_Icp",
               {"points_2d", "global_points", "accepted", "icp_iterations", "error_mm"}, false);
    printStage("Occupancy grid insertion per local map (one 9-view sweep)", "BM_GridInsert",
               {"points_3d", "frames", "grid_cells"}, false);
    printStage("Voxel (OctoMap) insertion per local map (the same sweep)", "BM_VoxelInsert",
               {"points_3d", "frames", "occupied_voxels"}, false);
    printStage("Grid publication: toOccupancyValues", "BM_OccupancyValues", {"grid_cells"}, false);
    printStage("Grid publication: occlusionBoundary", "BM_OcclusionBoundary", {"grid_cells", "boundary_cells"}, false);

    const double icp = ms("BM_Icp", "map_m:40/sweeps:1/crop:1");
    const double grid = ms("BM_GridInsert", "map_m:40/stripe_samples:" + std::to_string(kDefaultSamples));
    const double voxel = ms("BM_VoxelInsert", "map_m:40/stripe_samples:" + std::to_string(kDefaultSamples));
    const double values = ms("BM_OccupancyValues", "map_m:40");
    const double boundary = ms("BM_OcclusionBoundary", "map_m:40");
    if (icp > 0.0 && grid > 0.0 && voxel > 0.0 && values > 0.0 && boundary > 0.0)
    {
      std::printf("\nOne mapping step at 40 m, one sweep of %d samples per stripe [ms]: ICP %.1f + grid %.1f + "
                  "voxels %.1f + values %.1f + boundary %.1f = %.1f\n",
                  kDefaultSamples, icp, grid, voxel, values, boundary, icp + grid + voxel + values + boundary);
    }
  }
};

}  // namespace
}  // namespace trinocular_nbv

int main(int argc, char** argv)
{
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
  {
    return 1;
  }
  trinocular_nbv::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.printSummary();
  benchmark::Shutdown();
  return 0;
}
