#include "trinocular_nbv/core/local_map_registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include <Eigen/Dense>
#include <mrpt/maps/CSimplePointsMap.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPosePDFGaussian.h>
#include <mrpt/slam/CICP.h>

namespace trinocular_nbv
{

namespace
{

// Fraction by which the robust cost of the refinement from ICP's pose must undercut that from the odometry
// guess to win (see registerLocalMap()).
constexpr double kIcpCostMargin = 0.1;

double wrapAngle(double angle_rad) { return std::atan2(std::sin(angle_rad), std::cos(angle_rad)); }

bool finitePositive(double value) { return std::isfinite(value) && value > 0.0; }

std::string format(const char* fmt, double a, double b)
{
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b);
  return buffer;
}

std::vector<Eigen::Vector2d> finitePoints(const std::vector<Eigen::Vector2d>& points)
{
  std::vector<Eigen::Vector2d> finite;
  finite.reserve(points.size());
  for (const auto& p : points)
    if (p.allFinite())
      finite.push_back(p);
  return finite;
}

/// The finite points of a reference with their normals (zero where unknown or not finite).
void finiteReference(const RegistrationReference& reference, std::vector<Eigen::Vector2d>* points,
                     std::vector<Eigen::Vector2d>* normals)
{
  const bool with_normals = reference.normals_map.size() == reference.points_map.size();
  for (std::size_t i = 0; i < reference.points_map.size(); ++i)
  {
    if (!reference.points_map[i].allFinite())
      continue;
    points->push_back(reference.points_map[i]);
    const Eigen::Vector2d n = with_normals ? reference.normals_map[i] : Eigen::Vector2d::Zero();
    normals->push_back(n.allFinite() ? n : Eigen::Vector2d::Zero());
  }
}

void fillMap(const std::vector<Eigen::Vector2d>& points, mrpt::maps::CSimplePointsMap* map)
{
  map->clear();
  map->reserve(points.size());
  for (const auto& p : points)
    map->insertPoint(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f);
}

/// The metric n n^T of a point-to-line residual.
Eigen::Matrix2d lineMetric(const Eigen::Vector2d& normal)
{
  const Eigen::Vector2d n = normal.normalized();
  return n * n.transpose();
}

/**
 * Residual metric of each global point: n n^T (point-to-line) with its known normal (a unit vector in
 * `normals`), else with the normal of its neighbours where they lie along a line (minor scatter axis below
 * max_line_ratio times the major one), else the identity (point-to-point). The neighbours are those
 * within radius_m, or the `neighbours` nearest where fewer than three are (a wall seen sparsely at range):
 * the 8 nearest points of a door jamb's 10 cm end face reach across the door to the other jamb, and their
 * line would turn the jamb's normal along the wall, dropping the only constraint along a corridor. A
 * corner, a jamb or a lone point gets no normal; its point-to-point residual constrains both directions.
 */
std::vector<Eigen::Matrix2d> estimateMetrics(const mrpt::maps::CSimplePointsMap& map,
                                             const std::vector<Eigen::Vector2d>& points,
                                             const std::vector<Eigen::Vector2d>& normals, int neighbours,
                                             double radius_m, double max_line_ratio)
{
  std::vector<Eigen::Matrix2d> metrics(points.size(), Eigen::Matrix2d::Identity());
  const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(neighbours), points.size());
  const float radius_sqr = static_cast<float>(radius_m * radius_m);
  std::vector<std::size_t> indices;
  std::vector<float> dist_sqr;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    if (std::abs(normals[i].norm() - 1.0) < 1e-3)
    {
      metrics[i] = lineMetric(normals[i]);
      continue;
    }
    map.kdTreeNClosestPoint2DIdx(static_cast<float>(points[i].x()), static_cast<float>(points[i].y()), k, indices,
                                 dist_sqr);
    const std::size_t within = static_cast<std::size_t>(
        std::count_if(dist_sqr.begin(), dist_sqr.end(), [&](float d) { return d <= radius_sqr; }));
    const std::size_t n = within >= 3 ? within : indices.size();
    if (n < 3)
      continue;
    // kdTreeNClosestPoint2DIdx sorts by distance, so the first n are the nearest.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (std::size_t j = 0; j < n; ++j)
      mean += points[indices[j]];
    mean /= static_cast<double>(n);
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (std::size_t j = 0; j < n; ++j)
      scatter += (points[indices[j]] - mean) * (points[indices[j]] - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
    if (solver.eigenvalues()(0) <= max_line_ratio * solver.eigenvalues()(1))
      metrics[i] = lineMetric(solver.eigenvectors().col(0));
  }
  return metrics;
}

struct Match
{
  Eigen::Vector2d point_map;  ///< local point transformed into the map frame
  Eigen::Matrix2d metric;     ///< residual metric of its global partner (see estimateMetrics)
  Eigen::Vector2d offset_m;   ///< local point minus its global partner
  double residual_m;          ///< the offset's length in the metric: point-to-line or point-to-point distance
};

/// The Cauchy weight 1 / (1 + (r / scale)^2) of a match.
double cauchyWeight(const Match& m, double scale_m)
{
  return 1.0 / (1.0 + m.residual_m * m.residual_m / (scale_m * scale_m));
}

/// The local points at `pose` with a global partner within max_distance_m; the others, in the map frame, go
/// to unmatched_map unless it is null.
std::vector<Match> findMatches(const mrpt::maps::CSimplePointsMap& map, const std::vector<Eigen::Vector2d>& points_map,
                               const std::vector<Eigen::Matrix2d>& metrics,
                               const std::vector<Eigen::Vector2d>& points_local, const Pose2D& pose,
                               double max_distance_m, std::vector<Eigen::Vector2d>* unmatched_map = nullptr)
{
  const Eigen::Rotation2Dd rotation(pose.yaw_rad);
  const Eigen::Vector2d translation(pose.x_m, pose.y_m);
  const float max_dist_sqr = static_cast<float>(max_distance_m * max_distance_m);
  std::vector<Match> matches;
  matches.reserve(points_local.size());
  for (const auto& p : points_local)
  {
    const Eigen::Vector2d w = rotation * p + translation;
    float dist_sqr = 0.0f;
    const std::size_t index = map.kdTreeClosestPoint2D(static_cast<float>(w.x()), static_cast<float>(w.y()), dist_sqr);
    if (dist_sqr > max_dist_sqr)
    {
      if (unmatched_map)
        unmatched_map->push_back(w);
      continue;
    }
    const Eigen::Vector2d offset = w - points_map[index];
    const Eigen::Matrix2d& metric = metrics[index];
    matches.push_back({w, metric, offset, std::sqrt(std::max(offset.dot(metric * offset), 0.0))});
  }
  return matches;
}

/// d(offset)/d(x, y, yaw) of a pose with translation t: the point moves by perp(w - t) per radian.
Eigen::Matrix<double, 2, 3> jacobian(const Match& m, const Eigen::Vector2d& rotation_centre)
{
  const Eigen::Vector2d arm = m.point_map - rotation_centre;
  Eigen::Matrix<double, 2, 3> J;
  J << 1.0, 0.0, -arm.y(), 0.0, 1.0, arm.x();
  return J;
}

/// A refined pose and its robust cost: the Cauchy loss of every local point, an unmatched one at the match
/// distance, or free_space_penalty times that where it falls into space the map holds free.
struct Refinement
{
  Pose2D pose;
  double cost = 0.0;
};

double cauchyLoss(double residual_m, double scale_m)
{
  return 0.5 * scale_m * scale_m * std::log1p(residual_m * residual_m / (scale_m * scale_m));
}

/// Gauss-Newton on the residuals in their metrics (iteratively reweighted, Cauchy, annealed from half of
/// initial_scale_m down to robust_scale_m, or at robust_scale_m throughout when initial_scale_m is no larger). A
/// damping of 1e-6 of the trace keeps a sliding (rank-deficient) direction from running away; such a
/// registration is rejected later anyway.
Refinement refine(const LocalMapRegistrationConfig& config, const mrpt::maps::CSimplePointsMap& map_global,
                  const std::vector<Eigen::Vector2d>& global, const std::vector<Eigen::Matrix2d>& metrics,
                  const std::vector<Eigen::Vector2d>& local, const FreeSpaceQuery& is_free, const Pose2D& start,
                  double initial_scale_m)
{
  Pose2D pose = start;
  double scale_m = initial_scale_m;
  for (int it = 0; it < config.refinement_iterations; ++it)
  {
    scale_m = std::max(config.robust_scale_m, 0.5 * scale_m);
    const std::vector<Match> matches = findMatches(map_global, global, metrics, local, pose, config.match_distance_m);
    if (matches.size() < 3)
      break;
    const Eigen::Vector2d t(pose.x_m, pose.y_m);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const Match& m : matches)
    {
      const Eigen::Matrix<double, 2, 3> J = jacobian(m, t);
      const double w = cauchyWeight(m, scale_m);
      H += w * J.transpose() * m.metric * J;
      g += w * J.transpose() * m.metric * m.offset_m;
    }
    H += 1e-6 * H.trace() * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d delta = -H.ldlt().solve(g);
    if (!delta.allFinite())
      break;
    // First-order update consistent with the Jacobian (the yaw step rotates about t).
    pose.x_m += delta.x();
    pose.y_m += delta.y();
    pose.yaw_rad = wrapAngle(pose.yaw_rad + delta.z());
    if (delta.head<2>().norm() < 1e-6 && std::abs(delta.z()) < 1e-7)
      break;
  }
  std::vector<Eigen::Vector2d> unmatched;
  const std::vector<Match> matches =
      findMatches(map_global, global, metrics, local, pose, config.match_distance_m, &unmatched);
  Refinement result{pose, 0.0};
  for (const Match& m : matches)
    result.cost += cauchyLoss(m.residual_m, config.robust_scale_m);
  const double unmatched_loss = cauchyLoss(config.match_distance_m, config.robust_scale_m);
  for (const Eigen::Vector2d& w : unmatched)
    result.cost += is_free && is_free(w) ? config.free_space_penalty * unmatched_loss : unmatched_loss;
  return result;
}

}  // namespace

std::string LocalMapRegistrationConfig::validate() const
{
  if (icp_max_iterations < 1)
    return "icp_max_iterations must be at least 1";
  if (!finitePositive(icp_threshold_dist_end_m) || !finitePositive(icp_threshold_dist_start_m) ||
      icp_threshold_dist_end_m > icp_threshold_dist_start_m)
    return "need 0 < icp_threshold_dist_end_m <= icp_threshold_dist_start_m";
  if (!std::isfinite(icp_threshold_ang_rad) || icp_threshold_ang_rad < 0.0)
    return "icp_threshold_ang_rad must be finite and non-negative";
  if (!(std::isfinite(icp_alfa) && icp_alfa > 0.0 && icp_alfa < 1.0))
    return "icp_alfa must lie in (0, 1)";
  if (icp_decimation < 1)
    return "icp_decimation must be at least 1";
  if (!finitePositive(match_distance_m))
    return "match_distance_m must be positive";
  if (normal_neighbours < 3)
    return "normal_neighbours must be at least 3";
  if (!finitePositive(normal_radius_m))
    return "normal_radius_m must be positive";
  if (!(finitePositive(max_line_ratio) && max_line_ratio <= 1.0))
    return "max_line_ratio must lie in (0, 1]";
  if (refinement_iterations < 0)
    return "refinement_iterations must be non-negative";
  if (!finitePositive(robust_scale_m))
    return "robust_scale_m must be positive";
  if (!(std::isfinite(free_space_penalty) && free_space_penalty >= 1.0))
    return "free_space_penalty must be at least 1";
  if (!finitePositive(min_residual_sigma_m))
    return "min_residual_sigma_m must be positive";
  if (!finitePositive(unconstrained_sigma_m))
    return "unconstrained_sigma_m must be positive";
  if (!(std::isfinite(min_goodness) && min_goodness >= 0.0 && min_goodness <= 1.0))
    return "min_goodness must lie in [0, 1]";
  if (min_matched_points < 3)
    return "min_matched_points must be at least 3 (three degrees of freedom)";
  if (!finitePositive(max_correction_m))
    return "max_correction_m must be positive";
  if (!(finitePositive(max_correction_rad) && max_correction_rad <= M_PI))
    return "max_correction_rad must lie in (0, pi]";
  if (!(std::isfinite(min_information_eigenvalue) && min_information_eigenvalue >= 0.0 &&
        min_information_eigenvalue <= 1.0))
    return "min_information_eigenvalue must lie in [0, 1]";
  return "";
}

LocalMapRegistration::LocalMapRegistration(const LocalMapRegistrationConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("local map registration: " + error);
}

RegistrationResult LocalMapRegistration::registerLocalMap(const RegistrationReference& reference,
                                                          const std::vector<Eigen::Vector2d>& points_local,
                                                          const Pose2D& guess_map_local) const
{
  RegistrationResult result;
  result.pose_map = guess_map_local;
  if (!(std::isfinite(guess_map_local.x_m) && std::isfinite(guess_map_local.y_m) &&
        std::isfinite(guess_map_local.yaw_rad)))
  {
    result.reason = "odometry guess is not finite";
    return result;
  }
  std::vector<Eigen::Vector2d> global, global_normals;
  finiteReference(reference, &global, &global_normals);
  const std::vector<Eigen::Vector2d> local = finitePoints(points_local);
  const auto too_few = [&](const char* name, std::size_t finite, std::size_t total) {
    return std::string(name) + " has " + std::to_string(finite) + " finite points (" + std::to_string(total - finite) +
           " non-finite dropped), fewer than min_matched_points " + std::to_string(config_.min_matched_points);
  };
  if (global.size() < static_cast<std::size_t>(config_.min_matched_points))
  {
    result.reason = too_few("global map", global.size(), reference.points_map.size());
    return result;
  }
  if (local.size() < static_cast<std::size_t>(config_.min_matched_points))
  {
    result.reason = too_few("local map", local.size(), points_local.size());
    return result;
  }

  mrpt::maps::CSimplePointsMap map_global;
  mrpt::maps::CSimplePointsMap map_local;
  fillMap(global, &map_global);
  fillMap(local, &map_local);

  mrpt::slam::CICP icp;
  icp.options.ICP_algorithm = mrpt::slam::icpClassic;
  icp.options.maxIterations = static_cast<unsigned int>(config_.icp_max_iterations);
  icp.options.thresholdDist = config_.icp_threshold_dist_start_m;
  icp.options.thresholdAng = config_.icp_threshold_ang_rad;
  icp.options.ALFA = config_.icp_alfa;
  icp.options.smallestThresholdDist = config_.icp_threshold_dist_end_m;
  icp.options.corresponding_points_decimation = static_cast<uint32_t>(config_.icp_decimation);
  icp.options.skip_cov_calculation = true;  // our covariance comes from the information of the refinement below
  icp.options.doRANSAC = false;

  Pose2D pose = guess_map_local;
  try
  {
    mrpt::slam::CICP::TReturnInfo info;
    const mrpt::poses::CPose2D guess(guess_map_local.x_m, guess_map_local.y_m, guess_map_local.yaw_rad);
    const mrpt::poses::CPosePDF::Ptr pdf = icp.Align(&map_global, &map_local, guess, info);
    mrpt::poses::CPose2D mean;
    pdf->getMean(mean);
    pose.x_m = mean.x();
    pose.y_m = mean.y();
    pose.yaw_rad = wrapAngle(mean.phi());
    // MRPT counts correspondences, not points: it can exceed 1 slightly (seen 1.006 on one wall).
    result.goodness = std::min(info.goodness, 1.0);
    result.iterations = static_cast<int>(info.nIterations);
  }
  catch (const std::exception& e)
  {
    result.reason = std::string("MRPT ICP failed: ") + e.what();
    return result;
  }

  const std::vector<Eigen::Matrix2d> metrics = estimateMetrics(
      map_global, global, global_normals, config_.normal_neighbours, config_.normal_radius_m, config_.max_line_ratio);

  // Refinement from three starts: MRPT's result and the odometry guess with the Cauchy scale annealed from the
  // match distance (a start a few centimetres off must still feel its few decisive partners, door jambs, which
  // a narrow kernel would ignore), and the guess with the narrow kernel throughout. Point-to-point ICP can slide
  // along a corridor whose only features are door jambs, since it matches more of the newly seen walls there,
  // and so can the annealed refinement in its first, wide steps; odometry between two stops is off by
  // centimetres only, where the narrow kernel already holds on to the jambs. The lower robust cost wins, the
  // slid pose's larger overlap being outweighed by its jambs in door openings seen free; ICP's by a margin
  // only: at a corridor stop the two costs can differ by a single point in a free cell.
  const Refinement from_icp =
      refine(config_, map_global, global, metrics, local, reference.is_free, pose, config_.match_distance_m);
  Refinement from_guess =
      refine(config_, map_global, global, metrics, local, reference.is_free, guess_map_local, config_.match_distance_m);
  const Refinement from_guess_narrow =
      refine(config_, map_global, global, metrics, local, reference.is_free, guess_map_local, config_.robust_scale_m);
  if (from_guess_narrow.cost < from_guess.cost)
    from_guess = from_guess_narrow;
  pose = from_icp.cost < (1.0 - kIcpCostMargin) * from_guess.cost ? from_icp.pose : from_guess.pose;
  result.pose_map = pose;
  result.correction_m = std::hypot(pose.x_m - guess_map_local.x_m, pose.y_m - guess_map_local.y_m);
  result.correction_rad = std::abs(wrapAngle(pose.yaw_rad - guess_map_local.yaw_rad));

  const std::vector<Match> matches = findMatches(map_global, global, metrics, local, pose, config_.match_distance_m);
  result.matched_points = static_cast<int>(matches.size());
  if (matches.size() >= 3)
  {
    const double n = static_cast<double>(matches.size());
    const Eigen::Vector2d t(pose.x_m, pose.y_m);
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (const Match& m : matches)
      centroid += m.point_map;
    centroid /= n;
    double radius_sqr_sum = 0.0;
    double residual_sqr_sum = 0.0;
    for (const Match& m : matches)
    {
      radius_sqr_sum += (m.point_map - centroid).squaredNorm();
      residual_sqr_sum += m.residual_m * m.residual_m;
    }
    const double rms_radius_m = std::max(std::sqrt(radius_sqr_sum / n), 1e-3);
    result.rms_residual_m = std::sqrt(residual_sqr_sum / n);

    // Normalised information: rotation about the centroid, yaw scaled to arc length at the RMS radius,
    // weighted as in the refinement and divided by the total weight, so the eigenvalues are dimensionless
    // fractions of points. A point that does not fit its partner (a gross triangulation error, an unseen
    // surface near a known one) would otherwise lend its arbitrary normal to a direction nothing constrains.
    Eigen::Matrix3d H_normalised = Eigen::Matrix3d::Zero();
    double weight_sum = 0.0;
    for (const Match& m : matches)
    {
      Eigen::Matrix<double, 2, 3> J = jacobian(m, centroid);
      J.col(2) /= rms_radius_m;
      const double w = cauchyWeight(m, config_.robust_scale_m);
      H_normalised += w * J.transpose() * m.metric * J;
      weight_sum += w;
    }
    H_normalised /= weight_sum;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> normalised(H_normalised);
    result.information_eigenvalues = normalised.eigenvalues();
    result.weakest_direction = normalised.eigenvectors().col(0);
    result.constrains_all_dof = result.information_eigenvalues(0) >= config_.min_information_eigenvalue;

    // Covariance = sigma^2 (n H_normalised)^-1 in the normalised coordinates, where a direction below
    // min_information_eigenvalue gets unconstrained_sigma_m instead: its small information is mostly the
    // noise of the estimated normals, so inverting it would claim a precision the geometry lacks.
    const double dof = std::max(n - 3.0, 1.0);
    const double sigma_sqr =
        std::max(residual_sqr_sum / dof, config_.min_residual_sigma_m * config_.min_residual_sigma_m);
    Eigen::Vector3d variances;
    for (int i = 0; i < 3; ++i)
    {
      const double lambda = result.information_eigenvalues(i);
      variances(i) = lambda >= config_.min_information_eigenvalue && lambda > 0.0 ?
                         std::min(sigma_sqr / (n * lambda), config_.unconstrained_sigma_m * config_.unconstrained_sigma_m) :
                         config_.unconstrained_sigma_m * config_.unconstrained_sigma_m;
    }
    const Eigen::Matrix3d covariance_normalised =
        normalised.eigenvectors() * variances.asDiagonal() * normalised.eigenvectors().transpose();
    // Back to (x, y, yaw) of the pose: J_pose = J_normalised * M, so Cov_pose = M^-1 Cov_normalised M^-T.
    Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
    M(0, 2) = -(centroid.y() - t.y());
    M(1, 2) = centroid.x() - t.x();
    M(2, 2) = rms_radius_m;
    const Eigen::Matrix3d M_inverse = M.inverse();
    result.covariance = M_inverse * covariance_normalised * M_inverse.transpose();
    result.covariance = 0.5 * (result.covariance + result.covariance.transpose());
  }

  std::vector<std::string> failures;
  if (result.goodness < config_.min_goodness)
    failures.push_back(format("poor ICP goodness %.3f < min_goodness %.3f", result.goodness, config_.min_goodness));
  if (result.matched_points < config_.min_matched_points)
    failures.push_back(format("too few matched points %.0f < min_matched_points %.0f", result.matched_points,
                              config_.min_matched_points));
  if (result.correction_m > config_.max_correction_m)
    failures.push_back(format("correction too large: %.3f m > max_correction_m %.3f m", result.correction_m,
                              config_.max_correction_m));
  if (result.correction_rad > config_.max_correction_rad)
    failures.push_back(format("correction too large: %.1f deg > max_correction_rad %.1f deg",
                              result.correction_rad * 180.0 / M_PI, config_.max_correction_rad * 180.0 / M_PI));
  if (result.matched_points >= 3 && !result.constrains_all_dof)
  {
    const Eigen::Vector3d& d = result.weakest_direction;
    char buffer[256];
    std::snprintf(buffer, sizeof(buffer),
                  "featureless: geometry does not constrain all 3 DOF (smallest information eigenvalue %.4f < "
                  "min_information_eigenvalue %.4f, weakest direction x %.2f y %.2f yaw %.2f)",
                  result.information_eigenvalues(0), config_.min_information_eigenvalue, d.x(), d.y(), d.z());
    failures.push_back(buffer);
  }
  for (std::size_t i = 0; i < failures.size(); ++i)
    result.reason += (i ? "; " : "") + failures[i];
  result.accepted = failures.empty();
  return result;
}

}  // namespace trinocular_nbv
