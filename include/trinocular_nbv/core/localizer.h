#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/local_map_registration.h"
#include "trinocular_nbv/core/occupancy_mapper.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief a_c = a_b * b_c: the pose b_c, given in frame b, expressed in frame a (b's pose in a is a_b).
Pose2D composePoses(const Pose2D& a_b, const Pose2D& b_c);
/// @brief b_a from a_b.
Pose2D invertPose(const Pose2D& a_b);

/// @brief Parameters of Localizer: the registration and the 2D scan taken from a local map.
struct LocalizerConfig
{
  LocalMapRegistrationConfig registration;  ///< ICP and acceptance thresholds
  double min_obstacle_height_m = 0.05;      ///< lowest z of a point used for registration [m]
  double max_obstacle_height_m = 2.0;       ///< highest z of a point used for registration [m]
  /// edge of the cells that thin the 2D scan (obstaclePoints2D) [m]: finer than the map's 5 cm, so that a door
  /// jamb's 10 cm end face, often the only feature along a corridor, has several points to match
  double scan_cell_m = 0.02;
  /// least points of a scan cell that counts: a surface puts dozens of points into a cell, a wrong stereo
  /// match scatters single ones (about 1 % of the points, but up to 9 % of the cells)
  int min_cell_points = 3;
  /// A rejected local map is a misfit when at least this share of its obstacle points, placed at the odometry
  /// guess, lie deep in space the map holds free (every cell within misfit_margin_m free): walls where the map
  /// saw none, as after a kidnap. Unlike a featureless view, a view of mostly new ground (points in unseen
  /// space) or a guess a few cm off (points beside their walls), a sign that the pose is wrong
  double misfit_min_free_fraction = 0.2;
  double misfit_margin_m = 0.15;  ///< see misfit_min_free_fraction [m]
  /// Misfits in a row after which the localization is lost: the pose is not trusted until a local map fits
  /// again or an initial pose is given. One may have a passing cause (a person in view, a bad sweep), a
  /// second from another view hardly. 0: never lost
  int lost_after_misfits = 2;

  /// @brief Empty when valid, else the reason (including registration.validate()).
  std::string validate() const;
};

/// @brief Outcome of one local map.
struct LocalizationResult
{
  /// The verdict: accepted and reason are final (bootstrap and the checks before ICP included); the other
  /// fields are those of the ICP when it ran, else zero.
  RegistrationResult registration;
  bool bootstrap = false;  ///< the global map was empty: accepted at the guess without registration
  Pose2D guess_map_base;   ///< odometry guess of the base at capture in the map frame
  /// Base at capture in the map frame: the registered pose when accepted, else the guess
  Pose2D pose_map_base;
  /// Covariance of pose_map_base over (x [m], y [m], yaw [rad]): the registration's when registered, the
  /// initial pose's for a bootstrap, unconstrained_sigma_m squared on the diagonal when rejected
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  Pose2D map_from_odom;          ///< the estimate after this local map (unchanged when rejected)
  std::size_t local_points = 0;  ///< 2D obstacle points of the local map
  std::size_t map_points = 0;    ///< obstacle points of the global map
  /// Share of the obstacle points at the guess deep in free space (see misfit_min_free_fraction); computed for
  /// rejected registrations only, else 0
  double free_fraction_at_guess = 0.0;
  bool misfit = false;           ///< rejected with free_fraction_at_guess >= misfit_min_free_fraction
  int consecutive_misfits = 0;   ///< misfits in a row, this one included
  bool lost = false;             ///< after this local map: see Localizer::lost()
};

/**
 * @brief Keeps the map -> odom estimate of the localization and decides on each local map: bootstrap on an
 * empty global map, else registration (LocalMapRegistration) from the odometry guess; an accepted
 * registration moves map -> odom, a rejected one keeps it. Local maps that keep not fitting where odometry puts
 * them make it lost() (see LocalizerConfig::lost_after_misfits).
 *
 * Thread-safe: every method may be called from any thread. localize() runs the ICP without holding the
 * lock; when setInitialPose() or reset() intervene meanwhile, its result is discarded (rejected), since it
 * started from an estimate that no longer holds.
 */
class Localizer
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit Localizer(const LocalizerConfig& config);

  /**
   * @brief Sets the estimate from a pose of the base in the map and the odometry at the same time; it is
   * also the state that reset() returns to.
   * @param[in] map_base pose of the base in the map frame
   * @param[in] odom_base pose of the base in the odom frame at the same time
   * @param[in] covariance of map_base over (x [m], y [m], yaw [rad]), reported for a bootstrap
   */
  void setInitialPose(const Pose2D& map_base, const Pose2D& odom_base, const Eigen::Matrix3d& covariance);

  /// @brief Back to the estimate of the last setInitialPose() (if any); the last stamp is forgotten.
  void reset();

  /**
   * @brief Records the stamp of a local map about to be localized; when it is older than the last one
   * (time went backwards, e.g. a bag replayed in a loop), reset() first.
   * @param[in] stamp_s the local map's stamp [s]
   * @param[out] last_stamp_s the previous stamp when it returns true (may be null)
   * @return true when the state was reset
   */
  bool checkStamp(double stamp_s, double* last_stamp_s);

  /// @brief The current map -> odom (pose of odom in map); false before the first setInitialPose().
  bool mapFromOdom(Pose2D* map_from_odom) const;

  /**
   * @brief True once config().lost_after_misfits misfits came in a row (a kidnapped robot, odometry gone badly
   * wrong); false again after an accepted local map, setInitialPose() or reset().
   * @param[out] consecutive_misfits the current run of misfits (may be null)
   */
  bool lost(int* consecutive_misfits = nullptr) const;

  /**
   * @brief Localizes one local map.
   * @param[in] frames_local the local map's frames in the local frame (the base at capture)
   * @param[in] odom_base the base pose at capture in the odom frame
   * @param[in] reference the global map (see LocalMapRegistration::registerLocalMap()); no points: bootstrap
   */
  LocalizationResult localize(const std::vector<MapFrame>& frames_local, const Pose2D& odom_base,
                              const RegistrationReference& reference);

  const LocalizerConfig& config() const { return config_; }

private:
  void clearMisfits();  // mutex_ held

  const LocalizerConfig config_;
  const LocalMapRegistration registration_;

  mutable std::mutex mutex_;  // guards everything below
  bool initialized_ = false;
  Pose2D map_from_odom_;
  Pose2D initial_map_from_odom_;
  Eigen::Matrix3d initial_covariance_ = Eigen::Matrix3d::Zero();
  std::uint64_t epoch_ = 0;  // bumped by setInitialPose() and reset()
  bool has_last_stamp_ = false;
  double last_stamp_s_ = 0.0;
  int consecutive_misfits_ = 0;
  bool lost_ = false;
};

}  // namespace trinocular_nbv
