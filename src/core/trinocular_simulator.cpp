#include "trinocular_nbv/core/trinocular_simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>

namespace trinocular_nbv
{
namespace
{

// Rotation of an optical frame (z forward, x right, y down) in its link (x forward): URDF rpy(-pi/2, 0, -pi/2).
Eigen::Matrix3d opticalRotation()
{
  return (Eigen::AngleAxisd(-M_PI / 2.0, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-M_PI / 2.0, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Isometry3d opticalFrameAt(double x_m, double y_m, double z_m)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x_m, y_m, z_m);
  T.linear() = opticalRotation();
  return T;
}

bool isRigid(const Eigen::Isometry3d& T)
{
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         R.determinant() > 0.0;
}

void require(bool condition, const std::string& what)
{
  if (!condition)
  {
    throw std::invalid_argument("TrinocularSimulator: " + what);
  }
}

void validateConfig(const TrinocularSensorConfig& c)
{
  require(c.width_px >= 2 && c.height_px >= 2 && c.width_px <= 16384 && c.height_px <= 16384,
          "image size must be between 2 and 16384 px");
  require(std::isfinite(c.hfov_rad) && c.hfov_rad > 0.0 && c.hfov_rad < M_PI, "hfov_rad must lie in (0, pi)");
  require(std::isfinite(c.projector_hfov_rad) && c.projector_hfov_rad > 0.0 && c.projector_hfov_rad < M_PI,
          "projector_hfov_rad must lie in (0, pi)");
  require(c.stripe_count >= 1 && c.stripe_count <= c.width_px, "stripe_count must lie in [1, width_px]");
  for (double d : c.distortion)
  {
    require(std::isfinite(d), "distortion coefficients must be finite");
  }
  auto finite_at_least = [](double value, double min) { return std::isfinite(value) && value >= min; };
  require(finite_at_least(c.max_render_distance_m, 0.0) && c.max_render_distance_m > 0.0,
          "max_render_distance_m must be positive");
  require(finite_at_least(c.read_noise_grey, 0.0), "read_noise_grey must be non-negative");
  require(finite_at_least(c.stripe_peak_grey_at_1m, 0.0), "stripe_peak_grey_at_1m must be non-negative");
  require(finite_at_least(c.stripe_sigma_px, 0.0) && c.stripe_sigma_px > 0.0, "stripe_sigma_px must be positive");
  require(finite_at_least(c.focus_distance_m, 0.0) && c.focus_distance_m > 0.0, "focus_distance_m must be positive");
  require(finite_at_least(c.defocus_px_per_diopter, 0.0), "defocus_px_per_diopter must be non-negative");
  require(finite_at_least(c.ambient_min_grey, 0.0) && finite_at_least(c.ambient_max_grey, c.ambient_min_grey) &&
              c.ambient_max_grey <= 255.0,
          "ambient grey levels must satisfy 0 <= ambient_min_grey <= ambient_max_grey <= 255");
  require(finite_at_least(c.texture_cell_m, 0.0) && c.texture_cell_m > 0.0, "texture_cell_m must be positive");
  require(finite_at_least(c.speckle_fraction, 0.0), "speckle_fraction must be non-negative");
}

// Smooth 3D value noise in [0, 1]: hashed lattice values, trilinear with C1 fade weights.
double valueNoise(const Eigen::Vector3d& p_cells)
{
  auto lattice = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ULL ^
                      static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4FULL ^
                      static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ULL;
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDULL;
    h ^= h >> 33;
    h *= 0xC4CEB9FE1A85EC53ULL;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
  };
  const Eigen::Vector3d floor = p_cells.array().floor();
  const Eigen::Vector3d f = p_cells - floor;
  const Eigen::Vector3d w = f.array() * f.array() * (3.0 - 2.0 * f.array());
  const auto x = static_cast<std::int64_t>(floor.x()), y = static_cast<std::int64_t>(floor.y()),
             z = static_cast<std::int64_t>(floor.z());
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double x00 = lerp(lattice(x, y, z), lattice(x + 1, y, z), w.x());
  const double x10 = lerp(lattice(x, y + 1, z), lattice(x + 1, y + 1, z), w.x());
  const double x01 = lerp(lattice(x, y, z + 1), lattice(x + 1, y, z + 1), w.x());
  const double x11 = lerp(lattice(x, y + 1, z + 1), lattice(x + 1, y + 1, z + 1), w.x());
  return lerp(lerp(x00, x10, w.y()), lerp(x01, x11, w.y()), w.z());
}

// Plumb-bob distortion of normalized coordinates and its Jacobian d(distorted)/d(undistorted).
Eigen::Vector2d distort(const std::array<double, 5>& D, const Eigen::Vector2d& p, Eigen::Matrix2d* J)
{
  const double k1 = D[0], k2 = D[1], p1 = D[2], p2 = D[3], k3 = D[4];
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
  const Eigen::Vector2d d(x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y);
  if (J != nullptr)
  {
    (*J)(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J)(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J)(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  return d;
}

}  // namespace

HeadKinematics HeadKinematics::defaults()
{
  HeadKinematics head;
  head.T_base_pan = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.80));
  head.T_pan_tilt = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.06));
  head.T_tilt_left = opticalFrameAt(0.07, 0.06, 0.04);
  head.T_tilt_right = opticalFrameAt(0.07, -0.06, 0.04);
  head.T_tilt_projector = opticalFrameAt(0.07, 0.024, 0.04);
  return head;
}

Eigen::Isometry3d HeadKinematics::T_base_tilt(double pan_rad, double tilt_rad) const
{
  return T_base_pan * Eigen::AngleAxisd(pan_rad, Eigen::Vector3d::UnitZ()) * T_pan_tilt *
         Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY());
}

struct TrinocularSimulator::Impl
{
  // Undistorted normalized coordinates of a pixel's ray and their derivative along the image row.
  struct PixelRay
  {
    double x, y;
    double dx_du, dy_du;
  };

  Impl(std::shared_ptr<const World> w, const TrinocularSensorConfig& c, const HeadKinematics& h, std::uint64_t seed)
    : world(std::move(w)), config(c), head(h), raycaster(*world), rng(seed)
  {
  }

  void buildCalibration();
  void buildRays();
  Eigen::Isometry3d T_world_tilt(const Pose2D& base, double pan_rad, double tilt_rad) const;
  void renderCamera(const Eigen::Isometry3d& T_world_camera, const Eigen::Isometry3d& T_world_projector,
                    const WorldRaycaster::Fan& projector_rays, cv::Mat* image, cv::Mat* depth);

  std::shared_ptr<const World> world;
  TrinocularSensorConfig config;
  HeadKinematics head;
  WorldRaycaster raycaster;
  StereoCalibration stereo;
  ProjectorCalibration projector;
  double projector_fx_px = 0.0, projector_cx_px = 0.0, projector_cy_px = 0.0;
  std::vector<PixelRay> rays;  // row-major, width x height
  std::mt19937_64 rng;
  cv::Mat read_noise, speckle_noise;  // N(0, 1) per pixel, drawn afresh for every image
};

void TrinocularSimulator::Impl::buildCalibration()
{
  CameraIntrinsics camera;
  camera.width_px = config.width_px;
  camera.height_px = config.height_px;
  camera.fx_px = camera.fy_px = 0.5 * config.width_px / std::tan(0.5 * config.hfov_rad);
  camera.cx_px = 0.5 * (config.width_px - 1);
  camera.cy_px = 0.5 * (config.height_px - 1);
  camera.distortion = config.distortion;

  const Eigen::Isometry3d T_left_right = head.T_tilt_left.inverse() * head.T_tilt_right;
  const double baseline_m = T_left_right.translation().x();
  stereo.left = stereo.right = camera;
  stereo.P_left.leftCols<3>() = camera.K();
  stereo.P_right.leftCols<3>() = camera.K();
  stereo.P_right(0, 3) = -camera.fx_px * baseline_m;

  projector_fx_px = 0.5 * config.width_px / std::tan(0.5 * config.projector_hfov_rad);
  projector_cx_px = camera.cx_px;
  projector_cy_px = camera.cy_px;
  Eigen::Matrix3d K_p;
  K_p << projector_fx_px, 0.0, projector_cx_px, 0.0, projector_fx_px, projector_cy_px, 0.0, 0.0, 1.0;
  const Eigen::Isometry3d T_projector_left = head.T_tilt_projector.inverse() * head.T_tilt_left;
  projector.width_px = config.width_px;
  projector.height_px = config.height_px;
  projector.P = K_p * T_projector_left.matrix().topRows<3>();
  projector.stripe_columns_px.clear();
  const double step_rad = config.projector_hfov_rad / config.stripe_count;
  for (int k = 0; k < config.stripe_count; ++k)
  {
    const double theta = -0.5 * config.projector_hfov_rad + (k + 0.5) * step_rad;
    projector.stripe_columns_px.push_back(projector_cx_px + projector_fx_px * std::tan(theta));
  }
}

void TrinocularSimulator::Impl::buildRays()
{
  const CameraIntrinsics& camera = stereo.left;
  const int w = camera.width_px, h = camera.height_px;
  rays.assign(static_cast<std::size_t>(w) * h, PixelRay{});
  if (!camera.isDistorted())
  {
    for (int v = 0; v < h; ++v)
    {
      for (int u = 0; u < w; ++u)
      {
        rays[v * w + u] = PixelRay{ (u - camera.cx_px) / camera.fx_px, (v - camera.cy_px) / camera.fy_px,
                                    1.0 / camera.fx_px, 0.0 };
      }
    }
    return;
  }

  std::vector<cv::Point2d> pixels, undistorted;
  pixels.reserve(rays.size());
  for (int v = 0; v < h; ++v)
  {
    for (int u = 0; u < w; ++u)
    {
      pixels.emplace_back(u, v);
    }
  }
  cv::Mat K_cv(3, 3, CV_64F), D_cv(1, 5, CV_64F);
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      K_cv.at<double>(r, c) = camera.K()(r, c);
    }
  }
  for (int i = 0; i < 5; ++i)
  {
    D_cv.at<double>(0, i) = camera.distortion[i];
  }
  cv::undistortPoints(pixels, undistorted, K_cv, D_cv, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));

  // OpenCV's fixed-point iteration stops short of machine precision; Newton steps on the forward model
  // finish the job, and the residual tells whether the distortion is invertible over the image at all.
  for (std::size_t i = 0; i < rays.size(); ++i)
  {
    const Eigen::Vector2d target((pixels[i].x - camera.cx_px) / camera.fx_px,
                                 (pixels[i].y - camera.cy_px) / camera.fy_px);
    Eigen::Vector2d p(undistorted[i].x, undistorted[i].y);
    Eigen::Matrix2d J;
    for (int iteration = 0; iteration < 4; ++iteration)
    {
      const Eigen::Vector2d error = distort(camera.distortion, p, &J) - target;
      p -= J.inverse() * error;
    }
    const Eigen::Vector2d residual = distort(camera.distortion, p, &J) - target;
    require(p.allFinite() && residual.norm() * camera.fx_px < 1e-6 && J.determinant() > 0.0,
            "the lens distortion cannot be inverted over the whole image");
    // d(undistorted)/du = J^-1 * d(distorted normalized)/du, and d(distorted normalized)/du = (1/fx, 0).
    const Eigen::Vector2d d_du = J.inverse() * Eigen::Vector2d(1.0 / camera.fx_px, 0.0);
    rays[i] = PixelRay{ p.x(), p.y(), d_du.x(), d_du.y() };
  }
}

Eigen::Isometry3d TrinocularSimulator::Impl::T_world_tilt(const Pose2D& base, double pan_rad, double tilt_rad) const
{
  const Eigen::Isometry3d T_world_base =
      Eigen::Translation3d(base.x_m, base.y_m, 0.0) * Eigen::AngleAxisd(base.yaw_rad, Eigen::Vector3d::UnitZ());
  return T_world_base * head.T_base_tilt(pan_rad, tilt_rad);
}

void TrinocularSimulator::Impl::renderCamera(const Eigen::Isometry3d& T_world_camera,
                                             const Eigen::Isometry3d& T_world_projector,
                                             const WorldRaycaster::Fan& projector_rays, cv::Mat* image,
                                             cv::Mat* depth)
{
  const int w = config.width_px, h = config.height_px;
  image->create(h, w, CV_8UC1);
  if (depth)
    depth->create(h, w, CV_32FC1);
  // OpenCV's ziggurat draws the per-pixel normals several times faster than std::normal_distribution;
  // seeding it from the engine keeps the images a function of the seed.
  cv::RNG noise_rng(rng());
  read_noise.create(h, w, CV_32F);
  speckle_noise.create(h, w, CV_32F);
  noise_rng.fill(read_noise, cv::RNG::NORMAL, 0.0, 1.0);
  noise_rng.fill(speckle_noise, cv::RNG::NORMAL, 0.0, 1.0);

  const Eigen::Matrix3d R_wc = T_world_camera.linear();
  const Eigen::Vector3d o = T_world_camera.translation();
  const WorldRaycaster::Fan camera_rays(raycaster, o);
  const Eigen::Isometry3d T_projector_world = T_world_projector.inverse();
  const Eigen::Matrix3d R_pw = T_projector_world.linear();
  const Eigen::Vector3d t_pw = T_projector_world.translation();
  const Eigen::Vector3d projector_centre = T_world_projector.translation();
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, 0.2, 0.93).normalized();

  const double ambient_span = config.ambient_max_grey - config.ambient_min_grey;
  const double inv_texture_cell = 1.0 / config.texture_cell_m;
  const double inv_focus = 1.0 / config.focus_distance_m;
  const double sigma0_sq = config.stripe_sigma_px * config.stripe_sigma_px;
  const std::vector<double>& stripe_u = projector.stripe_columns_px;
  const double v_p_min = -0.5, v_p_max = projector.height_px - 0.5;

  for (int v = 0; v < h; ++v)
  {
    std::uint8_t* row = image->ptr<std::uint8_t>(v);
    const float* read_noise_row = read_noise.ptr<float>(v);
    const float* speckle_row = speckle_noise.ptr<float>(v);
    float* depth_row = depth ? depth->ptr<float>(v) : nullptr;
    for (int u = 0; u < w; ++u)
    {
      const PixelRay& ray = rays[v * w + u];
      const Eigen::Vector3d r_camera(ray.x, ray.y, 1.0);
      const double r_norm = r_camera.norm();
      const Eigen::Vector3d r_world = R_wc * r_camera;
      double value = 0.0;
      RayHit hit;
      const bool seen = camera_rays.cast(r_world / r_norm, config.max_render_distance_m, &hit);
      if (depth_row)
        depth_row[u] = seen ? static_cast<float>(hit.distance_m / r_norm) : std::numeric_limits<float>::quiet_NaN();
      if (seen)
      {
        const Eigen::Vector3d& P = hit.point;
        const Eigen::Vector3d& n = hit.normal;
        value = config.ambient_min_grey +
                ambient_span * (0.6 * valueNoise(P * inv_texture_cell) + 0.4 * std::abs(n.dot(light)));

        const Eigen::Vector3d P_p = R_pw * P + t_pw;
        const double v_p = P_p.z() > 0.0 ? projector_fx_px * P_p.y() / P_p.z() + projector_cy_px : v_p_min - 1.0;
        const double n_dot_r = n.dot(r_world);
        // The stripes are lines of the projector's virtual image, so they end at its top and bottom.
        if (v_p >= v_p_min && v_p <= v_p_max && n_dot_r != 0.0)
        {
          const double u_p = projector_fx_px * P_p.x() / P_p.z() + projector_cx_px;
          // g = du_p / du on the tangent plane at P: X(u) = o + t(u) r(u) with n.(X - P) = 0.
          const double t_plane = n.dot(P - o) / n_dot_r;
          const Eigen::Vector3d dr_world = R_wc * Eigen::Vector3d(ray.dx_du, ray.dy_du, 0.0);
          const Eigen::Vector3d dX = t_plane * (dr_world - r_world * (n.dot(dr_world) / n_dot_r));
          const Eigen::Vector3d dP_p = R_pw * dX;
          const double g = projector_fx_px * (dP_p.x() * P_p.z() - P_p.x() * dP_p.z()) / (P_p.z() * P_p.z());
          const double depth_m = hit.distance_m / r_norm;
          const double defocus_px = config.defocus_px_per_diopter * std::abs(1.0 / depth_m - inv_focus);
          const double sigma = std::sqrt(sigma0_sq + defocus_px * defocus_px);
          const double reach_p = 4.0 * sigma * std::abs(g);
          if (g != 0.0 && std::isfinite(reach_p))
          {
            const int k_lo = static_cast<int>(
                std::lower_bound(stripe_u.begin(), stripe_u.end(), u_p - reach_p) - stripe_u.begin());
            const int k_hi = static_cast<int>(
                std::upper_bound(stripe_u.begin(), stripe_u.end(), u_p + reach_p) - stripe_u.begin());
            double profile = 0.0;
            for (int k = k_lo; k < k_hi; ++k)
            {
              const double delta_cam = (u_p - stripe_u[k]) / g;
              if (std::abs(delta_cam) < 4.0 * sigma)
              {
                profile += std::exp(-delta_cam * delta_cam / (2.0 * sigma * sigma));
              }
            }
            if (profile > 0.0)
            {
              const Eigen::Vector3d to_projector = projector_centre - P;
              const double d_m = to_projector.norm();
              const double cos_incidence = n.dot(to_projector) / d_m;
              if (cos_incidence > 0.0 && projector_rays.isVisible(P))
              {
                const double speckle = std::max(0.0, 1.0 + config.speckle_fraction * speckle_row[u]);
                value += config.stripe_peak_grey_at_1m / (d_m * d_m) * cos_incidence * profile * speckle;
              }
            }
          }
        }
      }
      value += config.read_noise_grey * read_noise_row[u];
      row[u] = cv::saturate_cast<std::uint8_t>(value);
    }
  }
}

TrinocularSimulator::TrinocularSimulator(std::shared_ptr<const World> world, const TrinocularSensorConfig& config,
                                         const HeadKinematics& head, std::uint64_t seed)
{
  require(world != nullptr, "world must not be null");
  validateConfig(config);
  require(isRigid(head.T_base_pan) && isRigid(head.T_pan_tilt) && isRigid(head.T_tilt_left) &&
              isRigid(head.T_tilt_right) && isRigid(head.T_tilt_projector),
          "head transforms must be rigid");
  const Eigen::Isometry3d T_left_right = head.T_tilt_left.inverse() * head.T_tilt_right;
  require((T_left_right.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-6,
          "the cameras must be parallel (same orientation)");
  const Eigen::Vector3d offset = T_left_right.translation();
  require(offset.x() > 0.0 && std::abs(offset.y()) < 1e-6 && std::abs(offset.z()) < 1e-6,
          "the right camera must lie on the positive x axis of the left optical frame");

  impl_ = std::make_unique<Impl>(std::move(world), config, head, seed);
  impl_->buildCalibration();
  impl_->buildRays();
}

TrinocularSimulator::~TrinocularSimulator() = default;

const StereoCalibration& TrinocularSimulator::stereoCalibration() const
{
  return impl_->stereo;
}

const ProjectorCalibration& TrinocularSimulator::projectorCalibration() const
{
  return impl_->projector;
}

Eigen::Isometry3d TrinocularSimulator::T_world_left(const Pose2D& base_world, double pan_rad, double tilt_rad) const
{
  return impl_->T_world_tilt(base_world, pan_rad, tilt_rad) * impl_->head.T_tilt_left;
}

Eigen::Isometry3d TrinocularSimulator::T_world_right(const Pose2D& base_world, double pan_rad, double tilt_rad) const
{
  return impl_->T_world_tilt(base_world, pan_rad, tilt_rad) * impl_->head.T_tilt_right;
}

Eigen::Isometry3d TrinocularSimulator::T_world_projector(const Pose2D& base_world, double pan_rad,
                                                         double tilt_rad) const
{
  return impl_->T_world_tilt(base_world, pan_rad, tilt_rad) * impl_->head.T_tilt_projector;
}

void TrinocularSimulator::render(const Pose2D& base_world, double pan_rad, double tilt_rad, cv::Mat* left,
                                 cv::Mat* right, cv::Mat* left_depth_m)
{
  const Eigen::Isometry3d T_world_projector_frame = T_world_projector(base_world, pan_rad, tilt_rad);
  const WorldRaycaster::Fan projector_rays(impl_->raycaster, T_world_projector_frame.translation());
  impl_->renderCamera(T_world_left(base_world, pan_rad, tilt_rad), T_world_projector_frame, projector_rays, left,
                      left_depth_m);
  impl_->renderCamera(T_world_right(base_world, pan_rad, tilt_rad), T_world_projector_frame, projector_rays, right,
                      nullptr);
}

const World& TrinocularSimulator::world() const
{
  return *impl_->world;
}

const WorldRaycaster& TrinocularSimulator::raycaster() const
{
  return impl_->raycaster;
}

}  // namespace trinocular_nbv
