#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/sensor_model.h"
#include "trinocular_nbv/core/stripe_detector.h"

namespace trinocular_nbv
{

/// @brief One triangulated point of the sensing chain, in the left rectified optical frame.
struct TriangulatedPoint
{
  Eigen::Vector3f point_m;   ///< position [m]
  std::uint16_t stripe = 0;  ///< index of the projector stripe that lit it
  float intensity = 0.0f;    ///< mean peak amplitude of the two images [grey levels]
};

/// @brief Counts of one triangulation, for diagnostics.
struct TriangulationStats
{
  int left_peaks = 0;        ///< peaks detected in the left image
  int right_peaks = 0;       ///< peaks detected in the right image
  int candidate_pairs = 0;   ///< pairs on the same epipolar line within the disparity range
  int rejected_pairs = 0;    ///< candidate pairs refused by the trinocular test
  int ambiguous_peaks = 0;   ///< left peaks with several (supported) passing pairs, or sharing their right peak
  int isolated_peaks = 0;    ///< left peaks with passing pairs, none supported by stripe continuity
  int off_surface = 0;       ///< matches dropped by the surface check
  int out_of_range = 0;      ///< matches on the surface but outside [min_range_m, max_range_m], dropped
  int points = 0;            ///< points produced
  int stripes_found = 0;     ///< distinct stripe indices among the points
};

/// Farthest depth searched for pairs when StripeTriangulatorConfig::match_max_range_m is 0 (and max_range_m nearer) [m].
constexpr double kDefaultMatchMaxRangeM = 20.0;

/// @brief Matching tolerances; see config/stripe_triangulation.yaml for each key.
struct StripeTriangulatorConfig
{
  double stripe_tolerance_px = 0.3;  ///< largest distance of p3 from its stripe, projector pixels [px]
  double row_tolerance_px = 0.5;     ///< largest row difference of undistorted peaks of a pair [px]
  double min_range_m = 0.4;          ///< nearest depth kept [m]
  double max_range_m = 3.0;          ///< farthest depth kept [m]
  // Depths searched for pairs, at least the kept range: a surface nearer than min_range_m or beyond max_range_m
  // still claims its peaks, so that a wrong stripe's pair inside the kept range makes them ambiguous instead of
  // being their only candidate. Beyond, the search costs next to no true points; nearer, it makes many ambiguous
  // (config/stripe_triangulation.yaml), so by default it starts at min_range_m.
  double match_min_range_m = 0.0;  ///< nearest depth searched, in (0, min_range_m]; 0: min_range_m [m]
  /// Farthest depth searched, at least max_range_m; 0: the larger of kDefaultMatchMaxRangeM and max_range_m [m]
  double match_max_range_m = 0.0;
  /// Stripe continuity looks for support this many rectified rows above and below [rows]; 0 turns the
  /// check off.
  int continuity_rows = 2;
  double continuity_column_px = 2.0;        ///< largest left column difference of a supporting match [px]
  double continuity_depth_fraction = 0.03;  ///< largest depth difference of a supporting match, of the depth
  /// Surface check: largest depth difference to a point of an adjacent stripe beside it, as a fraction of
  /// the depth (0.2 passes adjacent stripes 1.6 deg apart on a surface at 80 deg incidence); 0, the default,
  /// turns the check off: it also drops surfaces lit by a single stripe, such as door jambs seen from afar.
  double neighbour_depth_fraction = 0.0;
};

/**
 * @brief The trinocular test and triangulation of ALGORITHM.md section 1.
 *
 * For each left peak p1, every right peak p2 on its epipolar line (the same rectified row) within the
 * disparity range of [match_min_range_m, match_max_range_m] is a candidate; the matches outside
 * [min_range_m, max_range_m] are dropped only after matching. The projector is the third camera: the
 * epipolar lines l3 of p1 and m3 of p2 meet at p3, the projection of the point triangulated from (p1, p2), and the pair passes when
 * p3 lies on a stripe of the pattern. Computing p3 by reprojection stays exact when the three centres
 * are collinear, where l3 and m3 coincide.
 *
 * A pair can pass by coincidence when the true partner went undetected or a peak is spurious, and one
 * such point, far off the surface, ruins the range statistics. A stripe is a continuous curve in the
 * image, a coincidence is not: a passing pair counts only when a passing pair of another left peak within
 * continuity_rows rows has the same stripe, a left column within continuity_column_px and a depth within
 * continuity_depth_fraction of its own. A left peak with one such pair gives a point; with several it is
 * ambiguous, with none isolated, and dropped; as the true chain is supported and a stray wrong pair is
 * not, the check also settles ambiguities. Wrong pairs forming a continuous family of their own (on some
 * slanted surfaces) pass it. Two left peaks claiming one right peak are both dropped.
 *
 * Such a family is caught across the stripes: on a surface, the point beside a true point in the left
 * image (the nearest to its left or right, in its row or the next) lit by the adjacent stripe lies at a
 * similar depth. A wrong pair's depth is where another stripe plane crosses the left ray, far from its
 * neighbours', so a point is kept only when such a neighbour lies within neighbour_depth_fraction of its
 * depth. This drops points of a single
 * lit stripe (an object narrower than the stripe spacing, a frame's edge stripe alone on a surface).
 *
 * Raw peaks are rectified with cv::undistortPoints (the peaks, never the images) when a camera's raw
 * pixels differ from its rectified ones (distortion, a rectifying rotation, or K other than P);
 * otherwise they are used as they are.
 * Immutable after construction: triangulate() is thread-safe.
 */
class StripeTriangulator
{
public:
  /// @throws std::invalid_argument when a calibration is invalid or the config impossible
  StripeTriangulator(const StereoCalibration& stereo, const ProjectorCalibration& projector,
                     const StripeTriangulatorConfig& config = StripeTriangulatorConfig());

  /**
   * @brief Matches and triangulates peaks found in raw left and right images.
   * @param[in] left_peaks, right_peaks peaks in raw pixel coordinates, sorted by row
   * @param[out] points valid points only
   * @param[out] stats counts (may be null)
   */
  void triangulate(const std::vector<StripePeak>& left_peaks, const std::vector<StripePeak>& right_peaks,
                   std::vector<TriangulatedPoint>* points, TriangulationStats* stats) const;

  const StereoCalibration& stereo() const { return stereo_; }
  const ProjectorCalibration& projector() const { return projector_; }
  const StripeTriangulatorConfig& config() const { return config_; }

private:
  StereoCalibration stereo_;
  ProjectorCalibration projector_;
  StripeTriangulatorConfig config_;
};

}  // namespace trinocular_nbv
