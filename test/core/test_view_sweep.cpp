#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "trinocular_nbv/core/view_sweep.h"

namespace trinocular_nbv
{
namespace
{

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(PanPlan, IncludesBothEndsWithSpacingAtMostTheStep)
{
  struct Case
  {
    double min_rad, max_rad, step_rad;
    std::size_t views;
  };
  // The URDF's +-2.7 rad with the default 0.6 rad step is an exact multiple: 9 intervals, not 10.
  const Case cases[] = {{-2.7, 2.7, 0.6, 10}, {-2.7, 2.7, 0.55, 11}, {-1.0, 1.0, 3.0, 2},
                        {0.0, 1.0, 0.25, 5},  {0.3, 0.31, 0.6, 2},   {-0.5, 0.7, 0.4000001, 4}};
  for (const Case& c : cases)
  {
    const std::vector<double> plan = panPlan(c.min_rad, c.max_rad, c.step_rad);
    ASSERT_EQ(plan.size(), c.views) << c.min_rad << " .. " << c.max_rad << " step " << c.step_rad;
    EXPECT_EQ(plan.front(), c.min_rad);
    EXPECT_EQ(plan.back(), c.max_rad);
    const double spacing = (c.max_rad - c.min_rad) / static_cast<double>(plan.size() - 1);
    for (std::size_t i = 1; i < plan.size(); ++i)
    {
      EXPECT_LE(plan[i] - plan[i - 1], c.step_rad + 1e-12);
      EXPECT_NEAR(plan[i] - plan[i - 1], spacing, 1e-12) << "unevenly spaced at " << i;
    }
    // The fewest views: one fewer would need a larger step.
    EXPECT_GT((c.max_rad - c.min_rad) / static_cast<double>(plan.size() - 2), c.step_rad);
  }
}

TEST(PanPlan, SingleAngleWhenMinEqualsMax)
{
  const std::vector<double> plan = panPlan(0.4, 0.4, 0.6);
  ASSERT_EQ(plan.size(), 1u);
  EXPECT_EQ(plan[0], 0.4);
}

TEST(PanPlan, RefusesImpossibleRanges)
{
  EXPECT_THROW(panPlan(1.0, -1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(panPlan(-1.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(panPlan(-1.0, 1.0, -0.5), std::invalid_argument);
  EXPECT_THROW(panPlan(kNaN, 1.0, 0.5), std::invalid_argument);
  EXPECT_THROW(panPlan(-1.0, INFINITY, 0.5), std::invalid_argument);
  EXPECT_THROW(panPlan(-1.0, 1.0, kNaN), std::invalid_argument);
}

const JointLimits kPan{-2.7, 2.7, 1.5}, kTilt{-0.6, 0.6, 1.0};

TEST(SweepRangeError, AcceptsRangesWithinTheLimits)
{
  EXPECT_EQ(sweepRangeError(-2.7, 2.7, 0.6, 0.35, kPan, kTilt), "");
  EXPECT_EQ(sweepRangeError(0.5, 0.5, 0.1, -0.6, kPan, kTilt), "");
}

TEST(SweepRangeError, NamesWhatIsWrong)
{
  struct Case
  {
    double pan_min, pan_max, step, tilt;
    const char* words;
  };
  const Case cases[] = {
      {0.5, -0.5, 0.3, 0.35, "pan_min_rad 0.500 > pan_max_rad -0.500"},
      {kNaN, 0.5, 0.3, 0.35, "finite"},
      {-0.5, 0.5, INFINITY, 0.35, "finite"},
      {-0.5, 0.5, 0.3, kNaN, "finite"},
      {-0.5, 0.5, 0.0, 0.35, "pan_step_rad 0.000 must be positive"},
      {-0.5, 0.5, -0.2, 0.35, "must be positive"},
      {-2.8, 0.5, 0.3, 0.35, "pan range [-2.800, 0.500] rad outside the joint limits [-2.700, 2.700]"},
      {-0.5, 2.71, 0.3, 0.35, "outside the joint limits"},
      {-0.5, 0.5, 0.3, 0.7, "tilt 0.700 rad outside the joint limits [-0.600, 0.600]"}};
  for (const Case& c : cases)
  {
    const std::string error = sweepRangeError(c.pan_min, c.pan_max, c.step, c.tilt, kPan, kTilt);
    EXPECT_NE(error.find(c.words), std::string::npos) << "got '" << error << "', expected '" << c.words << "'";
  }
}

TEST(ViewSweepConfig, DefaultsAreValidAndImpossibleValuesNamed)
{
  ViewSweepConfig config;
  config.pan_min_rad = kPan.min_rad;
  config.pan_max_rad = kPan.max_rad;
  EXPECT_EQ(config.validate(kPan, kTilt), "");
  EXPECT_EQ(panPlan(config.pan_min_rad, config.pan_max_rad, config.pan_step_rad).size(), 10u);
  const auto error_with = [&](auto change)
  {
    ViewSweepConfig c = config;
    change(&c);
    return c.validate(kPan, kTilt);
  };
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->pan_min_rad = 1.0, c->pan_max_rad = 0.0; }).rfind("pan_min_rad", 0),
            0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->tilt_rad = 0.9; }).rfind("pan_min_rad, pan_max_rad", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->settle_tolerance_rad = 0.0; }).rfind("settle_tolerance_rad", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->settle_time_s = -1.0; }).rfind("settle_time_s", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->clouds_per_view = 0; }).rfind("clouds_per_view", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->empty_view_frames = 0; }).rfind("empty_view_frames", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->view_timeout_s = kNaN; }).rfind("view_timeout_s", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->tf_timeout_s = 0.0; }).rfind("tf_timeout_s", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->return_pan_rad = 3.0; }).rfind("return_pan_rad", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->max_base_motion_m = -0.1; }).rfind("max_base_motion_m", 0), 0u);
  EXPECT_EQ(error_with([](ViewSweepConfig* c) { c->max_base_motion_rad = kNaN; }).rfind("max_base_motion_m", 0), 0u);
}

HeadSample sample(double t, double pan, double tilt, double pan_speed = 0.0, double tilt_speed = 0.0)
{
  return HeadSample{t, pan, tilt, pan_speed, tilt_speed};
}

TEST(SettleDetector, SettlesAfterStayingWithinToleranceForTheSettleTime)
{
  SettleDetector detector(1.0, 0.35, 0.01, 0.2);
  EXPECT_FALSE(detector.add(sample(0.0, 0.5, 0.35, 1.5)));  // still turning
  EXPECT_FALSE(detector.add(sample(0.2, 0.995, 0.35)));     // window starts
  EXPECT_FALSE(detector.add(sample(0.3, 1.002, 0.352)));
  EXPECT_TRUE(detector.add(sample(0.4, 1.0, 0.35)));  // 0.2 s inside
}

TEST(SettleDetector, LeavingTheToleranceRestartsTheWindow)
{
  SettleDetector detector(0.0, 0.0, 0.01, 0.2);
  EXPECT_FALSE(detector.add(sample(0.0, 0.0, 0.0)));
  EXPECT_FALSE(detector.add(sample(0.1, 0.0, 0.02)));  // tilt overshoot
  EXPECT_FALSE(detector.add(sample(0.2, 0.0, 0.0)));
  EXPECT_FALSE(detector.add(sample(0.3, 0.0, 0.0)));
  EXPECT_TRUE(detector.add(sample(0.4, 0.0, 0.0)));
}

TEST(SettleDetector, AReportedSpeedKeepsTheHeadUnsettled)
{
  // 0.01 rad within 0.2 s allows 0.05 rad/s; a head passing through the target faster is not at rest.
  SettleDetector detector(0.0, 0.0, 0.01, 0.2);
  for (int i = 0; i < 10; ++i)
    EXPECT_FALSE(detector.add(sample(0.1 * i, 0.0, 0.0, 0.2)));
  EXPECT_FALSE(detector.add(sample(1.0, 0.0, 0.0, 0.0, 0.0)));
  EXPECT_TRUE(detector.add(sample(1.2, 0.0, 0.0, 0.04, 0.0)));
}

TEST(SettleDetector, HeadsWithoutVelocityAreJudgedByPosition)
{
  SettleDetector detector(0.5, 0.0, 0.01, 0.2);
  EXPECT_FALSE(detector.add(sample(0.0, 0.5, 0.0, -1.0, -1.0)));
  EXPECT_TRUE(detector.add(sample(0.25, 0.505, 0.0, -1.0, -1.0)));
}

TEST(SettleDetector, ZeroSettleTimeSettlesAtTheFirstSampleInside)
{
  SettleDetector detector(0.5, 0.0, 0.01, 0.0);
  EXPECT_FALSE(detector.add(sample(0.0, 0.4, 0.0)));
  EXPECT_TRUE(detector.add(sample(0.1, 0.5, 0.0)));
}

TEST(SettleDetector, NaNPositionsAreNeverSettled)
{
  SettleDetector detector(0.0, 0.0, 0.01, 0.0);
  EXPECT_FALSE(detector.add(sample(0.0, kNaN, 0.0)));
  EXPECT_FALSE(detector.add(sample(0.1, 0.0, kNaN)));
}

TEST(SettleDetector, RefusesImpossibleSettings)
{
  EXPECT_THROW(SettleDetector(0.0, 0.0, 0.0, 0.2), std::invalid_argument);
  EXPECT_THROW(SettleDetector(0.0, 0.0, 0.01, -0.1), std::invalid_argument);
  EXPECT_THROW(SettleDetector(0.0, 0.0, kNaN, 0.2), std::invalid_argument);
}

TEST(WaitDeadline, EndsAfterTheTimeoutInRosTime)
{
  // Simulated time at a tenth of real time stretches the wait in wall time.
  WaitDeadline deadline(2.0, 100.0, 5000.0);
  EXPECT_FALSE(deadline.expired(101.0, 5010.0));
  EXPECT_FALSE(deadline.expired(101.9, 5019.0));
  EXPECT_TRUE(deadline.expired(102.0, 5020.0));
}

TEST(WaitDeadline, EndsWhenTheRosClockStops)
{
  WaitDeadline deadline(2.0, 100.0, 5000.0);
  EXPECT_FALSE(deadline.expired(100.5, 5000.5));
  EXPECT_FALSE(deadline.expired(100.5, 5002.4));  // stopped for 1.9 s of wall time
  EXPECT_TRUE(deadline.expired(100.5, 5002.5));
}

TEST(PlanarMotion, DistanceAndHeadingChange)
{
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  a.translate(Eigen::Vector3d(1.0, 2.0, 0.0));
  a.rotate(Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitZ()));
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translate(Eigen::Vector3d(1.03, 1.96, 0.5));  // height does not count
  b.rotate(Eigen::AngleAxisd(-3.0, Eigen::Vector3d::UnitZ()));
  const PlanarMotion motion = planarMotion(a, b);
  EXPECT_NEAR(motion.distance_m, 0.05, 1e-12);
  EXPECT_NEAR(motion.yaw_rad, 2.0 * M_PI - 6.0, 1e-12);  // across +-pi
  const PlanarMotion none = planarMotion(a, a);
  EXPECT_NEAR(none.distance_m, 0.0, 1e-12);
  EXPECT_NEAR(none.yaw_rad, 0.0, 1e-7);
}

Eigen::Isometry3d planar(double x, double y, double yaw)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(x, y, 0.0));
  T.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return T;
}

pcl::PointCloud<StripePointXYZ> cloudOf(const std::vector<Eigen::Vector3f>& points)
{
  pcl::PointCloud<StripePointXYZ> cloud;
  for (const Eigen::Vector3f& p : points)
  {
    StripePointXYZ point;
    point.x = p.x();
    point.y = p.y();
    point.z = p.z();
    cloud.push_back(point);
  }
  return cloud;
}

void expectNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tolerance)
{
  EXPECT_NEAR(actual.x(), expected.x(), tolerance);
  EXPECT_NEAR(actual.y(), expected.y(), tolerance);
  EXPECT_NEAR(actual.z(), expected.z(), tolerance);
}

TEST(LocalMapAssembler, MovesEachViewIntoTheLocalFrame)
{
  // The base stands at (2, 1) facing +y in odom; the local frame is that base frame.
  const Eigen::Isometry3d T_odom_local = planar(2.0, 1.0, M_PI / 2);
  LocalMapAssembler assembler(T_odom_local);

  // View 1: a cloud in the base frame itself, sensor 0.9 m above the base.
  assembler.beginView(Eigen::Vector3d(2.0, 1.0, 0.9));
  EXPECT_EQ(assembler.addCloud(cloudOf({{1.0, 0.0, 0.5}, {0.0, -2.0, 1.0}}), T_odom_local), 2u);

  // View 2: a camera-like frame in odom (pan 90 deg further, so looking along -x in odom), two clouds,
  // the second taken after the base crept 1 cm along odom y: its own transform moves it correctly.
  const Eigen::Isometry3d T_odom_camera = planar(2.0, 1.1, M_PI) * Eigen::Translation3d(0.0, 0.0, 0.9);
  Eigen::Isometry3d T_odom_camera_later = T_odom_camera;
  T_odom_camera_later.pretranslate(Eigen::Vector3d(0.0, 0.01, 0.0));
  assembler.beginView(T_odom_camera.translation());
  EXPECT_EQ(assembler.addCloud(cloudOf({{1.5, 0.0, 0.0}}), T_odom_camera), 1u);
  EXPECT_EQ(assembler.addCloud(cloudOf({{1.5, 0.0, 0.0}}), T_odom_camera_later), 1u);

  // View 3: an empty cloud still records its origin.
  assembler.beginView(Eigen::Vector3d(2.0, 1.0, 0.9));
  EXPECT_EQ(assembler.addCloud(pcl::PointCloud<StripePointXYZ>(), T_odom_local), 0u);

  const std::vector<MapFrame>& frames = assembler.frames();
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(assembler.points(), 4u);
  expectNear(frames[0].sensor_origin_map, Eigen::Vector3d(0.0, 0.0, 0.9), 1e-12);
  ASSERT_EQ(frames[0].points_map.size(), 2u);
  expectNear(frames[0].points_map[0].cast<double>(), Eigen::Vector3d(1.0, 0.0, 0.5), 1e-6);
  expectNear(frames[0].points_map[1].cast<double>(), Eigen::Vector3d(0.0, -2.0, 1.0), 1e-6);

  // Camera at odom (2, 1.1) is 0.1 m ahead of the base (local +x); facing odom -x is local +y.
  expectNear(frames[1].sensor_origin_map, Eigen::Vector3d(0.1, 0.0, 0.9), 1e-12);
  ASSERT_EQ(frames[1].points_map.size(), 2u);
  expectNear(frames[1].points_map[0].cast<double>(), Eigen::Vector3d(0.1, 1.5, 0.9), 1e-6);
  // 1 cm along odom +y is 1 cm along local +x.
  expectNear(frames[1].points_map[1].cast<double>(), Eigen::Vector3d(0.11, 1.5, 0.9), 1e-6);

  expectNear(frames[2].sensor_origin_map, Eigen::Vector3d(0.0, 0.0, 0.9), 1e-12);
  EXPECT_TRUE(frames[2].points_map.empty());
}

TEST(LocalMapAssembler, DropsAndCountsNonFinitePoints)
{
  LocalMapAssembler assembler(Eigen::Isometry3d::Identity());
  assembler.beginView(Eigen::Vector3d::Zero());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(assembler.addCloud(cloudOf({{1.0f, 0.0f, 0.5f}, {nan, 0.0f, 0.0f}, {0.0f, INFINITY, 0.0f}}),
                               Eigen::Isometry3d::Identity()),
            1u);
  EXPECT_EQ(assembler.nonFinite(), 2u);
  EXPECT_EQ(assembler.points(), 1u);
  ASSERT_EQ(assembler.frames()[0].points_map.size(), 1u);
  EXPECT_TRUE(assembler.frames()[0].points_map[0].allFinite());
}

TEST(LocalMapAssembler, RefusesACloudBeforeTheFirstView)
{
  LocalMapAssembler assembler(Eigen::Isometry3d::Identity());
  EXPECT_THROW(assembler.addCloud(cloudOf({{1.0f, 0.0f, 0.0f}}), Eigen::Isometry3d::Identity()), std::logic_error);
}

}  // namespace
}  // namespace trinocular_nbv
