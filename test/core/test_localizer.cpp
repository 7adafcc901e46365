#include "trinocular_nbv/core/localizer.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace trinocular_nbv
{
namespace
{

constexpr double kDeg = M_PI / 180.0;

using Points = std::vector<Eigen::Vector2d>;
using Segment = std::pair<Eigen::Vector2d, Eigen::Vector2d>;

double angleError(double a, double b)
{
  return std::abs(std::remainder(a - b, 2.0 * M_PI));
}

void expectPoseNear(const Pose2D& a, const Pose2D& b, double tolerance_m, double tolerance_rad)
{
  EXPECT_NEAR(a.x_m, b.x_m, tolerance_m);
  EXPECT_NEAR(a.y_m, b.y_m, tolerance_m);
  EXPECT_LT(angleError(a.yaw_rad, b.yaw_rad), tolerance_rad);
}

/// An 8 m x 6 m room with a box [m].
std::vector<Segment> roomSegments()
{
  using V = Eigen::Vector2d;
  return {{V(0, 0), V(8, 0)},   {V(8, 0), V(8, 6)},       {V(8, 6), V(0, 6)},       {V(0, 6), V(0, 0)},
          {V(5, 2), V(5.6, 2)}, {V(5.6, 2), V(5.6, 2.5)}, {V(5.6, 2.5), V(5, 2.5)}, {V(5, 2.5), V(5, 2)}};
}

Points sample(const std::vector<Segment>& segments, double spacing_m)
{
  Points points;
  for (const auto& [a, b] : segments)
  {
    const double length = (b - a).norm();
    for (double s = 0.0; s <= length; s += spacing_m)
      points.push_back(a + (b - a) * (s / length));
  }
  return points;
}

/// One view of the walls seen from `truth` within range_m, in the local frame, at several heights, with
/// floor and ceiling points the height band must drop.
std::vector<MapFrame> localMap(const std::vector<Segment>& segments, const Pose2D& truth, double range_m)
{
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.002);
  const Pose2D local_map = invertPose(truth);
  MapFrame frame;
  for (const Eigen::Vector2d& p : sample(segments, 0.02))
  {
    if ((p - Eigen::Vector2d(truth.x_m, truth.y_m)).norm() > range_m)
      continue;
    const Pose2D q = composePoses(local_map, Pose2D{p.x() + noise(rng), p.y() + noise(rng), 0.0});
    for (float z : {0.0f, 0.3f, 0.8f, 1.5f, 2.5f})
      frame.points_map.emplace_back(static_cast<float>(q.x_m), static_cast<float>(q.y_m), z);
  }
  return {frame};
}

/// A reference of points only: no normals, no free space.
RegistrationReference pointsOnly(const Points& points_map)
{
  RegistrationReference reference;
  reference.points_map = points_map;
  return reference;
}

LocalizerConfig defaultConfig()
{
  return LocalizerConfig();
}

TEST(Localizer, PoseAlgebra)
{
  const Pose2D poses[] = {{0, 0, 0}, {1.0, -2.0, 0.5}, {-3.0, 0.5, -2.9}, {0.2, 0.1, M_PI}};
  for (const Pose2D& a : poses)
  {
    expectPoseNear(composePoses(a, invertPose(a)), Pose2D{}, 1e-12, 1e-12);
    expectPoseNear(composePoses(invertPose(a), a), Pose2D{}, 1e-12, 1e-12);
    for (const Pose2D& b : poses)
      expectPoseNear(composePoses(invertPose(a), composePoses(a, b)), b, 1e-12, 1e-12);
  }
  // A quarter turn at (1, 0) maps the point (1, 0) of its frame to (1, 1).
  expectPoseNear(composePoses(Pose2D{1, 0, M_PI / 2}, Pose2D{1, 0, 0}), Pose2D{1, 1, M_PI / 2}, 1e-12, 1e-12);
}

TEST(Localizer, InvalidConfigIsRefused)
{
  EXPECT_TRUE(defaultConfig().validate().empty());
  std::vector<LocalizerConfig> bad(6);
  bad[0].min_obstacle_height_m = 2.5;  // above the max
  bad[1].max_obstacle_height_m = std::numeric_limits<double>::quiet_NaN();
  bad[2].scan_cell_m = 0.0;
  bad[3].registration.icp_max_iterations = 0;
  bad[4].registration.min_matched_points = 1;
  bad[5].lost_after_misfits = -1;
  for (std::size_t i = 0; i < bad.size(); ++i)
  {
    EXPECT_FALSE(bad[i].validate().empty()) << "config " << i;
    EXPECT_THROW(Localizer{bad[i]}, std::invalid_argument) << "config " << i;
  }
}

TEST(Localizer, NothingBeforeTheInitialPose)
{
  Localizer localizer(defaultConfig());
  Pose2D map_from_odom;
  EXPECT_FALSE(localizer.mapFromOdom(&map_from_odom));
  const LocalizationResult r =
      localizer.localize(localMap(roomSegments(), Pose2D{2, 2, 0}, 5.0), Pose2D{}, RegistrationReference());
  EXPECT_FALSE(r.registration.accepted);
  EXPECT_NE(r.registration.reason.find("initial pose"), std::string::npos) << r.registration.reason;
  EXPECT_FALSE(localizer.mapFromOdom(&map_from_odom));
}

TEST(Localizer, InitialPoseSetsMapFromOdom)
{
  Localizer localizer(defaultConfig());
  const Pose2D map_base{2.0, 1.0, 0.4}, odom_base{0.5, -0.2, 0.1};
  localizer.setInitialPose(map_base, odom_base, Eigen::Matrix3d::Identity() * 0.01);
  Pose2D map_from_odom;
  ASSERT_TRUE(localizer.mapFromOdom(&map_from_odom));
  expectPoseNear(composePoses(map_from_odom, odom_base), map_base, 1e-12, 1e-12);
}

TEST(Localizer, FirstLocalMapOfAnEmptyGlobalMapIsABootstrap)
{
  Localizer localizer(defaultConfig());
  const Pose2D map_base{2.0, 1.5, 0.2}, odom_base{0.3, 0.1, 0.05};
  const Eigen::Matrix3d covariance = Eigen::Vector3d(0.01, 0.02, 0.003).asDiagonal();
  localizer.setInitialPose(map_base, odom_base, covariance);
  const LocalizationResult r =
      localizer.localize(localMap(roomSegments(), map_base, 5.0), odom_base, RegistrationReference());
  EXPECT_TRUE(r.registration.accepted) << r.registration.reason;
  EXPECT_TRUE(r.bootstrap);
  expectPoseNear(r.pose_map_base, map_base, 1e-9, 1e-9);
  expectPoseNear(r.guess_map_base, map_base, 1e-9, 1e-9);
  EXPECT_TRUE(r.covariance.isApprox(covariance));
  EXPECT_EQ(r.map_points, 0u);
  EXPECT_GT(r.local_points, 300u);
  Pose2D map_from_odom;
  ASSERT_TRUE(localizer.mapFromOdom(&map_from_odom));
  expectPoseNear(map_from_odom, r.map_from_odom, 1e-12, 1e-12);
  expectPoseNear(composePoses(map_from_odom, odom_base), map_base, 1e-9, 1e-9);

  // Too few points to start a map with.
  std::vector<MapFrame> sparse(1);
  for (int i = 0; i < 10; ++i)
    for (float z : {0.5f, 0.6f, 0.7f})  // a stripe's points, enough support per cell
      sparse[0].points_map.emplace_back(1.0f, 0.1f * static_cast<float>(i), z);
  const LocalizationResult few = localizer.localize(sparse, odom_base, RegistrationReference());
  EXPECT_FALSE(few.registration.accepted);
  EXPECT_NE(few.registration.reason.find("too few"), std::string::npos) << few.registration.reason;
}

TEST(Localizer, EmptyLocalMapIsRejected)
{
  Localizer localizer(defaultConfig());
  localizer.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
  // Only floor and ceiling points: nothing in the height band.
  std::vector<MapFrame> frames(2);
  frames[1].points_map = {Eigen::Vector3f(1, 0, 0.0f), Eigen::Vector3f(1, 0.5f, 3.0f)};
  for (const std::vector<MapFrame>& local : {std::vector<MapFrame>{}, frames})
  {
    const LocalizationResult r = localizer.localize(local, Pose2D{}, pointsOnly(sample(roomSegments(), 0.05)));
    EXPECT_FALSE(r.registration.accepted);
    EXPECT_NE(r.registration.reason.find("empty local map"), std::string::npos) << r.registration.reason;
    EXPECT_EQ(r.local_points, 0u);
  }
}

TEST(Localizer, AcceptedRegistrationCorrectsMapFromOdom)
{
  Localizer localizer(defaultConfig());
  localizer.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
  const Points global = sample(roomSegments(), 0.05);
  const Pose2D odom_base{2.0, 1.5, 0.3};
  const Pose2D guess = composePoses(Pose2D{1, 1, 0}, odom_base);
  const Pose2D truth{guess.x_m + 0.10, guess.y_m - 0.05, guess.yaw_rad + 3.0 * kDeg};
  const LocalizationResult r = localizer.localize(localMap(roomSegments(), truth, 5.0), odom_base, pointsOnly(global));
  ASSERT_TRUE(r.registration.accepted) << r.registration.reason;
  EXPECT_FALSE(r.bootstrap);
  expectPoseNear(r.guess_map_base, guess, 1e-9, 1e-9);
  expectPoseNear(r.pose_map_base, truth, 0.01, 0.2 * kDeg);
  EXPECT_TRUE(r.registration.constrains_all_dof);
  EXPECT_GT(r.registration.matched_points, 300);
  EXPECT_LT(std::sqrt(r.covariance(0, 0)), 0.01);
  EXPECT_EQ(r.map_points, global.size());
  // The new map -> odom carries the odometry pose to the registered pose.
  Pose2D map_from_odom;
  ASSERT_TRUE(localizer.mapFromOdom(&map_from_odom));
  expectPoseNear(map_from_odom, r.map_from_odom, 1e-12, 1e-12);
  expectPoseNear(composePoses(map_from_odom, odom_base), r.pose_map_base, 1e-9, 1e-9);
  // The next local map at the same odometry pose starts at the corrected guess.
  const LocalizationResult again =
      localizer.localize(localMap(roomSegments(), truth, 5.0), odom_base, pointsOnly(global));
  ASSERT_TRUE(again.registration.accepted) << again.registration.reason;
  expectPoseNear(again.guess_map_base, r.pose_map_base, 1e-9, 1e-9);
  EXPECT_LT(again.registration.correction_m, 0.005);
}

TEST(Localizer, RejectedRegistrationKeepsMapFromOdom)
{
  const Points global = sample(roomSegments(), 0.05);
  const Pose2D odom_base{2.0, 1.5, 0.3};
  const Pose2D guess = composePoses(Pose2D{1, 1, 0}, odom_base);
  struct Case
  {
    const char* name;
    std::vector<MapFrame> local;
    const char* reason;
  };
  const Pose2D kidnapped{guess.x_m + 1.0, guess.y_m, guess.yaw_rad + 30.0 * kDeg};
  const std::vector<Segment> one_wall = {{Eigen::Vector2d(1.5, 0), Eigen::Vector2d(6.5, 0)}};
  const Case cases[] = {{"one straight wall", localMap(one_wall, guess, 5.0), "does not constrain all"},
                        {"kidnap 1 m / 30 deg", localMap(roomSegments(), kidnapped, 5.0), ""}};
  for (const Case& c : cases)
  {
    Localizer localizer(defaultConfig());
    localizer.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
    const LocalizationResult r = localizer.localize(c.local, odom_base, pointsOnly(global));
    std::printf("%s: %zu local points, reason: %s\n", c.name, r.local_points, r.registration.reason.c_str());
    EXPECT_FALSE(r.registration.accepted) << c.name;
    EXPECT_FALSE(r.registration.reason.empty()) << c.name;
    EXPECT_NE(r.registration.reason.find(c.reason), std::string::npos) << c.name << ": " << r.registration.reason;
    expectPoseNear(r.pose_map_base, guess, 1e-9, 1e-9);
    expectPoseNear(r.map_from_odom, Pose2D{1, 1, 0}, 1e-12, 1e-12);
    const double u = defaultConfig().registration.unconstrained_sigma_m;
    EXPECT_TRUE(r.covariance.isApprox(Eigen::Matrix3d::Identity() * u * u)) << c.name;
    Pose2D map_from_odom;
    ASSERT_TRUE(localizer.mapFromOdom(&map_from_odom));
    expectPoseNear(map_from_odom, Pose2D{1, 1, 0}, 1e-12, 1e-12);
  }
}

TEST(Localizer, TimeGoingBackwardsResetsToTheInitialPose)
{
  Localizer localizer(defaultConfig());
  localizer.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
  const Points global = sample(roomSegments(), 0.05);
  const Pose2D odom_base{2.0, 1.5, 0.3};
  const Pose2D guess = composePoses(Pose2D{1, 1, 0}, odom_base);
  const Pose2D truth{guess.x_m + 0.05, guess.y_m + 0.03, guess.yaw_rad + 1.0 * kDeg};

  double last = -1.0;
  EXPECT_FALSE(localizer.checkStamp(10.0, &last));
  ASSERT_TRUE(
      localizer.localize(localMap(roomSegments(), truth, 5.0), odom_base, pointsOnly(global)).registration.accepted);
  Pose2D map_from_odom;
  localizer.mapFromOdom(&map_from_odom);
  EXPECT_GT(std::hypot(map_from_odom.x_m - 1.0, map_from_odom.y_m - 1.0), 0.03);

  EXPECT_FALSE(localizer.checkStamp(10.0, &last));  // the same stamp is not going back
  EXPECT_FALSE(localizer.checkStamp(11.0, &last));
  localizer.mapFromOdom(&map_from_odom);
  EXPECT_GT(std::hypot(map_from_odom.x_m - 1.0, map_from_odom.y_m - 1.0), 0.03);
  EXPECT_TRUE(localizer.checkStamp(5.0, &last));
  EXPECT_DOUBLE_EQ(last, 11.0);
  ASSERT_TRUE(localizer.mapFromOdom(&map_from_odom));
  expectPoseNear(map_from_odom, Pose2D{1, 1, 0}, 1e-12, 1e-12);
  EXPECT_FALSE(localizer.checkStamp(6.0, &last));

  // reset() forgets the last stamp: an older one afterwards is not a jump.
  localizer.reset();
  EXPECT_FALSE(localizer.checkStamp(1.0, &last));
}

TEST(Localizer, MisfitsInARowMakeItLostUntilAFitOrAnInitialPose)
{
  const Points global = sample(roomSegments(), 0.05);
  const Pose2D odom_base{2.0, 1.5, 0.3};
  const Pose2D guess = composePoses(Pose2D{1, 1, 0}, odom_base);
  // Carried 3 m and turned a quarter: the walls seen run across the map's.
  const Pose2D kidnapped{guess.x_m + 3.0, guess.y_m + 1.0, guess.yaw_rad + M_PI / 2};
  const std::vector<MapFrame> misfit = localMap(roomSegments(), kidnapped, 5.0);
  const std::vector<MapFrame> fit = localMap(roomSegments(), guess, 5.0);
  const std::vector<Segment> one_wall = {{Eigen::Vector2d(1.5, 0), Eigen::Vector2d(6.5, 0)}};
  const std::vector<MapFrame> featureless = localMap(one_wall, guess, 5.0);

  // The room's inside, the box excepted, seen free.
  RegistrationReference reference = pointsOnly(global);
  reference.is_free = [](const Eigen::Vector2d& p)
  {
    const bool in_room = p.x() > 0.05 && p.x() < 7.95 && p.y() > 0.05 && p.y() < 5.95;
    const bool in_box = p.x() > 4.95 && p.x() < 5.65 && p.y() > 1.95 && p.y() < 2.55;
    return in_room && !in_box;
  };
  Localizer localizer(defaultConfig());
  localizer.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
  const auto localize = [&](const std::vector<MapFrame>& local)
  { return localizer.localize(local, odom_base, reference); };

  LocalizationResult r = localize(misfit);
  ASSERT_FALSE(r.registration.accepted);
  std::printf("kidnap 3 m / 90 deg: %.2f of the points deep in free space at the guess\n", r.free_fraction_at_guess);
  EXPECT_TRUE(r.misfit) << r.registration.reason;
  EXPECT_EQ(r.consecutive_misfits, 1);
  EXPECT_FALSE(r.lost) << "one misfit may have a passing cause";
  // A featureless view neither counts nor breaks the run, and no more does a view of new ground: a room 20 m
  // away, in space the map has not seen, where the robot is.
  r = localize(featureless);
  ASSERT_FALSE(r.registration.accepted);
  EXPECT_FALSE(r.misfit) << r.registration.reason;
  EXPECT_EQ(r.consecutive_misfits, 1);
  std::vector<Segment> far_room = roomSegments();
  for (Segment& segment : far_room)
    segment = { segment.first + Eigen::Vector2d(20.0, 0.0), segment.second + Eigen::Vector2d(20.0, 0.0) };
  const Pose2D odom_far{ odom_base.x_m + 20.0, odom_base.y_m, odom_base.yaw_rad };
  r = localizer.localize(localMap(far_room, composePoses(Pose2D{ 1, 1, 0 }, odom_far), 5.0), odom_far, reference);
  ASSERT_FALSE(r.registration.accepted);
  EXPECT_FALSE(r.misfit) << r.registration.reason << ", free fraction " << r.free_fraction_at_guess;
  EXPECT_EQ(r.consecutive_misfits, 1);
  r = localize(misfit);
  EXPECT_EQ(r.consecutive_misfits, 2);
  EXPECT_TRUE(r.lost);
  int misfits = 0;
  EXPECT_TRUE(localizer.lost(&misfits));
  EXPECT_EQ(misfits, 2);
  expectPoseNear(r.map_from_odom, Pose2D{1, 1, 0}, 1e-12, 1e-12);  // nothing moved while lost

  // A local map that fits again ends it.
  r = localize(fit);
  ASSERT_TRUE(r.registration.accepted) << r.registration.reason;
  EXPECT_FALSE(r.misfit);
  EXPECT_FALSE(r.lost);
  EXPECT_EQ(r.consecutive_misfits, 0);
  EXPECT_FALSE(localizer.lost());

  // So does an initial pose, and reset(); 0 never loses it.
  localize(misfit);
  localize(misfit);
  ASSERT_TRUE(localizer.lost());
  localizer.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
  EXPECT_FALSE(localizer.lost(&misfits));
  EXPECT_EQ(misfits, 0);
  localize(misfit);
  localize(misfit);
  ASSERT_TRUE(localizer.lost());
  localizer.reset();
  EXPECT_FALSE(localizer.lost());

  LocalizerConfig never = defaultConfig();
  never.lost_after_misfits = 0;
  Localizer patient(never);
  patient.setInitialPose(Pose2D{1, 1, 0}, Pose2D{}, Eigen::Matrix3d::Zero());
  for (int i = 0; i < 4; ++i)
    EXPECT_FALSE(patient.localize(misfit, odom_base, reference).lost);
}

}  // namespace
}  // namespace trinocular_nbv
