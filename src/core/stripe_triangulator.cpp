#include "trinocular_nbv/core/stripe_triangulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

namespace trinocular_nbv
{
namespace
{
// Undistortion iterates until the distorted reprojection is within this of the raw peak [px]; the
// default five iterations of cv::undistortPoints leave hundredths of a pixel near the image corners.
constexpr double kUndistortTolerancePx = 1e-6;
constexpr int kUndistortMaxIterations = 50;

/// A peak in rectified pixel coordinates.
struct RectifiedPeak
{
  double u = 0.0;
  double v = 0.0;
  float amplitude = 0.0f;
};

/// True when raw pixels of this camera differ from its rectified pixels: distortion, a rectifying
/// rotation, or a rectified camera matrix other than K.
bool needsRectification(const CameraIntrinsics& camera, const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P)
{
  const Eigen::Matrix3d K = camera.K();
  const double scale = K.cwiseAbs().maxCoeff();
  return camera.isDistorted() || !R.isApprox(Eigen::Matrix3d::Identity(), 1e-12) ||
         (P.leftCols<3>() - K).cwiseAbs().maxCoeff() > 1e-12 * scale;
}

/// Rectified coordinates of the finite peaks (others, before or after undistortion, are skipped).
std::vector<RectifiedPeak> rectify(const std::vector<StripePeak>& peaks, const CameraIntrinsics& camera,
                                   const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P)
{
  std::vector<RectifiedPeak> rectified;
  rectified.reserve(peaks.size());
  std::vector<cv::Point2d> raw;
  for (const StripePeak& peak : peaks)
  {
    if (std::isfinite(peak.u_px) && std::isfinite(peak.v_px) && std::isfinite(peak.amplitude_grey))
    {
      rectified.push_back({peak.u_px, peak.v_px, peak.amplitude_grey});
      raw.emplace_back(peak.u_px, peak.v_px);
    }
  }
  if (raw.empty() || !needsRectification(camera, R, P))
  {
    return rectified;
  }
  const cv::Matx33d K(camera.fx_px, 0.0, camera.cx_px, 0.0, camera.fy_px, camera.cy_px, 0.0, 0.0, 1.0);
  const cv::Matx<double, 1, 5> D(camera.distortion[0], camera.distortion[1], camera.distortion[2],
                                 camera.distortion[3], camera.distortion[4]);
  cv::Matx33d R_cv;
  cv::Matx34d P_cv;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      if (c < 3)
      {
        R_cv(r, c) = R(r, c);
      }
      P_cv(r, c) = P(r, c);
    }
  }
  std::vector<cv::Point2d> undistorted;
  cv::undistortPoints(raw, undistorted, K, D, R_cv, P_cv,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, kUndistortMaxIterations,
                                       kUndistortTolerancePx));
  std::size_t kept = 0;
  for (std::size_t i = 0; i < rectified.size(); ++i)
  {
    // Peaks far outside the image can come back from the iteration as non-finite values.
    if (std::isfinite(undistorted[i].x) && std::isfinite(undistorted[i].y))
    {
      rectified[kept] = {undistorted[i].x, undistorted[i].y, rectified[i].amplitude};
      ++kept;
    }
  }
  rectified.resize(kept);
  return rectified;
}

/// A pair passing the trinocular test, before the continuity check.
struct Candidate
{
  int right = 0;
  int row = 0;               // the left peak's rectified row, rounded
  std::uint16_t stripe = 0;
  float u_left = 0.0f;       // the left peak's rectified column [px]
  float intensity = 0.0f;
  Eigen::Vector3d point_m;
};

/**
 * Marks the candidates supported by a candidate of the same stripe in a row 1..rows away, within
 * column_px in the left image and depth_fraction of the depth. Rows differ, so the supporter belongs to
 * another left peak.
 */
std::vector<bool> supportedCandidates(const std::vector<Candidate>& candidates, int rows, double column_px,
                                      double depth_fraction)
{
  std::vector<bool> supported(candidates.size(), false);
  if (candidates.empty())
  {
    return supported;
  }
  // Counting sort by row (candidate rows are bounded by the right peak index), then each row by stripe
  // and column: a query is a binary search in a few short runs, far cheaper than a global sort.
  int min_row = candidates.front().row;
  int max_row = min_row;
  for (const Candidate& c : candidates)
  {
    min_row = std::min(min_row, c.row);
    max_row = std::max(max_row, c.row);
  }
  std::vector<int> row_begin(static_cast<std::size_t>(max_row - min_row) + 2, 0);
  for (const Candidate& c : candidates)
  {
    ++row_begin[static_cast<std::size_t>(c.row - min_row) + 1];
  }
  for (std::size_t r = 1; r < row_begin.size(); ++r)
  {
    row_begin[r] += row_begin[r - 1];
  }
  std::vector<int> order(candidates.size());
  std::vector<int> fill(row_begin.begin(), row_begin.end() - 1);
  for (std::size_t c = 0; c < candidates.size(); ++c)
  {
    order[static_cast<std::size_t>(fill[static_cast<std::size_t>(candidates[c].row - min_row)]++)] =
        static_cast<int>(c);
  }
  const auto before = [&](int a, int b) {
    return candidates[a].stripe != candidates[b].stripe ? candidates[a].stripe < candidates[b].stripe
                                                        : candidates[a].u_left < candidates[b].u_left;
  };
  for (std::size_t r = 0; r + 1 < row_begin.size(); ++r)
  {
    std::sort(order.begin() + row_begin[r], order.begin() + row_begin[r + 1], before);
  }

  for (std::size_t c = 0; c < candidates.size(); ++c)
  {
    const Candidate& own = candidates[c];
    const double max_dz = depth_fraction * own.point_m.z();
    for (int dr = -rows; dr <= rows && !supported[c]; ++dr)
    {
      const int row = own.row + dr;
      if (dr == 0 || row < min_row || row > max_row)
      {
        continue;
      }
      const auto end = order.begin() + row_begin[static_cast<std::size_t>(row - min_row) + 1];
      auto it = std::lower_bound(order.begin() + row_begin[static_cast<std::size_t>(row - min_row)], end,
                                 own.u_left - column_px, [&](int o, double u) {
                                   return candidates[o].stripe != own.stripe ? candidates[o].stripe < own.stripe
                                                                             : candidates[o].u_left < u;
                                 });
      for (; it != end && candidates[*it].stripe == own.stripe && candidates[*it].u_left <= own.u_left + column_px;
           ++it)
      {
        if (std::abs(candidates[*it].point_m.z() - own.point_m.z()) <= max_dz)
        {
          supported[c] = true;
          break;
        }
      }
    }
  }
  return supported;
}

/**
 * Marks the matches (indices into candidates) that have, among the matches of their own row and the rows
 * next to it, a nearest neighbour to the left or right in the left image lit by the adjacent stripe and
 * within depth_fraction of their depth.
 */
std::vector<bool> onSurface(const std::vector<Candidate>& candidates, const std::vector<int>& matches,
                            double depth_fraction)
{
  std::vector<int> order(matches);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return candidates[a].row != candidates[b].row ? candidates[a].row < candidates[b].row
                                                  : candidates[a].u_left < candidates[b].u_left;
  });
  std::vector<bool> on_surface(candidates.size(), false);
  const auto agrees = [&](const Candidate& own, int other) {
    const Candidate& c = candidates[other];
    return std::abs(static_cast<int>(c.stripe) - static_cast<int>(own.stripe)) == 1 &&
           std::abs(c.point_m.z() - own.point_m.z()) <= depth_fraction * own.point_m.z();
  };
  for (int m : matches)
  {
    const Candidate& own = candidates[m];
    for (int dr = -1; dr <= 1 && !on_surface[m]; ++dr)
    {
      const int row = own.row + dr;
      const auto row_lo = std::lower_bound(order.begin(), order.end(), row,
                                           [&](int o, int r) { return candidates[o].row < r; });
      const auto row_hi = std::upper_bound(row_lo, order.end(), row,
                                           [&](int r, int o) { return r < candidates[o].row; });
      // First match at or right of the column; in the own row that is the match itself.
      auto right = std::lower_bound(row_lo, row_hi, own.u_left,
                                    [&](int o, float u) { return candidates[o].u_left < u; });
      if (right != row_hi && *right == m)
      {
        ++right;
      }
      const bool left_agrees = right != row_lo && *(right - 1) != m && agrees(own, *(right - 1));
      const bool right_agrees = right != row_hi && agrees(own, *right);
      on_surface[m] = left_agrees || right_agrees;
    }
  }
  return on_surface;
}

}  // namespace

StripeTriangulator::StripeTriangulator(const StereoCalibration& stereo, const ProjectorCalibration& projector,
                                       const StripeTriangulatorConfig& config)
  : stereo_(stereo), projector_(projector), config_(config)
{
  if (!stereo_.isValid())
  {
    throw std::invalid_argument("StripeTriangulator: invalid stereo calibration (cameras, rectified focal lengths "
                                "or baseline)");
  }
  if (!(stereo_.P_left(0, 3) - stereo_.P_right(0, 3) > 0.0))
  {
    throw std::invalid_argument("StripeTriangulator: the right camera must lie right of the left one "
                                "(P_left(0, 3) - P_right(0, 3) > 0)");
  }
  if (!projector_.isValid())
  {
    throw std::invalid_argument("StripeTriangulator: invalid projector calibration (size, projection or stripes)");
  }
  if (projector_.stripe_columns_px.size() > std::numeric_limits<std::uint16_t>::max() + 1u)
  {
    throw std::invalid_argument("StripeTriangulator: more stripes than a stripe index can hold");
  }
  if (!(config_.stripe_tolerance_px > 0.0) || !(config_.row_tolerance_px >= 0.0) || !(config_.min_range_m > 0.0) ||
      !(config_.max_range_m > config_.min_range_m) || !std::isfinite(config_.stripe_tolerance_px) ||
      !std::isfinite(config_.row_tolerance_px) || !std::isfinite(config_.max_range_m))
  {
    throw std::invalid_argument("StripeTriangulator: impossible config (need stripe_tolerance_px > 0, "
                                "row_tolerance_px >= 0, 0 < min_range_m < max_range_m, all finite)");
  }
  if (config_.match_min_range_m == 0.0)
    config_.match_min_range_m = config_.min_range_m;
  if (config_.match_max_range_m == 0.0)
    config_.match_max_range_m = std::max(kDefaultMatchMaxRangeM, config_.max_range_m);
  if (!(config_.match_min_range_m > 0.0 && config_.match_min_range_m <= config_.min_range_m) ||
      !(config_.match_max_range_m >= config_.max_range_m && std::isfinite(config_.match_max_range_m)))
  {
    throw std::invalid_argument("StripeTriangulator: impossible matching range (need 0 < match_min_range_m <= "
                                "min_range_m and max_range_m <= match_max_range_m, finite, or 0 for the defaults)");
  }
  if (config_.continuity_rows < 0 || !(config_.continuity_column_px > 0.0) ||
      !std::isfinite(config_.continuity_column_px) || !(config_.continuity_depth_fraction > 0.0) ||
      !std::isfinite(config_.continuity_depth_fraction) || !(config_.neighbour_depth_fraction >= 0.0) ||
      !std::isfinite(config_.neighbour_depth_fraction))
  {
    throw std::invalid_argument("StripeTriangulator: impossible continuity config (need continuity_rows >= 0, "
                                "continuity_column_px > 0, continuity_depth_fraction > 0, "
                                "neighbour_depth_fraction >= 0, all finite)");
  }
}

void StripeTriangulator::triangulate(const std::vector<StripePeak>& left_peaks,
                                     const std::vector<StripePeak>& right_peaks,
                                     std::vector<TriangulatedPoint>* points, TriangulationStats* stats) const
{
  if (points == nullptr)
  {
    throw std::invalid_argument("StripeTriangulator::triangulate: points must not be null");
  }
  points->clear();
  TriangulationStats counts;
  counts.left_peaks = static_cast<int>(left_peaks.size());
  counts.right_peaks = static_cast<int>(right_peaks.size());

  const std::vector<RectifiedPeak> left = rectify(left_peaks, stereo_.left, stereo_.R_left, stereo_.P_left);
  const std::vector<RectifiedPeak> right = rectify(right_peaks, stereo_.right, stereo_.R_right, stereo_.P_right);

  // Rectified geometry: u = (fx X + cx Z + Tx) / Z, so the disparity d = (u1 - cx1) - (u2 - cx2) equals
  // (Tx1 - Tx2) / Z.
  const double fx = stereo_.P_left(0, 0);
  const double fy = stereo_.P_left(1, 1);
  const double cx_left = stereo_.P_left(0, 2);
  const double cy = stereo_.P_left(1, 2);
  const double tx_left = stereo_.P_left(0, 3);
  const double ty_left = stereo_.P_left(1, 3);
  const double cx_right = stereo_.P_right(0, 2);
  const double f_baseline = tx_left - stereo_.P_right(0, 3);
  const double min_disparity = f_baseline / config_.match_max_range_m;
  const double max_disparity = f_baseline / config_.match_min_range_m;

  // Right peaks indexed by integer rectified row, each row sorted by column. Rows far outside the image
  // cannot match (and would make the index huge).
  const int height = std::max(stereo_.left.height_px, stereo_.right.height_px);
  const int first_row = -height;
  const int row_count = 3 * height;
  std::vector<int> order;
  order.reserve(right.size());
  std::vector<int> bucket_of(right.size(), -1);
  for (std::size_t j = 0; j < right.size(); ++j)
  {
    const double row = std::floor(right[j].v);
    if (row >= first_row && row < first_row + row_count)
    {
      bucket_of[j] = static_cast<int>(row) - first_row;
      order.push_back(static_cast<int>(j));
    }
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return bucket_of[a] != bucket_of[b] ? bucket_of[a] < bucket_of[b] : right[a].u < right[b].u;
  });
  std::vector<int> bucket_begin(static_cast<std::size_t>(row_count) + 1, 0);
  for (int j : order)
  {
    ++bucket_begin[static_cast<std::size_t>(bucket_of[j]) + 1];
  }
  for (std::size_t b = 1; b < bucket_begin.size(); ++b)
  {
    bucket_begin[b] += bucket_begin[b - 1];
  }

  const Eigen::Matrix<double, 3, 4>& P3 = projector_.P;
  const std::vector<double>& stripes = projector_.stripe_columns_px;
  const auto nearest_stripe = [&](double u3) {
    const auto it = std::lower_bound(stripes.begin(), stripes.end(), u3);
    std::size_t k = static_cast<std::size_t>(it - stripes.begin());
    if (k == stripes.size() || (k > 0 && u3 - stripes[k - 1] < stripes[k] - u3))
    {
      --k;
    }
    return k;
  };

  // Stage 1: every pair passing the trinocular test; those of left peak i are
  // candidates[first_candidate[i] .. first_candidate[i + 1]).
  std::vector<Candidate> candidates;
  candidates.reserve(left.size() + left.size() / 2);
  std::vector<int> first_candidate(left.size() + 1, 0);
  for (std::size_t i = 0; i < left.size(); ++i)
  {
    first_candidate[i] = static_cast<int>(candidates.size());
    const RectifiedPeak& p1 = left[i];
    const double row_lo = std::floor(p1.v - config_.row_tolerance_px);
    const double row_hi = std::floor(p1.v + config_.row_tolerance_px);
    // u2 = u1 - cx1 + cx2 - d for d in [min_disparity, max_disparity].
    const double u2_lo = p1.u - cx_left + cx_right - max_disparity;
    const double u2_hi = p1.u - cx_left + cx_right - min_disparity;
    for (double row = std::max(row_lo, static_cast<double>(first_row));
         row <= std::min(row_hi, static_cast<double>(first_row + row_count - 1)); row += 1.0)
    {
      const std::size_t b = static_cast<std::size_t>(row - first_row);
      const auto begin = order.begin() + bucket_begin[b];
      const auto end = order.begin() + bucket_begin[b + 1];
      auto it = std::lower_bound(begin, end, u2_lo, [&](int j, double u) { return right[j].u < u; });
      for (; it != end && right[*it].u <= u2_hi; ++it)
      {
        const int j = *it;
        const RectifiedPeak& p2 = right[j];
        if (std::abs(p2.v - p1.v) > config_.row_tolerance_px)
        {
          continue;
        }
        ++counts.candidate_pairs;
        const double disparity = (p1.u - cx_left) - (p2.u - cx_right);
        const double z = f_baseline / disparity;
        const Eigen::Vector3d point((p1.u - cx_left) * z / fx - tx_left / fx, (p1.v - cy) * z / fy - ty_left / fy, z);
        // p3: where l3 (epipolar line of p1) and m3 (of p2) meet in the projector image.
        const Eigen::Vector3d p3 = P3.leftCols<3>() * point + P3.col(3);
        bool pass = false;
        std::size_t k = 0;
        if (z >= config_.match_min_range_m && z <= config_.match_max_range_m && p3.z() > 0.0)
        {
          const double u3 = p3.x() / p3.z();
          const double v3 = p3.y() / p3.z();
          if (v3 >= -0.5 && v3 <= projector_.height_px - 0.5)
          {
            k = nearest_stripe(u3);
            pass = std::abs(u3 - stripes[k]) <= config_.stripe_tolerance_px;
          }
        }
        if (!pass)
        {
          ++counts.rejected_pairs;
          continue;
        }
        candidates.push_back({j, static_cast<int>(std::lround(p1.v)), static_cast<std::uint16_t>(k),
                              static_cast<float>(p1.u), 0.5f * (p1.amplitude + p2.amplitude), point});
      }
    }
  }
  first_candidate[left.size()] = static_cast<int>(candidates.size());

  // Stage 2: stripe continuity, then one match per left peak.
  const bool check_continuity = config_.continuity_rows > 0;
  const std::vector<bool> supported =
      check_continuity ? supportedCandidates(candidates, config_.continuity_rows, config_.continuity_column_px,
                                             config_.continuity_depth_fraction)
                       : std::vector<bool>();
  std::vector<int> claim(left.size(), -1);  // index of the left peak's single remaining candidate, or -1
  std::vector<int> claims_on_right(right.size(), 0);
  for (std::size_t i = 0; i < left.size(); ++i)
  {
    int remaining = 0;
    for (int c = first_candidate[i]; c < first_candidate[i + 1]; ++c)
    {
      if (!check_continuity || supported[static_cast<std::size_t>(c)])
      {
        ++remaining;
        claim[i] = c;
      }
    }
    if (remaining == 1)
    {
      ++claims_on_right[static_cast<std::size_t>(candidates[static_cast<std::size_t>(claim[i])].right)];
      continue;
    }
    claim[i] = -1;
    if (remaining > 1)
    {
      ++counts.ambiguous_peaks;
    }
    else if (first_candidate[i + 1] > first_candidate[i])
    {
      ++counts.isolated_peaks;
    }
  }

  std::vector<int> matches;
  for (std::size_t i = 0; i < left.size(); ++i)
  {
    // A right peak that two left peaks claim is evidence that at least one match is wrong: drop both.
    if (claim[i] >= 0 && claims_on_right[static_cast<std::size_t>(candidates[claim[i]].right)] > 1)
    {
      ++counts.ambiguous_peaks;
    }
    else if (claim[i] >= 0)
    {
      matches.push_back(claim[i]);
    }
  }
  const bool check_surface = config_.neighbour_depth_fraction > 0.0;
  const std::vector<bool> on_surface =
      check_surface ? onSurface(candidates, matches, config_.neighbour_depth_fraction) : std::vector<bool>();

  std::vector<bool> stripe_seen(stripes.size(), false);
  for (int m : matches)
  {
    if (check_surface && !on_surface[static_cast<std::size_t>(m)])
    {
      ++counts.off_surface;
      continue;
    }
    const Candidate& match = candidates[static_cast<std::size_t>(m)];
    if (match.point_m.z() < config_.min_range_m || match.point_m.z() > config_.max_range_m)
    {
      ++counts.out_of_range;
      continue;
    }
    TriangulatedPoint out;
    out.point_m = match.point_m.cast<float>();
    out.stripe = match.stripe;
    out.intensity = match.intensity;
    points->push_back(out);
    if (!stripe_seen[match.stripe])
    {
      stripe_seen[match.stripe] = true;
      ++counts.stripes_found;
    }
  }
  counts.points = static_cast<int>(points->size());
  if (stats != nullptr)
  {
    *stats = counts;
  }
}

}  // namespace trinocular_nbv
