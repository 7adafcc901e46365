#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace trinocular_nbv
{

/// @brief Intrinsics of a pinhole camera with optional plumb-bob lens distortion (OpenCV / ROS convention).
struct CameraIntrinsics
{
  int width_px = 0;   ///< image width [px]
  int height_px = 0;  ///< image height [px]
  double fx_px = 0.0; ///< focal length along x [px]
  double fy_px = 0.0; ///< focal length along y [px]
  double cx_px = 0.0; ///< principal point x [px]
  double cy_px = 0.0; ///< principal point y [px]
  std::array<double, 5> distortion{};  ///< plumb_bob k1, k2, p1, p2, k3; all zero for undistorted images

  /// @brief True when any distortion coefficient is non-zero.
  bool isDistorted() const;
  /// @brief True when sizes and focal lengths are positive and all values finite.
  bool isValid() const;
  /// @brief The 3x3 camera matrix K.
  Eigen::Matrix3d K() const;
};

/**
 * @brief Calibration of a horizontal stereo pair in the ROS camera_info sense.
 *
 * Raw images carry intrinsics K, D; R rotates each raw camera into the common rectified frame; the
 * rectified projections are P = [f 0 cx Tx; 0 f cy 0; 0 0 1 0] with Tx = 0 for the left camera and
 * Tx = -f * baseline for the right one. All 3D points of this package's sensing chain are expressed in
 * the left rectified optical frame (x right, y down, z forward).
 */
struct StereoCalibration
{
  CameraIntrinsics left;                                     ///< raw left intrinsics
  CameraIntrinsics right;                                    ///< raw right intrinsics
  Eigen::Matrix3d R_left = Eigen::Matrix3d::Identity();      ///< left rectification rotation
  Eigen::Matrix3d R_right = Eigen::Matrix3d::Identity();     ///< right rectification rotation
  Eigen::Matrix<double, 3, 4> P_left = Eigen::Matrix<double, 3, 4>::Zero();   ///< left rectified projection
  Eigen::Matrix<double, 3, 4> P_right = Eigen::Matrix<double, 3, 4>::Zero();  ///< right rectified projection

  /// @brief Baseline from P_right [m]; positive for a valid pair.
  double baselineM() const;
  /// @brief True when both cameras are valid, the rectified focal lengths agree and the baseline is positive.
  bool isValid() const;
};

/**
 * @brief The stripe projector modelled as a third pinhole camera whose image holds the stripes.
 *
 * Stripe k is the vertical line u = stripe_columns_px[k] of the projector's image: the light plane
 * through the projector centre and that line.
 */
struct ProjectorCalibration
{
  int width_px = 0;   ///< width of the projector's virtual image [px]
  int height_px = 0;  ///< height of the projector's virtual image [px]
  /// Projects homogeneous points of the left rectified optical frame to projector pixels.
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
  std::vector<double> stripe_columns_px;  ///< centre column of each stripe, strictly ascending [px]

  /// @brief True when sizes are positive, P is finite with a valid left 3x3 block and stripes ascend.
  bool isValid() const;
};

}  // namespace trinocular_nbv
