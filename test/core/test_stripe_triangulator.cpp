#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include "trinocular_nbv/core/stripe_detector.h"
#include "trinocular_nbv/core/stripe_triangulator.h"
#include "trinocular_nbv/core/trinocular_simulator.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{
namespace
{

constexpr double kBaselineM = 0.12;
constexpr double kProjectorOffsetM = 0.036;  // 0.3 of the baseline: see the ambiguity note in the simulator
constexpr int kStripes = 31;
constexpr double kFovRad = 50.0 * M_PI / 180.0;

/// The simulator's default rig: rectified pinhole cameras and projector sharing one set of intrinsics.
struct Rig
{
  StereoCalibration stereo;
  ProjectorCalibration projector;
};

CameraIntrinsics pinhole(int width, int height)
{
  CameraIntrinsics camera;
  camera.width_px = width;
  camera.height_px = height;
  camera.fx_px = 0.5 * width / std::tan(0.5 * kFovRad);
  camera.fy_px = camera.fx_px;
  camera.cx_px = 0.5 * (width - 1);
  camera.cy_px = 0.5 * (height - 1);
  return camera;
}

Eigen::Matrix<double, 3, 4> projection(const CameraIntrinsics& camera, double x_offset_m)
{
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  P.leftCols<3>() = camera.K();
  P(0, 3) = -camera.fx_px * x_offset_m;
  return P;
}

Rig simulatorRig(int width = 640, int height = 480)
{
  Rig rig;
  const CameraIntrinsics camera = pinhole(width, height);
  rig.stereo.left = camera;
  rig.stereo.right = camera;
  rig.stereo.P_left = projection(camera, 0.0);
  rig.stereo.P_right = projection(camera, kBaselineM);
  rig.projector.width_px = width;
  rig.projector.height_px = height;
  rig.projector.P = projection(camera, kProjectorOffsetM);
  for (int k = 0; k < kStripes; ++k)
  {
    const double theta = -0.5 * kFovRad + (k + 0.5) * kFovRad / kStripes;
    rig.projector.stripe_columns_px.push_back(camera.cx_px + camera.fx_px * std::tan(theta));
  }
  return rig;
}

/// A stripe point of the scene with its exact peaks in both rectified images.
struct Truth
{
  Eigen::Vector3d point_m;
  int stripe = 0;
  int row = 0;
  double u_left = 0.0;
  double u_right = 0.0;
};

/**
 * Exact stripe points on the plane n' X = d (left rectified frame): for each stripe k and rectified left
 * row v, the intersection of the stripe's light plane, the plane of the row through the left centre and
 * the scene plane. Points outside the range or outside either rectified image are left out.
 */
std::vector<Truth> planeTruth(const Rig& rig, const Eigen::Vector3d& normal, double d)
{
  const Eigen::Matrix<double, 3, 4>& P3 = rig.projector.P;
  const CameraIntrinsics& camera = rig.stereo.left;
  std::vector<Truth> truth;
  for (int v = 0; v < camera.height_px; ++v)
  {
    for (int k = 0; k < kStripes; ++k)
    {
      const Eigen::Vector4d light = P3.row(0).transpose() - rig.projector.stripe_columns_px[k] * P3.row(2).transpose();
      Eigen::Matrix3d A;
      Eigen::Vector3d b;
      A.row(0) = light.head<3>().transpose();
      b(0) = -light(3);
      A.row(1) = Eigen::Vector3d(0.0, rig.stereo.P_left(1, 1), -(v - rig.stereo.P_left(1, 2))).transpose();
      b(1) = 0.0;
      A.row(2) = normal.transpose();
      b(2) = d;
      const Eigen::Vector3d X = A.colPivHouseholderQr().solve(b);
      if (!(X.z() > 0.45 && X.z() < 2.95))
      {
        continue;
      }
      Truth t;
      t.point_m = X;
      t.stripe = k;
      t.row = v;
      const Eigen::Vector3d left = rig.stereo.P_left * X.homogeneous();
      const Eigen::Vector3d right = rig.stereo.P_right * X.homogeneous();
      t.u_left = left.x() / left.z();
      t.u_right = right.x() / right.z();
      if (t.u_left < 0.0 || t.u_left > camera.width_px - 1 || t.u_right < 0.0 || t.u_right > camera.width_px - 1)
      {
        continue;
      }
      truth.push_back(t);
    }
  }
  return truth;
}

/// The truth of a row and stripe, which the caller knows to exist.
const Truth& truthAt(const std::vector<Truth>& truth, int row, int stripe)
{
  const auto it =
      std::find_if(truth.begin(), truth.end(), [&](const Truth& t) { return t.row == row && t.stripe == stripe; });
  if (it == truth.end())
  {
    throw std::logic_error("no truth at that row and stripe");
  }
  return *it;
}

StripePeak peakAt(double u, double v)
{
  StripePeak peak;
  peak.u_px = static_cast<float>(u);
  peak.v_px = static_cast<float>(v);
  peak.amplitude_grey = 100.0f;
  peak.width_px = 1.0f;
  return peak;
}

void sortByRowThenColumn(std::vector<StripePeak>* peaks)
{
  std::sort(peaks->begin(), peaks->end(), [](const StripePeak& a, const StripePeak& b) {
    return a.v_px != b.v_px ? a.v_px < b.v_px : a.u_px < b.u_px;
  });
}

/// Peaks of the truth, optionally with Gaussian noise on the columns [px].
void peaksOf(const std::vector<Truth>& truth, double noise_px, std::uint64_t seed, std::vector<StripePeak>* left,
             std::vector<StripePeak>* right)
{
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  left->clear();
  right->clear();
  for (const Truth& t : truth)
  {
    left->push_back(peakAt(t.u_left + (noise_px > 0.0 ? noise(rng) : 0.0), t.row));
    right->push_back(peakAt(t.u_right + (noise_px > 0.0 ? noise(rng) : 0.0), t.row));
  }
  sortByRowThenColumn(left);
  sortByRowThenColumn(right);
}

/// How the output compares with the truth: each point is looked up by (row, stripe).
struct Comparison
{
  int matched = 0;          ///< points whose (row, stripe) is a truth
  int wrong = 0;            ///< points with no truth of their row and stripe, or far from it
  double max_error_m = 0.0; ///< largest distance of a matched point from its truth
  double sum_sq_dz_m2 = 0.0;  ///< sum of squared depth errors of the matched points
  double sum_z4_m4 = 0.0;     ///< sum of Z^4 of their truths (for the expected depth error)
};

Comparison compare(const Rig& rig, const std::vector<Truth>& truth, const std::vector<TriangulatedPoint>& points,
                   double wrong_beyond_m)
{
  std::map<std::pair<int, int>, Eigen::Vector3d> by_row_stripe;
  for (const Truth& t : truth)
  {
    by_row_stripe[{t.row, t.stripe}] = t.point_m;
  }
  Comparison c;
  for (const TriangulatedPoint& p : points)
  {
    const Eigen::Vector3d X = p.point_m.cast<double>();
    const int row = static_cast<int>(std::lround(rig.stereo.P_left(1, 1) * X.y() / X.z() + rig.stereo.P_left(1, 2)));
    const auto it = by_row_stripe.find({row, p.stripe});
    if (it == by_row_stripe.end() || (it->second - X).norm() > wrong_beyond_m)
    {
      ++c.wrong;
      continue;
    }
    ++c.matched;
    c.max_error_m = std::max(c.max_error_m, (it->second - X).norm());
    c.sum_sq_dz_m2 += std::pow(it->second.z() - X.z(), 2);
    c.sum_z4_m4 += std::pow(it->second.z(), 4);
  }
  return c;
}

/**
 * A plane and the fraction of its stripe points that must be recovered at the default stripe tolerance
 * (0.3 px) and at a loose one (0.8 px).
 *
 * Not all are: a wrong pair (left stripe i, right stripe j) reprojects to u3 = 0.7 u_i + 0.3 u_j +
 * 0.21 (s_i - s_j) in the projector (s the true disparities), which misses the stripes by 0.1 spacing on
 * a fronto-parallel plane only where the stripes are evenly spaced. Their columns follow tan(theta), so
 * near the edge of the field the pairs j = i - 7 (depth about 0.41 to 0.45 m) come within 0.19 to 0.71 px
 * of a stripe; on a slanted plane the disparity term moves u3 anywhere. Such wrong pairs form continuous
 * stripes of their own, so the continuity check keeps them: the left peaks have two supported partners
 * and are dropped as ambiguous: lost, never wrong.
 */
struct Scene
{
  const char* name;
  Eigen::Vector3d normal;
  double d;
  double recovered_default;
  double recovered_loose;
};

constexpr double kLooseTolerancePx = 0.8;

std::vector<Scene> scenes()
{
  // Fronto-parallel planes at the paper's ranges and a plane slanted by 40 degrees about the vertical.
  const double slant = 40.0 * M_PI / 180.0;
  return {{"plane 0.7 m", Eigen::Vector3d::UnitZ(), 0.7, 1.0, 1.0},
          {"plane 1.4 m", Eigen::Vector3d::UnitZ(), 1.4, 0.99, 0.85},
          {"plane 2.1 m", Eigen::Vector3d::UnitZ(), 2.1, 0.95, 0.85},
          {"slanted 40 deg at 1.4 m", Eigen::Vector3d(std::sin(slant), 0.0, std::cos(slant)), 1.4 * std::cos(slant),
           0.85, 0.6}};
}

/// The default config without the surface check, for hand-made peaks of a single stripe.
StripeTriangulatorConfig singleStripeConfig()
{
  StripeTriangulatorConfig config;
  config.neighbour_depth_fraction = 0.0;
  return config;
}

/// Without the continuity check as well, for hand-made peaks in a single row.
StripeTriangulatorConfig singleRowConfig()
{
  StripeTriangulatorConfig config = singleStripeConfig();
  config.continuity_rows = 0;
  return config;
}

TEST(StripeTriangulator, RecoversExactPeaksOfPlanes)
{
  const Rig rig = simulatorRig();
  StripeTriangulatorConfig loose;
  loose.stripe_tolerance_px = kLooseTolerancePx;
  for (const bool is_loose : {false, true})
  {
    const StripeTriangulator triangulator(rig.stereo, rig.projector,
                                          is_loose ? loose : StripeTriangulatorConfig());
    for (const Scene& scene : scenes())
    {
      const std::vector<Truth> truth = planeTruth(rig, scene.normal, scene.d);
      ASSERT_GT(truth.size(), 3000u) << scene.name;
      std::vector<StripePeak> left;
      std::vector<StripePeak> right;
      peaksOf(truth, 0.0, 0, &left, &right);
      std::vector<TriangulatedPoint> points;
      TriangulationStats stats;
      const auto start = std::chrono::steady_clock::now();
      triangulator.triangulate(left, right, &points, &stats);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      const Comparison c = compare(rig, truth, points, 1e-4);
      std::set<int> stripes;
      for (const TriangulatedPoint& p : points)
      {
        stripes.insert(p.stripe);
      }
      std::printf("[ EXACT    ] tolerance %.1f px, %-24s %d of %zu recovered, %d wrong, largest error %.2g m; "
                  "%d candidate pairs, %d rejected, %d ambiguous, %d isolated; %.2f ms\n",
                  triangulator.config().stripe_tolerance_px, scene.name, c.matched, truth.size(), c.wrong,
                  c.max_error_m, stats.candidate_pairs, stats.rejected_pairs, stats.ambiguous_peaks,
                  stats.isolated_peaks, ms);
      EXPECT_EQ(c.wrong, 0) << scene.name;
      EXPECT_LT(c.max_error_m, 1e-4) << scene.name;
      EXPECT_GE(c.matched, (is_loose ? scene.recovered_loose : scene.recovered_default) * truth.size()) << scene.name;
      EXPECT_LE(static_cast<int>(truth.size()) - c.matched,
                stats.ambiguous_peaks + stats.isolated_peaks + stats.off_surface)
          << "lost points are ambiguous, isolated or off the surface";
      EXPECT_EQ(stats.left_peaks, static_cast<int>(left.size()));
      EXPECT_EQ(stats.right_peaks, static_cast<int>(right.size()));
      EXPECT_EQ(stats.points, static_cast<int>(points.size()));
      EXPECT_EQ(stats.stripes_found, static_cast<int>(stripes.size()));
      EXPECT_GE(stats.candidate_pairs, stats.points + stats.rejected_pairs);
    }
  }
}

TEST(StripeTriangulator, NoisyPeaksGiveTheExpectedDepthError)
{
  const Rig rig = simulatorRig();
  const StripeTriangulator triangulator(rig.stereo, rig.projector);
  const double f_baseline = rig.stereo.P_left(0, 0) * kBaselineM;
  for (const double noise_px : {0.05, 0.11})  // the detector's bound at about 1.4 m and at 3 m
  {
    for (const Scene& scene : scenes())
    {
      const std::vector<Truth> truth = planeTruth(rig, scene.normal, scene.d);
      std::vector<StripePeak> left;
      std::vector<StripePeak> right;
      peaksOf(truth, noise_px, 17, &left, &right);
      std::vector<TriangulatedPoint> points;
      triangulator.triangulate(left, right, &points, nullptr);
      // dZ = Z^2 / (f B) * d_disparity, the disparity noise sqrt(2) times the peak noise. A pair with a
      // gross error (a wrong match) would be far beyond 8 times that.
      const double rough_rms = std::pow(scene.d / scene.normal.z(), 2) / f_baseline * std::sqrt(2.0) * noise_px;
      const Comparison c = compare(rig, truth, points, 8.0 * rough_rms + 1e-4);
      const int found = std::max(c.matched, 1);
      const double expected_rms = std::sqrt(c.sum_z4_m4 / found) / f_baseline * std::sqrt(2.0) * noise_px;
      const double rms = std::sqrt(c.sum_sq_dz_m2 / found);
      std::printf("[ NOISY    ] peak noise %.2f px, %-24s %d of %zu recovered, %d wrong; depth RMS %.2f mm "
                  "(expected %.2f mm)\n",
                  noise_px, scene.name, c.matched, truth.size(), c.wrong, 1e3 * rms, 1e3 * expected_rms);
      EXPECT_EQ(c.wrong, 0) << scene.name;
      EXPECT_GE(c.matched, (scene.recovered_default - 0.02) * truth.size()) << scene.name;
      EXPECT_LT(rms, 1.15 * expected_rms) << scene.name;
      EXPECT_GT(rms, 0.85 * expected_rms) << scene.name;
    }
  }
}

TEST(StripeTriangulator, SpuriousPeaksAreRejected)
{
  // A spurious peak (noise, a reflection) in one image either finds no partner passing the test, or
  // makes the partner it finds ambiguous, or, where the true partner of that peak is unclaimed (its
  // own left peak ambiguous), passes with it alone: a wrong point, off the surface. Without the
  // continuity check such points get through; with it they are isolated (a spurious peak has no
  // neighbours of its stripe in the adjacent rows) and dropped.
  const Rig rig = simulatorRig();
  const StripeTriangulator checking(rig.stereo, rig.projector);
  const StripeTriangulator unchecked(rig.stereo, rig.projector, singleRowConfig());
  for (const Scene& scene : scenes())
  {
    const std::vector<Truth> truth = planeTruth(rig, scene.normal, scene.d);
    std::vector<StripePeak> left;
    std::vector<StripePeak> right;
    peaksOf(truth, 0.0, 0, &left, &right);
    std::vector<TriangulatedPoint> clean;
    checking.triangulate(left, right, &clean, nullptr);
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> column(0.0, rig.stereo.left.width_px - 1.0);
    for (int side = 0; side < 2; ++side)
    {
      std::vector<StripePeak> spurious = side == 0 ? left : right;
      for (int v = 0; v < rig.stereo.left.height_px; ++v)
      {
        spurious.push_back(peakAt(column(rng), v));
        spurious.push_back(peakAt(column(rng), v));
      }
      sortByRowThenColumn(&spurious);
      for (const StripeTriangulator* triangulator : {&unchecked, &checking})
      {
        std::vector<TriangulatedPoint> points;
        TriangulationStats stats;
        triangulator->triangulate(side == 0 ? spurious : left, side == 0 ? right : spurious, &points, &stats);
        const Comparison c = compare(rig, truth, points, 1e-4);
        const bool checked = triangulator == &checking;
        std::printf("[ SPURIOUS ] %-24s %d spurious %s peaks, continuity %s: %d of %zu points kept, %d wrong, "
                    "%d ambiguous, %d isolated\n",
                    scene.name, 2 * rig.stereo.left.height_px, side == 0 ? "left" : "right",
                    checked ? "on " : "off", c.matched, truth.size(), c.wrong, stats.ambiguous_peaks,
                    stats.isolated_peaks);
        if (checked)
        {
          EXPECT_EQ(c.wrong, 0) << scene.name;
          EXPECT_GE(c.matched, 0.985 * clean.size()) << scene.name << ": 2 spurious peaks a row cost under 1.5 %";
          EXPECT_LE(static_cast<int>(truth.size()) - c.matched,
                    stats.ambiguous_peaks + stats.isolated_peaks + stats.off_surface)
              << "a lost point is an ambiguous, isolated or off-surface one";
        }
      }
    }
  }
}

/// Two peaks in the other image on the epipolar line of one peak, both passing the test.
TEST(StripeTriangulator, AmbiguousMatchesAreDropped)
{
  const Rig rig = simulatorRig();
  const StripeTriangulator triangulator(rig.stereo, rig.projector, singleRowConfig());
  const double v = 200.0;
  // The left ray through u1 meets stripes k and k + 1 of the projector at two depths; a right peak at
  // each of those depths passes the test with the same left peak.
  const std::vector<Truth> near_plane = planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.0);
  const Truth& t = *std::find_if(near_plane.begin(), near_plane.end(),
                                 [&](const Truth& c) { return c.row == static_cast<int>(v) && c.stripe == 15; });
  const double fx = rig.stereo.P_left(0, 0);
  const auto right_u_for_stripe = [&](double u_left, int k) {
    // Along the left ray X = Z ((u - cx) / fx, ...), u3 = u_left + fx * offset / Z: solve for Z.
    const double z = fx * kProjectorOffsetM / (u_left - rig.projector.stripe_columns_px[k]);
    return u_left - fx * kBaselineM / z;
  };
  const auto left_u_for_stripe = [&](double u_right, int k) {
    // Along the right ray u_left = u_right + fx B / Z and u3 = u_left - fx offset / Z.
    const double z = fx * (kBaselineM - kProjectorOffsetM) / (rig.projector.stripe_columns_px[k] - u_right);
    return u_right + fx * kBaselineM / z;
  };
  std::vector<TriangulatedPoint> points;
  TriangulationStats stats;

  const std::vector<StripePeak> one_left = {peakAt(t.u_left, v)};
  const std::vector<StripePeak> two_right = {peakAt(right_u_for_stripe(t.u_left, 14), v),
                                             peakAt(right_u_for_stripe(t.u_left, 15), v)};
  triangulator.triangulate(one_left, two_right, &points, &stats);
  EXPECT_TRUE(points.empty());
  EXPECT_EQ(stats.candidate_pairs, 2);
  EXPECT_EQ(stats.rejected_pairs, 0);
  EXPECT_EQ(stats.ambiguous_peaks, 1);

  const std::vector<StripePeak> two_left = {peakAt(left_u_for_stripe(t.u_right, 15), v),
                                            peakAt(left_u_for_stripe(t.u_right, 16), v)};
  const std::vector<StripePeak> one_right = {peakAt(t.u_right, v)};
  triangulator.triangulate(two_left, one_right, &points, &stats);
  EXPECT_TRUE(points.empty());
  EXPECT_EQ(stats.candidate_pairs, 2);
  EXPECT_EQ(stats.rejected_pairs, 0);
  EXPECT_EQ(stats.ambiguous_peaks, 2);

  // Either pair alone is a point.
  triangulator.triangulate(one_left, {two_right[1]}, &points, &stats);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].stripe, 15);
  EXPECT_LT((points[0].point_m.cast<double>() - t.point_m).norm(), 1e-4);
}

/// Where the true partner of a left peak is missing, a wrong partner can pass alone: a point far off.
TEST(StripeTriangulator, IsolatedMatchesAreDropped)
{
  const Rig rig = simulatorRig();
  const std::vector<Truth> truth = planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.4);
  // In row 200 the left peak of stripe 15 goes undetected and a spurious left peak appears where the
  // ray through it meets stripe 16 at the depth of stripe 15's right peak (about 0.95 m): the pair
  // passes, and that right peak has no other claimant.
  const Truth& t = truthAt(truth, 200, 15);
  const double fx = rig.stereo.P_left(0, 0);
  const double z_wrong = fx * (kBaselineM - kProjectorOffsetM) / (rig.projector.stripe_columns_px[16] - t.u_right);
  std::vector<StripePeak> left;
  std::vector<StripePeak> right;
  peaksOf(truth, 0.0, 0, &left, &right);
  const auto undetected = std::find_if(left.begin(), left.end(), [&](const StripePeak& p) {
    return p.v_px == t.row && std::abs(p.u_px - t.u_left) < 1e-3;
  });
  ASSERT_TRUE(undetected != left.end());
  left.erase(undetected);
  left.push_back(peakAt(t.u_right + fx * kBaselineM / z_wrong, t.row));
  sortByRowThenColumn(&left);

  for (const bool checked : {false, true})
  {
    const StripeTriangulator triangulator(rig.stereo, rig.projector,
                                          checked ? StripeTriangulatorConfig() : singleRowConfig());
    std::vector<TriangulatedPoint> points;
    TriangulationStats stats;
    triangulator.triangulate(left, right, &points, &stats);
    const Comparison c = compare(rig, truth, points, 1e-4);
    const auto wrong = std::find_if(points.begin(), points.end(), [&](const TriangulatedPoint& p) {
      return std::abs(p.point_m.z() - z_wrong) < 1e-3;
    });
    if (checked)
    {
      EXPECT_EQ(c.wrong, 0);
      EXPECT_TRUE(wrong == points.end());
      EXPECT_EQ(stats.isolated_peaks, 1);
    }
    else
    {
      ASSERT_EQ(c.wrong, 1);
      ASSERT_TRUE(wrong != points.end());
      EXPECT_EQ(wrong->stripe, 16);
      EXPECT_EQ(stats.isolated_peaks, 0);
    }
    EXPECT_EQ(c.matched, static_cast<int>(truth.size()) - 1);
  }
}

/// Two passing partners, of which only the true one continues the stripe in the neighbouring rows.
TEST(StripeTriangulator, ContinuityResolvesAmbiguity)
{
  const Rig rig = simulatorRig();
  const std::vector<Truth> plane = planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.0);
  std::vector<Truth> truth;
  std::copy_if(plane.begin(), plane.end(), std::back_inserter(truth),
               [](const Truth& c) { return c.stripe == 15 && c.row >= 198 && c.row <= 202; });
  ASSERT_EQ(truth.size(), 5u);
  std::vector<StripePeak> left;
  std::vector<StripePeak> right;
  peaksOf(truth, 0.0, 0, &left, &right);
  // In row 200 a right peak (spurious, or of another surface) where the left ray of stripe 15 meets
  // stripe 14: it passes the test with that left peak, at another depth.
  const Truth& t = truth[2];
  const double fx = rig.stereo.P_left(0, 0);
  const double z_wrong = fx * kProjectorOffsetM / (t.u_left - rig.projector.stripe_columns_px[14]);
  right.push_back(peakAt(t.u_left - fx * kBaselineM / z_wrong, t.row));
  sortByRowThenColumn(&right);

  std::vector<TriangulatedPoint> points;
  TriangulationStats stats;
  StripeTriangulator(rig.stereo, rig.projector, singleRowConfig()).triangulate(left, right, &points, &stats);
  EXPECT_EQ(points.size(), 4u);
  EXPECT_EQ(stats.ambiguous_peaks, 1) << "without the check, row 200 has two passing partners";

  StripeTriangulator(rig.stereo, rig.projector, singleStripeConfig()).triangulate(left, right, &points, &stats);
  ASSERT_EQ(points.size(), 5u);
  EXPECT_EQ(stats.ambiguous_peaks, 0);
  EXPECT_EQ(stats.isolated_peaks, 0);
  const Comparison c = compare(rig, truth, points, 1e-4);
  EXPECT_EQ(c.matched, 5);
  EXPECT_EQ(c.wrong, 0);
}

/// A true stripe is supported only by the same stripe, at a similar column and depth, in a near row.
TEST(StripeTriangulator, ContinuityNeedsSameStripeNearby)
{
  const Rig rig = simulatorRig();
  const std::vector<Truth> plane = planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.0);
  const auto at = [&](int row, int stripe) { return truthAt(plane, row, stripe); };
  const auto count = [&](const std::vector<Truth>& truth, const StripeTriangulatorConfig& config) {
    std::vector<StripePeak> left;
    std::vector<StripePeak> right;
    peaksOf(truth, 0.0, 0, &left, &right);
    std::vector<TriangulatedPoint> points;
    TriangulationStats stats;
    StripeTriangulator(rig.stereo, rig.projector, config).triangulate(left, right, &points, &stats);
    EXPECT_EQ(stats.isolated_peaks + static_cast<int>(points.size()), static_cast<int>(truth.size()));
    return static_cast<int>(points.size());
  };
  const StripeTriangulatorConfig defaults = singleStripeConfig();
  EXPECT_EQ(count({at(200, 15), at(201, 15)}, defaults), 2);
  EXPECT_EQ(count({at(200, 15), at(202, 15)}, defaults), 2) << "a one-row gap is bridged";
  EXPECT_EQ(count({at(200, 15), at(203, 15)}, defaults), 0) << "beyond continuity_rows";
  EXPECT_EQ(count({at(200, 15), at(201, 16)}, defaults), 0) << "another stripe";
  StripeTriangulatorConfig three_rows = defaults;
  three_rows.continuity_rows = 3;
  EXPECT_EQ(count({at(200, 15), at(203, 15)}, three_rows), 2);

  // The same stripe at another depth (another surface) or shifted in the image does not support.
  const Truth near = at(200, 15);
  const std::vector<Truth> far_plane = planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.1);
  const Truth& far = truthAt(far_plane, 201, 15);
  EXPECT_GT(std::abs(far.u_left - near.u_left), defaults.continuity_column_px);
  EXPECT_EQ(count({near, far}, defaults), 0);
  StripeTriangulatorConfig wide = defaults;
  wide.continuity_column_px = 10.0;
  EXPECT_EQ(count({near, far}, wide), 0) << "depths differ by 10 %";
  wide.continuity_depth_fraction = 0.15;
  EXPECT_EQ(count({near, far}, wide), 2);
}

TEST(StripeTriangulator, SurfaceCheckDropsAWrongStripeFamily)
{
  // Stripe 15 on a plane at 1.4 m is hidden from the right camera, and the right image has instead, in
  // each row, the peak where the left ray crosses stripe 14's light plane (at about 0.66 m): a wrong pair
  // that passes the trinocular test and continues from row to row, so the continuity check keeps it.
  // Beside it in the left image lie stripes 14 and 16 at 1.4 m: not the adjacent stripe at its depth.
  const Rig rig = simulatorRig();
  const int hidden = 15;
  const int wrong_stripe = 14;
  const Eigen::Matrix<double, 3, 4>& P3 = rig.projector.P;
  const Eigen::Vector4d light =
      P3.row(0).transpose() - rig.projector.stripe_columns_px[wrong_stripe] * P3.row(2).transpose();
  std::vector<Truth> truth;
  std::vector<StripePeak> left;
  std::vector<StripePeak> right;
  int wrong_family = 0;
  for (const Truth& t : planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.4))
  {
    left.push_back(peakAt(t.u_left, t.row));
    if (t.stripe != hidden)
    {
      truth.push_back(t);
      right.push_back(peakAt(t.u_right, t.row));
      continue;
    }
    // X = s * ray on the left ray; light' (X, 1) = 0 gives s.
    const Eigen::Vector3d ray((t.u_left - rig.stereo.P_left(0, 2)) / rig.stereo.P_left(0, 0),
                              (t.row - rig.stereo.P_left(1, 2)) / rig.stereo.P_left(1, 1), 1.0);
    const Eigen::Vector3d X = ray * (-light(3) / light.head<3>().dot(ray));
    const Eigen::Vector3d r = rig.stereo.P_right * X.homogeneous();
    right.push_back(peakAt(r.x() / r.z(), t.row));
    ++wrong_family;
  }
  ASSERT_GT(wrong_family, 300);
  sortByRowThenColumn(&left);
  sortByRowThenColumn(&right);

  std::vector<TriangulatedPoint> points;
  StripeTriangulator(rig.stereo, rig.projector).triangulate(left, right, &points, nullptr);
  const Comparison without = compare(rig, truth, points, 1e-3);
  EXPECT_GT(without.wrong, wrong_family / 2) << "the wrong family passes the continuity check";

  StripeTriangulatorConfig checked;
  checked.neighbour_depth_fraction = 0.2;
  TriangulationStats stats;
  StripeTriangulator(rig.stereo, rig.projector, checked).triangulate(left, right, &points, &stats);
  const Comparison with = compare(rig, truth, points, 1e-3);
  std::printf("[ SURFACE  ] wrong family of %d: %d wrong points without the surface check, %d with it; "
              "%d of %zu true points kept, %d off surface\n",
              wrong_family, without.wrong, with.wrong, with.matched, truth.size(), stats.off_surface);
  EXPECT_EQ(with.wrong, 0);
  EXPECT_GE(with.matched, 0.97 * without.matched) << "the true points beside the family stay";
}

/// Raw pixels of a rectified-frame point in a camera with rectification R and intrinsics (K, D).
cv::Point2d rawPixel(const Eigen::Vector3d& X_rect, const Eigen::Matrix3d& R, const CameraIntrinsics& camera)
{
  const Eigen::Vector3d X_raw = R.transpose() * X_rect;
  const std::vector<cv::Point3d> object = {cv::Point3d(X_raw.x(), X_raw.y(), X_raw.z())};
  const cv::Matx33d K(camera.fx_px, 0.0, camera.cx_px, 0.0, camera.fy_px, camera.cy_px, 0.0, 0.0, 1.0);
  const std::vector<double> D(camera.distortion.begin(), camera.distortion.end());
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, cv::Vec3d(0.0, 0.0, 0.0), cv::Vec3d(0.0, 0.0, 0.0), K, D, image);
  return image[0];
}

TEST(StripeTriangulator, UndistortsRawPeaks)
{
  // Raw cameras with plumb-bob distortion, their own camera matrices and small rectifying rotations;
  // the rectified projections are those of the simulator rig.
  Rig rig = simulatorRig();
  rig.stereo.left.distortion = {-0.12, 0.03, 0.0008, -0.0005, 0.0};
  rig.stereo.left.fx_px += 4.0;
  rig.stereo.left.fy_px += 3.0;
  rig.stereo.left.cx_px += 2.5;
  rig.stereo.right.distortion = {-0.10, 0.02, -0.0006, 0.0004, 0.001};
  rig.stereo.right.cx_px -= 3.0;
  rig.stereo.right.cy_px += 1.5;
  rig.stereo.R_left = Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  rig.stereo.R_right = Eigen::AngleAxisd(-0.008, Eigen::Vector3d(0.1, 1.0, -0.2).normalized()).toRotationMatrix();
  const StripeTriangulator triangulator(rig.stereo, rig.projector);
  const Eigen::Vector3d baseline(kBaselineM, 0.0, 0.0);
  for (const Scene& scene : scenes())
  {
    std::vector<Truth> truth;
    std::vector<StripePeak> left;
    std::vector<StripePeak> right;
    for (const Truth& t : planeTruth(rig, scene.normal, scene.d))
    {
      const cv::Point2d l = rawPixel(t.point_m, rig.stereo.R_left, rig.stereo.left);
      const cv::Point2d r = rawPixel(t.point_m - baseline, rig.stereo.R_right, rig.stereo.right);
      const double w = rig.stereo.left.width_px - 1.0;
      const double h = rig.stereo.left.height_px - 1.0;
      if (l.x < 0.0 || l.x > w || l.y < 0.0 || l.y > h || r.x < 0.0 || r.x > w || r.y < 0.0 || r.y > h)
      {
        continue;
      }
      truth.push_back(t);
      left.push_back(peakAt(l.x, l.y));
      right.push_back(peakAt(r.x, r.y));
    }
    ASSERT_GT(truth.size(), 2000u);
    sortByRowThenColumn(&left);
    sortByRowThenColumn(&right);
    std::vector<TriangulatedPoint> points;
    TriangulationStats stats;
    triangulator.triangulate(left, right, &points, &stats);
    const Comparison c = compare(rig, truth, points, 1e-4);
    std::printf("[ DISTORT  ] %-24s %d of %zu recovered, %d wrong, largest error %.2g m\n", scene.name, c.matched,
                truth.size(), c.wrong, c.max_error_m);
    EXPECT_EQ(c.wrong, 0) << scene.name;
    EXPECT_LT(c.max_error_m, 1e-4) << scene.name;
    // The surface check drops a few points of the edge stripes, whose only neighbour left the image.
    EXPECT_GE(c.matched, (scene.recovered_default - 0.01) * truth.size()) << scene.name;
    EXPECT_LE(static_cast<int>(truth.size()) - c.matched, stats.ambiguous_peaks + stats.off_surface) << scene.name;
  }
}

TEST(StripeTriangulator, RejectsInvalidCalibration)
{
  const Rig rig = simulatorRig();
  EXPECT_NO_THROW(StripeTriangulator(rig.stereo, rig.projector));

  Rig zero_baseline = rig;
  zero_baseline.stereo.P_right(0, 3) = 0.0;
  EXPECT_THROW(StripeTriangulator(zero_baseline.stereo, rig.projector), std::invalid_argument);

  Rig swapped = rig;
  swapped.stereo.P_right(0, 3) = -swapped.stereo.P_right(0, 3);  // right camera on the left
  EXPECT_THROW(StripeTriangulator(swapped.stereo, rig.projector), std::invalid_argument);

  EXPECT_THROW(StripeTriangulator(StereoCalibration(), rig.projector), std::invalid_argument);
  EXPECT_THROW(StripeTriangulator(rig.stereo, ProjectorCalibration()), std::invalid_argument);

  Rig no_stripes = rig;
  no_stripes.projector.stripe_columns_px.clear();
  EXPECT_THROW(StripeTriangulator(rig.stereo, no_stripes.projector), std::invalid_argument);

  Rig unordered = rig;
  std::swap(unordered.projector.stripe_columns_px[3], unordered.projector.stripe_columns_px[4]);
  EXPECT_THROW(StripeTriangulator(rig.stereo, unordered.projector), std::invalid_argument);

  Rig nan_camera = rig;
  nan_camera.stereo.left.cx_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(StripeTriangulator(nan_camera.stereo, rig.projector), std::invalid_argument);

  StripeTriangulatorConfig config;
  config.min_range_m = 3.0;
  config.max_range_m = 1.0;
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  config = StripeTriangulatorConfig();
  config.stripe_tolerance_px = 0.0;
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  config = StripeTriangulatorConfig();
  config.continuity_rows = -1;
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  config = StripeTriangulatorConfig();
  config.continuity_column_px = 0.0;
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  config = StripeTriangulatorConfig();
  config.continuity_depth_fraction = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  config = StripeTriangulatorConfig();
  config.neighbour_depth_fraction = -0.1;
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  config.neighbour_depth_fraction = std::numeric_limits<double>::infinity();
  EXPECT_THROW(StripeTriangulator(rig.stereo, rig.projector, config), std::invalid_argument);
  EXPECT_NO_THROW(StripeTriangulator(rig.stereo, rig.projector, singleRowConfig())) << "0 rows: check off";
}

TEST(StripeTriangulator, IgnoresNonFinitePeaks)
{
  const Rig rig = simulatorRig();
  const StripeTriangulator triangulator(rig.stereo, rig.projector);
  const std::vector<Truth> truth = planeTruth(rig, Eigen::Vector3d::UnitZ(), 1.4);
  std::vector<StripePeak> left;
  std::vector<StripePeak> right;
  peaksOf(truth, 0.0, 0, &left, &right);
  std::vector<TriangulatedPoint> clean;
  triangulator.triangulate(left, right, &clean, nullptr);

  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (std::vector<StripePeak>* peaks : {&left, &right})
  {
    peaks->insert(peaks->begin() + 10, peakAt(nan, 100.0));
    peaks->insert(peaks->begin() + 20, peakAt(300.0, nan));
    peaks->push_back(peakAt(inf, 200.0));
    peaks->push_back(peakAt(200.0, -inf));
    StripePeak no_amplitude = peakAt(250.0, 120.0);
    no_amplitude.amplitude_grey = nan;
    peaks->push_back(no_amplitude);
    peaks->push_back(peakAt(300.0, 1e30f));
  }
  std::vector<TriangulatedPoint> dirty;
  TriangulationStats stats;
  triangulator.triangulate(left, right, &dirty, &stats);
  ASSERT_EQ(dirty.size(), clean.size());
  for (std::size_t i = 0; i < clean.size(); ++i)
  {
    EXPECT_EQ(dirty[i].point_m, clean[i].point_m);
    EXPECT_TRUE(dirty[i].point_m.allFinite());
  }
  EXPECT_EQ(stats.left_peaks, static_cast<int>(left.size()));

  // The distorted path hands the peaks to OpenCV: the non-finite ones must not get there.
  Rig distorted = rig;
  distorted.stereo.left.distortion[0] = -0.1;
  const StripeTriangulator undistorting(distorted.stereo, rig.projector);
  EXPECT_NO_THROW(undistorting.triangulate(left, right, &dirty, &stats));
  for (const TriangulatedPoint& p : dirty)
  {
    EXPECT_TRUE(p.point_m.allFinite());
  }
}

TEST(StripeTriangulator, EmptyInputGivesEmptyOutput)
{
  const Rig rig = simulatorRig();
  const StripeTriangulator triangulator(rig.stereo, rig.projector);
  std::vector<TriangulatedPoint> points(3);
  TriangulationStats stats;
  stats.points = 7;
  triangulator.triangulate({}, {}, &points, &stats);
  EXPECT_TRUE(points.empty());
  EXPECT_EQ(stats.left_peaks, 0);
  EXPECT_EQ(stats.right_peaks, 0);
  EXPECT_EQ(stats.candidate_pairs, 0);
  EXPECT_EQ(stats.points, 0);
  EXPECT_EQ(stats.stripes_found, 0);
  EXPECT_EQ(stats.isolated_peaks, 0);
  triangulator.triangulate({peakAt(300.0, 100.0)}, {}, &points, &stats);
  EXPECT_TRUE(points.empty());
  EXPECT_EQ(stats.left_peaks, 1);
  EXPECT_THROW(triangulator.triangulate({}, {}, nullptr, &stats), std::invalid_argument);
}

TEST(StripeTriangulator, KeepsStripeIndexAndIntensity)
{
  const Rig rig = simulatorRig();
  const StripeTriangulator triangulator(rig.stereo, rig.projector, singleRowConfig());
  const std::vector<Truth> truth = planeTruth(rig, Eigen::Vector3d::UnitZ(), 2.1);
  const Truth& t = truth[truth.size() / 2];
  StripePeak left = peakAt(t.u_left, t.row);
  StripePeak right = peakAt(t.u_right, t.row);
  left.amplitude_grey = 40.0f;
  right.amplitude_grey = 60.0f;
  std::vector<TriangulatedPoint> points;
  triangulator.triangulate({left}, {right}, &points, nullptr);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].stripe, t.stripe);
  EXPECT_FLOAT_EQ(points[0].intensity, 50.0f);
  EXPECT_LT((points[0].point_m.cast<double>() - t.point_m).norm(), 1e-4);
}

TEST(StripeTriangulator, HonoursRangeAndRowTolerance)
{
  const Rig rig = simulatorRig();
  const std::vector<Truth> truth = planeTruth(rig, Eigen::Vector3d::UnitZ(), 2.1);
  const Truth& t = truth[truth.size() / 2];
  std::vector<TriangulatedPoint> points;

  StripeTriangulatorConfig near_only = singleRowConfig();
  near_only.max_range_m = 2.0;
  StripeTriangulator(rig.stereo, rig.projector, near_only)
      .triangulate({peakAt(t.u_left, t.row)}, {peakAt(t.u_right, t.row)}, &points, nullptr);
  EXPECT_TRUE(points.empty());

  const StripeTriangulator triangulator(rig.stereo, rig.projector, singleRowConfig());
  triangulator.triangulate({peakAt(t.u_left, t.row)}, {peakAt(t.u_right, t.row + 0.4)}, &points, nullptr);
  EXPECT_EQ(points.size(), 1u);
  triangulator.triangulate({peakAt(t.u_left, t.row)}, {peakAt(t.u_right, t.row + 0.6)}, &points, nullptr);
  EXPECT_TRUE(points.empty());
  triangulator.triangulate({peakAt(t.u_left, t.row + 0.3)}, {peakAt(t.u_right, t.row - 0.15)}, &points, nullptr);
  EXPECT_EQ(points.size(), 1u) << "rows on both sides of an integer boundary";
}

// The whole chain on a rendered wall whose face, at x = 2, is nearer than the working range or beyond it. Searched
// within the working range only, a wrong stripe's pair at a depth inside it was a peak's only candidate: at 0.3 m,
// 1000 of 1261 points lay up to 1.7 m behind the wall (rays through it clear the map), at 2.9 m about 50 points
// stood in front of it.
TEST(StripeTriangulator, SearchingBeyondTheWorkingRangeLeavesNoWrongPoints)
{
  const auto world = std::make_shared<const World>(parseWorld(R"(format: 1
name: wall
wall_height: 2.0
walls:
  - points: [[2.05, -5.0], [2.05, 5.0]]
    thickness: 0.1
start: [0.0, 0.0, 0.0]
)"));
  TrinocularSimulator sim(world, TrinocularSensorConfig(), HeadKinematics::defaults(), 1);
  const StripeDetector detector;
  // Points farther from the face than 5 cm and 2 % of their distance are wrong.
  const auto wrongPoints = [&](const StripeTriangulatorConfig& config, double camera_to_face_m, int* kept) {
    const Pose2D base{2.0 - camera_to_face_m - 0.11, 0.0, 0.0};  // the cameras sit about 0.11 m ahead of the base
    const double tilt_rad = 0.35;
    cv::Mat left, right;
    sim.render(base, 0.0, tilt_rad, &left, &right);
    std::vector<TriangulatedPoint> points;
    StripeTriangulator(sim.stereoCalibration(), sim.projectorCalibration(), config)
        .triangulate(detector.detect(left), detector.detect(right), &points, nullptr);
    const Eigen::Isometry3d T_world_left = sim.T_world_left(base, 0.0, tilt_rad);
    int wrong = 0;
    *kept = 0;
    for (const TriangulatedPoint& p : points)
    {
      const Eigen::Vector3d w = T_world_left * p.point_m.cast<double>();
      if (w.z() < 0.05)
        continue;  // the floor
      ++*kept;
      wrong += std::abs(w.x() - 2.0) > 0.05 + 0.02 * w.x();
    }
    return wrong;
  };
  StripeTriangulatorConfig working_range_only;
  working_range_only.match_min_range_m = working_range_only.min_range_m;
  working_range_only.match_max_range_m = working_range_only.max_range_m;
  StripeTriangulatorConfig from_near;
  from_near.match_min_range_m = 0.25;
  int kept = 0, kept_before = 0;

  // Beyond the range: the default search, to 20 m (an isolated coincidence or two remain).
  EXPECT_LE(wrongPoints(StripeTriangulatorConfig(), 2.9, &kept), 2);
  EXPECT_GT(kept, 2000);
  EXPECT_GT(wrongPoints(working_range_only, 2.9, &kept_before), 40) << "the case is moot";
  // Nearer: searched from 0.25 m (not the default).
  for (const double distance_m : {0.3, 0.35})
  {
    EXPECT_EQ(wrongPoints(from_near, distance_m, &kept), 0) << distance_m << " m";
    EXPECT_GT(kept, 100) << distance_m << " m";
    EXPECT_GT(wrongPoints(working_range_only, distance_m, &kept_before), 400) << distance_m << " m: the case is moot";
  }
  // On a wall inside the range, the search beyond it costs next to no points; the one from 0.25 m makes about
  // a tenth of them ambiguous.
  EXPECT_EQ(wrongPoints(StripeTriangulatorConfig(), 1.0, &kept), 0);
  wrongPoints(working_range_only, 1.0, &kept_before);
  EXPECT_GE(kept, 0.97 * kept_before);
  wrongPoints(from_near, 1.0, &kept);
  EXPECT_GT(kept, 0.8 * kept_before);

  // A search narrower than the working range is refused.
  const auto refused = [&](const StripeTriangulatorConfig& config) {
    try
    {
      StripeTriangulator(sim.stereoCalibration(), sim.projectorCalibration(), config);
    }
    catch (const std::invalid_argument&)
    {
      return true;
    }
    return false;
  };
  StripeTriangulatorConfig narrow;
  narrow.match_min_range_m = narrow.min_range_m + 0.1;
  EXPECT_TRUE(refused(narrow));
  narrow = StripeTriangulatorConfig();
  narrow.match_max_range_m = narrow.max_range_m - 0.1;
  EXPECT_TRUE(refused(narrow));
  narrow.match_max_range_m = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(refused(narrow));
  EXPECT_FALSE(refused(from_near));
}

}  // namespace
}  // namespace trinocular_nbv
