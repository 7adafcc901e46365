// Throughput of the sensing chain (detect both images, triangulate) against OpenCV block matching (what
// stereo_image_proc runs) and a plain read of the two images, on the same simulated pair, one thread.
//
//   sensing_bench                       # all benchmarks, then a summary of pairs per second and ratios
//   sensing_bench --benchmark_filter=Chain
//
// The images are rendered once per resolution, outside the timed loops.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <pcl/filters/statistical_outlier_removal.h>

#include "trinocular_nbv/core/cloud_filter.h"
#include "trinocular_nbv/core/stripe_detector.h"
#include "trinocular_nbv/core/stripe_triangulator.h"
#include "trinocular_nbv/core/trinocular_simulator.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{
namespace
{

// A wall about 1.4 m ahead of the cameras (they sit 0.07 m ahead of the base) and a box at about 1 m
// in front of it, left of centre.
constexpr char kWorldYaml[] = R"(format: 1
name: sensing_bench
wall_height: 2.0
walls:
  - points: [[1.52, -3.0], [1.52, 3.0]]
    thickness: 0.1
obstacles:
  - points: [[0.95, 0.05], [1.25, 0.05], [1.25, 0.35], [0.95, 0.35]]
    height: 1.2
start: [0.0, 0.0, 0.0]
)";

/// One rendered stereo pair and its calibration.
struct SensingData
{
  cv::Mat left;
  cv::Mat right;
  StereoCalibration stereo;
  ProjectorCalibration projector;
};

const SensingData& sensingData(int width_px, int height_px)
{
  static std::map<std::pair<int, int>, SensingData> cache;
  const auto key = std::make_pair(width_px, height_px);
  auto it = cache.find(key);
  if (it == cache.end())
  {
    const auto world = std::make_shared<const World>(parseWorld(kWorldYaml));
    TrinocularSensorConfig config;
    config.width_px = width_px;
    config.height_px = height_px;
    TrinocularSimulator simulator(world, config, HeadKinematics::defaults(), 1);
    SensingData data;
    simulator.render(world->start, 0.0, 0.0, &data.left, &data.right);
    data.stereo = simulator.stereoCalibration();
    data.projector = simulator.projectorCalibration();
    it = cache.emplace(key, std::move(data)).first;
  }
  return it->second;
}

void setPairRate(benchmark::State& state)
{
  state.counters["pairs_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                     benchmark::Counter::kIsRate);
}

/// The whole chain: detect in both images, match and triangulate.
void BM_TrinocularChain(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const StripeDetector detector;
  const StripeTriangulator triangulator(data.stereo, data.projector);
  std::vector<TriangulatedPoint> points;
  TriangulationStats stats;
  for (auto _ : state)
  {
    const std::vector<StripePeak> left = detector.detect(data.left);
    const std::vector<StripePeak> right = detector.detect(data.right);
    triangulator.triangulate(left, right, &points, &stats);
    benchmark::DoNotOptimize(points.data());
  }
  setPairRate(state);
  state.counters["peaks"] = stats.left_peaks + stats.right_peaks;
  state.counters["points"] = stats.points;
  state.counters["stripes"] = stats.stripes_found;
}

/// Detection in one image.
void BM_DetectOneImage(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const StripeDetector detector;
  std::size_t peaks = 0;
  for (auto _ : state)
  {
    const std::vector<StripePeak> found = detector.detect(data.left);
    peaks = found.size();
    benchmark::DoNotOptimize(found.data());
  }
  state.counters["peaks"] = static_cast<double>(peaks);
}

/// Matching and triangulation of the peaks of one pair.
void BM_Triangulate(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const StripeDetector detector;
  const std::vector<StripePeak> left = detector.detect(data.left);
  const std::vector<StripePeak> right = detector.detect(data.right);
  const StripeTriangulator triangulator(data.stereo, data.projector);
  std::vector<TriangulatedPoint> points;
  TriangulationStats stats;
  for (auto _ : state)
  {
    triangulator.triangulate(left, right, &points, &stats);
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["points"] = stats.points;
  state.counters["ambiguous"] = stats.ambiguous_peaks;
}

/**
 * stereo_image_proc's dense path: block matching with its default parameters over the disparity range
 * of the same working range (0.4 to 3 m), the fixed-point disparity converted to float, then
 * reprojection of every pixel to 3D.
 */
void BM_StereoBM(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const double f = data.stereo.P_left(0, 0);
  const double tx = data.stereo.P_right(0, 3) / data.stereo.P_right(0, 0);  // -baseline [m]
  const double f_baseline = -f * tx;
  const int min_disparity = static_cast<int>(f_baseline / 3.0) / 16 * 16;
  const int disparities = (static_cast<int>(f_baseline / 0.4) - min_disparity + 16) / 16 * 16;
  cv::Ptr<cv::StereoBM> matcher = cv::StereoBM::create(disparities, 15);
  matcher->setMinDisparity(min_disparity);
  matcher->setPreFilterSize(9);
  matcher->setPreFilterCap(31);
  matcher->setTextureThreshold(10);
  matcher->setUniquenessRatio(15);
  matcher->setSpeckleWindowSize(100);
  matcher->setSpeckleRange(4);
  // Q as cv::stereoRectify builds it: (x, y, d, 1) -> (X, Y, Z, W).
  const double cx = data.stereo.P_left(0, 2);
  const double cy = data.stereo.P_left(1, 2);
  const double cx_right = data.stereo.P_right(0, 2);
  const cv::Matx44d Q(1.0, 0.0, 0.0, -cx, 0.0, 1.0, 0.0, -cy, 0.0, 0.0, 0.0, f, 0.0, 0.0, -1.0 / tx,
                      (cx - cx_right) / tx);
  cv::Mat disparity_fixed;
  cv::Mat disparity;
  cv::Mat points;
  for (auto _ : state)
  {
    matcher->compute(data.left, data.right, disparity_fixed);
    disparity_fixed.convertTo(disparity, CV_32F, 1.0 / 16.0);
    cv::reprojectImageTo3D(disparity, points, Q, true);
    benchmark::DoNotOptimize(points.data);
  }
  setPairRate(state);
  state.counters["valid_disparities"] = cv::countNonZero(disparity >= static_cast<float>(min_disparity));
}

/// The simulator rendering both cameras of the bench scene (ray casting, shading, stripes, noise).
void BM_RenderPair(benchmark::State& state)
{
  const auto world = std::make_shared<const World>(parseWorld(kWorldYaml));
  TrinocularSensorConfig config;
  config.width_px = static_cast<int>(state.range(0));
  config.height_px = static_cast<int>(state.range(1));
  TrinocularSimulator simulator(world, config, HeadKinematics::defaults(), 1);
  cv::Mat left, right;
  for (auto _ : state)
  {
    simulator.render(world->start, 0.0, 0.0, &left, &right);
    benchmark::DoNotOptimize(left.data);
  }
  setPairRate(state);
}

/// The pair's triangulated cloud as the filter receives it, and the optical-to-base_link transform.
pcl::PointCloud<StripePointXYZ> pairCloud(const SensingData& data)
{
  const StripeDetector detector;
  const StripeTriangulator triangulator(data.stereo, data.projector);
  std::vector<TriangulatedPoint> points;
  triangulator.triangulate(detector.detect(data.left), detector.detect(data.right), &points, nullptr);
  pcl::PointCloud<StripePointXYZ> cloud;
  for (const TriangulatedPoint& p : points)
  {
    StripePointXYZ q;
    q.getVector3fMap() = p.point_m;
    q.intensity = p.intensity;
    q.stripe = p.stripe;
    cloud.push_back(q);
  }
  return cloud;
}

Eigen::Isometry3f opticalToBase()
{
  const HeadKinematics head = HeadKinematics::defaults();
  return (head.T_base_tilt(0.0, 0.0) * head.T_tilt_left).cast<float>();
}

/// The filter stage with its defaults: transform, height band, voxel grid, radius outliers.
void BM_CloudFilter(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const pcl::PointCloud<StripePointXYZ> cloud = pairCloud(data);
  const CloudFilter filter{CloudFilterConfig()};
  const Eigen::Isometry3f T_base_optical = opticalToBase();
  pcl::PointCloud<StripePointXYZ> filtered;
  CloudFilterStats stats;
  for (auto _ : state)
  {
    filter.filter(cloud, T_base_optical, &filtered, &stats);
    benchmark::DoNotOptimize(filtered.data());
  }
  state.counters["points_in"] = static_cast<double>(stats.input);
  state.counters["points_out"] = static_cast<double>(stats.output);
}

/// For scale: PCL's statistical outlier removal alone on the full cloud, the order the filter avoids.
void BM_StatisticalOutliersOnFullCloud(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto xyz = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const StripePointXYZ& p : pairCloud(data))
    xyz->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> outliers;
  outliers.setMeanK(8);
  outliers.setStddevMulThresh(1.0);
  pcl::PointCloud<pcl::PointXYZ> kept;
  for (auto _ : state)
  {
    outliers.setInputCloud(xyz);
    outliers.filter(kept);
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["points_in"] = static_cast<double>(xyz->size());
}

/// The floor: reading every pixel of both images once.
void BM_PlainRead(benchmark::State& state)
{
  const SensingData& data = sensingData(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  for (auto _ : state)
  {
    std::uint64_t sum = 0;
    for (const cv::Mat* image : {&data.left, &data.right})
    {
      for (int v = 0; v < image->rows; ++v)
      {
        const std::uint8_t* row = image->ptr<std::uint8_t>(v);
        for (int u = 0; u < image->cols; ++u)
        {
          sum += row[u];
        }
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  setPairRate(state);
}

void resolutions(benchmark::internal::Benchmark* b)
{
  b->Args({640, 480})->Args({1280, 1024})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_TrinocularChain)->Apply(resolutions);
BENCHMARK(BM_DetectOneImage)->Apply(resolutions);
BENCHMARK(BM_Triangulate)->Apply(resolutions);
BENCHMARK(BM_StereoBM)->Apply(resolutions);
BENCHMARK(BM_PlainRead)->Apply(resolutions);
BENCHMARK(BM_CloudFilter)->Apply(resolutions);
BENCHMARK(BM_RenderPair)->Apply(resolutions);
BENCHMARK(BM_StatisticalOutliersOnFullCloud)->Apply(resolutions);

/// The console output, plus the real time per iteration of every run for the summary.
class SummaryReporter : public benchmark::ConsoleReporter
{
public:
  SummaryReporter()
    : ConsoleReporter(isatty(fileno(stdout)) ? benchmark::ConsoleReporter::OO_Defaults
                                             : benchmark::ConsoleReporter::OO_Tabular)
  {
  }

  void ReportRuns(const std::vector<Run>& runs) override
  {
    for (const Run& run : runs)
    {
      if (run.run_type == Run::RT_Iteration && !run.error_occurred)
      {
        const std::string& args = run.run_name.args;
        if (std::find(order_.begin(), order_.end(), args) == order_.end())
        {
          order_.push_back(args);
        }
        seconds_[args][run.run_name.function_name] =
            run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit);
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }

  /// Pairs per second of the chain, StereoBM and the plain read, and the ratios, per resolution; the
  /// filter stage's time per frame beside PCL's statistical outlier removal on the full cloud.
  void printSummary() const
  {
    std::printf("\n%-10s %14s %14s %14s %14s %14s %12s %12s\n", "image", "ours pairs/s", "StereoBM", "plain read",
                "ours/StereoBM", "ours/read", "filter ms", "full SOR ms");
    for (const std::string& args : order_)
    {
      const std::map<std::string, double>& by_name = seconds_.at(args);
      const auto rate = [&](const char* name) {
        const auto it = by_name.find(name);
        return it == by_name.end() ? 0.0 : 1.0 / it->second;
      };
      const auto milliseconds = [&](const char* name) {
        const auto it = by_name.find(name);
        return it == by_name.end() ? 0.0 : 1e3 * it->second;
      };
      const double ours = rate("BM_TrinocularChain");
      const double block_matching = rate("BM_StereoBM");
      const double read = rate("BM_PlainRead");
      if (ours > 0.0 && block_matching > 0.0 && read > 0.0)
      {
        std::printf("%-10s %14.1f %14.1f %14.1f %14.3f %14.4f %12.2f %12.2f\n", args.c_str(), ours, block_matching,
                    read, ours / block_matching, ours / read, milliseconds("BM_CloudFilter"),
                    milliseconds("BM_StatisticalOutliersOnFullCloud"));
      }
    }
  }

private:
  std::vector<std::string> order_;                                // resolutions in the order run
  std::map<std::string, std::map<std::string, double>> seconds_;  // [args][function] -> s per iteration
};

}  // namespace
}  // namespace trinocular_nbv

int main(int argc, char** argv)
{
  // One thread for every contender (OpenCV would spread block matching over all cores).
  cv::setNumThreads(1);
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
