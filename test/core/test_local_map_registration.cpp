#include "trinocular_nbv/core/local_map_registration.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace trinocular_nbv
{
namespace
{

constexpr double kDeg = M_PI / 180.0;

using Points = std::vector<Eigen::Vector2d>;
using Segment = std::pair<Eigen::Vector2d, Eigen::Vector2d>;

/// Samples a segment every spacing_m from a random phase, with Gaussian noise.
void sampleSegment(const Segment& segment, double spacing_m, double noise_m, std::mt19937* rng, Points* points)
{
  std::normal_distribution<double> noise(0.0, noise_m);
  std::uniform_real_distribution<double> phase(0.0, spacing_m);
  const Eigen::Vector2d d = segment.second - segment.first;
  const double length = d.norm();
  for (double s = phase(*rng); s <= length; s += spacing_m)
    points->push_back(segment.first + d * (s / length) + Eigen::Vector2d(noise(*rng), noise(*rng)));
}

Points sample(const std::vector<Segment>& segments, double spacing_m, double noise_m, unsigned seed)
{
  std::mt19937 rng(seed);
  Points points;
  for (const auto& s : segments)
    sampleSegment(s, spacing_m, noise_m, &rng, &points);
  return points;
}

/// An 8 m x 5 m room with a box, an interior wall stub and a pillar [m].
std::vector<Segment> roomSegments()
{
  using V = Eigen::Vector2d;
  return {{V(0, 0), V(8, 0)},     {V(8, 0), V(8, 5)},     {V(8, 5), V(0, 5)},     {V(0, 5), V(0, 0)},
          {V(5, 0), V(5, 2)},     {V(3, 2), V(3.6, 2)},   {V(3.6, 2), V(3.6, 2.5)}, {V(3.6, 2.5), V(3, 2.5)},
          {V(3, 2.5), V(3, 2)},   {V(6.5, 3.5), V(6.8, 3.5)}, {V(6.8, 3.5), V(6.8, 3.8)}};
}

/// Points of the map frame expressed in the frame whose pose in the map is T_map_local.
Points toLocal(const Points& points_map, const Pose2D& T_map_local)
{
  const Eigen::Rotation2Dd R(T_map_local.yaw_rad);
  const Eigen::Vector2d t(T_map_local.x_m, T_map_local.y_m);
  Points local;
  for (const auto& p : points_map)
    local.push_back(R.inverse() * (p - t));
  return local;
}

/// A scene: the global map, and a local map captured at `truth` (within range_m of it, independently
/// resampled, plus an obstacle the global map has not seen yet).
struct Scene
{
  Points global;
  Points local;
  Pose2D truth;
};

Scene roomScene(double range_m = 4.0)
{
  Scene scene;
  scene.truth = {2.0, 1.5, 0.3};
  scene.global = sample(roomSegments(), 0.03, 0.003, 1);
  std::vector<Segment> local_segments = roomSegments();
  local_segments.push_back({Eigen::Vector2d(1.0, 3.5), Eigen::Vector2d(1.8, 3.5)});  // new, not in the global map
  Points local_map;
  for (const auto& p : sample(local_segments, 0.03, 0.003, 2))
    if ((p - Eigen::Vector2d(scene.truth.x_m, scene.truth.y_m)).norm() < range_m)
      local_map.push_back(p);
  scene.local = toLocal(local_map, scene.truth);
  return scene;
}

/// A reference of points only: no normals, no free space.
RegistrationReference pointsOnly(const Points& points_map)
{
  RegistrationReference reference;
  reference.points_map = points_map;
  return reference;
}

Pose2D offset(const Pose2D& pose, double dx_m, double dy_m, double dyaw_rad)
{
  return {pose.x_m + dx_m, pose.y_m + dy_m, pose.yaw_rad + dyaw_rad};
}

double yawError(const Pose2D& a, const Pose2D& b)
{
  return std::abs(std::atan2(std::sin(a.yaw_rad - b.yaw_rad), std::cos(a.yaw_rad - b.yaw_rad)));
}

double translationError(const Pose2D& a, const Pose2D& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

bool recovered(const RegistrationResult& r, const Pose2D& truth)
{
  return translationError(r.pose_map, truth) < 0.01 && yawError(r.pose_map, truth) < 0.2 * kDeg;
}

TEST(LocalMapRegistration, RecoversKnownOffsets)
{
  const Scene scene = roomScene();
  ASSERT_GT(scene.local.size(), 300u);
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  struct Case
  {
    double dx_m, dy_m, dyaw_deg;
  };
  const Case cases[] = {{0.0, 0.0, 0.0},   {0.10, 0.0, 5.0},   {0.20, 0.0, -8.0}, {-0.15, 0.10, 3.0},
                        {0.0, -0.25, 10.0}, {-0.2, -0.2, -6.0}, {0.05, 0.3, 0.0}};
  for (const Case& c : cases)
  {
    const Pose2D guess = offset(scene.truth, c.dx_m, c.dy_m, c.dyaw_deg * kDeg);
    const RegistrationResult r = registration.registerLocalMap(pointsOnly(scene.global), scene.local, guess);
    const double et = translationError(r.pose_map, scene.truth);
    const double ey = yawError(r.pose_map, scene.truth);
    std::printf("offset (%5.2f, %5.2f) m %5.1f deg: error %.4f m %.4f deg, goodness %.3f, matched %d, "
                "eigenvalues %.3f %.3f %.3f, iterations %d, rms %.4f m, sigma x %.4f m yaw %.4f deg\n",
                c.dx_m, c.dy_m, c.dyaw_deg, et, ey / kDeg, r.goodness, r.matched_points, r.information_eigenvalues(0),
                r.information_eigenvalues(1), r.information_eigenvalues(2), r.iterations, r.rms_residual_m,
                std::sqrt(r.covariance(0, 0)), std::sqrt(r.covariance(2, 2)) / kDeg);
    EXPECT_TRUE(r.accepted) << r.reason;
    EXPECT_TRUE(r.reason.empty());
    EXPECT_LT(et, 0.01);
    EXPECT_LT(ey, 0.2 * kDeg);
    EXPECT_TRUE(r.constrains_all_dof);
    EXPECT_NEAR(r.correction_m, std::hypot(c.dx_m, c.dy_m), 0.01);
    EXPECT_NEAR(r.correction_rad, std::abs(c.dyaw_deg) * kDeg, 0.2 * kDeg);
    // Covariance: symmetric positive definite, and small for a well-constrained room.
    EXPECT_TRUE(r.covariance.isApprox(r.covariance.transpose()));
    EXPECT_GT(r.covariance.determinant(), 0.0);
    EXPECT_LT(std::sqrt(r.covariance(0, 0)), 0.01);
    EXPECT_LT(std::sqrt(r.covariance(2, 2)), 0.2 * kDeg);
  }
  // For information: MRPT's point-to-point ICP alone, without the point-to-line refinement.
  LocalMapRegistrationConfig icp_only;
  icp_only.refinement_iterations = 0;
  const RegistrationResult r = LocalMapRegistration(icp_only).registerLocalMap(pointsOnly(scene.global), scene.local,
                                                                               offset(scene.truth, 0.2, 0, -8 * kDeg));
  std::printf("MRPT ICP only (0.20 m, -8 deg): error %.4f m %.4f deg\n", translationError(r.pose_map, scene.truth),
              yawError(r.pose_map, scene.truth) / kDeg);
}

TEST(LocalMapRegistration, ConvergenceBasin)
{
  const Scene scene = roomScene();
  // The basin is set by the first correspondence distance; measured with a wide one (the default, 0.3 m,
  // keeps unseen parts of a local map from being pulled onto known walls).
  LocalMapRegistrationConfig wide;
  wide.icp_threshold_dist_start_m = 1.0;
  const LocalMapRegistration registration{wide};
  const int kDirections = 8;

  // Translation basin: the largest start error recovered from in all eight directions (no rotation).
  std::printf("translation basin (rotation 0): start error [m] -> directions recovered of %d\n", kDirections);
  double basin_translation_m = 0.0;
  for (double e = 0.1; e <= 2.5001; e += 0.1)
  {
    int ok = 0;
    for (int k = 0; k < kDirections; ++k)
    {
      const double a = 2.0 * M_PI * k / kDirections;
      ok += recovered(registration.registerLocalMap(pointsOnly(scene.global), scene.local,
                                                    offset(scene.truth, e * std::cos(a), e * std::sin(a), 0.0)),
                      scene.truth);
    }
    std::printf("  %.1f m: %d\n", e, ok);
    if (ok < kDirections)
      break;
    basin_translation_m = e;
  }

  // Rotation basin: the largest start error recovered from with both signs (no translation).
  std::printf("rotation basin (translation 0): start error [deg] -> signs recovered of 2\n");
  double basin_rotation_deg = 0.0;
  for (double e = 5.0; e <= 90.001; e += 5.0)
  {
    int ok = 0;
    for (double sign : {-1.0, 1.0})
      ok += recovered(registration.registerLocalMap(pointsOnly(scene.global), scene.local,
                                                    offset(scene.truth, 0, 0, sign * e * kDeg)),
                      scene.truth);
    std::printf("  %4.1f deg: %d\n", e, ok);
    if (ok < 2)
      break;
    basin_rotation_deg = e;
  }

  // Combined: translation and rotation together (all 8 directions x both signs).
  std::printf("combined basin: start error [m] x [deg] -> recovered of %d\n", 2 * kDirections);
  std::printf("        ");
  const double rotations_deg[] = {0.0, 10.0, 20.0, 30.0, 40.0};
  for (double r : rotations_deg)
    std::printf(" %5.1f", r);
  std::printf("\n");
  for (double e : {0.2, 0.4, 0.6, 0.8, 1.0, 1.2})
  {
    std::printf("  %.1f m:", e);
    for (double rot : rotations_deg)
    {
      int ok = 0;
      for (int k = 0; k < kDirections; ++k)
        for (double sign : {-1.0, 1.0})
        {
          const double a = 2.0 * M_PI * k / kDirections;
          ok += recovered(registration.registerLocalMap(
                              pointsOnly(scene.global), scene.local,
                              offset(scene.truth, e * std::cos(a), e * std::sin(a), sign * rot * kDeg)),
                          scene.truth);
        }
      std::printf(" %5d", ok);
    }
    std::printf("\n");
  }
  std::printf("convergence basin: %.1f m (no rotation), %.1f deg (no translation)\n", basin_translation_m,
              basin_rotation_deg);
  // Measured on this scene: 1.1 m and 50 deg; asserted with margin. Recovery only: beyond
  // max_correction_m / max_correction_rad an accurate registration is still rejected (see KidnapIsRejected).
  EXPECT_GE(basin_translation_m, 0.8 - 1e-9);
  EXPECT_GE(basin_rotation_deg, 35.0 - 1e-9);
}

TEST(LocalMapRegistration, StraightWallIsFeatureless)
{
  // One 12 m wall; the local map sees 5 m of it: sliding along it is unobservable.
  const std::vector<Segment> wall = {{Eigen::Vector2d(-6, 0), Eigen::Vector2d(6, 0)}};
  const Points global = sample(wall, 0.03, 0.003, 3);
  const Pose2D truth{0.5, -1.0, 0.1};
  Points seen;
  for (const auto& p : sample(wall, 0.03, 0.003, 4))
    if (std::abs(p.x() - truth.x_m) < 2.5)
      seen.push_back(p);
  const Points local = toLocal(seen, truth);
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  const RegistrationResult r =
      registration.registerLocalMap(pointsOnly(global), local, offset(truth, 0.05, 0.03, 1.0 * kDeg));
  std::printf("straight wall: eigenvalues %.5f %.5f %.5f, weakest (%.2f %.2f %.2f), goodness %.3f, sigma x %.3g m, "
              "reason: %s\n",
              r.information_eigenvalues(0), r.information_eigenvalues(1), r.information_eigenvalues(2),
              r.weakest_direction.x(), r.weakest_direction.y(), r.weakest_direction.z(), r.goodness,
              std::sqrt(r.covariance(0, 0)), r.reason.c_str());
  EXPECT_FALSE(r.constrains_all_dof);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("featureless"), std::string::npos) << r.reason;
  EXPECT_LT(r.information_eigenvalues(0), 0.01);
  EXPECT_GT(std::abs(r.weakest_direction.x()), 0.9);  // along the wall (x)
  EXPECT_GT(r.goodness, 0.9);                         // well matched, yet untrustworthy
  EXPECT_GT(std::sqrt(r.covariance(0, 0)), 1.0);      // the covariance shows it, too
  EXPECT_LT(std::sqrt(r.covariance(1, 1)), 0.01);     // while across the wall it is precise
}

TEST(LocalMapRegistration, LShapeConstrainsAllDof)
{
  // Two perpendicular walls, the "two features" of the paper, are enough.
  const std::vector<Segment> corner = {{Eigen::Vector2d(0, 0), Eigen::Vector2d(6, 0)},
                                       {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 4)}};
  const Points global = sample(corner, 0.03, 0.003, 5);
  const Pose2D truth{1.5, 1.0, -0.2};
  const Points local = toLocal(sample(corner, 0.03, 0.003, 6), truth);
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  const RegistrationResult r =
      registration.registerLocalMap(pointsOnly(global), local, offset(truth, -0.1, 0.1, 4.0 * kDeg));
  std::printf("L shape: eigenvalues %.4f %.4f %.4f, error %.4f m %.4f deg\n", r.information_eigenvalues(0),
              r.information_eigenvalues(1), r.information_eigenvalues(2), translationError(r.pose_map, truth),
              yawError(r.pose_map, truth) / kDeg);
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_TRUE(r.constrains_all_dof);
  EXPECT_TRUE(recovered(r, truth));
}

TEST(LocalMapRegistration, KidnapIsRejected)
{
  const Scene scene = roomScene();
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  for (double sign : {-1.0, 1.0})
  {
    const Pose2D guess = offset(scene.truth, sign * 1.0 / std::sqrt(2.0), 1.0 / std::sqrt(2.0), sign * 30.0 * kDeg);
    const RegistrationResult r = registration.registerLocalMap(pointsOnly(scene.global), scene.local, guess);
    std::printf("kidnap 1 m / %+.0f deg: correction %.3f m %.1f deg, goodness %.3f, reason: %s\n", sign * 30.0,
                r.correction_m, r.correction_rad / kDeg, r.goodness, r.reason.c_str());
    EXPECT_FALSE(r.accepted);
    EXPECT_TRUE(r.reason.find("correction too large") != std::string::npos ||
                r.reason.find("goodness") != std::string::npos)
        << r.reason;
  }
}

TEST(LocalMapRegistration, MostlyUnmappedLocalMapIsRejected)
{
  // The local map sees mostly walls the global map does not have (over 80 % of its points): too few
  // correspondences to trust.
  Scene scene = roomScene();
  const std::vector<Segment> unmapped = {{Eigen::Vector2d(-9, -6), Eigen::Vector2d(-9, 6)},
                                         {Eigen::Vector2d(-9, 6), Eigen::Vector2d(9, 6)},
                                         {Eigen::Vector2d(9, 6), Eigen::Vector2d(9, -6)}};
  for (const auto& p : sample(unmapped, 0.015, 0.003, 7))
    scene.local.push_back(p);
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  const RegistrationResult r =
      registration.registerLocalMap(pointsOnly(scene.global), scene.local, offset(scene.truth, 0.1, 0, 0.05));
  std::printf("mostly unmapped: goodness %.3f, matched %d of %zu, reason: %s\n", r.goodness, r.matched_points,
              scene.local.size(), r.reason.c_str());
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("goodness"), std::string::npos) << r.reason;
}

TEST(LocalMapRegistration, EmptyAndNonFiniteInputsAreRejected)
{
  const Scene scene = roomScene();
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  const double nan = std::numeric_limits<double>::quiet_NaN();

  RegistrationResult r = registration.registerLocalMap(RegistrationReference(), scene.local, scene.truth);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("global map"), std::string::npos) << r.reason;

  r = registration.registerLocalMap(pointsOnly(scene.global), {}, scene.truth);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("local map"), std::string::npos) << r.reason;

  const Points all_nan(500, Eigen::Vector2d(nan, 1.0));
  r = registration.registerLocalMap(pointsOnly(scene.global), all_nan, scene.truth);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("500 non-finite"), std::string::npos) << r.reason;

  r = registration.registerLocalMap(pointsOnly(scene.global), scene.local, Pose2D{nan, 0.0, 0.0});
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("guess"), std::string::npos) << r.reason;

  // A few NaN and infinite points among good ones are dropped; the registration still works.
  Points local = scene.local;
  Points global = scene.global;
  for (int i = 0; i < 20; ++i)
  {
    local.insert(local.begin() + 7 * i, Eigen::Vector2d(nan, nan));
    global.push_back(Eigen::Vector2d(std::numeric_limits<double>::infinity(), 0.0));
  }
  r = registration.registerLocalMap(pointsOnly(global), local, offset(scene.truth, 0.1, -0.1, 3.0 * kDeg));
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_TRUE(recovered(r, scene.truth));
}

/// A corridor along x, its walls' faces at y = 0 and y = 2, with a door from x = 4.0 to 4.9 in the upper
/// (10 cm thick) wall, as far as it is seen from x_min_m to x_max_m: along the corridor only the door
/// jambs' end faces constrain x.
std::vector<Segment> corridorSegments(double x_min_m, double x_max_m)
{
  using V = Eigen::Vector2d;
  std::vector<Segment> segments = {
      {V(x_min_m, 0.0), V(x_max_m, 0.0)}, {V(x_min_m, 2.0), V(4.0, 2.0)}, {V(4.0, 2.0), V(4.0, 2.1)}};
  if (x_max_m > 4.9)
  {
    segments.push_back({V(4.9, 2.1), V(4.9, 2.0)});
    segments.push_back({V(4.9, 2.0), V(x_max_m, 2.0)});
  }
  return segments;
}

/// The global map knows the corridor up to x = 5.2; the local map, 3 m either side of the truth, sees
/// 1.4 m of new walls beyond. Free space: the corridor up to 5.2 and the door opening with the room behind.
struct CorridorScene
{
  Pose2D truth{3.6, 1.0, 0.05};
  RegistrationReference reference;
  Points local;

  CorridorScene()
  {
    reference.points_map = sample(corridorSegments(-2.0, 5.2), 0.05, 0.002, 11);
    local = toLocal(sample(corridorSegments(truth.x_m - 3.0, truth.x_m + 3.0), 0.02, 0.002, 12), truth);
  }
  static bool isFree(const Eigen::Vector2d& p)
  {
    return (p.y() > 0.05 && p.y() < 1.95 && p.x() < 5.2) ||
           (p.x() > 4.05 && p.x() < 4.85 && p.y() > 1.9 && p.y() < 3.0);
  }
};

TEST(LocalMapRegistration, CorridorSlideIsRefusedByFreeSpace)
{
  CorridorScene scene;
  const Pose2D guess = offset(scene.truth, 0.03, 0.02, 1.0 * kDeg);
  const LocalMapRegistration registration{LocalMapRegistrationConfig()};
  // Point-to-point ICP slides back along the corridor, where more of the new walls match; without free space
  // its pose also has the lower cost (more matched points), so the registration lands there.
  const RegistrationResult blind = registration.registerLocalMap(scene.reference, scene.local, guess);
  std::printf("corridor without free space: error x %+.3f m, correction %.3f m, reason: %s\n",
              blind.pose_map.x_m - scene.truth.x_m, blind.correction_m, blind.reason.c_str());
  EXPECT_GT(translationError(blind.pose_map, scene.truth), 0.2);
  EXPECT_FALSE(blind.accepted);
  // With it, the slid pose puts the jambs into the door opening seen free; the pose from the guess wins.
  scene.reference.is_free = &CorridorScene::isFree;
  const RegistrationResult r = registration.registerLocalMap(scene.reference, scene.local, guess);
  std::printf("corridor with free space: error x %+.4f m y %+.4f m yaw %+.3f deg, eigenvalue %.4f\n",
              r.pose_map.x_m - scene.truth.x_m, r.pose_map.y_m - scene.truth.y_m,
              (r.pose_map.yaw_rad - scene.truth.yaw_rad) / kDeg, r.information_eigenvalues(0));
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_TRUE(recovered(r, scene.truth));
}

TEST(LocalMapRegistration, DoorJambsConstrainACorridor)
{
  CorridorScene scene;
  scene.reference.is_free = &CorridorScene::isFree;
  const Pose2D guess = offset(scene.truth, 0.03, 0.02, 1.0 * kDeg);
  // Normals from the 8 nearest points whatever their spread: a jamb's end face borrows the line to the jamb
  // across the door, its points constrain y instead of x, and the corridor looks featureless.
  LocalMapRegistrationConfig unbounded;
  unbounded.normal_radius_m = 100.0;
  unbounded.max_line_ratio = 1.0;
  const RegistrationResult borrowed =
      LocalMapRegistration(unbounded).registerLocalMap(scene.reference, scene.local, guess);
  const RegistrationResult r =
      LocalMapRegistration(LocalMapRegistrationConfig()).registerLocalMap(scene.reference, scene.local, guess);
  std::printf("door jambs: smallest eigenvalue %.4f (unbounded normals %.4f), error x %+.4f m\n",
              r.information_eigenvalues(0), borrowed.information_eigenvalues(0), r.pose_map.x_m - scene.truth.x_m);
  EXPECT_FALSE(borrowed.constrains_all_dof);
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_GT(std::abs(r.weakest_direction.x()), 0.9);  // still the weakest, yet constrained
  EXPECT_TRUE(recovered(r, scene.truth));
  // Normals given with the reference take precedence over the estimated ones: with the true normals even the
  // unbounded estimate sees the jambs (an end face's normal is x; a point without one stays point-to-point).
  scene.reference.normals_map.clear();
  for (const Eigen::Vector2d& p : scene.reference.points_map)
    scene.reference.normals_map.push_back(std::abs(p.y()) < 0.01 || std::abs(p.y() - 2.0) < 0.01 ?
                                              Eigen::Vector2d(0.0, 1.0) :
                                              Eigen::Vector2d(1.0, 0.0));
  const RegistrationResult given =
      LocalMapRegistration(unbounded).registerLocalMap(scene.reference, scene.local, guess);
  EXPECT_TRUE(given.accepted) << given.reason;
  EXPECT_TRUE(recovered(given, scene.truth));
}

TEST(LocalMapRegistration, InvalidConfigIsRefused)
{
  EXPECT_TRUE(LocalMapRegistrationConfig().validate().empty());
  std::vector<LocalMapRegistrationConfig> bad(16);
  bad[12].unconstrained_sigma_m = 0.0;
  bad[13].normal_radius_m = 0.0;
  bad[14].max_line_ratio = 1.5;
  bad[15].free_space_penalty = 0.5;
  bad[0].icp_max_iterations = 0;
  bad[1].icp_threshold_dist_end_m = 2.0;  // above the start
  bad[2].icp_threshold_dist_start_m = std::numeric_limits<double>::quiet_NaN();
  bad[3].icp_alfa = 1.0;
  bad[4].icp_decimation = 0;
  bad[5].match_distance_m = 0.0;
  bad[6].normal_neighbours = 2;
  bad[7].min_goodness = 1.5;
  bad[8].min_matched_points = 2;
  bad[9].max_correction_m = -1.0;
  bad[10].max_correction_rad = 4.0;
  bad[11].min_information_eigenvalue = -0.1;
  for (std::size_t i = 0; i < bad.size(); ++i)
  {
    EXPECT_FALSE(bad[i].validate().empty()) << "config " << i;
    EXPECT_THROW(LocalMapRegistration{bad[i]}, std::invalid_argument) << "config " << i;
  }
}

}  // namespace
}  // namespace trinocular_nbv
