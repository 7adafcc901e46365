#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "trinocular_nbv/core/stripe_detector.h"

namespace trinocular_nbv
{
namespace
{

/// The simulator's noise model (the defaults of TrinocularSensorConfig).
struct NoiseModel
{
  double read_grey = 2.0;     ///< Gaussian read noise sigma
  double speckle = 0.10;      ///< multiplicative speckle sigma of the stripe light
  double clip_grey = 255.0;   ///< 8-bit ceiling
};

using Vector5d = Eigen::Matrix<double, 5, 1>;
using Matrix5d = Eigen::Matrix<double, 5, 5>;

/// A stripe profile s_i = b + slope (i - x0) + a exp(-(i - x0)^2 / (2 w^2)).
struct Profile
{
  double x0 = 0.0;
  double a = 0.0;
  double w = 1.0;
  double b = 40.0;      ///< ambient light at the peak [grey levels]
  double slope = 0.0;   ///< ambient gradient [grey levels / px]

  double stripe(double i) const { return a * std::exp(-(i - x0) * (i - x0) / (2.0 * w * w)); }
  double ambient(double i) const { return b + slope * (i - x0); }
  /// d(stripe)/d(x0, a, w, b0, b1); the last two, the background's, are left to the caller.
  Vector5d stripeGradient(double i) const
  {
    const double dx = i - x0;
    const double g = std::exp(-dx * dx / (2.0 * w * w));
    Vector5d d;
    d << a * g * dx / (w * w), g, a * g * dx * dx / (w * w * w), 0.0, 0.0;
    return d;
  }
};

/// Noisy quantized samples exactly as the simulator forms them: ambient + stripe (1 + speckle n1) +
/// read n2, clipped to [0, 255], rounded.
void render(const Profile& p, const NoiseModel& noise, std::mt19937_64* rng, std::vector<float>* row)
{
  std::normal_distribution<double> normal(0.0, 1.0);
  for (std::size_t i = 0; i < row->size(); ++i)
  {
    const double s = p.stripe(static_cast<double>(i));
    const double value =
        p.ambient(static_cast<double>(i)) + s * (1.0 + noise.speckle * normal(*rng)) + noise.read_grey * normal(*rng);
    (*row)[i] = static_cast<float>(std::round(std::clamp(value, 0.0, noise.clip_grey)));
  }
}

/*
 * Cramer-Rao bounds for the peak centre.
 *
 * For s_i(x0) = b0 + b1 (i - c) + A exp(-(i - x0)^2 / (2 w^2)) (c the centre of the fit window) observed
 * with variance
 * v_i = sigma_n^2 + (k s'_i)^2 + 1/12 (k the speckle fraction, s'_i the stripe part, 1/12 the 8-bit
 * quantization), the Gaussian Fisher information of parameters theta is
 *   F_jl = sum_i (ds_i/dtheta_j)(ds_i/dtheta_l) / v_i + 0.5 sum_i (dv_i/dtheta_j)(dv_i/dtheta_l) / v_i^2,
 * with ds_i/db0 = 1, ds_i/db1 = i - c (the variance depends on the stripe part only), and for x0 alone
 * (A, w, b0, b1 known) sigma(x0) >= 1 / sqrt(F_x0x0).
 *
 * The detector estimates all five of theta = (x0, A, w, b0, b1), so the bound that applies to it is
 * sigma(x0) >= sqrt((F^-1)_x0x0) of the full 5x5 matrix; that one is asserted. It is evaluated on the
 * samples the detector fits (half_window_px either side of the peak, plus the saturated top). The
 * slope's derivative i - c is odd about the window centre, as is ds_i/dx0, so unlike the offset the slope
 * is correlated with x0: estimating it costs some precision, which the printed x0-only bound shows.
 *
 * The Gaussian formula above ignores clipping at 255, which near saturation throws information away;
 * gaussianFisher() evaluates it as written, exactFisher() evaluates the Fisher information of the
 * actual discrete observation (quantized, clipped Gaussian: F_jl = sum_i sum_q dP_iq/dtheta_j
 * dP_iq/dtheta_l / P_iq), which equals the formula away from saturation and is the honest bound at and
 * near it. The test asserts against the exact one and prints both.
 */
/// d(mean)/d(x0, A, w, b0, b1) of sample i of the window [lo, hi].
Vector5d meanGradient(const Profile& p, int i, int lo, int hi)
{
  Vector5d dmean = p.stripeGradient(i);
  dmean(3) = 1.0;
  dmean(4) = i - 0.5 * (lo + hi);
  return dmean;
}

Matrix5d gaussianFisher(const Profile& p, const NoiseModel& noise, int lo, int hi)
{
  Matrix5d f = Matrix5d::Zero();
  for (int i = lo; i <= hi; ++i)
  {
    const double s = p.stripe(i);
    const Vector5d dvar = 2.0 * noise.speckle * noise.speckle * s * p.stripeGradient(i);
    const Vector5d dmean = meanGradient(p, i, lo, hi);
    const double v = noise.read_grey * noise.read_grey + std::pow(noise.speckle * s, 2) + 1.0 / 12.0;
    f += dmean * dmean.transpose() / v + 0.5 * dvar * dvar.transpose() / (v * v);
  }
  return f;
}

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double normalPdf(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI); }

Matrix5d exactFisher(const Profile& p, const NoiseModel& noise, int lo, int hi)
{
  Matrix5d f = Matrix5d::Zero();
  for (int i = lo; i <= hi; ++i)
  {
    const double s = p.stripe(i);
    const double mean = p.ambient(i) + s;
    const double sd = std::hypot(noise.read_grey, noise.speckle * s);
    const Vector5d dsd = noise.speckle * noise.speckle * s * p.stripeGradient(i) / sd;
    const Vector5d dmean = meanGradient(p, i, lo, hi);
    // P(q) = Phi(t_hi) - Phi(t_lo) with t = (edge - mean) / sd; the edges of q = 0 and q = 255 are open.
    const auto edge = [&](double e, double* cdf, Vector5d* dcdf) {
      const double t = (e - mean) / sd;
      *cdf = normalCdf(t);
      *dcdf = normalPdf(t) * (-dmean / sd - t * dsd / sd);
    };
    const int q_lo = std::max(0, static_cast<int>(std::floor(mean - 9.0 * sd)));
    const int q_hi = std::min(static_cast<int>(noise.clip_grey), static_cast<int>(std::ceil(mean + 9.0 * sd)));
    for (int q = q_lo; q <= q_hi; ++q)
    {
      double c_lo = 0.0;
      double c_hi = 1.0;
      Vector5d d_lo = Vector5d::Zero();
      Vector5d d_hi = Vector5d::Zero();
      if (q > 0)
      {
        edge(q - 0.5, &c_lo, &d_lo);
      }
      if (q < noise.clip_grey)
      {
        edge(q + 0.5, &c_hi, &d_hi);
      }
      const double prob = c_hi - c_lo;
      if (prob > 1e-300)
      {
        const Vector5d dprob = d_hi - d_lo;
        f += dprob * dprob.transpose() / prob;
      }
    }
  }
  return f;
}

/// sqrt((F^-1)_00): the bound on x0 when all five parameters are unknown.
double boundAllUnknown(const Matrix5d& f) { return std::sqrt(f.inverse()(0, 0)); }

/// The samples the detector fits for this profile: half_window_px either side of the top, the top
/// being the samples whose mean saturates (or the nearest sample).
void fitWindow(const Profile& p, const NoiseModel& noise, int half, int* lo, int* hi)
{
  int first = static_cast<int>(std::lround(p.x0));
  int last = first;
  while (p.ambient(first - 1) + p.stripe(first - 1) >= noise.clip_grey - 0.5)
  {
    --first;
  }
  while (p.ambient(last + 1) + p.stripe(last + 1) >= noise.clip_grey - 0.5)
  {
    ++last;
  }
  *lo = first - half;
  *hi = last + half;
}

const StripePeak* nearestPeak(const std::vector<StripePeak>& peaks, double u)
{
  const StripePeak* best = nullptr;
  for (const StripePeak& peak : peaks)
  {
    if (best == nullptr || std::abs(peak.u_px - u) < std::abs(best->u_px - u))
    {
      best = &peak;
    }
  }
  return best;
}

TEST(StripeDetector, SubPixelErrorWithinCramerRaoBound)
{
  const StripeDetector detector;
  const NoiseModel noise;
  struct Case
  {
    const char* name;
    double a;
    double w;
    double slope;  ///< ambient gradient [grey levels / px]
  };
  // A = 220 / Z^2 at the paper's ranges and the far limit; 0.7 m already saturates the top; 200 puts the
  // top at 220..260, right at the ceiling. Sigma 1 px is the focused stripe; the last two are out of
  // focus as the simulator blurs them (0.6 px per diopter from 1.2 m, added to the 1 px). The last is the
  // ambient texture compressed on a surface seen at a grazing angle.
  const Case cases[] = {{"Z 0.7 m (saturated)", 220.0 / (0.7 * 0.7), 1.0, 0.0},
                        {"Z 1.4 m", 220.0 / (1.4 * 1.4), 1.0, 0.0},
                        {"Z 2.1 m", 220.0 / (2.1 * 2.1), 1.0, 0.0},
                        {"Z 3.0 m", 220.0 / (3.0 * 3.0), 1.0, 0.0},
                        {"near saturation", 200.0, 1.0, 0.0},
                        {"Z 0.5 m, defocused", 220.0 / (0.5 * 0.5), 1.7, 0.0},
                        {"Z 3.0 m, defocused", 220.0 / (3.0 * 3.0), 1.3, 0.0},
                        {"Z 3.0 m, slope 3/px", 220.0 / (3.0 * 3.0), 1.0, 3.0}};
  constexpr int kTrials = 3000;
  std::mt19937_64 rng(20240601);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::uniform_real_distribution<double> ambient(20.0, 60.0);
  std::vector<float> row(48);
  for (const Case& c : cases)
  {
    double sum_sq_error = 0.0;
    double sum_exact_var = 0.0;
    double sum_gauss_var = 0.0;
    double sum_x0_only_var = 0.0;
    int misses = 0;
    int extras = 0;
    for (int trial = 0; trial < kTrials; ++trial)
    {
      Profile p;
      p.x0 = 24.0 + phase(rng);
      p.a = c.a;
      p.w = c.w;
      p.b = ambient(rng);
      p.slope = c.slope;
      render(p, noise, &rng, &row);
      std::vector<StripePeak> peaks;
      detector.detectRow(row.data(), static_cast<int>(row.size()), 0.0f, &peaks);
      const StripePeak* peak = nearestPeak(peaks, p.x0);
      if (peak == nullptr || std::abs(peak->u_px - p.x0) > 1.5)
      {
        ++misses;
        continue;
      }
      // Noise peaks elsewhere in the row (FlatNoisyRowsGiveFewPeaks measures their rate).
      extras += static_cast<int>(peaks.size()) - 1;
      sum_sq_error += std::pow(peak->u_px - p.x0, 2);

      int lo = 0;
      int hi = 0;
      fitWindow(p, noise, detector.config().half_window_px, &lo, &hi);
      sum_exact_var += std::pow(boundAllUnknown(exactFisher(p, noise, lo, hi)), 2);
      const Matrix5d gauss = gaussianFisher(p, noise, lo, hi);
      sum_gauss_var += std::pow(boundAllUnknown(gauss), 2);
      sum_x0_only_var += 1.0 / gauss(0, 0);
    }
    const int found = kTrials - misses;
    ASSERT_GT(found, 0);
    // Mean squared error against the mean of the per-trial bounds (the phase and background vary).
    const double rms = std::sqrt(sum_sq_error / found);
    const double bound = std::sqrt(sum_exact_var / found);
    std::printf("[ CRB      ] %-20s A %6.1f sigma %.1f: RMS %.4f px, bound (5 params, exact) %.4f px, ratio %.2f; "
                "Gaussian formula 5 params %.4f, x0 only %.4f; missed %d, noise peaks elsewhere %d / %d\n",
                c.name, c.a, c.w, rms, bound, rms / bound, std::sqrt(sum_gauss_var / found),
                std::sqrt(sum_x0_only_var / found), misses, extras, kTrials);
    // A saturated in-focus stripe now and then keeps too few unsaturated samples for five parameters. A
    // stripe under twice the threshold (Z 3 m: its nearest sample, at up to half a pixel, rises some 7 grey
    // levels, 3 noise sigma, above the 14 of the threshold) falls under it a few times in a thousand: the
    // threshold's doing, not the fit's, so it is allowed twice the misses.
    const int allowed_misses = c.a < 2.0 * detector.config().min_amplitude_grey ? kTrials / 250 : kTrials / 500;
    EXPECT_LE(misses, allowed_misses) << c.name;
    EXPECT_LE(rms, 1.5 * bound) << c.name;
  }
}

TEST(StripeDetector, FindsEveryStripeOfARow)
{
  const StripeDetector detector;
  const NoiseModel noise;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  // The weakest stripes 7 grey levels (3.5 sigma of the read noise) above the threshold, whatever it is.
  std::uniform_real_distribution<double> amplitude(detector.config().min_amplitude_grey + 7.0, 300.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  constexpr int kWidth = 640;
  constexpr int kStripes = 31;
  constexpr int kRows = 300;
  int missed = 0;
  int doubled = 0;
  int extra = 0;
  double max_normalised_error = 0.0;
  double sum_sq_normalised = 0.0;
  int found = 0;
  for (int r = 0; r < kRows; ++r)
  {
    // Stripes about 19 px apart as in the simulated images, each with its own amplitude (Z from 0.86 m
    // to about 3.8 m, some saturating) and width (in focus to defocused).
    std::vector<Profile> profiles(kStripes);
    std::vector<double> stripe_light(kWidth, 0.0);
    for (int k = 0; k < kStripes; ++k)
    {
      profiles[k].x0 = 30.0 + 19.0 * k + phase(rng);
      profiles[k].a = amplitude(rng);
      profiles[k].w = 1.0 + 0.3 * (k % 3);
      for (int i = 0; i < kWidth; ++i)
      {
        stripe_light[i] += profiles[k].stripe(i);
      }
    }
    std::vector<float> row(kWidth);
    for (int i = 0; i < kWidth; ++i)
    {
      const double ambient = 40.0 + 20.0 * std::sin(i / 40.0);
      const double value =
          ambient + stripe_light[i] * (1.0 + noise.speckle * normal(rng)) + noise.read_grey * normal(rng);
      row[i] = static_cast<float>(std::round(std::clamp(value, 0.0, 255.0)));
    }
    std::vector<StripePeak> peaks;
    detector.detectRow(row.data(), kWidth, static_cast<float>(r), &peaks);
    int matched = 0;
    for (const Profile& p : profiles)
    {
      int near = 0;
      for (const StripePeak& peak : peaks)
      {
        if (std::abs(peak.u_px - p.x0) < 1.5)
        {
          ++near;
          int lo = 0;
          int hi = 0;
          fitWindow(p, noise, detector.config().half_window_px, &lo, &hi);
          const double bound = boundAllUnknown(exactFisher(p, noise, lo, hi));
          const double normalised = std::abs(peak.u_px - p.x0) / bound;
          max_normalised_error = std::max(max_normalised_error, normalised);
          sum_sq_normalised += normalised * normalised;
          ++found;
          EXPECT_FLOAT_EQ(peak.v_px, static_cast<float>(r));
        }
      }
      missed += near == 0 ? 1 : 0;
      doubled += near > 1 ? 1 : 0;
      matched += near;
    }
    extra += static_cast<int>(peaks.size()) - matched;
  }
  const double rms_normalised = std::sqrt(sum_sq_normalised / std::max(found, 1));
  std::printf("[ ROWS     ] %d stripes x %d rows: %d missed, %d found twice, %d noise peaks; error / bound: RMS "
              "%.2f, largest %.2f\n",
              kStripes, kRows, missed, doubled, extra, rms_normalised, max_normalised_error);
  // The weakest stripes are missed now and then.
  EXPECT_LE(missed, kStripes * kRows / 1000);
  EXPECT_EQ(doubled, 0);
  EXPECT_LE(extra, kRows / 10);
  // Neighbouring tails and the sloped ambient cost a little; the weakest stripes have heavier tails
  // than the bound's Gaussian.
  EXPECT_LT(rms_normalised, 1.5);
  EXPECT_LT(max_normalised_error, 6.0);
}

/// Peaks per row found in rows of ambient light and read noise only.
double falsePeaksPerRow(const StripeDetector& detector, bool textured, std::uint64_t seed)
{
  const NoiseModel noise;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> level(20.0, 60.0);
  constexpr int kWidth = 640;
  constexpr int kRows = 2000;
  std::vector<float> row(kWidth);
  std::size_t false_peaks = 0;
  for (int r = 0; r < kRows; ++r)
  {
    const double flat = level(rng);
    for (int i = 0; i < kWidth; ++i)
    {
      // The ambient texture: smooth, 20..60 grey levels.
      const double ambient = textured ? 40.0 + 20.0 * std::sin(i / (15.0 + r % 30)) : flat;
      row[i] = static_cast<float>(std::round(std::clamp(ambient + noise.read_grey * normal(rng), 0.0, 255.0)));
    }
    std::vector<StripePeak> peaks;
    detector.detectRow(row.data(), kWidth, 0.0f, &peaks);
    false_peaks += peaks.size();
  }
  return static_cast<double>(false_peaks) / kRows;
}

TEST(StripeDetector, FlatNoisyRowsGiveFewPeaks)
{
  // A threshold of 8 grey levels is 4 sigma of the read noise: over the ~200 local maxima of a 640 px row
  // of noise a few in a hundred rows pass. That is a few per image against ~15000 stripe peaks, and the
  // trinocular test rejects them; the default, 6 sigma or more, removes them.
  StripeDetectorConfig permissive;
  permissive.min_amplitude_grey = 8.0;
  const double flat_permissive = falsePeaksPerRow(StripeDetector(permissive), false, 11);
  const double textured_permissive = falsePeaksPerRow(StripeDetector(permissive), true, 12);
  const double flat = falsePeaksPerRow(StripeDetector(), false, 13);
  const double textured = falsePeaksPerRow(StripeDetector(), true, 14);
  std::printf("[ FALSE    ] peaks per 640 px row of noise at 8 grey: flat %.4f, textured %.4f; at the default %.0f "
              "grey: %.4f, %.4f\n",
              flat_permissive, textured_permissive, StripeDetectorConfig().min_amplitude_grey, flat, textured);
  EXPECT_LT(flat_permissive, 0.1);
  EXPECT_LT(textured_permissive, 0.15);
  EXPECT_LT(flat, 0.002);
  EXPECT_LT(textured, 0.005);
}

/**
 * First-order bias of x0 of a weighted least-squares fit on a constant background (the model this
 * detector used before) when the background has a slope: with J the Jacobian of that model in
 * (x0, A, w, b), W the inverse variances and e_i = slope (i - x0) the part of the mean it cannot
 * represent, the bias is ((J' W J)^-1 J' W e)_x0.
 */
double constantBackgroundBias(const Profile& p, const NoiseModel& noise, int lo, int hi)
{
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  for (int i = lo; i <= hi; ++i)
  {
    const Eigen::Vector4d j = meanGradient(p, i, lo, hi).head<4>();
    const double weight = 1.0 / (noise.read_grey * noise.read_grey + std::pow(noise.speckle * p.stripe(i), 2) + 1.0 / 12.0);
    normal += weight * j * j.transpose();
    rhs += weight * j * p.slope * (i - p.x0);
  }
  return normal.ldlt().solve(rhs)(0);
}

TEST(StripeDetector, SlopedBackgroundLeavesCentreUnbiased)
{
  // Weak stripes on ambient texture compressed at a grazing angle: 3 grey levels per pixel either way.
  const StripeDetector detector;
  const NoiseModel noise;
  constexpr int kTrials = 3000;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::vector<float> row(48);
  for (double slope : {3.0, -3.0})
  {
    for (double a : {18.0, 20.0, 25.0})
    {
      double sum_error = 0.0;
      double sum_old_bias = 0.0;
      int found = 0;
      for (int trial = 0; trial < kTrials; ++trial)
      {
        Profile p;
        p.x0 = 24.0 + phase(rng);
        p.a = a;
        p.b = 100.0;  // keeps the sloped row inside [0, 255]
        p.slope = slope;
        render(p, noise, &rng, &row);
        std::vector<StripePeak> peaks;
        detector.detectRow(row.data(), static_cast<int>(row.size()), 0.0f, &peaks);
        EXPECT_LE(peaks.size(), 1u) << "the slope itself is no stripe";
        const StripePeak* peak = nearestPeak(peaks, p.x0);
        if (peak == nullptr || std::abs(peak->u_px - p.x0) > 1.5)
        {
          continue;
        }
        ++found;
        sum_error += peak->u_px - p.x0;
        int lo = 0;
        int hi = 0;
        fitWindow(p, noise, detector.config().half_window_px, &lo, &hi);
        sum_old_bias += constantBackgroundBias(p, noise, lo, hi);
      }
      ASSERT_GT(found, kTrials / 2) << "slope " << slope << " A " << a;
      const double mean_error = sum_error / found;
      std::printf("[ SLOPE    ] slope %+.0f grey/px, A %.0f: found %d / %d, mean error %+.4f px; constant-background "
                  "fit, first order: %+.4f px\n",
                  slope, a, found, kTrials, mean_error, sum_old_bias / found);
      EXPECT_LT(std::abs(mean_error), 0.05) << "slope " << slope << " A " << a;
    }
  }
}

TEST(StripeDetector, SaturatedPlateauGivesOnePeak)
{
  const StripeDetector detector;
  const NoiseModel noise;
  std::mt19937_64 rng(3);
  std::vector<float> row(64);
  const auto peaks_near = [](const std::vector<StripePeak>& peaks, double u) {
    std::vector<StripePeak> near;
    std::copy_if(peaks.begin(), peaks.end(), std::back_inserter(near),
                 [u](const StripePeak& peak) { return std::abs(peak.u_px - u) < 5.0; });
    return near;
  };
  // The near limit, 0.4 m: several samples clip at 255. There the stripe is out of focus (sigma 1.4 to 2
  // px in the simulator); an in-focus stripe that bright leaves one unsaturated sample per flank, too few
  // for four parameters: it must then be rejected or right, never wrong.
  for (double w : {1.0, 1.2, 1.6, 2.0})
  {
    int found = 0;
    for (int trial = 0; trial < 200; ++trial)
    {
      Profile p;
      p.x0 = 31.3 + 0.01 * trial;
      p.a = 220.0 / (0.4 * 0.4);
      p.w = w;
      render(p, noise, &rng, &row);
      ASSERT_GE(std::count(row.begin(), row.end(), 255.0f), 3);
      std::vector<StripePeak> peaks;
      detector.detectRow(row.data(), static_cast<int>(row.size()), 0.0f, &peaks);
      const std::vector<StripePeak> near = peaks_near(peaks, p.x0);
      ASSERT_LE(near.size(), 1u) << "w " << w << " trial " << trial;
      if (!near.empty())
      {
        ++found;
        EXPECT_NEAR(near[0].u_px, p.x0, 0.2) << "w " << w;
        EXPECT_NEAR(near[0].width_px, w, 0.3 * w);
      }
    }
    std::printf("[ SATURATE ] sigma %.1f px, A %.0f: found %d / 200\n", w, 220.0 / (0.4 * 0.4), found);
    if (w > 1.1)
    {
      EXPECT_GE(found, 198) << "w " << w;
    }
  }

  // A broad saturated blob (a specular highlight) is no stripe.
  std::fill(row.begin(), row.end(), 40.0f);
  std::fill(row.begin() + 20, row.begin() + 44, 255.0f);
  std::vector<StripePeak> peaks;
  detector.detectRow(row.data(), static_cast<int>(row.size()), 0.0f, &peaks);
  EXPECT_TRUE(peaks.empty());

  // Saturation below the largest value: the clipped top is still one plateau.
  StripeDetectorConfig config;
  config.saturation_grey = 200;
  const StripeDetector low_ceiling(config);
  Profile p;
  p.x0 = 30.4;
  p.a = 400.0;
  for (std::size_t i = 0; i < row.size(); ++i)
  {
    row[i] = static_cast<float>(std::min(255.0, std::round(p.b + p.stripe(static_cast<double>(i)))));
  }
  peaks.clear();
  low_ceiling.detectRow(row.data(), static_cast<int>(row.size()), 0.0f, &peaks);
  ASSERT_EQ(peaks.size(), 1u);
  EXPECT_NEAR(peaks[0].u_px, p.x0, 0.05);
}

cv::Mat stripeImage(int width, int height, std::mt19937_64* rng)
{
  const NoiseModel noise;
  cv::Mat image(height, width, CV_8UC1);
  std::vector<float> row(static_cast<std::size_t>(width));
  for (int v = 0; v < height; ++v)
  {
    std::fill(row.begin(), row.end(), 0.0f);
    for (int k = 0; k < width / 20; ++k)
    {
      Profile p;
      p.x0 = 10.0 + 20.0 * k + 0.01 * v;
      p.a = 120.0;
      std::vector<float> one(row.size());
      render(p, noise, rng, &one);
      for (std::size_t i = 0; i < row.size(); ++i)
      {
        row[i] = std::max(row[i], one[i]);
      }
    }
    for (int u = 0; u < width; ++u)
    {
      image.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(row[u]);
    }
  }
  return image;
}

TEST(StripeDetector, ImagePeaksSortedByRowThenColumn)
{
  std::mt19937_64 rng(5);
  const cv::Mat image = stripeImage(200, 30, &rng);
  const std::vector<StripePeak> peaks = StripeDetector().detect(image);
  ASSERT_EQ(peaks.size(), 30u * 10u);
  for (std::size_t i = 1; i < peaks.size(); ++i)
  {
    const bool ordered = peaks[i - 1].v_px < peaks[i].v_px ||
                         (peaks[i - 1].v_px == peaks[i].v_px && peaks[i - 1].u_px < peaks[i].u_px);
    EXPECT_TRUE(ordered) << i;
  }
}

TEST(StripeDetector, Mono16IsScaledToMono8)
{
  std::mt19937_64 rng(9);
  const cv::Mat mono8 = stripeImage(200, 20, &rng);
  cv::Mat mono16;
  mono8.convertTo(mono16, CV_16UC1, 257.0);
  const StripeDetector detector;
  const std::vector<StripePeak> a = detector.detect(mono8);
  const std::vector<StripePeak> b = detector.detect(mono16);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    EXPECT_NEAR(a[i].u_px, b[i].u_px, 1e-4);
    EXPECT_NEAR(a[i].amplitude_grey, b[i].amplitude_grey, 1e-3);
  }
}

TEST(StripeDetector, RejectsOtherImageTypes)
{
  const StripeDetector detector;
  EXPECT_THROW(detector.detect(cv::Mat(4, 4, CV_32FC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(detector.detect(cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 0, 0))), std::invalid_argument);
  EXPECT_THROW(detector.detect(cv::Mat(4, 4, CV_16SC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_TRUE(detector.detect(cv::Mat()).empty());
}

TEST(StripeDetector, RejectsImpossibleConfig)
{
  const auto make = [](auto edit) {
    StripeDetectorConfig config;
    edit(&config);
    return StripeDetector(config);
  };
  EXPECT_THROW(make([](StripeDetectorConfig* c) { c->min_amplitude_grey = 0.0; }), std::invalid_argument);
  EXPECT_THROW(make([](StripeDetectorConfig* c) { c->half_window_px = 1; }), std::invalid_argument);
  EXPECT_THROW(make([](StripeDetectorConfig* c) { c->half_window_px = 100; }), std::invalid_argument);
  EXPECT_THROW(make([](StripeDetectorConfig* c) { c->min_width_px = 2.0; c->max_width_px = 1.0; }),
               std::invalid_argument);
  EXPECT_THROW(make([](StripeDetectorConfig* c) { c->read_noise_grey = -1.0; }), std::invalid_argument);
  EXPECT_THROW(make([](StripeDetectorConfig* c) { c->speckle_fraction = NAN; }), std::invalid_argument);
  EXPECT_NO_THROW(make([](StripeDetectorConfig*) {}));
}

}  // namespace
}  // namespace trinocular_nbv
