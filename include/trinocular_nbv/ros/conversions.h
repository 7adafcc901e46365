#pragma once

#include <string>
#include <vector>

#include <geometry_msgs/Pose.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <opencv2/core.hpp>
#include <pcl/point_cloud.h>

#include "trinocular_nbv/LocalMap.h"
#include "trinocular_nbv/ProjectorInfo.h"
#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/sensor_model.h"
#include "trinocular_nbv/core/stripe_point.h"
#include "trinocular_nbv/core/stripe_triangulator.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief camera_info of one camera (plumb_bob when distorted) from intrinsics, rectification R and projection P.
void toMsg(const CameraIntrinsics& intrinsics, const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P,
           sensor_msgs::CameraInfo* msg);

/**
 * @brief Stereo calibration from the two camera_info messages.
 * @return false with a reason when a message is unusable (zero sizes or focal lengths, non-finite
 *         values, a distortion model other than plumb_bob or rational_polynomial's first five, a
 *         non-positive baseline, rectified focal lengths that disagree)
 */
bool fromMsg(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right, StereoCalibration* stereo,
             std::string* error);

/// @brief ProjectorInfo message from a projector calibration.
void toMsg(const ProjectorCalibration& projector, ProjectorInfo* msg);
/// @brief Projector calibration from its message; false with a reason when it is unusable.
bool fromMsg(const ProjectorInfo& msg, ProjectorCalibration* projector, std::string* error);

/// @brief A dense PointCloud2 with fields x, y, z, intensity (float32) and stripe (uint16).
void toMsg(const std::vector<TriangulatedPoint>& points, sensor_msgs::PointCloud2* msg);
/// @brief The same layout from a PCL cloud of StripePointXYZ.
void toMsg(const pcl::PointCloud<StripePointXYZ>& cloud, sensor_msgs::PointCloud2* msg);

/**
 * @brief Checks that a PointCloud2 is self-consistent (sizes computed in 64 bits) and carries float32
 * x, y, z within its point step; at most max_points points.
 * @return empty when usable, else the reason
 */
std::string validateCloud(const sensor_msgs::PointCloud2& msg, std::size_t max_points);

/**
 * @brief Points of a validated PointCloud2 (x, y, z; intensity and stripe when present, else 0).
 * The message must have passed validateCloud().
 */
void fromMsg(const sensor_msgs::PointCloud2& msg, pcl::PointCloud<StripePointXYZ>* cloud);

/**
 * @brief Checks an image's size, step and data length (64-bit arithmetic) and that its encoding is one
 * the triangulation reads: mono8, mono16, bgr8, rgb8.
 * @return empty when usable, else the reason
 */
std::string validateImage(const sensor_msgs::Image& msg);

/**
 * @brief Checks that two images and their camera_info form a usable stereo pair: each image valid
 * (validateImage), equal sizes, image frames equal to their camera_info frames and distinct, stamps
 * within max_offset_s.
 * @return empty when usable, else the reason, starting with its category ("bad image", "size mismatch",
 *         "frame mismatch", "unsynchronized pair")
 */
std::string validateStereoPair(const sensor_msgs::Image& left, const sensor_msgs::CameraInfo& left_info,
                               const sensor_msgs::Image& right, const sensor_msgs::CameraInfo& right_info,
                               double max_offset_s);

/**
 * @brief A grey view of a validated image: mono8 and mono16 share the message's buffer (no copy), bgr8
 * and rgb8 are converted. The view lives as long as the message.
 */
void toGrey(const sensor_msgs::Image& image, cv::Mat* grey);

/**
 * @brief A LocalMap's cloud (x, y, z float32, dense), view_offsets and view_origins from frames in the
 * local frame; the caller sets header, pose and the cloud's header.
 */
void toMsg(const std::vector<MapFrame>& frames_local, LocalMap* msg);

/**
 * @brief Checks a LocalMap before fromMsg(): the cloud's layout (validateCloud), one origin per view,
 * non-decreasing offsets within the cloud, finite origins and pose, a unit quaternion.
 * @return empty when usable, else the reason
 */
std::string validateLocalMap(const LocalMap& msg, std::size_t max_points);

/**
 * @brief The frames of a validated LocalMap, in the local frame.
 * @param[out] frames_local one frame per view
 * @param[out] non_finite points dropped because a coordinate was NaN or infinite (may be null)
 */
void fromMsg(const LocalMap& msg, std::vector<MapFrame>* frames_local, std::size_t* non_finite);

/// @brief Empty when every value of the pose is finite and its orientation a unit quaternion, else the reason.
std::string validatePose(const geometry_msgs::Pose& pose);

/// @brief The planar part of a pose: x, y and the yaw of its quaternion.
Pose2D toPose2D(const geometry_msgs::Pose& pose);
/// @brief A pose on the floor (z = 0) from a planar one.
void toMsg(const Pose2D& pose, geometry_msgs::Pose* msg);

}  // namespace trinocular_nbv
