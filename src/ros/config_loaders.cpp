#include "trinocular_nbv/ros/config_loaders.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <urdf/model.h>

namespace trinocular_nbv
{
namespace
{
template <typename T>
void load(const ros::NodeHandle& pnh, const std::string& name, T* value)
{
  pnh.param(name, *value, *value);
}

void load(const ros::NodeHandle& pnh, const std::string& name, std::array<double, 5>* value)
{
  std::vector<double> list(value->begin(), value->end());
  pnh.param(name, list, list);
  if (list.size() != value->size())
    throw std::invalid_argument("~" + name + " needs 5 values (plumb_bob k1 k2 p1 p2 k3), got " +
                                std::to_string(list.size()));
  std::copy(list.begin(), list.end(), value->begin());
}

void require(bool ok, const std::string& name, const std::string& reason)
{
  if (!ok)
    throw std::invalid_argument("~" + name + " " + reason);
}

void requirePositive(double value, const std::string& name)
{
  require(std::isfinite(value) && value > 0.0, name, "must be positive, got " + std::to_string(value));
}

void requireNonNegative(double value, const std::string& name)
{
  require(std::isfinite(value) && value >= 0.0, name, "must be zero or positive, got " + std::to_string(value));
}
}  // namespace

TrinocularSensorConfig loadTrinocularSensorConfig(const ros::NodeHandle& pnh)
{
  TrinocularSensorConfig c;
  load(pnh, "width_px", &c.width_px);
  load(pnh, "height_px", &c.height_px);
  load(pnh, "hfov_rad", &c.hfov_rad);
  load(pnh, "distortion", &c.distortion);
  load(pnh, "stripe_count", &c.stripe_count);
  load(pnh, "projector_hfov_rad", &c.projector_hfov_rad);
  load(pnh, "max_render_distance_m", &c.max_render_distance_m);
  load(pnh, "read_noise_grey", &c.read_noise_grey);
  load(pnh, "stripe_peak_grey_at_1m", &c.stripe_peak_grey_at_1m);
  load(pnh, "stripe_sigma_px", &c.stripe_sigma_px);
  load(pnh, "focus_distance_m", &c.focus_distance_m);
  load(pnh, "defocus_px_per_diopter", &c.defocus_px_per_diopter);
  load(pnh, "ambient_min_grey", &c.ambient_min_grey);
  load(pnh, "ambient_max_grey", &c.ambient_max_grey);
  load(pnh, "texture_cell_m", &c.texture_cell_m);
  load(pnh, "speckle_fraction", &c.speckle_fraction);
  // The simulator validates the values itself.
  return c;
}

StripeDetectorConfig loadStripeDetectorConfig(const ros::NodeHandle& pnh)
{
  StripeDetectorConfig c;
  load(pnh, "min_amplitude_grey", &c.min_amplitude_grey);
  load(pnh, "half_window_px", &c.half_window_px);
  load(pnh, "min_width_px", &c.min_width_px);
  load(pnh, "max_width_px", &c.max_width_px);
  load(pnh, "read_noise_grey", &c.read_noise_grey);
  load(pnh, "speckle_fraction", &c.speckle_fraction);
  load(pnh, "saturation_grey", &c.saturation_grey);
  requirePositive(c.min_amplitude_grey, "min_amplitude_grey");
  require(c.half_window_px >= 2 && c.half_window_px <= 15, "half_window_px", "must be within 2..15");
  requirePositive(c.min_width_px, "min_width_px");
  require(std::isfinite(c.max_width_px) && c.max_width_px > c.min_width_px, "max_width_px",
          "must exceed min_width_px");
  requirePositive(c.read_noise_grey, "read_noise_grey");
  requireNonNegative(c.speckle_fraction, "speckle_fraction");
  require(c.saturation_grey >= 1 && c.saturation_grey <= 255, "saturation_grey", "must be within 1..255");
  return c;
}

StripeTriangulatorConfig loadStripeTriangulatorConfig(const ros::NodeHandle& pnh)
{
  StripeTriangulatorConfig c;
  load(pnh, "stripe_tolerance_px", &c.stripe_tolerance_px);
  load(pnh, "row_tolerance_px", &c.row_tolerance_px);
  load(pnh, "min_range_m", &c.min_range_m);
  load(pnh, "max_range_m", &c.max_range_m);
  load(pnh, "match_min_range_m", &c.match_min_range_m);
  load(pnh, "match_max_range_m", &c.match_max_range_m);
  load(pnh, "continuity_rows", &c.continuity_rows);
  load(pnh, "continuity_column_px", &c.continuity_column_px);
  load(pnh, "continuity_depth_fraction", &c.continuity_depth_fraction);
  load(pnh, "neighbour_depth_fraction", &c.neighbour_depth_fraction);
  requirePositive(c.stripe_tolerance_px, "stripe_tolerance_px");
  requirePositive(c.row_tolerance_px, "row_tolerance_px");
  requirePositive(c.min_range_m, "min_range_m");
  require(std::isfinite(c.max_range_m) && c.max_range_m > c.min_range_m, "max_range_m", "must exceed min_range_m");
  require(c.match_min_range_m == 0.0 || (c.match_min_range_m > 0.0 && c.match_min_range_m <= c.min_range_m),
          "match_min_range_m", "must be in (0, min_range_m], or 0 for min_range_m");
  require(c.match_max_range_m == 0.0 || (std::isfinite(c.match_max_range_m) && c.match_max_range_m >= c.max_range_m),
          "match_max_range_m", "must be finite and at least max_range_m, or 0 for the default");
  require(c.continuity_rows >= 0, "continuity_rows", "must be zero (check off) or positive");
  requirePositive(c.continuity_column_px, "continuity_column_px");
  requirePositive(c.continuity_depth_fraction, "continuity_depth_fraction");
  requireNonNegative(c.neighbour_depth_fraction, "neighbour_depth_fraction");
  return c;
}

CloudFilterConfig loadCloudFilterConfig(const ros::NodeHandle& pnh)
{
  CloudFilterConfig c;
  load(pnh, "height_band_enabled", &c.height_band_enabled);
  load(pnh, "min_height_m", &c.min_height_m);
  load(pnh, "max_height_m", &c.max_height_m);
  load(pnh, "voxel_enabled", &c.voxel_enabled);
  load(pnh, "voxel_leaf_m", &c.voxel_leaf_m);
  load(pnh, "outlier_enabled", &c.outlier_enabled);
  load(pnh, "outlier_radius_m", &c.outlier_radius_m);
  load(pnh, "outlier_min_neighbours", &c.outlier_min_neighbours);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument(error);
  return c;
}

DiffDriveBaseConfig loadDiffDriveBaseConfig(const ros::NodeHandle& pnh)
{
  DiffDriveBaseConfig c;
  load(pnh, "max_linear_speed_m_s", &c.max_linear_speed_m_s);
  load(pnh, "max_angular_speed_rad_s", &c.max_angular_speed_rad_s);
  load(pnh, "max_linear_accel_m_s2", &c.max_linear_accel_m_s2);
  load(pnh, "max_angular_accel_rad_s2", &c.max_angular_accel_rad_s2);
  load(pnh, "robot_radius_m", &c.robot_radius_m);
  load(pnh, "command_timeout_s", &c.command_timeout_s);
  load(pnh, "odom_scale_error", &c.odom_scale_error);
  load(pnh, "odom_distance_noise", &c.odom_distance_noise);
  load(pnh, "odom_heading_bias_rad_per_m", &c.odom_heading_bias_rad_per_m);
  load(pnh, "odom_heading_noise_rad_per_sqrt_m", &c.odom_heading_noise_rad_per_sqrt_m);
  // XmlRpc has no unsigned 64-bit integers.
  int seed = static_cast<int>(c.seed);
  load(pnh, "odom_seed", &seed);
  require(seed >= 0, "odom_seed", "must be zero or positive, got " + std::to_string(seed));
  c.seed = static_cast<std::uint64_t>(seed);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument("~" + error);
  return c;
}

OccupancyMapperConfig loadOccupancyMapperConfig(const ros::NodeHandle& pnh)
{
  OccupancyMapperConfig c;
  load(pnh, "resolution_m", &c.resolution_m);
  load(pnh, "initial_half_extent_m", &c.initial_half_extent_m);
  load(pnh, "max_half_extent_m", &c.max_half_extent_m);
  load(pnh, "min_obstacle_height_m", &c.min_obstacle_height_m);
  load(pnh, "max_obstacle_height_m", &c.max_obstacle_height_m);
  load(pnh, "max_range_m", &c.max_range_m);
  load(pnh, "ray_width_rad", &c.ray_width_rad);
  load(pnh, "max_ray_gap_rad", &c.max_ray_gap_rad);
  load(pnh, "join_gap_m", &c.join_gap_m);
  load(pnh, "blind_range_m", &c.blind_range_m);
  load(pnh, "min_join_angle_rad", &c.min_join_angle_rad);
  load(pnh, "hit_probability", &c.hit_probability);
  load(pnh, "miss_probability", &c.miss_probability);
  load(pnh, "occupied_threshold", &c.occupied_threshold);
  load(pnh, "free_threshold", &c.free_threshold);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument(pnh.getNamespace() + ": " + error);
  return c;
}

VoxelMapperConfig loadVoxelMapperConfig(const ros::NodeHandle& pnh)
{
  VoxelMapperConfig c;
  load(pnh, "resolution_m", &c.resolution_m);
  load(pnh, "max_range_m", &c.max_range_m);
  load(pnh, "probability_hit", &c.probability_hit);
  load(pnh, "probability_miss", &c.probability_miss);
  load(pnh, "clamping_min_probability", &c.clamping_min_probability);
  load(pnh, "clamping_max_probability", &c.clamping_max_probability);
  load(pnh, "occupancy_threshold", &c.occupancy_threshold);
  load(pnh, "max_coordinate_m", &c.max_coordinate_m);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument(pnh.getNamespace() + ": " + error);
  return c;
}

LocalMapRegistrationConfig loadLocalMapRegistrationConfig(const ros::NodeHandle& pnh)
{
  LocalMapRegistrationConfig c;
  load(pnh, "icp_max_iterations", &c.icp_max_iterations);
  load(pnh, "icp_threshold_dist_start_m", &c.icp_threshold_dist_start_m);
  load(pnh, "icp_threshold_dist_end_m", &c.icp_threshold_dist_end_m);
  load(pnh, "icp_threshold_ang_rad", &c.icp_threshold_ang_rad);
  load(pnh, "icp_alfa", &c.icp_alfa);
  load(pnh, "icp_decimation", &c.icp_decimation);
  load(pnh, "match_distance_m", &c.match_distance_m);
  load(pnh, "normal_neighbours", &c.normal_neighbours);
  load(pnh, "normal_radius_m", &c.normal_radius_m);
  load(pnh, "max_line_ratio", &c.max_line_ratio);
  load(pnh, "refinement_iterations", &c.refinement_iterations);
  load(pnh, "robust_scale_m", &c.robust_scale_m);
  load(pnh, "free_space_penalty", &c.free_space_penalty);
  load(pnh, "min_residual_sigma_m", &c.min_residual_sigma_m);
  load(pnh, "unconstrained_sigma_m", &c.unconstrained_sigma_m);
  load(pnh, "min_goodness", &c.min_goodness);
  load(pnh, "min_matched_points", &c.min_matched_points);
  load(pnh, "max_correction_m", &c.max_correction_m);
  load(pnh, "max_correction_rad", &c.max_correction_rad);
  load(pnh, "min_information_eigenvalue", &c.min_information_eigenvalue);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument(pnh.getNamespace() + ": " + error);
  return c;
}

namespace
{
Eigen::Isometry3d toEigen(const urdf::Pose& pose)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << pose.position.x, pose.position.y, pose.position.z;
  T.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return T;
}

// Pose of `link` in `ancestor` through fixed joints only.
Eigen::Isometry3d fixedChain(const urdf::Model& model, const std::string& ancestor, const std::string& link)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::string current = link;
  while (current != ancestor)
  {
    const urdf::LinkConstSharedPtr l = model.getLink(current);
    if (!l)
      throw std::invalid_argument("robot_description has no link '" + current + "'");
    const urdf::JointConstSharedPtr joint = l->parent_joint;
    if (!joint)
      throw std::invalid_argument("robot_description: '" + link + "' is not below '" + ancestor + "'");
    if (joint->type != urdf::Joint::FIXED)
      throw std::invalid_argument("robot_description: joint '" + joint->name + "' between '" + ancestor +
                                  "' and '" + link + "' must be fixed");
    T = toEigen(joint->parent_to_joint_origin_transform) * T;
    current = joint->parent_link_name;
  }
  return T;
}

const urdf::JointConstSharedPtr revolute(const urdf::Model& model, const std::string& name, const urdf::Vector3& axis)
{
  const urdf::JointConstSharedPtr joint = model.getJoint(name);
  if (!joint)
    throw std::invalid_argument("robot_description has no joint '" + name + "'");
  if (joint->type != urdf::Joint::REVOLUTE)
    throw std::invalid_argument("robot_description: '" + name + "' must be revolute");
  if (std::abs(joint->axis.x - axis.x) > 1e-9 || std::abs(joint->axis.y - axis.y) > 1e-9 ||
      std::abs(joint->axis.z - axis.z) > 1e-9)
    throw std::invalid_argument("robot_description: '" + name + "' must turn about " +
                                (axis.z != 0 ? std::string("z") : std::string("y")));
  return joint;
}
}  // namespace

namespace
{
urdf::Model parseUrdf(const std::string& urdf_xml)
{
  urdf::Model model;
  if (urdf_xml.empty() || !model.initString(urdf_xml))
    throw std::invalid_argument("robot_description is missing or does not parse as URDF");
  return model;
}

JointLimits limitsOf(const urdf::Joint& joint)
{
  if (!joint.limits || !(joint.limits->lower < joint.limits->upper) || !(joint.limits->velocity > 0.0))
    throw std::invalid_argument("robot_description: '" + joint.name + "' needs limits lower < upper, velocity > 0");
  return JointLimits{joint.limits->lower, joint.limits->upper, joint.limits->velocity};
}
}  // namespace

void headLimitsFromUrdf(const std::string& urdf_xml, JointLimits* pan, JointLimits* tilt)
{
  const urdf::Model model = parseUrdf(urdf_xml);
  *pan = limitsOf(*revolute(model, "pan_joint", urdf::Vector3(0, 0, 1)));
  *tilt = limitsOf(*revolute(model, "tilt_joint", urdf::Vector3(0, 1, 0)));
}

HeadKinematics headKinematicsFromUrdf(const std::string& urdf_xml)
{
  const urdf::Model model = parseUrdf(urdf_xml);
  const auto pan = revolute(model, "pan_joint", urdf::Vector3(0, 0, 1));
  const auto tilt = revolute(model, "tilt_joint", urdf::Vector3(0, 1, 0));
  if (tilt->parent_link_name != pan->child_link_name)
    throw std::invalid_argument("robot_description: tilt_joint must follow pan_joint");
  HeadKinematics head;
  head.T_base_pan = fixedChain(model, "base_link", pan->parent_link_name) * toEigen(pan->parent_to_joint_origin_transform);
  head.T_pan_tilt = toEigen(tilt->parent_to_joint_origin_transform);
  head.T_tilt_left = fixedChain(model, tilt->child_link_name, "left_camera_optical_frame");
  head.T_tilt_right = fixedChain(model, tilt->child_link_name, "right_camera_optical_frame");
  head.T_tilt_projector = fixedChain(model, tilt->child_link_name, "projector_optical_frame");
  return head;
}

NextViewPlannerConfig loadNextViewPlannerConfig(const ros::NodeHandle& pnh)
{
  NextViewPlannerConfig c;
  ViewDecisionConfig& d = c.decision;
  std::string strategy = toString(d.strategy);
  load(pnh, "strategy", &strategy);
  const std::optional<DecisionStrategy> parsed = strategyFromString(strategy);
  require(parsed.has_value(), "strategy", "must be fuzzy, nearest_frontier or gain_distance, got '" + strategy + "'");
  d.strategy = *parsed;
  load(pnh, "w1", &d.w1);
  load(pnh, "w2", &d.w2);
  load(pnh, "c1", &d.c1);
  load(pnh, "c2", &d.c2);
  load(pnh, "d1", &d.d1);
  load(pnh, "d2", &d.d2);
  load(pnh, "lambda_per_m", &d.lambda_per_m);
  load(pnh, "potential_scale_per_m", &d.potential_scale_per_m);
  load(pnh, "gain_scale_per_cell", &d.gain_scale_per_cell);
  load(pnh, "max_consistency_ratio", &d.max_consistency_ratio);
  std::vector<double> pairwise;
  load(pnh, "pairwise_comparison", &pairwise);
  if (!pairwise.empty())
  {
    require(pairwise.size() == 4, "pairwise_comparison", "needs the 2x2 matrix row by row (4 values)");
    Eigen::MatrixXd m(2, 2);
    m << pairwise[0], pairwise[1], pairwise[2], pairwise[3];
    const AhpResult ahp = ahpWeights(m, d.max_consistency_ratio);
    require(ahp.valid, "pairwise_comparison", ahp.reason);
    d.pairwise_comparison = m;
  }

  GridNavigatorConfig& n = c.navigation;
  load(pnh, "robot_radius_m", &n.robot_radius_m);
  load(pnh, "clearance_m", &n.clearance_m);
  load(pnh, "view_clearance_m", &n.view_clearance_m);
  load(pnh, "max_shift_m", &n.max_shift_m);
  load(pnh, "shift_step_m", &n.shift_step_m);

  ViewPredictorConfig& v = c.prediction;
  load(pnh, "max_range_m", &v.max_range_m);
  load(pnh, "min_range_m", &v.min_range_m);
  load(pnh, "fov_rad", &v.fov_rad);
  load(pnh, "pan_half_range_rad", &v.pan_half_range_rad);
  load(pnh, "coarsening", &v.coarsening);

  CandidateGeneratorConfig& g = c.generation;
  g.max_range_m = v.max_range_m;
  g.fov_rad = std::min(2.0 * M_PI, v.fov_rad + 2.0 * v.pan_half_range_rad);
  load(pnh, "min_segment_cells", &g.min_segment_cells);
  load(pnh, "max_segment_extent_m", &g.max_segment_extent_m);
  load(pnh, "standoff_distances_m", &g.standoff_distances_m);
  load(pnh, "min_line_length_m", &g.min_line_length_m);
  load(pnh, "min_line_angle_rad", &g.min_line_angle_rad);
  load(pnh, "min_visible_length_m", &g.min_visible_length_m);
  load(pnh, "corner_standoff_distances_m", &g.corner_standoff_distances_m);
  load(pnh, "lattice_spacing_m", &g.lattice_spacing_m);
  load(pnh, "lattice_radius_m", &g.lattice_radius_m);
  load(pnh, "max_localization_candidates", &g.max_localization_candidates);

  load(pnh, "min_gain_cells", &c.min_gain_cells);
  load(pnh, "heading_step_rad", &c.heading_step_rad);
  load(pnh, "heading_tries", &c.heading_tries);
  const std::string reason = c.validate();
  if (!reason.empty())
    throw std::invalid_argument("planner parameters: " + reason);
  return c;
}

}  // namespace trinocular_nbv
