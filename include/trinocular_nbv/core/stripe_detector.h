#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace trinocular_nbv
{

/// @brief A sub-pixel stripe peak found in one image row.
struct StripePeak
{
  float u_px = 0.0f;           ///< sub-pixel column of the peak centre [px]
  float v_px = 0.0f;           ///< row [px]
  float amplitude_grey = 0.0f; ///< fitted peak height above the local background [grey levels]
  float width_px = 0.0f;       ///< fitted Gaussian sigma [px]
};

/// @brief Detection thresholds; see config/stripe_triangulation.yaml for each key.
struct StripeDetectorConfig
{
  double min_amplitude_grey = 14.0;  ///< smallest peak height above background accepted [grey levels]
  int half_window_px = 4;            ///< the fit uses 2 * half_window_px + 1 samples
  double min_width_px = 0.4;         ///< narrowest accepted Gaussian sigma [px]
  double max_width_px = 3.5;         ///< widest accepted Gaussian sigma [px]
  double read_noise_grey = 2.0;      ///< additive noise sigma used to weight the fit [grey levels]
  double speckle_fraction = 0.10;    ///< multiplicative noise sigma used to weight the fit
  int saturation_grey = 255;         ///< samples at or above this are excluded from the fit (mono8 scale)
};

/**
 * @brief Finds stripe peaks row by row with sub-pixel accuracy.
 *
 * Candidates are local maxima standing out from their neighbourhood by min_amplitude_grey; each is
 * refined by a weighted least-squares fit of a Gaussian on a linear background (Levenberg-Marquardt,
 * weights from the noise model), which comes close to the Cramer-Rao bound of the noise. The background
 * is linear because ambient texture seen at grazing angles slopes under a stripe.
 * Stateless after construction: detect() is thread-safe.
 */
class StripeDetector
{
public:
  /// @throws std::invalid_argument when the config is impossible (e.g. min_width_px >= max_width_px)
  explicit StripeDetector(const StripeDetectorConfig& config = StripeDetectorConfig());

  /**
   * @brief Peaks of every row of a mono8 (CV_8UC1) or mono16 (CV_16UC1, scaled to 8 bit) image.
   * @return peaks sorted by row, then column
   * @throws std::invalid_argument for other image types
   */
  std::vector<StripePeak> detect(const cv::Mat& image) const;

  /// @brief Peaks of one row of samples (grey levels on the mono8 scale), appended to peaks.
  void detectRow(const float* samples, int count, float v_px, std::vector<StripePeak>* peaks) const;

  const StripeDetectorConfig& config() const { return config_; }

private:
  StripeDetectorConfig config_;
};

}  // namespace trinocular_nbv
