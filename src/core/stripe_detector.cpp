#include "trinocular_nbv/core/stripe_detector.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace trinocular_nbv
{
namespace
{
// Bounds that let the fit work on fixed-size stack arrays (no allocation per peak).
constexpr int kMinHalfWindowPx = 2;
constexpr int kMaxHalfWindowPx = 16;
constexpr int kMaxPlateauPx = 32;
constexpr int kMaxFitSamples = 2 * kMaxHalfWindowPx + kMaxPlateauPx;

constexpr double kWindowWidths = 2.5;   // a refit spans this many fitted widths either side
constexpr int kSaturationGapPx = 2;     // saturated samples this close belong to one top
constexpr int kMinFitSamples = 6;       // five parameters and at least one degree of freedom
constexpr int kMaxIterations = 20;
constexpr double kStepTolerance = 0.1;        // last step, in standard errors of the parameters
constexpr double kNewtonStepTolerance = 0.5;  // last accepted Newton step, in standard errors
constexpr double kGiveUpWidthFactor = 3.0;    // a fit wider than this times max_width_px is abandoned
constexpr double kMaxCentreShiftPx = 1.5;     // farthest a fitted centre may move from its candidate
constexpr double kDuplicateSigmas = 2.0;      // peaks closer than this many widths are one stripe
constexpr double kQuantisationVariance = 1.0 / 12.0;  // uniform rounding error of one grey level
constexpr double kMono16ToMono8 = 1.0 / 257.0;        // 65535 / 255

/// Samples of one fit, positions relative to the candidate's centre, ascending. That centre is the
/// middle of the window (except at the ends of a row), so the background's offset and slope are nearly
/// uncorrelated and the normal equations well conditioned.
struct FitSamples
{
  double x[kMaxFitSamples];
  double y[kMaxFitSamples];
  int n = 0;
};

/// s(x) = b0 + b1 x + a exp(-(x - x0)^2 / (2 w^2)). The background is linear because the ambient
/// texture, compressed on surfaces seen at grazing angles, slopes by a few grey levels per pixel under a
/// stripe; a constant background biased weak stripes' centres by tenths of a pixel.
struct GaussianParams
{
  double b0 = 0.0;
  double b1 = 0.0;
  double a = 0.0;
  double x0 = 0.0;
  double w = 1.0;
};

/**
 * Solves a x = rhs for a symmetric positive definite N x N matrix (lower triangle read) by a
 * square-root-free LDL' factorisation; false when a is not (numerically) positive definite. Written out
 * because Eigen's fixed-size LDLT is not inlined and costs more than the model evaluation at these sizes.
 */
template <int N>
bool solveSymmetric(const double (&a)[N][N], const double (&rhs)[N], double (&x)[N])
{
  double l[N][N];
  double d[N];
  double inv_d[N];
  for (int j = 0; j < N; ++j)
  {
    double pivot = a[j][j];
    for (int k = 0; k < j; ++k)
    {
      pivot -= l[j][k] * l[j][k] * d[k];
    }
    // Relative pivot test: a nearly singular system (a degenerate fit) counts as not definite.
    if (!(pivot > 1e-12 * std::abs(a[j][j])) || !(pivot > 0.0))
    {
      return false;
    }
    d[j] = pivot;
    inv_d[j] = 1.0 / pivot;
    for (int i = j + 1; i < N; ++i)
    {
      double value = a[i][j];
      for (int k = 0; k < j; ++k)
      {
        value -= l[i][k] * l[j][k] * d[k];
      }
      l[i][j] = value * inv_d[j];
    }
  }
  double z[N];
  for (int i = 0; i < N; ++i)
  {
    double value = rhs[i];
    for (int k = 0; k < i; ++k)
    {
      value -= l[i][k] * z[k];
    }
    z[i] = value;
  }
  for (int i = N - 1; i >= 0; --i)
  {
    double value = z[i] * inv_d[i];
    for (int k = i + 1; k < N; ++k)
    {
      value -= l[k][i] * x[k];
    }
    x[i] = value;
  }
  return true;
}

/**
 * Initial Gaussian from a log-parabola through the background-subtracted points (exact 3-point formula
 * for three points; least squares weighted by y^2, the inverse variance of ln y, for more). Returns false
 * when the points do not form a concave parabola.
 */
bool logParabola(const double* x, const double* y, int n, GaussianParams* p)
{
  double normal[3][3] = {};
  double rhs[3] = {};
  for (int i = 0; i < n; ++i)
  {
    const double row[3] = {1.0, x[i], x[i] * x[i]};
    const double weight = y[i] * y[i];
    const double log_y = std::log(y[i]);
    for (int r = 0; r < 3; ++r)
    {
      for (int c = 0; c <= r; ++c)
      {
        normal[r][c] += weight * row[r] * row[c];
      }
      rhs[r] += weight * log_y * row[r];
    }
  }
  double c[3];
  if (!solveSymmetric(normal, rhs, c) || !(c[2] < 0.0))
  {
    return false;
  }
  p->x0 = -c[1] / (2.0 * c[2]);
  p->w = std::sqrt(-1.0 / (2.0 * c[2]));
  p->a = std::exp(c[0] - c[1] * c[1] / (4.0 * c[2]));
  return std::isfinite(p->x0) && std::isfinite(p->w) && std::isfinite(p->a);
}

/// Index of the sample nearest x0.
int nearestSample(const FitSamples& s, double x0)
{
  int nearest = 0;
  for (int i = 1; i < s.n; ++i)
  {
    if (std::abs(s.x[i] - x0) < std::abs(s.x[nearest] - x0))
    {
      nearest = i;
    }
  }
  return nearest;
}

/**
 * g_i = exp(-(x_i - x0)^2 / (2 w^2)) at the unit-spaced (gaps allowed) sample positions by the
 * recurrence g(x + 1) = g(x) r(x), r(x + 1) = r(x) exp(-1 / w^2): three exponentials instead of one per
 * sample. It runs outwards from the sample nearest x0, so underflow only reaches the tails.
 */
void evaluateGaussian(const FitSamples& s, const GaussianParams& p, double* g)
{
  const double k = 1.0 / (2.0 * p.w * p.w);
  const int nearest = nearestSample(s, p.x0);
  const double d = s.x[nearest] - p.x0;
  const double g0 = std::exp(-d * d * k);
  const double q = std::exp(-2.0 * k);
  const double right_ratio = std::exp(-(2.0 * d + 1.0) * k);  // g(x + 1) / g(x) at the nearest sample
  g[nearest] = g0;

  double value = g0;
  double ratio = right_ratio;
  double position = s.x[nearest];
  for (int i = nearest + 1; i < s.n; ++i)
  {
    while (position < s.x[i] - 0.5)
    {
      value *= ratio;
      ratio *= q;
      position += 1.0;
    }
    g[i] = value;
  }
  value = g0;
  ratio = q / right_ratio;  // g(x - 1) / g(x)
  position = s.x[nearest];
  for (int i = nearest - 1; i >= 0; --i)
  {
    while (position > s.x[i] + 0.5)
    {
      value *= ratio;
      ratio *= q;
      position -= 1.0;
    }
    g[i] = value;
  }
}

/**
 * Levenberg-Marquardt minimisation of sum_i weight_i (y_i - s(x_i))^2 with fixed weights, from *params
 * with g = its Gaussian at the samples (used as scratch); false when it does not converge. The steps use
 * the full Hessian (with the residual-times-curvature term) where it is positive definite: on a noisy row
 * the residuals are as large as the signal's curvature and Gauss-Newton alone converges only linearly,
 * zig-zagging for tens of iterations. The damping adds lambda times the Gauss-Newton diagonal, and a step
 * is taken only when it lowers the cost.
 */
bool levenbergMarquardt(const FitSamples& s, const double* weight, double max_width_px, double* g,
                        GaussianParams* params)
{
  constexpr int kParams = 5;
  double g_trial[kMaxFitSamples];
  const auto cost = [&](const GaussianParams& q, const double* gq) {
    double chi2 = 0.0;
    for (int i = 0; i < s.n; ++i)
    {
      const double r = s.y[i] - q.b0 - q.b1 * s.x[i] - q.a * gq[i];
      chi2 += weight[i] * r * r;
    }
    return chi2;
  };

  GaussianParams p = *params;
  double chi2 = cost(p, g);
  double lambda = 1e-3;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration)
  {
    // Normal matrix N = J' W J (lower triangle), J' W r and the curvature sum_i w_i r_i d2s_i, parameters
    // in the order (b0, b1, a, x0, w). The model is linear in b0 and b1, and d2s/da2 vanishes: the
    // curvature only touches the (a, x0, w) block.
    double normal[kParams][kParams] = {};
    double rhs[kParams] = {};
    double c32 = 0.0, c42 = 0.0, c33 = 0.0, c43 = 0.0, c44 = 0.0;
    const double inv_w = 1.0 / p.w;
    const double inv_w2 = inv_w * inv_w;
    for (int i = 0; i < s.n; ++i)
    {
      const double u = (s.x[i] - p.x0) * inv_w;  // offset in widths
      const double u2 = u * u;
      const double ag = p.a * g[i];
      const double j[kParams] = {1.0, s.x[i], g[i], ag * u * inv_w, ag * u2 * inv_w};
      const double wt = weight[i];
      const double wr = wt * (s.y[i] - p.b0 - p.b1 * s.x[i] - ag);
      for (int r = 0; r < kParams; ++r)
      {
        const double wj = wt * j[r];
        for (int c = 0; c <= r; ++c)
        {
          normal[r][c] += wj * j[c];
        }
        rhs[r] += wr * j[r];
      }
      const double wrg = wr * g[i];
      const double wrag = wr * ag * inv_w2;
      c32 += wrg * u * inv_w;
      c42 += wrg * u2 * inv_w;
      c33 += wrag * (u2 - 1.0);
      c43 += wrag * u * (u2 - 2.0);
      c44 += wrag * u2 * (u2 - 3.0);
    }
    double hessian[kParams][kParams];
    std::copy(&normal[0][0], &normal[0][0] + kParams * kParams, &hessian[0][0]);
    hessian[3][2] -= c32;
    hessian[4][2] -= c42;
    hessian[3][3] -= c33;
    hessian[4][3] -= c43;
    hessian[4][4] -= c44;

    for (;;)
    {
      // Far from the minimum the full Hessian may be indefinite even when damped: Gauss-Newton there.
      double step[kParams] = {};
      bool solved = false;
      bool newton = false;
      for (int attempt = 0; attempt < 2 && !solved; ++attempt)
      {
        newton = attempt == 0 && lambda <= 1e-3;
        const double(&base)[kParams][kParams] = attempt == 0 ? hessian : normal;
        double damped[kParams][kParams];
        for (int r = 0; r < kParams; ++r)
        {
          for (int c = 0; c < r; ++c)
          {
            damped[r][c] = base[r][c];
          }
          damped[r][r] = base[r][r] + lambda * normal[r][r];
        }
        solved = solveSymmetric(damped, rhs, step);
      }
      const GaussianParams trial{p.b0 + step[0], p.b1 + step[1], p.a + step[2], p.x0 + step[3], p.w + step[4]};
      // A step may at most halve or double the width: from a poor start a long step can otherwise land
      // in the degenerate w -> 0 corner, where only the background is left to fit.
      if (solved && std::isfinite(trial.a) && std::isfinite(trial.b0) && std::isfinite(trial.b1) &&
          std::isfinite(trial.x0) && trial.w > 0.5 * p.w && trial.w < 2.0 * p.w)
      {
        // Converged when the step is small against the statistical uncertainty of every parameter,
        // step' N step bounding step_j^2 / (N^-1)_jj; near the minimum the Newton step leaves an error of
        // the order of its square. Such a step needs no cost check.
        double length2 = 0.0;
        for (int r = 0; r < kParams; ++r)
        {
          double row = 0.0;
          for (int c = 0; c < kParams; ++c)
          {
            row += (c <= r ? normal[r][c] : normal[c][r]) * step[c];
          }
          length2 += step[r] * row;
        }
        if (length2 < kStepTolerance * kStepTolerance)
        {
          *params = trial;
          return true;
        }
        evaluateGaussian(s, trial, g_trial);
        const double trial_chi2 = cost(trial, g_trial);
        if (trial_chi2 <= chi2)
        {
          // An accepted, nearly undamped Newton step of under kNewtonStepTolerance standard errors
          // leaves an error of the order of its square: no need to compute the next, tiny one.
          if (newton && length2 < kNewtonStepTolerance * kNewtonStepTolerance)
          {
            *params = trial;
            return true;
          }
          p = trial;
          chi2 = trial_chi2;
          std::copy(g_trial, g_trial + s.n, g);
          lambda = std::max(lambda * 0.1, 1e-7);
          break;
        }
      }
      lambda = std::max(lambda * 10.0, 1e-3);
      if (lambda > 1e8)
      {
        return false;
      }
    }
    // Widths far beyond the accepted range only flatten further into the background: give up early.
    if (p.w > kGiveUpWidthFactor * max_width_px)
    {
      return false;
    }
  }
  return false;
}

/**
 * Weighted least-squares fit of b0 + b1 x + a exp(-(x - x0)^2 / (2 w^2)) with weights 1 / v_i, v_i = read^2 +
 * (speckle a g_i)^2 + 1/12 from the noise model. The weights depend on the unknown profile; they are taken
 * from the initial estimate and kept fixed (feasible weighted least squares: a consistent first estimate
 * suffices for efficiency; re-weighting from the fit cost a second pass and changed the error by < 1 %).
 */
bool fitGaussian(const FitSamples& s, double base_variance, double speckle2, double max_width_px,
                 GaussianParams* params)
{
  double g[kMaxFitSamples];
  double weight[kMaxFitSamples];
  evaluateGaussian(s, *params, g);
  for (int i = 0; i < s.n; ++i)
  {
    const double stripe = std::max(0.0, params->a * g[i]);
    weight[i] = 1.0 / (base_variance + speckle2 * stripe * stripe);
  }
  return levenbergMarquardt(s, weight, max_width_px, g, params);
}

/// The unsaturated samples of [lo, hi] (clamped to the row), positions relative to centre.
void gatherFitSamples(const float* samples, int count, int lo, int hi, double centre, float saturation,
                      FitSamples* fit)
{
  fit->n = 0;
  for (int k = std::max(0, lo); k <= std::min(count - 1, hi); ++k)
  {
    if (samples[k] < saturation)
    {
      fit->x[fit->n] = k - centre;
      fit->y[fit->n] = samples[k];
      ++fit->n;
    }
  }
}

bool finite(const StripeDetectorConfig& c)
{
  return std::isfinite(c.min_amplitude_grey) && std::isfinite(c.min_width_px) && std::isfinite(c.max_width_px) &&
         std::isfinite(c.read_noise_grey) && std::isfinite(c.speckle_fraction);
}

}  // namespace

StripeDetector::StripeDetector(const StripeDetectorConfig& config) : config_(config)
{
  if (!finite(config_) || !(config_.min_amplitude_grey > 0.0) || config_.half_window_px < kMinHalfWindowPx ||
      config_.half_window_px > kMaxHalfWindowPx || !(config_.min_width_px > 0.0) ||
      !(config_.max_width_px > config_.min_width_px) || config_.read_noise_grey < 0.0 ||
      config_.speckle_fraction < 0.0 || config_.saturation_grey <= 0)
  {
    throw std::invalid_argument("StripeDetector: impossible config (need min_amplitude_grey > 0, half_window_px in [" +
                                std::to_string(kMinHalfWindowPx) + ", " + std::to_string(kMaxHalfWindowPx) +
                                "], 0 < min_width_px < max_width_px, non-negative noise, saturation_grey > 0)");
  }
}

std::vector<StripePeak> StripeDetector::detect(const cv::Mat& image) const
{
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1)
  {
    throw std::invalid_argument("StripeDetector: expected a mono8 or mono16 image, got OpenCV type " +
                                std::to_string(image.type()));
  }
  std::vector<StripePeak> peaks;
  std::vector<float> row(static_cast<std::size_t>(image.cols));
  for (int v = 0; v < image.rows; ++v)
  {
    if (image.type() == CV_8UC1)
    {
      const std::uint8_t* src = image.ptr<std::uint8_t>(v);
      std::copy(src, src + image.cols, row.begin());
    }
    else
    {
      const std::uint16_t* src = image.ptr<std::uint16_t>(v);
      std::transform(src, src + image.cols, row.begin(),
                     [](std::uint16_t value) { return static_cast<float>(value * kMono16ToMono8); });
    }
    detectRow(row.data(), image.cols, static_cast<float>(v), &peaks);
  }
  return peaks;
}

void StripeDetector::detectRow(const float* samples, int count, float v_px, std::vector<StripePeak>* peaks) const
{
  const float saturation = static_cast<float>(config_.saturation_grey);
  // Clipping at the saturation level makes a saturated top one plateau of equal values even when the
  // saturation threshold lies below the largest representable value.
  const auto level = [&](int i) { return std::min(samples[i], saturation); };
  const int half = config_.half_window_px;
  const double base_variance = config_.read_noise_grey * config_.read_noise_grey + kQuantisationVariance;
  const double speckle2 = config_.speckle_fraction * config_.speckle_fraction;

  std::vector<StripePeak> row_peaks;
  int i = 1;
  while (i < count - 1)
  {
    const float top = level(i);
    if (!(top > level(i - 1)))
    {
      ++i;
      continue;
    }
    int last = i;  // end of a plateau of equal values (saturation, or quantization)
    while (last + 1 < count && level(last + 1) == top)
    {
      ++last;
    }
    if (top >= saturation)
    {
      // Speckle breaks a saturated top into pieces: one stripe, not several.
      for (int k = last + 1; k < count && k <= last + 1 + kSaturationGapPx; ++k)
      {
        if (level(k) >= saturation)
        {
          last = k;
        }
      }
    }
    const int first = i;
    i = last + 1;
    if (last + 1 >= count || !(level(last + 1) < top) || last - first + 1 > kMaxPlateauPx)
    {
      continue;
    }

    // The window spans half_window_px samples either side of the plateau, so a saturated top keeps its
    // flanks. The local background is the line through the means of the two samples at either end, as
    // the fit's is linear: on sloped ambient texture a constant level (the lower end, say) lets the
    // texture's own rise pass as a peak. The window minimum, biased low by about 1.5 sigma of the noise,
    // let ten times more noise maxima through to the (costly) fit, all to be rejected there.
    const int lo = std::max(0, first - half);
    const int hi = std::min(count - 1, last + half);
    const double centre = 0.5 * (first + last);
    const double left_mean = 0.5 * (samples[lo] + samples[lo + 1]);
    const double right_mean = 0.5 * (samples[hi - 1] + samples[hi]);
    const double slope = (right_mean - left_mean) / (hi - lo - 1);  // hi - lo >= 2: the top has a sample each side
    const auto background = [&](int k) { return left_mean + slope * (k - lo - 0.5); };
    const double centre_background = left_mean + slope * (centre - lo - 0.5);
    if (!(top - centre_background >= config_.min_amplitude_grey))
    {
      continue;
    }

    // Initial estimate: log-parabola through the top (or, when saturated, the two samples next to each
    // end of the plateau), background-subtracted.
    double init_x[kMaxPlateauPx + 4];
    double init_y[kMaxPlateauPx + 4];
    int init_n = 0;
    const auto add_init = [&](int k) {
      if (k >= 0 && k < count && samples[k] < saturation && samples[k] - background(k) > 0.5)
      {
        init_x[init_n] = k - centre;
        init_y[init_n] = samples[k] - background(k);
        ++init_n;
      }
    };
    if (top >= saturation)
    {
      add_init(first - 2);
      add_init(first - 1);
      add_init(last + 1);
      add_init(last + 2);
    }
    else
    {
      for (int k = first - 1; k <= last + 1; ++k)
      {
        add_init(k);
      }
    }
    GaussianParams p;
    if (init_n < 3 || !logParabola(init_x, init_y, init_n, &p) || std::abs(p.x0) > 1.0)
    {
      p.x0 = 0.0;
      p.w = std::max(1.0, 0.5 * (last - first + 1));
      p.a = top - centre_background;
    }
    p.w = std::clamp(p.w, config_.min_width_px, config_.max_width_px);
    p.b0 = centre_background;
    p.b1 = slope;

    // A stripe wider than the window leaves its background to a trade-off between b0, b1, a and w: refit once
    // over +-kWindowWidths fitted widths.
    FitSamples fits[2];
    int fitted = -1;  // the attempt whose fit is kept
    int reach = half;
    for (int attempt = 0; attempt < 2; ++attempt)
    {
      gatherFitSamples(samples, count, first - reach, last + reach, centre, saturation, &fits[attempt]);
      GaussianParams trial = p;
      if (fits[attempt].n < kMinFitSamples ||
          !fitGaussian(fits[attempt], base_variance, speckle2, config_.max_width_px, &trial))
      {
        break;
      }
      p = trial;
      fitted = attempt;
      const int needed = static_cast<int>(std::ceil(kWindowWidths * p.w));
      if (needed <= reach || reach >= kMaxHalfWindowPx)
      {
        break;
      }
      reach = std::min(needed, kMaxHalfWindowPx);
    }
    if (fitted < 0)
    {
      continue;
    }
    if (!(p.w >= config_.min_width_px) || !(p.w <= config_.max_width_px) || !(std::abs(p.x0) <= kMaxCentreShiftPx))
    {
      continue;
    }
    // The amplitude test uses the rise the fitted profile shows across its samples, from the farthest
    // one to the nearest: a narrow fit centred between two samples, or a wide one whose tails leave the
    // window, extrapolates a height that no sample supports, which is how noise ripples would pass.
    const FitSamples& fit = fits[fitted];
    const double near_offset = fit.x[nearestSample(fit, p.x0)] - p.x0;
    const double far_offset = std::max(p.x0 - fit.x[0], fit.x[fit.n - 1] - p.x0);
    const double inv_two_w2 = 1.0 / (2.0 * p.w * p.w);
    const double rise =
        p.a * (std::exp(-near_offset * near_offset * inv_two_w2) - std::exp(-far_offset * far_offset * inv_two_w2));
    if (!(rise >= config_.min_amplitude_grey))
    {
      continue;
    }
    StripePeak peak;
    peak.u_px = static_cast<float>(centre + p.x0);
    peak.v_px = v_px;
    peak.amplitude_grey = static_cast<float>(p.a);
    peak.width_px = static_cast<float>(p.w);
    row_peaks.push_back(peak);
  }

  // Candidates on the flank of one stripe (noise ripples) converge to the same peak: keep the stronger.
  std::sort(row_peaks.begin(), row_peaks.end(),
            [](const StripePeak& a, const StripePeak& b) { return a.u_px < b.u_px; });
  const std::size_t row_begin = peaks->size();
  for (const StripePeak& peak : row_peaks)
  {
    if (peaks->size() > row_begin)
    {
      StripePeak& previous = peaks->back();
      if (peak.u_px - previous.u_px < kDuplicateSigmas * std::max(peak.width_px, previous.width_px))
      {
        if (peak.amplitude_grey > previous.amplitude_grey)
        {
          previous = peak;
        }
        continue;
      }
    }
    peaks->push_back(peak);
  }
}

}  // namespace trinocular_nbv
