// Cost of the next-view planner's steps against the map size and the number of candidates, one thread:
// the sensor data prediction (ALGORITHM.md section 4, step 3), preparing the grid once per decision, then A_k
// for every candidate; and the whole decision on given candidates (NextViewPlanner::evaluate: positioning with
// its validity and Dijkstra, prediction, D_k, the fuzzy decision), with the share of each; and positioning's
// own parts: GridNavigator's preparation (setMap + setRobot) and the positioning checks of 1000 candidates; and the
// candidate generation that precedes them in NextViewPlanner::plan (ALGORITHM.md section 4, step 1).
//
//   planning_bench                          # all benchmarks, then a summary per stage with ratios to its first case
//   planning_bench --benchmark_filter=Gain
//   planning_bench --benchmark_filter='Navigation|Positioning'
//   planning_bench --benchmark_filter=Generation
//
// The maps are rasterized directly as planning grids (0.05 m cells): a square of 5 m rooms (10, 40 or 100 m a side:
// 200^2, 800^2, 2000^2 cells) with 0.1 m walls, a 1 m door at a random place in every inner wall and two boxes per
// room. What the robot knows of it: "explored" (kind 0), half of the rooms swept (four sweeps per room, the rooms
// nearest the centre first), the rest unseen behind walls and doors; "fresh" (1), one sweep in the centre room;
// "unknown" (2), nothing yet, so every disc is open and unseen (not the costliest case: shadow edges cost more than
// open cells). The sweeps reveal what the predictor itself says is visible from them on the true map, up to 3 m.
// Candidates are random explored empty cells at least 0.25 m (the robot's radius) from any occupied cell (any cell
// of the unknown map), with random headings, and the default sensor (3 m, a 359.4 deg wedge). Maps and candidates
// are built once per case, outside the timed loops. The summary reports CPU time: on a shared machine the real time
// also counts waiting for a core.
//
// A new stage (e.g. the whole decision) takes a Scene from scene() and a line in printSummary().

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "recording_reporter.h"
#include "trinocular_nbv/core/candidate_generator.h"
#include "trinocular_nbv/core/grid_navigation.h"
#include "trinocular_nbv/core/next_view_planner.h"
#include "trinocular_nbv/core/planning_grid.h"
#include "trinocular_nbv/core/view_predictor.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{
namespace
{

constexpr double kResolutionM = 0.05;
constexpr int kRoomCells = 100;  // 5 m
constexpr int kWallCells = 2;
constexpr int kDoorCells = 20;
constexpr int kRobotRadiusCells = 5;
constexpr int8_t kUnseen = -1;
constexpr int8_t kEmpty = 0;
constexpr int8_t kOccupied = 100;
constexpr int kMapSizesM[] = {10, 40, 100};
constexpr int kCandidateCounts[] = {50, 200, 1000};

enum MapKind
{
  kExplored = 0,
  kFresh = 1,
  kUnknown = 2
};

/// The true map: rooms, walls with doors, boxes; every cell known.
PlanningGrid roomsMap(int size_m, std::mt19937* rng)
{
  const int n = static_cast<int>(std::lround(size_m / kResolutionM));
  PlanningGrid g;
  g.width = g.height = n;
  g.resolution_m = kResolutionM;
  g.origin_x_m = g.origin_y_m = -0.5 * size_m;
  g.values.assign(static_cast<std::size_t>(n) * n, kEmpty);
  const auto fill = [&](int x0, int y0, int x1, int y1)
  {
    for (int y = std::max(0, y0); y < std::min(n, y1); ++y)
      for (int x = std::max(0, x0); x < std::min(n, x1); ++x)
        g.values[g.index(x, y)] = kOccupied;
  };
  const int rooms = n / kRoomCells;
  std::uniform_int_distribution<int> door(kWallCells + 5, kRoomCells - kDoorCells - 5);
  for (int k = 0; k <= rooms; ++k)
  {
    const int line = std::min(n - kWallCells, k * kRoomCells - kWallCells / 2);
    for (int j = 0; j < rooms; ++j)
    {
      const int lo = j * kRoomCells, hi = lo + kRoomCells;
      const bool inner = k > 0 && k < rooms;
      const int dx = inner ? lo + door(*rng) : hi, dy = inner ? lo + door(*rng) : hi;
      fill(line, lo, line + kWallCells, dx);  // vertical wall, a door in inner walls
      fill(line, dx + kDoorCells, line + kWallCells, hi);
      fill(lo, line, dy, line + kWallCells);  // horizontal wall
      fill(dy + kDoorCells, line, hi, line + kWallCells);
    }
  }
  std::uniform_int_distribution<int> place(12, kRoomCells - 32), side(6, 20);
  for (int j = 0; j < rooms; ++j)
    for (int i = 0; i < rooms; ++i)
      for (int b = 0; b < 2; ++b)
      {
        const int x = i * kRoomCells + place(*rng), y = j * kRoomCells + place(*rng);
        fill(x, y, x + side(*rng), y + side(*rng));
      }
  return g;
}

bool clearOfObstacles(const PlanningGrid& g, int ix, int iy)
{
  for (int y = iy - kRobotRadiusCells; y <= iy + kRobotRadiusCells; ++y)
    for (int x = ix - kRobotRadiusCells; x <= ix + kRobotRadiusCells; ++x)
      if (!g.inside(x, y) || g.occupied(x, y))
        return false;
  return true;
}

/// What the robot knows after sweeping rooms: the true cells seen from the sweeps, the rest unseen.
PlanningGrid explore(const PlanningGrid& truth, MapKind kind, std::mt19937* rng)
{
  ViewPredictorConfig sensor;
  sensor.pan_half_range_rad = M_PI;
  const ViewPredictor predictor(sensor, kResolutionM);
  const PredictionGrid prepared = predictor.prepare(truth);
  PlanningGrid known = truth;
  std::fill(known.values.begin(), known.values.end(), kUnseen);
  if (kind == kUnknown)
    return known;

  const int rooms = truth.width / kRoomCells;
  std::vector<std::pair<int, int>> order;  // rooms, nearest the centre first
  for (int j = 0; j < rooms; ++j)
    for (int i = 0; i < rooms; ++i)
      order.emplace_back(i, j);
  const double mid = 0.5 * (rooms - 1);
  std::stable_sort(order.begin(), order.end(),
                   [mid](const auto& a, const auto& b)
                   { return std::hypot(a.first - mid, a.second - mid) < std::hypot(b.first - mid, b.second - mid); });
  const std::size_t swept = kind == kFresh ? 1 : std::max<std::size_t>(1, order.size() / 2);
  std::uniform_int_distribution<int> jitter(-10, 10);
  std::vector<std::pair<int, int>> cells;
  for (std::size_t r = 0; r < swept; ++r)
    for (int q = 0; q < (kind == kFresh ? 1 : 4); ++q)
    {
      // The room's centre for a fresh map, else one sweep in each quarter, nudged off obstacles.
      int ix = order[r].first * kRoomCells + kRoomCells / 2, iy = order[r].second * kRoomCells + kRoomCells / 2;
      if (kind != kFresh)
      {
        ix += (q & 1 ? 1 : -1) * kRoomCells / 4;
        iy += (q & 2 ? 1 : -1) * kRoomCells / 4;
      }
      for (int attempt = 0; attempt < 50 && !clearOfObstacles(truth, ix, iy); ++attempt)
      {
        ix += jitter(*rng) / 3;
        iy += jitter(*rng) / 3;
      }
      predictor.visibleCells(prepared, {truth.centreX(ix), truth.centreY(iy), 0.0}, &cells);
      for (const auto& c : cells)
        if (truth.inside(c.first, c.second))
          known.values[known.index(c.first, c.second)] = truth.values[truth.index(c.first, c.second)];
    }
  return known;
}

/// Candidate sensor poses: random explored empty cells clear of obstacles (any cell of an unknown map), random
/// headings.
std::vector<Pose2D> candidates(const PlanningGrid& known, MapKind kind, int count, std::mt19937* rng)
{
  std::vector<std::pair<int, int>> free;
  for (int iy = 0; iy < known.height; ++iy)
    for (int ix = 0; ix < known.width; ++ix)
      if (kind == kUnknown || (known.empty(ix, iy) && clearOfObstacles(known, ix, iy)))
        free.emplace_back(ix, iy);
  std::uniform_int_distribution<std::size_t> pick(0, free.size() - 1);
  std::uniform_real_distribution<double> frac(0.0, 1.0), yaw(-M_PI, M_PI);
  std::vector<Pose2D> poses;
  for (int k = 0; k < count; ++k)
  {
    const auto& c = free[pick(*rng)];
    poses.push_back({known.origin_x_m + (c.first + frac(*rng)) * kResolutionM,
                     known.origin_y_m + (c.second + frac(*rng)) * kResolutionM, yaw(*rng)});
  }
  return poses;
}

/// One benchmark case's input: the robot's map and the candidates to evaluate on it.
struct Scene
{
  PlanningGrid grid;
  std::vector<Pose2D> candidates;
};

/// The scene of a case, built on first use; the same map for every candidate count.
const Scene& scene(int size_m, MapKind kind, int candidate_count)
{
  static std::map<std::tuple<int, int, int>, std::unique_ptr<Scene>> scenes;
  static std::map<std::pair<int, int>, std::unique_ptr<PlanningGrid>> maps;
  std::unique_ptr<Scene>& s = scenes[{size_m, kind, candidate_count}];
  if (!s)
  {
    std::unique_ptr<PlanningGrid>& map = maps[{size_m, kind}];
    if (!map)
    {
      std::mt19937 rng(static_cast<std::uint32_t>(size_m));
      map = std::make_unique<PlanningGrid>(explore(roomsMap(size_m, &rng), kind, &rng));
    }
    s = std::make_unique<Scene>();
    s->grid = *map;
    std::mt19937 rng(static_cast<std::uint32_t>(7 * size_m + candidate_count));
    s->candidates = candidates(s->grid, kind, candidate_count, &rng);
  }
  return *s;
}

double unseenFraction(const PlanningGrid& g)
{
  return static_cast<double>(std::count_if(g.values.begin(), g.values.end(), [](int8_t v) { return v < 0; })) /
         static_cast<double>(g.values.size());
}

// Args: map_m, kind (MapKind), candidates, coarsening.
void BM_Gain(benchmark::State& state)
{
  const Scene& s =
      scene(static_cast<int>(state.range(0)), static_cast<MapKind>(state.range(1)), static_cast<int>(state.range(2)));
  ViewPredictorConfig config;
  config.coarsening = static_cast<int>(state.range(3));
  const ViewPredictor predictor(config, kResolutionM);
  const PredictionGrid prepared = predictor.prepare(s.grid);
  double total_gain = 0.0;
  for (auto _ : state)
  {
    total_gain = 0.0;
    for (const Pose2D& p : s.candidates)
      total_gain += predictor.gain(prepared, p);
    benchmark::DoNotOptimize(total_gain);
  }
  state.counters["candidates"] = static_cast<double>(s.candidates.size());
  state.counters["mean_gain"] = total_gain / static_cast<double>(s.candidates.size());
}

// Args: map_m, kind, coarsening.
void BM_Prepare(benchmark::State& state)
{
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<MapKind>(state.range(1)), kCandidateCounts[0]);
  ViewPredictorConfig config;
  config.coarsening = static_cast<int>(state.range(2));
  const ViewPredictor predictor(config, kResolutionM);
  for (auto _ : state)
    benchmark::DoNotOptimize(predictor.prepare(s.grid));
  state.counters["grid_cells"] = static_cast<double>(s.grid.values.size());
  state.counters["unseen_pct"] = 100.0 * unseenFraction(s.grid);
}

// Args: map_m, candidates. The robot stands at the first candidate; the candidates are map-expansion views.
void BM_Decision(benchmark::State& state)
{
  const Scene& s = scene(static_cast<int>(state.range(0)), kExplored, static_cast<int>(state.range(1)));
  std::vector<CandidateView> candidates(s.candidates.size());
  for (std::size_t k = 0; k < candidates.size(); ++k)
    candidates[k].pose = s.candidates[k];
  const NextViewPlanner planner;
  ViewPlan plan;
  double positioning_ms = 0.0, prediction_ms = 0.0;
  for (auto _ : state)
  {
    plan = planner.evaluate(s.grid, s.candidates.front(), PlanRequest(), candidates);
    positioning_ms += plan.positioning_time_ms;
    prediction_ms += plan.prediction_time_ms;
    benchmark::DoNotOptimize(plan.chosen);
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["positioning_ms"] = positioning_ms / runs;
  state.counters["prediction_ms"] = prediction_ms / runs;
  state.counters["reachable"] = static_cast<double>(
      std::count_if(plan.candidates.begin(), plan.candidates.end(), [](const CandidateView& c) { return !c.rejected; }));
}

// Args: map_m, kind, part (0: the whole of generate(), 1: extractSegments, 2: extractLines). The robot stands at the
// first candidate, as in BM_Decision.
void BM_Generation(benchmark::State& state)
{
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<MapKind>(state.range(1)), kCandidateCounts[2]);
  const int part = static_cast<int>(state.range(2));
  const CandidateGenerator generator;
  for (auto _ : state)
  {
    if (part == 1)
      benchmark::DoNotOptimize(generator.extractSegments(s.grid));
    else if (part == 2)
      benchmark::DoNotOptimize(generator.extractLines(s.grid));
    else
      benchmark::DoNotOptimize(generator.generate(s.grid, s.candidates.front()));
  }
  const CandidateSet set = generator.generate(s.grid, s.candidates.front());
  state.counters["segments"] = static_cast<double>(set.segments.size());
  state.counters["lines"] = static_cast<double>(set.lines.size());
  double line_length_m = 0.0;
  for (const LineFeature& line : set.lines)
    line_length_m += line.length_m;
  state.counters["line_length_m"] = line_length_m;
  state.counters["candidates"] = static_cast<double>(set.candidates.size());
}

/// The navigator's defaults with view_clearance_m from a case's argument [cm]: 0 (off) or the planner's.
GridNavigatorConfig navigatorConfig(int64_t view_clearance_cm)
{
  GridNavigatorConfig config;
  config.view_clearance_m = 0.01 * static_cast<double>(view_clearance_cm);
  return config;
}

// Args: map_m, view_clearance_cm. Positioning's per-decision preparation: setMap (validity) and setRobot (Dijkstra
// from the first candidate, as in BM_Decision), on a fresh navigator as NextViewPlanner::evaluate does.
void BM_Navigation(benchmark::State& state)
{
  const Scene& s = scene(static_cast<int>(state.range(0)), kExplored, kCandidateCounts[2]);
  const Eigen::Vector2d robot(s.candidates.front().x_m, s.candidates.front().y_m);
  const GridNavigatorConfig config = navigatorConfig(state.range(1));
  for (auto _ : state)
  {
    GridNavigator navigator(config);
    navigator.setMap(s.grid);
    benchmark::DoNotOptimize(navigator.setRobot(robot));
  }
  GridNavigator navigator(config);
  navigator.setMap(s.grid);
  navigator.setRobot(robot);
  std::size_t valid = 0, reachable = 0;
  for (int iy = 0; iy < s.grid.height; ++iy)
    for (int ix = 0; ix < s.grid.width; ++ix)
    {
      valid += navigator.validCell(ix, iy);
      reachable += std::isfinite(navigator.gridPathLengthM(ix, iy));
    }
  state.counters["grid_cells"] = static_cast<double>(s.grid.values.size());
  state.counters["valid_cells"] = static_cast<double>(valid);
  state.counters["reachable_cells"] = static_cast<double>(reachable);
}

// Args: map_m, view_clearance_cm. The positioning checks of 1000 candidates right after setRobot (BM_Navigation's,
// untimed): they share what they learn of the robot's paths, so a navigator reused across iterations would time
// less.
void BM_Positioning(benchmark::State& state)
{
  const Scene& s = scene(static_cast<int>(state.range(0)), kExplored, kCandidateCounts[2]);
  const Eigen::Vector2d robot(s.candidates.front().x_m, s.candidates.front().y_m);
  GridNavigator navigator(navigatorConfig(state.range(1)));
  navigator.setMap(s.grid);
  double total_length_m = 0.0;
  int accepted = 0;
  for (auto _ : state)
  {
    state.PauseTiming();
    navigator.setRobot(robot);
    state.ResumeTiming();
    total_length_m = 0.0;
    accepted = 0;
    for (const Pose2D& p : s.candidates)
    {
      const Positioning positioning = navigator.checkPositioning(p);
      if (positioning.accepted)
      {
        ++accepted;
        total_length_m += positioning.path_length_m;
      }
    }
    benchmark::DoNotOptimize(total_length_m);
  }
  state.counters["candidates"] = static_cast<double>(s.candidates.size());
  state.counters["accepted"] = accepted;
  state.counters["mean_path_m"] = accepted > 0 ? total_length_m / accepted : 0.0;
}

void navigationCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "view_clearance_cm"});
  const int64_t planner_clearance_cm = std::lround(100.0 * NextViewPlannerConfig().navigation.view_clearance_m);
  for (int64_t clearance_cm : { int64_t{ 0 }, planner_clearance_cm })
    for (int size : kMapSizesM)
      b->Args({size, clearance_cm});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
}

void decisionCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "candidates"});
  for (int size : kMapSizesM)
    for (int count : kCandidateCounts)
      b->Args({size, count});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
}

void gainCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "kind", "candidates", "coarsening"});
  for (int size : kMapSizesM)
    for (int count : kCandidateCounts)
      b->Args({size, kExplored, count, 1});
  for (int count : kCandidateCounts)
    b->Args({40, kFresh, count, 1});
  b->Args({40, kUnknown, 1000, 1});
  for (int count : kCandidateCounts)
    b->Args({40, kExplored, count, 2});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
}

void generationCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "kind", "part"});
  for (int part = 0; part < 3; ++part)
  {
    for (int size : kMapSizesM)
      b->Args({size, kExplored, part});
    b->Args({40, kFresh, part});
  }
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
}

void prepareCases(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"map_m", "kind", "coarsening"});
  for (int size : kMapSizesM)
    b->Args({size, kExplored, 1});
  b->Args({40, kExplored, 2});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
}

BENCHMARK(BM_Prepare)->Apply(prepareCases);
BENCHMARK(BM_Gain)->Apply(gainCases);
BENCHMARK(BM_Navigation)->Apply(navigationCases);
BENCHMARK(BM_Positioning)->Apply(navigationCases);
BENCHMARK(BM_Decision)->Apply(decisionCases);
BENCHMARK(BM_Generation)->Apply(generationCases);

/// The console output, then a summary of every stage.
class SummaryReporter : public RecordingReporter
{
public:
  /// Per stage: CPU ms per call, its ratio to the stage's first case, the real time and the counters; then
  /// how the costs grow, and the prediction's share of one decision with 1000 candidates on the 40 m map.
  void printSummary() const
  {
    printStage("Prediction: prepare the grid (once per decision)", "BM_Prepare", {"grid_cells", "unseen_pct"}, true);
    printStage("Prediction: A_k for all candidates", "BM_Gain", {"candidates", "mean_gain"}, true);

    const auto perCandidate = [this](int map_m, int kind, int candidates, int coarsening)
    {
      const std::string args = "map_m:" + std::to_string(map_m) + "/kind:" + std::to_string(kind) +
                               "/candidates:" + std::to_string(candidates) +
                               "/coarsening:" + std::to_string(coarsening);
      return 1e3 * cpuMs("BM_Gain", args) / candidates;
    };
    std::printf("\nPrediction cost per candidate [us, CPU]\n  by map size (explored, 1000 candidates):");
    for (int size : kMapSizesM)
      std::printf("  %d m %.1f", size, perCandidate(size, kExplored, 1000, 1));
    std::printf("\n  by candidate count (explored 40 m):");
    for (int count : kCandidateCounts)
      std::printf("  %d: %.1f", count, perCandidate(40, kExplored, count, 1));
    std::printf("\n  40 m, 1000: fresh map %.1f, unknown map %.1f, explored with coarsening 2 %.1f\n",
                perCandidate(40, kFresh, 1000, 1), perCandidate(40, kUnknown, 1000, 1),
                perCandidate(40, kExplored, 1000, 2));

    printStage("Positioning: setMap + setRobot (once per decision)", "BM_Navigation",
               {"grid_cells", "valid_cells", "reachable_cells"}, true);
    printStage("Positioning: checkPositioning of 1000 candidates", "BM_Positioning",
               {"candidates", "accepted", "mean_path_m"}, true);
    const std::string clearance_cm =
        std::to_string(std::lround(100.0 * NextViewPlannerConfig().navigation.view_clearance_m));
    std::printf("\nThe view clearance's cost on the 40 m map [ms, CPU]: setMap + setRobot %.2f -> %.2f, 1000 checks "
                "%.2f -> %.2f\n",
                cpuMs("BM_Navigation", "map_m:40/view_clearance_cm:0"),
                cpuMs("BM_Navigation", "map_m:40/view_clearance_cm:" + clearance_cm),
                cpuMs("BM_Positioning", "map_m:40/view_clearance_cm:0"),
                cpuMs("BM_Positioning", "map_m:40/view_clearance_cm:" + clearance_cm));
    printStage("Whole decision on given candidates (positioning, prediction, decision)", "BM_Decision",
               {"positioning_ms", "prediction_ms", "reachable"}, true);
    std::printf("\nDecision [ms, CPU] by map size and candidate count:\n  %-10s", "map");
    for (int count : kCandidateCounts)
      std::printf(" %10d", count);
    for (int size : kMapSizesM)
    {
      std::printf("\n  %-10s", (std::to_string(size / kResolutionM > 0 ? static_cast<int>(size / kResolutionM) : 0) +
                                 "^2").c_str());
      for (int count : kCandidateCounts)
        std::printf(" %10.2f",
                    cpuMs("BM_Decision", "map_m:" + std::to_string(size) + "/candidates:" + std::to_string(count)));
    }
    std::printf("\n");

    printStage("Candidate generation (generate(), its boundary segments, its line features)", "BM_Generation",
               {"segments", "lines", "candidates"}, true);
    std::printf("\nGeneration [ms, CPU] by map size (explored): whole / segments / lines\n");
    for (int size : kMapSizesM)
    {
      const auto part = [&](int p)
      { return cpuMs("BM_Generation", "map_m:" + std::to_string(size) + "/kind:0/part:" + std::to_string(p)); };
      std::printf("  %d m: %.2f / %.2f / %.2f\n", size, part(0), part(1), part(2));
    }

    const double prepare = cpuMs("BM_Prepare", "map_m:40/kind:0/coarsening:1");
    const double gains = cpuMs("BM_Gain", "map_m:40/kind:0/candidates:1000/coarsening:1");
    if (prepare > 0.0 && gains > 0.0)
      std::printf(
          "\nPrediction in one decision, 1000 candidates on the 40 m map (800 x 800 cells) [ms, CPU]: "
          "prepare %.2f + gains %.2f = %.2f; the whole decision's budget is 20\n",
          prepare, gains, prepare + gains);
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
