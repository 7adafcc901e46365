#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "trinocular_nbv/core/trinocular_simulator.h"

namespace trinocular_nbv
{
namespace
{

// A robot at the origin looking along +x at a wall whose face is the plane x = wall_x_m, 2.5 m high;
// optionally a thin pole between them.
std::shared_ptr<const World> wallWorld(double wall_x_m, bool with_pole = false)
{
  std::string yaml = "format: 1\nobstacles:\n  - points: [[" + std::to_string(wall_x_m) + ", -4], [" +
                     std::to_string(wall_x_m + 0.2) + ", -4], [" + std::to_string(wall_x_m + 0.2) + ", 4], [" +
                     std::to_string(wall_x_m) + ", 4]]\n    height: 2.5\n";
  if (with_pole)
  {
    yaml += "  - points: [[0.55, -0.02], [0.60, -0.02], [0.60, 0.02], [0.55, 0.02]]\n    height: 2.5\n";
  }
  yaml += "start: [0, 0, 0]\n";
  return std::make_shared<const World>(parseWorld(yaml));
}

// Noise-free images with a flat ambient, so that stripe centres can be measured exactly.
TrinocularSensorConfig exactConfig()
{
  TrinocularSensorConfig config;
  config.read_noise_grey = 0.0;
  config.speckle_fraction = 0.0;
  config.ambient_min_grey = config.ambient_max_grey = 20.0;
  return config;
}

// Centroid of the grey levels above `background` within +-4 px of `column` in `row`.
std::optional<double> centroid(const cv::Mat& image, int row, double column, double background)
{
  const int centre = static_cast<int>(std::lround(column));
  if (row < 0 || row >= image.rows || centre - 4 < 0 || centre + 4 >= image.cols)
  {
    return std::nullopt;
  }
  double sum = 0.0, weighted = 0.0;
  for (int u = centre - 4; u <= centre + 4; ++u)
  {
    const double w = std::max(0.0, image.at<std::uint8_t>(row, u) - background);
    sum += w;
    weighted += w * u;
  }
  if (sum <= 0.0)
  {
    return std::nullopt;
  }
  return weighted / sum;
}

// Where stripe k crosses row v of a camera, from the calibrations alone: the stripe's light plane
// (projector P and column u_k) meets the wall plane (in the left optical frame) in a line; the point of
// that line imaged on row v is found by bisection. With distortion, the undistorted prediction is
// distorted by OpenCV's own model (cv::projectPoints).
struct StripePrediction
{
  double column_px;
  Eigen::Vector3d point_left;  // on the wall, in the left optical frame [m]
};

std::optional<StripePrediction> predictStripe(const ProjectorCalibration& projector, int k,
                                              const Eigen::Vector4d& wall_plane_left,
                                              const Eigen::Matrix<double, 3, 4>& P_camera,
                                              const CameraIntrinsics& intrinsics, int row)
{
  const double u_k = projector.stripe_columns_px[k];
  const Eigen::Vector4d light_plane = (projector.P.row(0) - u_k * projector.P.row(2)).transpose();
  const Eigen::Vector3d n1 = light_plane.head<3>(), n2 = wall_plane_left.head<3>();
  Eigen::Vector3d direction = n1.cross(n2).normalized();
  if (direction.y() < 0.0)
  {
    direction = -direction;  // down the image
  }
  // The point of both planes nearest the left camera centre.
  Eigen::Matrix3d A;
  A.row(0) = n1.transpose();
  A.row(1) = n2.transpose();
  A.row(2) = direction.transpose();
  const Eigen::Vector3d x0 = A.colPivHouseholderQr().solve(Eigen::Vector3d(-light_plane(3), -wall_plane_left(3), 0.0));

  cv::Mat K(3, 3, CV_64F), D(1, 5, CV_64F);
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      K.at<double>(r, c) = intrinsics.K()(r, c);
    }
  }
  for (int i = 0; i < 5; ++i)
  {
    D.at<double>(0, i) = intrinsics.distortion[i];
  }
  // The camera's own optical frame: P_camera = K [I | -K^-1 ... ] for a pair with R = I.
  const Eigen::Vector3d t_camera_left = intrinsics.K().inverse() * P_camera.col(3);
  auto image_of = [&](double s) {
    const Eigen::Vector3d p = x0 + s * direction + t_camera_left;
    std::vector<cv::Point3d> object{ cv::Point3d(p.x(), p.y(), p.z()) };
    std::vector<cv::Point2d> image;
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, image);
    return image[0];
  };
  // Along the line over a little more than the field of view, short of where the lens model folds over.
  const double reach_m = 0.6 * std::abs(x0.z());
  double lo = -reach_m, hi = reach_m;
  if (!(image_of(lo).y < row && image_of(hi).y > row))
  {
    return std::nullopt;
  }
  for (int i = 0; i < 50; ++i)
  {
    const double mid = 0.5 * (lo + hi);
    (image_of(mid).y < row ? lo : hi) = mid;
  }
  const double s = 0.5 * (lo + hi);
  return StripePrediction{ image_of(s).x, x0 + s * direction };
}

// The wall face x = wall_x_m of the world as a plane n.X + d = 0 in the left optical frame.
Eigen::Vector4d wallPlaneLeft(const Eigen::Isometry3d& T_world_left, const Eigen::Vector3d& normal_world,
                              double offset_world)
{
  const Eigen::Vector3d n = T_world_left.linear().transpose() * normal_world;
  const double d = offset_world + normal_world.dot(T_world_left.translation());
  return Eigen::Vector4d(n.x(), n.y(), n.z(), d);
}

struct StripeErrors
{
  int measured = 0;
  double max_abs_px = 0.0, sum_abs_px = 0.0;
};

// Only where the stripe meets the wall clear of the floor, the wall's top and the projector image's edges.
StripeErrors compareStripes(const cv::Mat& image, const ProjectorCalibration& projector,
                            const Eigen::Isometry3d& T_world_left, const Eigen::Vector4d& wall_plane_left,
                            const Eigen::Matrix<double, 3, 4>& P_camera, const CameraIntrinsics& intrinsics)
{
  StripeErrors errors;
  for (int row = 10; row < image.rows - 10; row += 7)
  {
    for (std::size_t k = 0; k < projector.stripe_columns_px.size(); ++k)
    {
      const std::optional<StripePrediction> expected =
          predictStripe(projector, static_cast<int>(k), wall_plane_left, P_camera, intrinsics, row);
      if (!expected)
      {
        continue;
      }
      const double height_m = (T_world_left * expected->point_left).z();
      const Eigen::Vector3d in_projector = projector.P * expected->point_left.homogeneous();
      const double projector_row = in_projector.y() / in_projector.z();  // the stripes end at its image's edges
      if (height_m < 0.1 || height_m > 2.4 || projector_row < 5.0 || projector_row > projector.height_px - 5.0)
      {
        continue;
      }
      const std::optional<double> measured = centroid(image, row, expected->column_px, 20.0);
      if (!measured)
      {
        continue;
      }
      const double error = std::abs(*measured - expected->column_px);
      ++errors.measured;
      errors.sum_abs_px += error;
      errors.max_abs_px = std::max(errors.max_abs_px, error);
    }
  }
  return errors;
}

TEST(TrinocularSimulator, Calibration)
{
  const TrinocularSimulator sim(wallWorld(2.0), TrinocularSensorConfig(), HeadKinematics::defaults(), 1);
  const StereoCalibration& stereo = sim.stereoCalibration();
  ASSERT_TRUE(stereo.isValid());
  EXPECT_NEAR(stereo.left.fx_px, 320.0 / std::tan(25.0 * M_PI / 180.0), 1e-9);
  EXPECT_NEAR(stereo.left.fx_px, 686.2, 0.05);
  EXPECT_EQ(stereo.left.fy_px, stereo.left.fx_px);
  EXPECT_EQ(stereo.left.cx_px, 319.5);
  EXPECT_EQ(stereo.left.cy_px, 239.5);
  EXPECT_FALSE(stereo.left.isDistorted());
  EXPECT_NEAR(stereo.baselineM(), 0.12, 1e-12);
  EXPECT_NEAR(stereo.P_right(0, 3), -stereo.left.fx_px * 0.12, 1e-9);
  EXPECT_TRUE(stereo.R_right.isIdentity());

  const ProjectorCalibration& projector = sim.projectorCalibration();
  ASSERT_TRUE(projector.isValid());
  ASSERT_EQ(projector.stripe_columns_px.size(), 31u);
  EXPECT_NEAR(projector.stripe_columns_px[15], 319.5, 1e-9);  // the middle stripe goes straight ahead
  EXPECT_NEAR(projector.stripe_columns_px[0] + projector.stripe_columns_px[30], 2 * 319.5, 1e-9);
  // The projector centre lies 0.036 m to the right of the left camera, and P maps it to nothing.
  EXPECT_NEAR((projector.P * Eigen::Vector4d(0.036, 0.0, 0.0, 1.0)).norm(), 0.0, 1e-9);
  // A point straight ahead of the projector lands on its principal point.
  const Eigen::Vector3d ahead = projector.P * Eigen::Vector4d(0.036, 0.0, 2.0, 1.0);
  EXPECT_NEAR(ahead.x() / ahead.z(), 319.5, 1e-9);
  EXPECT_NEAR(ahead.y() / ahead.z(), 239.5, 1e-9);

  // The validity checks refuse what the simulator never produces.
  StereoCalibration no_baseline = stereo;
  no_baseline.P_right(0, 3) = 0.0;
  EXPECT_FALSE(no_baseline.isValid());
  StereoCalibration other_focal = stereo;
  other_focal.P_right(0, 0) *= 1.01;
  EXPECT_FALSE(other_focal.isValid());
  StereoCalibration bad_distortion = stereo;
  bad_distortion.left.distortion[2] = NAN;
  EXPECT_FALSE(bad_distortion.isValid());
  ProjectorCalibration unordered = projector;
  std::swap(unordered.stripe_columns_px[3], unordered.stripe_columns_px[4]);
  EXPECT_FALSE(unordered.isValid());
  ProjectorCalibration singular = projector;
  singular.P.col(2).setZero();
  EXPECT_FALSE(singular.isValid());

  TrinocularSensorConfig large;
  large.width_px = 1280;
  large.height_px = 1024;
  const TrinocularSimulator sim_large(wallWorld(2.0), large, HeadKinematics::defaults(), 1);
  EXPECT_NEAR(sim_large.stereoCalibration().left.fx_px, 640.0 / std::tan(25.0 * M_PI / 180.0), 1e-9);
  EXPECT_EQ(sim_large.stereoCalibration().left.cy_px, 511.5);
}

TEST(TrinocularSimulator, OpticalFramePoses)
{
  const TrinocularSimulator sim(wallWorld(2.0), TrinocularSensorConfig(), HeadKinematics::defaults(), 1);
  struct Case
  {
    Pose2D base;
    double pan_rad, tilt_rad;
    Eigen::Vector3d left_centre, forward;
  };
  const double c = std::cos(0.3), s = std::sin(0.3);
  const std::vector<Case> table = {
    { { 0, 0, 0 }, 0.0, 0.0, { 0.07, 0.06, 0.90 }, { 1, 0, 0 } },
    { { 1, 2, M_PI / 2 }, 0.0, 0.0, { 1 - 0.06, 2 + 0.07, 0.90 }, { 0, 1, 0 } },
    { { 0, 0, M_PI / 4 }, M_PI / 4, 0.0, { -0.06, 0.07, 0.90 }, { 0, 1, 0 } },
    // Positive tilt looks down; the camera turns about the tilt axis 0.86 m above the floor.
    { { 0, 0, 0 }, 0.0, 0.3, { 0.07 * c + 0.04 * s, 0.06, 0.86 + 0.04 * c - 0.07 * s }, { c, 0, -s } },
  };
  for (const Case& t : table)
  {
    const Eigen::Isometry3d T = sim.T_world_left(t.base, t.pan_rad, t.tilt_rad);
    EXPECT_NEAR((T.translation() - t.left_centre).norm(), 0.0, 1e-12) << t.left_centre.transpose();
    EXPECT_NEAR((T.linear().col(2) - t.forward).norm(), 0.0, 1e-12);
    const Eigen::Isometry3d T_left_right = T.inverse() * sim.T_world_right(t.base, t.pan_rad, t.tilt_rad);
    EXPECT_NEAR((T_left_right.translation() - Eigen::Vector3d(0.12, 0, 0)).norm(), 0.0, 1e-12);
    const Eigen::Isometry3d T_left_projector = T.inverse() * sim.T_world_projector(t.base, t.pan_rad, t.tilt_rad);
    EXPECT_NEAR((T_left_projector.translation() - Eigen::Vector3d(0.036, 0, 0)).norm(), 0.0, 1e-12);
  }
}

TEST(TrinocularSimulator, StripesLieWherePleftAndPrightPredict)
{
  struct Case
  {
    std::string what;
    double wall_x_m, pan_rad, tilt_rad;
  };
  const std::vector<Case> table = {
    { "facing wall at 1.5 m", 1.5, 0.0, 0.0 },
    { "facing wall at 3 m", 3.0, 0.0, 0.0 },
    { "wall seen obliquely, head tilted", 1.5, 0.5, 0.15 },
  };
  for (const Case& c : table)
  {
    SCOPED_TRACE(c.what);
    TrinocularSimulator sim(wallWorld(c.wall_x_m), exactConfig(), HeadKinematics::defaults(), 3);
    cv::Mat left, right;
    const Pose2D base{ 0, 0, 0 };
    sim.render(base, c.pan_rad, c.tilt_rad, &left, &right);
    ASSERT_EQ(left.type(), CV_8UC1);
    ASSERT_EQ(left.size(), cv::Size(640, 480));
    const Eigen::Isometry3d T_world_left = sim.T_world_left(base, c.pan_rad, c.tilt_rad);
    const Eigen::Vector4d wall = wallPlaneLeft(T_world_left, Eigen::Vector3d(-1, 0, 0), c.wall_x_m);
    const StereoCalibration& stereo = sim.stereoCalibration();
    const ProjectorCalibration& projector = sim.projectorCalibration();
    const StripeErrors l = compareStripes(left, projector, T_world_left, wall, stereo.P_left, stereo.left);
    const StripeErrors r = compareStripes(right, projector, T_world_left, wall, stereo.P_right, stereo.right);
    EXPECT_GT(l.measured, 800);
    EXPECT_GT(r.measured, 800);
    EXPECT_LT(l.max_abs_px, 0.2);
    EXPECT_LT(r.max_abs_px, 0.2);
    EXPECT_LT(l.sum_abs_px / l.measured, 0.05);
    EXPECT_LT(r.sum_abs_px / r.measured, 0.05);
  }
}

TEST(TrinocularSimulator, DistortedStripesLieAtTheDistortedPrediction)
{
  TrinocularSensorConfig config = exactConfig();
  config.distortion = { -0.25, 0.08, 0.001, -0.0015, 0.0 };
  TrinocularSimulator sim(wallWorld(1.5), config, HeadKinematics::defaults(), 3);
  cv::Mat left, right;
  sim.render(Pose2D{ 0, 0, 0 }, 0.2, 0.0, &left, &right);
  const StereoCalibration& stereo = sim.stereoCalibration();
  ASSERT_TRUE(stereo.left.isDistorted());
  const Eigen::Isometry3d T_world_left = sim.T_world_left(Pose2D{ 0, 0, 0 }, 0.2, 0.0);
  const Eigen::Vector4d wall = wallPlaneLeft(T_world_left, Eigen::Vector3d(-1, 0, 0), 1.5);
  const ProjectorCalibration& projector = sim.projectorCalibration();
  const StripeErrors l = compareStripes(left, projector, T_world_left, wall, stereo.P_left, stereo.left);
  const StripeErrors r = compareStripes(right, projector, T_world_left, wall, stereo.P_right, stereo.right);
  EXPECT_GT(l.measured, 800);
  EXPECT_GT(r.measured, 800);
  EXPECT_LT(l.max_abs_px, 0.2);
  EXPECT_LT(r.max_abs_px, 0.2);

  // The same stripes without distortion lie elsewhere: the comparison above can tell.
  CameraIntrinsics undistorted = stereo.left;
  undistorted.distortion = {};
  const StripeErrors wrong = compareStripes(left, projector, T_world_left, wall, stereo.P_left, undistorted);
  EXPECT_GT(wrong.sum_abs_px / std::max(1, wrong.measured), 0.5);
}

TEST(TrinocularSimulator, PoleCastsAProjectorShadow)
{
  TrinocularSimulator sim(wallWorld(1.5, true), exactConfig(), HeadKinematics::defaults(), 3);
  cv::Mat left, right;
  const Pose2D base{ 0, 0, 0 };
  sim.render(base, 0.0, 0.0, &left, &right);
  const Eigen::Isometry3d T_world_left = sim.T_world_left(base, 0, 0);
  const Eigen::Vector3d projector_centre = sim.T_world_projector(base, 0, 0).translation();
  const Eigen::Vector4d wall = wallPlaneLeft(T_world_left, Eigen::Vector3d(-1, 0, 0), 1.5);
  const StereoCalibration& stereo = sim.stereoCalibration();

  // The pole's footprint: x in [0.55, 0.60], y in [-0.02, 0.02]. A planar slab test tells whether a
  // straight line from `from` to a wall point passes it (the pole is taller than everything in view).
  auto crosses_pole = [](const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    double t0 = 0.0, t1 = 1.0;
    const double lo[2] = { 0.55, -0.02 }, hi[2] = { 0.60, 0.02 };
    for (int k = 0; k < 2; ++k)
    {
      const double d = to[k] - from[k];
      const double ta = (lo[k] - from[k]) / d, tb = (hi[k] - from[k]) / d;
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
    return t0 <= t1;
  };
  int lit = 0, shadowed = 0;
  for (int row = 20; row < left.rows - 20; row += 5)
  {
    for (std::size_t k = 0; k < sim.projectorCalibration().stripe_columns_px.size(); ++k)
    {
      const std::optional<StripePrediction> expected = predictStripe(
          sim.projectorCalibration(), static_cast<int>(k), wall, stereo.P_left, stereo.left, row);
      if (!expected)
      {
        continue;
      }
      // The wall points imaged at the stripe and 2 px either side: skip stripes at a shadow's or the pole's edge.
      const int column = static_cast<int>(std::lround(expected->column_px));
      if (column < 2 || column > left.cols - 3)
      {
        continue;
      }
      int seen = 0, in_shadow = 0;
      for (int u = column - 2; u <= column + 2; ++u)
      {
        const Eigen::Vector3d ray((u - stereo.left.cx_px) / stereo.left.fx_px,
                                  (row - stereo.left.cy_px) / stereo.left.fy_px, 1.0);
        const Eigen::Vector3d point_world = T_world_left * (ray * (-wall(3) / wall.head<3>().dot(ray)));
        seen += !crosses_pole(T_world_left.translation(), point_world);
        in_shadow += crosses_pole(projector_centre, point_world);
      }
      if (seen < 5 || (in_shadow > 0 && in_shadow < 5))
      {
        continue;
      }
      int peak = 0;
      for (int u = std::max(0, column - 1); u <= std::min(left.cols - 1, column + 1); ++u)
      {
        peak = std::max(peak, static_cast<int>(left.at<std::uint8_t>(row, u)));
      }
      if (in_shadow == 5)
      {
        ++shadowed;
        EXPECT_EQ(peak, 20) << "row " << row << " stripe " << k << ": light in the shadow";
      }
      else
      {
        ++lit;
        EXPECT_GT(peak, 60) << "row " << row << " stripe " << k << ": no stripe where it is lit";
      }
    }
  }
  EXPECT_GT(shadowed, 20);  // a stripe or more falls into the shadow and is seen
  EXPECT_GT(lit, 1000);
}

TEST(TrinocularSimulator, BackgroundStaysWithinAmbientRange)
{
  TrinocularSensorConfig config;
  config.stripe_peak_grey_at_1m = 0.0;  // ambient and noise only
  const auto world = std::make_shared<const World>(loadWorld("worlds/office.yaml"));
  TrinocularSimulator sim(world, config, HeadKinematics::defaults(), 5);
  cv::Mat left, right;
  sim.render(world->start, 0.4, 0.1, &left, &right);
  const double low = config.ambient_min_grey - 4.0 * config.read_noise_grey;
  const double high = config.ambient_max_grey + 4.0 * config.read_noise_grey;
  const Eigen::Isometry3d T_world_left = sim.T_world_left(world->start, 0.4, 0.1);
  const CameraIntrinsics& K = sim.stereoCalibration().left;
  int hits = 0, misses = 0, outside = 0;
  double sum = 0.0, sum_sq = 0.0;
  for (int v = 0; v < left.rows; ++v)
  {
    for (int u = 0; u < left.cols; ++u)
    {
      const Eigen::Vector3d ray((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1.0);
      const bool hit = sim.raycaster().cast(T_world_left.translation(), T_world_left.linear() * ray.normalized(),
                                            config.max_render_distance_m, nullptr);
      const int value = left.at<std::uint8_t>(v, u);
      if (hit)
      {
        ++hits;
        sum += value;
        sum_sq += value * value;
        outside += value < low || value > high;
      }
      else
      {
        ++misses;
        outside += value > 4.0 * config.read_noise_grey;
      }
    }
  }
  ASSERT_GT(hits, 100000);
  ASSERT_GT(misses, 1000);
  // Gaussian noise passes 4 sigma for 6e-5 of the pixels.
  EXPECT_LT(outside, 50);
  const double mean = sum / hits, sd = std::sqrt(sum_sq / hits - mean * mean);
  EXPECT_GT(mean, config.ambient_min_grey + 5.0);
  EXPECT_LT(mean, config.ambient_max_grey - 5.0);
  EXPECT_GT(sd, 3.0);  // textured, not flat
}

TEST(TrinocularSimulator, SeedDecidesTheNoise)
{
  const auto world = std::make_shared<const World>(loadWorld("worlds/simple_room.yaml"));
  const TrinocularSensorConfig config;
  TrinocularSimulator a(world, config, HeadKinematics::defaults(), 42);
  TrinocularSimulator b(world, config, HeadKinematics::defaults(), 42);
  TrinocularSimulator c(world, config, HeadKinematics::defaults(), 43);
  cv::Mat la, ra, lb, rb, lc, rc;
  a.render(world->start, 0.0, 0.0, &la, &ra);
  b.render(world->start, 0.0, 0.0, &lb, &rb);
  c.render(world->start, 0.0, 0.0, &lc, &rc);
  EXPECT_EQ(cv::norm(la, lb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ra, rb, cv::NORM_INF), 0.0);
  // Another seed changes the noise, not the scene: small differences almost everywhere.
  cv::Mat diff;
  cv::absdiff(la, lc, diff);
  EXPECT_GT(cv::countNonZero(diff), la.total() / 2);
  EXPECT_LT(cv::mean(diff)[0], 6.0);
  // The next frame of the same simulator draws new noise.
  cv::Mat la2, ra2;
  a.render(world->start, 0.0, 0.0, &la2, &ra2);
  EXPECT_GT(cv::norm(la, la2, cv::NORM_INF), 0.0);
}

TEST(TrinocularSimulator, InvalidConfigurationThrows)
{
  const auto world = wallWorld(2.0);
  struct Case
  {
    std::string what;
    void (*spoil)(TrinocularSensorConfig*, HeadKinematics*);
  };
  const std::vector<Case> table = {
    { "zero width", [](TrinocularSensorConfig* c, HeadKinematics*) { c->width_px = 0; } },
    { "negative height", [](TrinocularSensorConfig* c, HeadKinematics*) { c->height_px = -5; } },
    { "zero fov", [](TrinocularSensorConfig* c, HeadKinematics*) { c->hfov_rad = 0.0; } },
    { "fov of pi", [](TrinocularSensorConfig* c, HeadKinematics*) { c->hfov_rad = M_PI; } },
    { "projector fov NaN", [](TrinocularSensorConfig* c, HeadKinematics*) { c->projector_hfov_rad = NAN; } },
    { "no stripes", [](TrinocularSensorConfig* c, HeadKinematics*) { c->stripe_count = 0; } },
    { "negative noise", [](TrinocularSensorConfig* c, HeadKinematics*) { c->read_noise_grey = -1.0; } },
    { "zero stripe width", [](TrinocularSensorConfig* c, HeadKinematics*) { c->stripe_sigma_px = 0.0; } },
    { "ambient min above max", [](TrinocularSensorConfig* c, HeadKinematics*) { c->ambient_min_grey = 70.0; } },
    { "zero texture cell", [](TrinocularSensorConfig* c, HeadKinematics*) { c->texture_cell_m = 0.0; } },
    { "zero render distance", [](TrinocularSensorConfig* c, HeadKinematics*) { c->max_render_distance_m = 0.0; } },
    { "infinite distortion", [](TrinocularSensorConfig* c, HeadKinematics*) { c->distortion[0] = INFINITY; } },
    { "distortion folding the image", [](TrinocularSensorConfig* c, HeadKinematics*) { c->distortion[0] = -3.0; } },
    { "cameras not parallel",
      [](TrinocularSensorConfig*, HeadKinematics* h) {
        h->T_tilt_right.rotate(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()));
      } },
    { "right camera left of the left one",
      [](TrinocularSensorConfig*, HeadKinematics* h) { std::swap(h->T_tilt_left, h->T_tilt_right); } },
    { "zero baseline", [](TrinocularSensorConfig*, HeadKinematics* h) { h->T_tilt_right = h->T_tilt_left; } },
    { "right camera above the left one",
      [](TrinocularSensorConfig*, HeadKinematics* h) { h->T_tilt_right.translation().z() += 0.01; } },
  };
  for (const Case& c : table)
  {
    TrinocularSensorConfig config;
    HeadKinematics head = HeadKinematics::defaults();
    c.spoil(&config, &head);
    EXPECT_THROW(TrinocularSimulator(world, config, head, 1), std::invalid_argument) << c.what;
  }
  EXPECT_THROW(TrinocularSimulator(nullptr, TrinocularSensorConfig(), HeadKinematics::defaults(), 1),
               std::invalid_argument);
  EXPECT_NO_THROW(TrinocularSimulator(world, TrinocularSensorConfig(), HeadKinematics::defaults(), 1));
}

}  // namespace
}  // namespace trinocular_nbv

namespace trinocular_nbv
{

TEST(TrinocularSimulator, GroundTruthDepthIsTheWallDistance)
{
  const auto world = wallWorld(2.0);
  TrinocularSimulator simulator(world, exactConfig(), HeadKinematics::defaults(), 1);
  cv::Mat left, right, depth;
  simulator.render(world->start, 0.0, 0.0, &left, &right, &depth);
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(depth.size(), left.size());
  // The optical centre sits 0.07 m ahead of base_link and looks along +x at the face x = 2.0.
  const double expected_m = 2.0 - simulator.T_world_left(world->start, 0.0, 0.0).translation().x();
  for (const cv::Point pixel : {cv::Point(0, 0), cv::Point(320, 240), cv::Point(639, 479), cv::Point(10, 400)})
    EXPECT_NEAR(depth.at<float>(pixel), expected_m, 1e-5) << pixel;

  // Pixels that see nothing (no wall in that direction) hold NaN.
  const auto empty = std::make_shared<const World>(parseWorld("format: 1\nstart: [0, 0, 0]\n"));
  TrinocularSimulator open_space(empty, exactConfig(), HeadKinematics::defaults(), 1);
  open_space.render(empty->start, 0.0, -0.5, &left, &right, &depth);
  EXPECT_TRUE(std::isnan(depth.at<float>(0, 320)));
}

}  // namespace trinocular_nbv
