#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/**
 * @brief Parameters of LocalMapRegistration: MRPT ICP, the refinement and the acceptance
 * thresholds. Defaults suit 5 cm-voxelized indoor obstacle maps of a few thousand points.
 */
struct LocalMapRegistrationConfig
{
  /// @name MRPT ICP (mrpt::slam::CICP::TConfigParams, classic point-to-point algorithm)
  /// @{
  int icp_max_iterations = 200;             ///< iteration cap of the ICP (all threshold stages together)
  /// initial correspondence distance: sets the convergence basin, and how far an unseen part of the local map
  /// may be pulled onto known walls (odometry between stops errs by centimetres) [m]
  double icp_threshold_dist_start_m = 0.3;
  double icp_threshold_dist_end_m = 0.05;   ///< ICP stops once the shrinking distance falls below this [m]
  double icp_threshold_ang_rad = 0.05;      ///< extra correspondence distance per metre of range [rad]
  double icp_alfa = 0.5;                    ///< factor that shrinks the thresholds at each convergence (0, 1)
  int icp_decimation = 2;                   ///< use every n-th local point for correspondences (>= 1)
  /// @}

  /// @name Refinement (point-to-line, point-to-point without a normal), information matrix and covariance
  /// @{
  double match_distance_m = 0.1;   ///< local point matches the nearest global point within this distance [m]
  /// most global neighbours of the PCA normal of a global point without a normal of its own (>= 3)
  int normal_neighbours = 8;
  /// neighbours of a global point farther than this do not count for its PCA normal (unless fewer than three
  /// are this near): a wall's normal needs a few cells of it, while a door jamb's 10 cm end face must not
  /// borrow the wall across the door [m]
  double normal_radius_m = 0.12;
  /// a global point's neighbours lie along a line (it gets their normal and a point-to-line residual) when
  /// their minor scatter axis is below this times the major one, in (0, 1]; else (a corner, a jamb end
  /// face, a lone point) its residual is point-to-point
  double max_line_ratio = 0.1;
  int refinement_iterations = 20;  ///< Gauss-Newton steps after ICP, from each start (0 = off)
  /// Final scale of the Cauchy weight 1 / (1 + (r / c)^2) of each residual r in the
  /// refinement (it starts at half the match distance and halves each step down to this): true partners
  /// lie within millimetres, while a surface seen for the first time that happens to lie near a known one
  /// gives residuals of centimetres and must not pull the pose [m]
  double robust_scale_m = 0.01;
  /**
   * Cost of a local point that has no global partner yet falls into space the map has seen free, in
   * multiples of the cost of one in unknown space (>= 1). It tells the true pose from one slid along a
   * corridor: there the walls match equally well, and sliding toward the known part matches more of the
   * newly seen walls, but puts the door jambs into the door openings seen free before.
   */
  double free_space_penalty = 10.0;
  double min_residual_sigma_m = 0.005;  ///< floor of the residual sigma that scales the covariance [m]
  /// standard deviation given to a direction the geometry does not constrain (smallest eigenvalue
  /// below min_information_eigenvalue) [m; for yaw: m of arc at the RMS radius of the matched points]
  double unconstrained_sigma_m = 10.0;
  /// @}

  /// @name Acceptance thresholds: a registration failing any is rejected
  /// @{
  /// least fraction of local points with a global correspondence (MRPT goodness) [0, 1]; low, because each
  /// stop of an exploration sees much that is new (the other thresholds decide trust)
  double min_goodness = 0.2;
  int min_matched_points = 50;  ///< least local points matched within match_distance_m
  double max_correction_m = 0.5;  ///< largest translation from the odometry guess [m]; a 1 m kidnap is refused
  double max_correction_rad = 0.2618;  ///< largest rotation from the odometry guess [rad] (15 deg); 30 deg is refused
  /**
   * Least smallest eigenvalue of the normalised information matrix (see RegistrationResult::
   * information_eigenvalues): ~ the fraction of matched points that constrain the weakest direction.
   * One straight wall gives ~1e-3 along the wall (a simulated office corridor with its jambs cut out
   * 1e-3 to 5e-3, from the noise of the normals); an L with a 10 % side gives ~0.1; a corridor stop
   * whose only features are two door jambs' 10 cm end faces, each hit by two or three stripes, 0.02 to
   * 0.05, and registers within 5 mm. The paper's "at least two features".
   */
  double min_information_eigenvalue = 0.01;
  /// @}

  /// @brief Empty when valid, else the reason.
  std::string validate() const;
};

/// @brief True when a point [m, map frame] lies in space the map has observed free.
using FreeSpaceQuery = std::function<bool(const Eigen::Vector2d& point_map)>;

/// @brief The global map as a registration uses it.
struct RegistrationReference
{
  std::vector<Eigen::Vector2d> points_map;  ///< obstacle points, map frame [m]
  /// unit surface normal of each point where it is known, else zero (estimated from the neighbouring points);
  /// empty: none known
  std::vector<Eigen::Vector2d> normals_map;
  FreeSpaceQuery is_free;  ///< where the map has seen free space (see free_space_penalty); empty: nowhere known
};

/// @brief Outcome and quality report of one registration.
struct RegistrationResult
{
  bool accepted = false;   ///< true when every threshold is met; else keep odometry, do not insert the local map
  std::string reason;      ///< empty when accepted, else why it was rejected
  Pose2D pose_map;         ///< registered pose of the local frame in the map frame, also when rejected (the guess when ICP did not run); use only when accepted
  /// covariance of pose_map over (x [m], y [m], yaw [rad]): residual variance (floored at
  /// min_residual_sigma_m^2) times the inverse information matrix of the refinement's residuals; a direction
  /// that is not constrained gets unconstrained_sigma_m instead. MRPT's own ICP covariance is not used: it comes from
  /// point-to-point matching, which hides sliding along a wall.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  double goodness = 0.0;   ///< MRPT ICP goodness: fraction of (decimated) local points with a correspondence, clamped to [0, 1]
  int matched_points = 0;  ///< local points matched within match_distance_m after registration
  /**
   * Eigenvalues (ascending) of the information matrix of the residuals divided by matched_points, with
   * yaw scaled by the RMS radius of the matched points about their centroid, so all three are
   * dimensionless in [0, 1]: 1 = every matched point constrains that direction, 0 = none does.
   */
  Eigen::Vector3d information_eigenvalues = Eigen::Vector3d::Zero();
  Eigen::Vector3d weakest_direction = Eigen::Vector3d::Zero();  ///< eigenvector of the smallest eigenvalue (x, y, scaled yaw)
  bool constrains_all_dof = false;  ///< smallest eigenvalue >= min_information_eigenvalue
  double correction_m = 0.0;    ///< translation of pose_map from the guess [m]
  double correction_rad = 0.0;  ///< |rotation| of pose_map from the guess [rad]
  /// RMS residual (point-to-line, or point-to-point without a normal) of the matched points [m]
  double rms_residual_m = 0.0;
  int iterations = 0;           ///< ICP iterations
};

/**
 * @brief Registers a local obstacle map against the global one with MRPT ICP, starting from odometry.
 *
 * Steps: drop non-finite points; MRPT classic ICP (point-to-point, shrinking thresholds, which gives
 * the convergence basin); a few Gauss-Newton steps, from ICP's pose and from the guess (there also with the
 * narrow robust kernel throughout), on point-to-line
 * residuals along the global normals (the reference's own, else from PCA of neighbours; removes the
 * along-wall bias of point-to-point matching between differently sampled walls) and point-to-point ones
 * at global points without a normal (corners, door jambs); the lower robust cost wins (ICP's only by a
 * 10 % margin over the guess's: it slides along corridors), counting unmatched local points in known free
 * space extra (see free_space_penalty); the information matrix of those
 * residuals, which shows sliding (a corridor, one long wall) as a near-zero eigenvalue, which
 * point-to-point Jacobians everywhere would hide; acceptance tests.
 * Immutable after construction: registerLocalMap() is thread-safe.
 */
class LocalMapRegistration
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit LocalMapRegistration(const LocalMapRegistrationConfig& config);

  /**
   * @param[in] reference the global map (its normals_map empty or one per point)
   * @param[in] points_local obstacle points of the local map, local frame (robot odom pose at capture) [m]
   * @param[in] guess_map_local pose of the local frame in the map frame from odometry
   * @return the registration and its quality report; never throws on bad data (it is rejected with a reason)
   */
  RegistrationResult registerLocalMap(const RegistrationReference& reference,
                                      const std::vector<Eigen::Vector2d>& points_local,
                                      const Pose2D& guess_map_local) const;

  const LocalMapRegistrationConfig& config() const { return config_; }

private:
  LocalMapRegistrationConfig config_;
};

}  // namespace trinocular_nbv
