#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "trinocular_nbv/core/sensor_model.h"
#include "trinocular_nbv/core/world.h"
#include "trinocular_nbv/core/world_raycaster.h"

namespace trinocular_nbv
{

/**
 * @brief Kinematics of the sensor head, as in urdf/trinocular_robot.urdf (the nodelet reads them from
 * robot_description; the defaults equal that file).
 *
 * T_a_b is the pose of frame b in frame a. Pan turns about the z axis of the pan frame, tilt about the
 * y axis of the tilt frame (positive tilt looks down, REP 103). Optical frames are x right, y down,
 * z forward. The cameras must share one orientation (the simulated pair is rectified by construction).
 */
struct HeadKinematics
{
  Eigen::Isometry3d T_base_pan;         ///< pan joint origin in base_link (pan = 0)
  Eigen::Isometry3d T_pan_tilt;         ///< tilt joint origin in the pan link (tilt = 0)
  Eigen::Isometry3d T_tilt_left;        ///< left camera optical frame in the tilt link
  Eigen::Isometry3d T_tilt_right;       ///< right camera optical frame in the tilt link
  Eigen::Isometry3d T_tilt_projector;   ///< projector optical frame in the tilt link

  /// @brief The geometry of urdf/trinocular_robot.urdf.
  static HeadKinematics defaults();
  /// @brief Pose of the tilt link in base_link for the given joints.
  Eigen::Isometry3d T_base_tilt(double pan_rad, double tilt_rad) const;
};

/// @brief Image formation and noise of the simulated sensor; see config/simulator.yaml for each key.
struct TrinocularSensorConfig
{
  int width_px = 640;                       ///< camera image width [px]
  int height_px = 480;                      ///< camera image height [px]
  double hfov_rad = 50.0 * M_PI / 180.0;    ///< camera horizontal field of view [rad]
  std::array<double, 5> distortion{};       ///< optional plumb_bob lens distortion of both cameras
  int stripe_count = 31;                    ///< number of projected stripes
  double projector_hfov_rad = 50.0 * M_PI / 180.0;  ///< field spanned by the stripes [rad]
  double max_render_distance_m = 12.0;      ///< rays longer than this see nothing [m]

  double read_noise_grey = 2.0;             ///< Gaussian read noise sigma [grey levels]
  double stripe_peak_grey_at_1m = 220.0;    ///< stripe peak at 1 m, normal incidence [grey levels]
  double stripe_sigma_px = 1.0;             ///< stripe cross-profile sigma in focus [px]
  double focus_distance_m = 1.2;            ///< distance in focus [m]
  double defocus_px_per_diopter = 0.6;      ///< blur sigma added per diopter of defocus [px m]
  double ambient_min_grey = 20.0;           ///< darkest ambient texture [grey levels]
  double ambient_max_grey = 60.0;           ///< brightest ambient texture [grey levels]
  double texture_cell_m = 0.04;             ///< size of the ambient texture's cells [m]
  double speckle_fraction = 0.10;           ///< multiplicative speckle of the laser light, sigma
};

/**
 * @brief Renders the two mono8 camera images of the active trinocular sensor in a world.
 *
 * Each pixel's ray is cast into the extruded world; the hit is shaded with a procedural ambient
 * texture and lit by every stripe plane that reaches it unshadowed from the projector, with a
 * Gaussian cross-profile in the image, 1/Z^2 fall-off, cosine of incidence, speckle and read noise.
 * Thread-compatible: render() uses the object's random generator.
 */
class TrinocularSimulator
{
public:
  /**
   * @param[in] world the world to render (shared, immutable)
   * @param[in] config image formation and noise
   * @param[in] head head kinematics
   * @param[in] seed random seed of the noise
   * @throws std::invalid_argument on impossible configurations (non-parallel cameras, zero baseline, ...)
   */
  TrinocularSimulator(std::shared_ptr<const World> world, const TrinocularSensorConfig& config,
                      const HeadKinematics& head, std::uint64_t seed);
  ~TrinocularSimulator();

  /// @brief Calibration the simulated pair satisfies exactly (R = I; D = the configured distortion).
  const StereoCalibration& stereoCalibration() const;
  /// @brief Calibration of the simulated projector.
  const ProjectorCalibration& projectorCalibration() const;

  /// @brief Poses of the optical frames in the world for a base pose and head joints.
  Eigen::Isometry3d T_world_left(const Pose2D& base_world, double pan_rad, double tilt_rad) const;
  Eigen::Isometry3d T_world_right(const Pose2D& base_world, double pan_rad, double tilt_rad) const;
  Eigen::Isometry3d T_world_projector(const Pose2D& base_world, double pan_rad, double tilt_rad) const;

  /**
   * @brief Renders both cameras; a Mat already of the right size and type is written in place.
   * @param[out] left, right mono8 images of the configured size
   * @param[out] left_depth_m optional ground truth: the left camera's depth (optical z) per pixel,
   *             CV_32FC1 [m], NaN where the ray meets nothing
   */
  void render(const Pose2D& base_world, double pan_rad, double tilt_rad, cv::Mat* left, cv::Mat* right,
              cv::Mat* left_depth_m = nullptr);

  const World& world() const;
  const WorldRaycaster& raycaster() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trinocular_nbv
