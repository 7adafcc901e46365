#pragma once

#include <ros/node_handle.h>

#include "trinocular_nbv/core/cloud_filter.h"
#include "trinocular_nbv/core/diff_drive_base.h"
#include "trinocular_nbv/core/local_map_registration.h"
#include "trinocular_nbv/core/next_view_planner.h"
#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/pan_tilt_head.h"
#include "trinocular_nbv/core/stripe_detector.h"
#include "trinocular_nbv/core/stripe_triangulator.h"
#include "trinocular_nbv/core/trinocular_simulator.h"
#include "trinocular_nbv/core/voxel_mapper.h"

namespace trinocular_nbv
{

// Each loader reads the struct's fields from private parameters of the same names, taking the
// defaults from the struct, and throws std::invalid_argument naming the parameter when a value is
// impossible.

/// @brief Simulated sensor (config/simulator.yaml); TrinocularSimulator validates the values.
TrinocularSensorConfig loadTrinocularSensorConfig(const ros::NodeHandle& pnh);
/// @brief Stripe detection (config/stripe_triangulation.yaml).
StripeDetectorConfig loadStripeDetectorConfig(const ros::NodeHandle& pnh);
/// @brief Trinocular matching (config/stripe_triangulation.yaml).
StripeTriangulatorConfig loadStripeTriangulatorConfig(const ros::NodeHandle& pnh);
/// @brief Cloud filter steps (config/cloud_filter.yaml).
CloudFilterConfig loadCloudFilterConfig(const ros::NodeHandle& pnh);
/// @brief Simulated differential-drive base (config/simulator.yaml), checked by DiffDriveBaseConfig::validate();
/// `odom_seed` must be a non-negative integer.
DiffDriveBaseConfig loadDiffDriveBaseConfig(const ros::NodeHandle& pnh);
/// @brief Occupancy grid (config/mapping.yaml), checked by OccupancyMapperConfig::validate().
OccupancyMapperConfig loadOccupancyMapperConfig(const ros::NodeHandle& pnh);
/// @brief OctoMap voxels (config/mapping.yaml, the `voxel/` keys: pass ros::NodeHandle(pnh, "voxel")),
/// checked by VoxelMapperConfig::validate().
VoxelMapperConfig loadVoxelMapperConfig(const ros::NodeHandle& pnh);
/// @brief ICP registration and its acceptance thresholds (config/localization.yaml), checked by
/// LocalMapRegistrationConfig::validate().
LocalMapRegistrationConfig loadLocalMapRegistrationConfig(const ros::NodeHandle& pnh);

/**
 * @brief The head's kinematic chain from a URDF (robot_description): pan_joint, tilt_joint and the fixed
 * chain from tilt_link to left_camera_optical_frame, right_camera_optical_frame, projector_optical_frame.
 * @throws std::invalid_argument when the URDF does not parse or lacks a joint or frame
 */
HeadKinematics headKinematicsFromUrdf(const std::string& urdf_xml);

/// @brief Position and velocity limits of pan_joint and tilt_joint from a URDF.
/// @throws std::invalid_argument when the URDF does not parse, lacks a joint or has an empty range
void headLimitsFromUrdf(const std::string& urdf_xml, JointLimits* pan, JointLimits* tilt);

/// @brief The planner's settings from ~ keys named as config/planner.yaml (flat: decision, footprint,
/// sensor and generation keys side by side); defaults from NextViewPlannerConfig.
/// @throws std::invalid_argument naming the first invalid key (an inconsistent AHP matrix included)
NextViewPlannerConfig loadNextViewPlannerConfig(const ros::NodeHandle& pnh);

}  // namespace trinocular_nbv
