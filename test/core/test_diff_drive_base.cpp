#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/diff_drive_base.h"

namespace trinocular_nbv
{
namespace
{

constexpr double kDeg = M_PI / 180.0;

std::shared_ptr<const World> emptyWorld() { return std::make_shared<World>(); }

DiffDriveBaseConfig noiseless()
{
  DiffDriveBaseConfig config;
  config.odom_scale_error = 0.0;
  config.odom_distance_noise = 0.0;
  config.odom_heading_bias_rad_per_m = 0.0;
  config.odom_heading_noise_rad_per_sqrt_m = 0.0;
  return config;
}

// Runs `steps` steps of dt_s from step index *k, commanding (v, w) before each step.
void drive(DiffDriveBase* base, double v, double w, int steps, double dt_s, int* k,
           const std::function<void(const DiffDriveBase&)>& after_step = nullptr)
{
  for (int i = 0; i < steps; ++i, ++*k)
  {
    base->command(v, w, *k * dt_s);
    base->step(dt_s, (*k + 1) * dt_s);
    if (after_step)
      after_step(*base);
  }
}

// Pose of `world_pose` relative to `origin` (origin^-1 * world_pose).
Pose2D relative(const Pose2D& origin, const Pose2D& world_pose)
{
  const double c = std::cos(origin.yaw_rad), s = std::sin(origin.yaw_rad);
  const double dx = world_pose.x_m - origin.x_m, dy = world_pose.y_m - origin.y_m;
  return { c * dx + s * dy, -s * dx + c * dy, std::remainder(world_pose.yaw_rad - origin.yaw_rad, 2.0 * M_PI) };
}

TEST(DiffDriveBase, StraightDriveFollowsTrapezoid)
{
  // dt does not divide the 1 s ramp: the ramp ends inside a step, which the base must still get exact.
  const double dt = 0.03;
  const Pose2D start{ 1.0, 2.0, 0.3 };
  DiffDriveBase base(emptyWorld(), noiseless(), start);
  // Analytic trapezoid for a = 0.5 m/s², v_max = 0.5 m/s: 1 s ramp covering 0.25 m.
  const auto accelerating = [](double t) { return t < 1.0 ? 0.25 * t * t : 0.5 * t - 0.25; };
  int k = 0;
  drive(&base, 0.5, 0.0, 100, dt, &k, [&](const DiffDriveBase& b) {
    ASSERT_NEAR(b.distanceTravelled(), accelerating(k * dt + dt), 1e-9) << "at t = " << k * dt + dt;
  });
  EXPECT_NEAR(base.distanceTravelled(), 1.25, 1e-9);
  EXPECT_DOUBLE_EQ(base.linearVelocity(), 0.5);
  // Braking with the same deceleration adds another 0.25 m.
  drive(&base, 0.0, 0.0, 100, dt, &k);
  EXPECT_NEAR(base.distanceTravelled(), 1.5, 1e-9);
  EXPECT_EQ(base.linearVelocity(), 0.0);
  EXPECT_NEAR(base.truePose().x_m, 1.0 + 1.5 * std::cos(0.3), 1e-9);
  EXPECT_NEAR(base.truePose().y_m, 2.0 + 1.5 * std::sin(0.3), 1e-9);
  EXPECT_NEAR(base.truePose().yaw_rad, 0.3, 1e-12);
  EXPECT_FALSE(base.inContact());
}

TEST(DiffDriveBase, RotatesInPlace)
{
  const double dt = 0.01;
  const Pose2D start{ 0.5, -0.5, 0.0 };
  DiffDriveBase base(emptyWorld(), DiffDriveBaseConfig(), start);  // with the default noise
  int k = 0;
  drive(&base, 0.0, 1.0, 300, dt, &k);
  // 0.5 s ramp at 2 rad/s² covers 0.25 rad, then 2.5 s at 1 rad/s.
  EXPECT_NEAR(base.truePose().yaw_rad, 2.75, 1e-9);
  EXPECT_DOUBLE_EQ(base.truePose().x_m, 0.5);
  EXPECT_DOUBLE_EQ(base.truePose().y_m, -0.5);
  EXPECT_EQ(base.distanceTravelled(), 0.0);
  EXPECT_DOUBLE_EQ(base.angularVelocity(), 1.0);
  // The noise model is per metre of travel: turning on the spot is measured exactly.
  EXPECT_NEAR(base.odomPose().yaw_rad, 2.75, 1e-9);
  EXPECT_EQ(base.odomPose().x_m, 0.0);
  EXPECT_EQ(base.odomPose().y_m, 0.0);
}

TEST(DiffDriveBase, RespectsSpeedAndAccelerationLimits)
{
  const DiffDriveBaseConfig config;
  const double dt = 0.02;
  DiffDriveBase base(emptyWorld(), config, Pose2D());
  EXPECT_FALSE(base.command(2.0, 5.0, 0.0));  // clamped
  EXPECT_TRUE(base.command(0.1, -0.2, 0.0));
  struct Phase
  {
    double v, w;
    int steps;
  };
  const std::vector<Phase> phases = { { 2.0, 5.0, 150 }, { -2.0, -5.0, 200 }, { 0.3, 0.7, 50 }, { 0.0, 0.0, 100 } };
  double v_prev = 0.0, w_prev = 0.0, v_peak = 0.0, w_peak = 0.0;
  int k = 0;
  for (const Phase& phase : phases)
  {
    drive(&base, phase.v, phase.w, phase.steps, dt, &k, [&](const DiffDriveBase& b) {
      EXPECT_LE(std::abs(b.linearVelocity()), config.max_linear_speed_m_s + 1e-12);
      EXPECT_LE(std::abs(b.angularVelocity()), config.max_angular_speed_rad_s + 1e-12);
      EXPECT_LE(std::abs(b.linearVelocity() - v_prev), config.max_linear_accel_m_s2 * dt + 1e-12);
      EXPECT_LE(std::abs(b.angularVelocity() - w_prev), config.max_angular_accel_rad_s2 * dt + 1e-12);
      v_peak = std::max(v_peak, std::abs(b.linearVelocity()));
      w_peak = std::max(w_peak, std::abs(b.angularVelocity()));
      v_prev = b.linearVelocity();
      w_prev = b.angularVelocity();
    });
  }
  // The limits are reached, not merely kept by standing still.
  EXPECT_DOUBLE_EQ(v_peak, config.max_linear_speed_m_s);
  EXPECT_DOUBLE_EQ(w_peak, config.max_angular_speed_rad_s);
  EXPECT_EQ(base.linearVelocity(), 0.0);
  EXPECT_EQ(base.angularVelocity(), 0.0);
}

TEST(DiffDriveBase, CommandTimeoutStops)
{
  const double dt = 0.01;
  DiffDriveBase base(emptyWorld(), noiseless(), Pose2D());
  EXPECT_TRUE(base.command(0.5, 0.0, 0.0));
  for (int k = 0; k < 300; ++k)
  {
    // Non-finite commands are ignored and do not refresh the timeout.
    EXPECT_FALSE(base.command(std::nan(""), 0.0, k * dt));
    EXPECT_FALSE(base.command(0.5, std::numeric_limits<double>::infinity(), k * dt));
    base.step(dt, (k + 1) * dt);
  }
  // Accelerates for the 0.5 s timeout (to 0.25 m/s, 0.0625 m), then brakes for 0.5 s (another 0.0625 m).
  EXPECT_EQ(base.linearVelocity(), 0.0);
  EXPECT_NEAR(base.distanceTravelled(), 0.125, 0.5 * 0.5 * dt);
  const double x = base.truePose().x_m;
  base.step(dt, 3.5);
  EXPECT_EQ(base.truePose().x_m, x);
}

TEST(DiffDriveBase, StopsAtWallAndBacksAway)
{
  auto world = std::make_shared<World>();
  Wall wall;
  wall.points = { { 2.0, -2.0 }, { 2.0, 2.0 } };
  wall.thickness_m = 0.1;
  wall.height_m = 2.0;
  world->walls.push_back(wall);
  Prism box;
  box.footprint = { { -3.0, -1.0 }, { -2.0, -1.0 }, { -2.0, 0.0 }, { -3.0, 0.0 } };
  box.height_m = 1.0;
  world->obstacles.push_back(box);

  const DiffDriveBaseConfig config;
  const double dt = 0.02;
  const double step_travel = config.max_linear_speed_m_s * dt;
  DiffDriveBase base(world, config, Pose2D());
  int k = 0;
  drive(&base, 0.5, 0.0, 500, dt, &k, [](const DiffDriveBase& b) { ASSERT_GE(b.clearance(), 0.0); });
  EXPECT_TRUE(base.inContact());
  EXPECT_EQ(base.contactSolid(), 0);
  EXPECT_NE(base.contactReason().find("solid 0"), std::string::npos) << base.contactReason();
  EXPECT_GE(base.clearance(), 0.0);
  EXPECT_LT(base.clearance(), step_travel);
  EXPECT_NEAR(base.truePose().x_m, 2.0 - 0.05 - config.robot_radius_m, step_travel);
  EXPECT_EQ(base.linearVelocity(), 0.0);

  // Turning on the spot keeps the contact; the footprint is a circle.
  drive(&base, 0.0, 1.0, 50, dt, &k);
  EXPECT_TRUE(base.inContact());
  EXPECT_GE(base.clearance(), 0.0);
  drive(&base, 0.0, -1.0, 50, dt, &k);
  drive(&base, 0.0, 0.0, 50, dt, &k);

  // Backing away is allowed and ends the contact.
  const double x_contact = base.truePose().x_m;
  drive(&base, -0.3, 0.0, 100, dt, &k);
  EXPECT_FALSE(base.inContact());
  EXPECT_TRUE(base.contactReason().empty());
  EXPECT_LT(base.truePose().x_m, x_contact - 0.3);
  EXPECT_GT(base.clearance(), 0.3);

  // A slanted approach to the box (solid 1) also stops just clear of it.
  DiffDriveBase other(world, config, Pose2D{ 0.0, 1.0, M_PI + 0.5 });
  k = 0;
  drive(&other, 0.5, 0.0, 500, dt, &k, [](const DiffDriveBase& b) { ASSERT_GE(b.clearance(), 0.0); });
  EXPECT_TRUE(other.inContact());
  EXPECT_EQ(other.contactSolid(), 1);
  EXPECT_GE(other.clearance(), 0.0);
  EXPECT_LT(other.clearance(), step_travel);
}

struct ErrorStats
{
  double distance_mean = 0.0, distance_std = 0.0, heading_mean = 0.0, heading_std = 0.0;
};

// Straight drives of `distance_m` with seeds 1..runs: error of the odometric distance (chord) and heading.
ErrorStats straightDriveErrors(double distance_m, int runs, const DiffDriveBaseConfig& model)
{
  const double dt = 0.05;
  // Ramp of 0.25 m, then 0.5 m/s; the velocity need not come back to 0 for the comparison.
  const int steps = static_cast<int>(std::lround((distance_m + 0.25) / 0.5 / dt));
  std::vector<double> de, he;
  for (int run = 1; run <= runs; ++run)
  {
    DiffDriveBaseConfig config = model;
    config.seed = static_cast<std::uint64_t>(run);
    DiffDriveBase base(emptyWorld(), config, Pose2D{ 3.0, 4.0, 1.0 });
    int k = 0;
    drive(&base, 0.5, 0.0, steps, dt, &k);
    EXPECT_NEAR(base.distanceTravelled(), distance_m, 1e-9);
    const Pose2D odom = base.odomPose();
    de.push_back(std::hypot(odom.x_m, odom.y_m) - base.distanceTravelled());
    he.push_back(odom.yaw_rad - relative(Pose2D{ 3.0, 4.0, 1.0 }, base.truePose()).yaw_rad);
  }
  const auto mean_std = [](const std::vector<double>& x, double* mean, double* sd) {
    double s = 0.0, s2 = 0.0;
    for (double v : x)
      s += v;
    *mean = s / x.size();
    for (double v : x)
      s2 += (v - *mean) * (v - *mean);
    *sd = std::sqrt(s2 / (x.size() - 1));
  };
  ErrorStats stats;
  mean_std(de, &stats.distance_mean, &stats.distance_std);
  mean_std(he, &stats.heading_mean, &stats.heading_std);
  return stats;
}

TEST(DiffDriveBase, OdometryErrorMatchesModel)
{
  const DiffDriveBaseConfig c;
  // 10 m: systematic parts set the mean, random walks the spread (sigma * sqrt(10)).
  // 200 runs: the mean is known to about 1/14 of the spread, the spread to about 5 %.
  // The distance is checked with the heading noise off: a drifting heading shortens the chord by a
  // few centimetres, which would blur the scale error.
  DiffDriveBaseConfig straight = c;
  straight.odom_heading_bias_rad_per_m = 0.0;
  straight.odom_heading_noise_rad_per_sqrt_m = 0.0;
  const ErrorStats ten_d = straightDriveErrors(10.0, 200, straight);
  EXPECT_NEAR(ten_d.distance_mean, c.odom_scale_error * 10.0, 0.015);
  EXPECT_NEAR(ten_d.distance_std, c.odom_distance_noise * std::sqrt(10.0), 0.2 * c.odom_distance_noise * std::sqrt(10.0));
  EXPECT_EQ(ten_d.heading_mean, 0.0);
  const ErrorStats ten = straightDriveErrors(10.0, 200, c);
  EXPECT_NEAR(ten.heading_mean, c.odom_heading_bias_rad_per_m * 10.0, 0.025);
  EXPECT_NEAR(ten.heading_std, c.odom_heading_noise_rad_per_sqrt_m * std::sqrt(10.0),
              0.2 * c.odom_heading_noise_rad_per_sqrt_m * std::sqrt(10.0));
  std::printf("10 m: distance error %.4f +- %.4f m (heading noise off; %.4f +- %.4f m with it), "
              "heading error %.2f +- %.2f deg\n",
              ten_d.distance_mean, ten_d.distance_std, ten.distance_mean, ten.distance_std, ten.heading_mean / kDeg,
              ten.heading_std / kDeg);

  // 1 m: the documented root-mean-square errors, about 3 % of the distance and 2 degrees.
  const ErrorStats one = straightDriveErrors(1.0, 400, c);
  const double distance_rms = std::hypot(one.distance_mean, one.distance_std);
  const double heading_rms = std::hypot(one.heading_mean, one.heading_std);
  EXPECT_NEAR(distance_rms, 0.028, 0.004);
  EXPECT_NEAR(heading_rms, 2.0 * kDeg, 0.3 * kDeg);
  std::printf("1 m: rms distance error %.2f %%, rms heading error %.2f deg\n", 100.0 * distance_rms,
              heading_rms / kDeg);
}

TEST(DiffDriveBase, OdometryCovarianceMatchesErrors)
{
  const DiffDriveBaseConfig c;
  const double distance_m = 4.0, dt = 0.05;
  const int steps = static_cast<int>(std::lround((distance_m + 0.25) / 0.5 / dt));
  // Mean squares over 400 seeds of the error along the path (x of the start frame), across it (y) and of
  // the heading; each is known to about 10 % (the heading's relative spread of a squared normal / sqrt(400)).
  double along = 0.0, across = 0.0, heading = 0.0;
  Eigen::Matrix3d predicted;
  const int runs = 400;
  for (int run = 1; run <= runs; ++run)
  {
    DiffDriveBaseConfig config = c;
    config.seed = static_cast<std::uint64_t>(run);
    DiffDriveBase base(emptyWorld(), config, Pose2D{ -1.0, 2.0, 2.0 });
    EXPECT_EQ(base.odometryCovariance(), Eigen::Matrix3d::Zero());
    int k = 0;
    drive(&base, 0.5, 0.0, steps, dt, &k);
    const Pose2D drift = base.odometryDrift();
    along += drift.x_m * drift.x_m / runs;
    across += drift.y_m * drift.y_m / runs;
    heading += drift.yaw_rad * drift.yaw_rad / runs;
    predicted = base.odometryCovariance();
  }
  const double k = c.odom_scale_error, sd = c.odom_distance_noise, b = c.odom_heading_bias_rad_per_m,
               sh = c.odom_heading_noise_rad_per_sqrt_m, d = distance_m;
  const double along_model = k * k * d * d + sd * sd * d;
  const double across_model = 0.25 * b * b * d * d * d * d + sh * sh * d * d * d / 3.0;
  const double heading_model = b * b * d * d + sh * sh * d;
  EXPECT_NEAR(predicted(0, 0), along_model + across_model, 1e-12);
  EXPECT_NEAR(predicted(1, 1), along_model + across_model, 1e-12);
  EXPECT_NEAR(predicted(2, 2), heading_model, 1e-12);
  EXPECT_EQ(predicted(0, 1), 0.0);
  EXPECT_NEAR(along, along_model, 0.25 * along_model);
  EXPECT_NEAR(across, across_model, 0.25 * across_model);
  EXPECT_NEAR(heading, heading_model, 0.25 * heading_model);
  std::printf("4 m: rms error along %.3f (model %.3f) m, across %.3f (model %.3f) m, heading %.2f (model %.2f) deg\n",
              std::sqrt(along), std::sqrt(along_model), std::sqrt(across), std::sqrt(across_model),
              std::sqrt(heading) / kDeg, std::sqrt(heading_model) / kDeg);
}

TEST(DiffDriveBase, NoiselessOdometryEqualsTruePose)
{
  const Pose2D start{ 1.0, 2.0, 0.7 };
  DiffDriveBase base(emptyWorld(), noiseless(), start);
  const auto check = [&](const DiffDriveBase& b) {
    const Pose2D expected = relative(start, b.truePose());
    ASSERT_NEAR(b.odomPose().x_m, expected.x_m, 1e-9);
    ASSERT_NEAR(b.odomPose().y_m, expected.y_m, 1e-9);
    ASSERT_NEAR(std::remainder(b.odomPose().yaw_rad - expected.yaw_rad, 2.0 * M_PI), 0.0, 1e-9);
  };
  int k = 0;
  drive(&base, 0.4, 0.8, 300, 0.02, &k, check);
  drive(&base, -0.3, -1.2, 200, 0.02, &k, check);
  drive(&base, 0.5, 0.0, 100, 0.02, &k, check);
  EXPECT_GT(base.distanceTravelled(), 2.0);
  // With the default noise the same drive does drift.
  DiffDriveBase noisy(emptyWorld(), DiffDriveBaseConfig(), start);
  k = 0;
  drive(&noisy, 0.4, 0.8, 300, 0.02, &k);
  const Pose2D expected = relative(start, noisy.truePose());
  EXPECT_GT(std::hypot(noisy.odomPose().x_m - expected.x_m, noisy.odomPose().y_m - expected.y_m), 1e-4);
}

TEST(DiffDriveBase, TeleportMovesOnlyTheTruth)
{
  auto world = std::make_shared<World>();
  Wall wall;
  wall.points = { { 1.0, -2.0 }, { 1.0, 2.0 } };
  wall.thickness_m = 0.1;
  wall.height_m = 2.0;
  world->walls.push_back(wall);
  const double dt = 0.02;
  DiffDriveBase base(world, DiffDriveBaseConfig(), Pose2D());
  int k = 0;
  drive(&base, 0.5, 0.0, 200, dt, &k);
  ASSERT_TRUE(base.inContact());
  const Pose2D odom = base.odomPose();
  const double distance = base.distanceTravelled();
  ASSERT_GT(distance, 0.5);

  // A turning, commanded base in contact is kidnapped to the other side of the wall.
  drive(&base, 0.0, 1.0, 10, dt, &k);
  ASSERT_TRUE(base.inContact());
  ASSERT_NE(base.angularVelocity(), 0.0);
  const Pose2D before = base.odomPose();
  ASSERT_NE(before.yaw_rad, odom.yaw_rad);
  base.command(0.4, 0.5, k * dt);
  base.teleport(Pose2D{ 3.0, 1.0, 3.0 * M_PI });
  EXPECT_EQ(base.truePose().x_m, 3.0);
  EXPECT_EQ(base.truePose().y_m, 1.0);
  EXPECT_NEAR(std::abs(base.truePose().yaw_rad), M_PI, 1e-12);  // wrapped
  EXPECT_EQ(base.odomPose().x_m, before.x_m);
  EXPECT_EQ(base.odomPose().y_m, before.y_m);
  EXPECT_EQ(base.odomPose().yaw_rad, before.yaw_rad);
  EXPECT_EQ(base.distanceTravelled(), distance);
  EXPECT_EQ(base.linearVelocity(), 0.0);
  EXPECT_EQ(base.angularVelocity(), 0.0);
  EXPECT_FALSE(base.inContact());
  EXPECT_EQ(base.contactSolid(), -1);
  EXPECT_TRUE(base.contactReason().empty());
  // The goal is gone too: without a new command the base stays where it was put.
  base.step(dt, k * dt + dt);
  EXPECT_EQ(base.truePose().x_m, 3.0);
  EXPECT_EQ(base.truePose().y_m, 1.0);
  EXPECT_EQ(base.distanceTravelled(), distance);
  EXPECT_EQ(base.odomPose().yaw_rad, before.yaw_rad);
  // A new command drives it from there.
  base.command(0.4, 0.0, k * dt + dt);
  base.step(dt, k * dt + 2.0 * dt);
  const double x = base.truePose().x_m;
  EXPECT_LT(x, 3.0);

  // A non-finite pose is refused and changes nothing.
  EXPECT_THROW(base.teleport(Pose2D{ std::nan(""), 0.0, 0.0 }), std::invalid_argument);
  EXPECT_THROW(base.teleport(Pose2D{ 0.0, 0.0, std::numeric_limits<double>::infinity() }), std::invalid_argument);
  EXPECT_EQ(base.truePose().x_m, x);
  EXPECT_EQ(base.truePose().y_m, 1.0);
}

TEST(DiffDriveBase, OdometryDriftSinceStartOrTeleport)
{
  const Pose2D start{ 1.0, 2.0, 0.7 };
  DiffDriveBase exact(emptyWorld(), noiseless(), start);
  DiffDriveBase noisy(emptyWorld(), DiffDriveBaseConfig(), start);
  int k = 0, m = 0;
  drive(&exact, 0.4, 0.5, 200, 0.02, &k);
  drive(&noisy, 0.4, 0.5, 200, 0.02, &m);
  EXPECT_NEAR(exact.odometryDrift().x_m, 0.0, 1e-9);
  EXPECT_NEAR(exact.odometryDrift().y_m, 0.0, 1e-9);
  EXPECT_NEAR(exact.odometryDrift().yaw_rad, 0.0, 1e-9);
  // The drift is the difference of the odometric and the true pose, seen from the start.
  const Pose2D truth = relative(start, noisy.truePose());
  EXPECT_NEAR(noisy.odometryDrift().x_m, noisy.odomPose().x_m - truth.x_m, 1e-12);
  EXPECT_NEAR(noisy.odometryDrift().y_m, noisy.odomPose().y_m - truth.y_m, 1e-12);
  EXPECT_NEAR(noisy.odometryDrift().yaw_rad, std::remainder(noisy.odomPose().yaw_rad - truth.yaw_rad, 2.0 * M_PI),
              1e-12);
  EXPECT_GT(std::hypot(noisy.odometryDrift().x_m, noisy.odometryDrift().y_m), 1e-4);

  // A kidnap is no odometry error: the drift restarts from zero and then grows with the new motion only.
  exact.teleport(Pose2D{ -4.0, 3.0, -2.0 });
  noisy.teleport(Pose2D{ -4.0, 3.0, -2.0 });
  EXPECT_EQ(noisy.odometryDrift().x_m, 0.0);
  EXPECT_EQ(noisy.odometryDrift().y_m, 0.0);
  EXPECT_EQ(noisy.odometryDrift().yaw_rad, 0.0);
  drive(&exact, -0.3, 0.6, 200, 0.02, &k);
  EXPECT_NEAR(exact.odometryDrift().x_m, 0.0, 1e-9);
  EXPECT_NEAR(exact.odometryDrift().y_m, 0.0, 1e-9);
  EXPECT_NEAR(exact.odometryDrift().yaw_rad, 0.0, 1e-9);
}

TEST(DiffDriveBase, SameSeedSameOdometry)
{
  const auto run = [](std::uint64_t seed) {
    DiffDriveBaseConfig config;
    config.seed = seed;
    DiffDriveBase base(emptyWorld(), config, Pose2D());
    int k = 0;
    drive(&base, 0.5, 0.3, 400, 0.02, &k);
    return base.odomPose();
  };
  const Pose2D a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a.x_m, b.x_m);
  EXPECT_EQ(a.y_m, b.y_m);
  EXPECT_EQ(a.yaw_rad, b.yaw_rad);
  EXPECT_NE(a.x_m, c.x_m);
  EXPECT_NE(a.yaw_rad, c.yaw_rad);
}

TEST(DiffDriveBase, InvalidConfigThrows)
{
  EXPECT_EQ(DiffDriveBaseConfig().validate(), "");
  const double nan = std::nan("");
  const std::vector<std::pair<std::string, std::function<void(DiffDriveBaseConfig*)>>> table = {
    { "max_linear_speed_m_s", [](DiffDriveBaseConfig* c) { c->max_linear_speed_m_s = 0.0; } },
    { "max_angular_speed_rad_s", [&](DiffDriveBaseConfig* c) { c->max_angular_speed_rad_s = nan; } },
    { "max_linear_accel_m_s2", [](DiffDriveBaseConfig* c) { c->max_linear_accel_m_s2 = -1.0; } },
    { "max_angular_accel_rad_s2", [](DiffDriveBaseConfig* c) { c->max_angular_accel_rad_s2 = 0.0; } },
    { "robot_radius_m", [](DiffDriveBaseConfig* c) { c->robot_radius_m = 0.0; } },
    { "command_timeout_s", [](DiffDriveBaseConfig* c) { c->command_timeout_s = -0.1; } },
    { "odom_scale_error", [](DiffDriveBaseConfig* c) { c->odom_scale_error = -1.0; } },
    { "odom_distance_noise", [](DiffDriveBaseConfig* c) { c->odom_distance_noise = -0.01; } },
    { "odom_heading_bias_rad_per_m", [](DiffDriveBaseConfig* c) {
       c->odom_heading_bias_rad_per_m = std::numeric_limits<double>::infinity();
     } },
    { "odom_heading_noise_rad_per_sqrt_m", [](DiffDriveBaseConfig* c) { c->odom_heading_noise_rad_per_sqrt_m = -1.0; } },
  };
  for (const auto& [key, mutate] : table)
  {
    SCOPED_TRACE(key);
    DiffDriveBaseConfig config;
    mutate(&config);
    EXPECT_NE(config.validate().find(key), std::string::npos) << config.validate();
    EXPECT_THROW(DiffDriveBase(emptyWorld(), config, Pose2D()), std::invalid_argument);
  }
  EXPECT_THROW(DiffDriveBase(nullptr, DiffDriveBaseConfig(), Pose2D()), std::invalid_argument);
  EXPECT_THROW(DiffDriveBase(emptyWorld(), DiffDriveBaseConfig(), Pose2D{ nan, 0.0, 0.0 }), std::invalid_argument);
  DiffDriveBase base(emptyWorld(), DiffDriveBaseConfig(), Pose2D());
  EXPECT_THROW(base.step(-0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(base.step(0.1, nan), std::invalid_argument);
}

}  // namespace
}  // namespace trinocular_nbv
