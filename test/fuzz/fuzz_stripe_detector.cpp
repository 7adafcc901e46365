// The stripe detector on arbitrary mono8 and mono16 images, of any size up to 64 rows and fit windows: every
// peak lies on the image (within its pixels' extent) with a finite amplitude and a width within the configured
// range.
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "fuzz_input.h"
#include "trinocular_nbv/core/stripe_detector.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
  using namespace trinocular_nbv;
  fuzz::FuzzInput in(data, size);
  const int rows = 1 + in.take<uint8_t>() % 64;
  const bool mono16 = in.take<uint8_t>() & 1;
  StripeDetectorConfig config;
  config.half_window_px = 2 + in.take<uint8_t>() % 15;  // the detector's range, 2 to 16
  std::vector<uint8_t> pixels = in.rest();
  const std::size_t bytes_per_pixel = mono16 ? 2 : 1;
  const int cols = static_cast<int>(pixels.size() / (bytes_per_pixel * rows));
  if (cols == 0)
    return 0;
  const cv::Mat image(rows, cols, mono16 ? CV_16UC1 : CV_8UC1, pixels.data());

  const StripeDetector detector(config);
  for (const StripePeak& peak : detector.detect(image))
  {
    fuzz::require(peak.u_px >= -0.5f && peak.u_px <= cols - 0.5f && peak.v_px >= 0.0f && peak.v_px <= rows - 1);
    fuzz::require(std::isfinite(peak.amplitude_grey) &&
                  peak.amplitude_grey >= static_cast<float>(config.min_amplitude_grey));
    fuzz::require(peak.width_px >= static_cast<float>(config.min_width_px) &&
                  peak.width_px <= static_cast<float>(config.max_width_px));
  }
  return 0;
}
