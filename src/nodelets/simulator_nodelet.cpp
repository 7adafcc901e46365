// Simulator nodelet: a differential-drive robot in a world file with a pan-tilt head and the active trinocular
// sensor. It owns the simulated time when asked to (~publish_clock), so runs can go faster than real time.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Pose2D.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2_ros/transform_broadcaster.h>

#include "trinocular_nbv/ProjectorInfo.h"
#include "trinocular_nbv/core/diff_drive_base.h"
#include "trinocular_nbv/core/pan_tilt_head.h"
#include "trinocular_nbv/core/trinocular_simulator.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/input_health.h"

namespace trinocular_nbv
{
namespace
{
geometry_msgs::Quaternion yawToMsg(double yaw_rad)
{
  tf2::Quaternion q;
  q.setRPY(0.0, 0.0, yaw_rad);
  geometry_msgs::Quaternion msg;
  msg.x = q.x();
  msg.y = q.y();
  msg.z = q.z();
  msg.w = q.w();
  return msg;
}

// Variance of the components a planar base cannot move in (z, roll, pitch): known, yet not 0 so that the
// matrices stay positive definite.
constexpr double kPlanarVariance = 1e-9;
}  // namespace

class SimulatorNodelet : public nodelet::Nodelet
{
public:
  ~SimulatorNodelet() override
  {
    running_ = false;
    if (loop_.joinable())
      loop_.join();
  }

private:
  // State of one step, copied out of the lock for publishing.
  struct Snapshot
  {
    Pose2D true_pose, odom_pose;
    double v_m_s = 0.0, w_rad_s = 0.0;
    Eigen::Matrix3d odom_covariance = Eigen::Matrix3d::Zero();
    bool in_contact = false;
    std::string contact_reason;
    double pan = 0.0, tilt = 0.0, pan_velocity = 0.0, tilt_velocity = 0.0;
  };

  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      std::string world_file;
      if (!pnh.getParam("world_file", world_file))
        throw std::invalid_argument("~world_file is required (a world file of format 1, see worlds/README.md)");
      auto world = std::make_shared<const World>(loadWorld(world_file));
      std::string urdf;
      if (!nh.getParam("robot_description", urdf))
        throw std::invalid_argument("robot_description is not set (load urdf/trinocular_robot.urdf)");
      JointLimits pan_limits, tilt_limits;
      headLimitsFromUrdf(urdf, &pan_limits, &tilt_limits);
      const TrinocularSensorConfig sensor_config = loadTrinocularSensorConfig(pnh);
      const DiffDriveBaseConfig base_config = loadDiffDriveBaseConfig(pnh);
      int seed = 1;
      pnh.param("seed", seed, seed);
      pnh.param("frame_rate_hz", frame_rate_hz_, frame_rate_hz_);
      pnh.param("physics_rate_hz", physics_rate_hz_, physics_rate_hz_);
      pnh.param("publish_clock", publish_clock_, publish_clock_);
      pnh.param("real_time_factor", real_time_factor_, real_time_factor_);
      pnh.param("odom_frame", odom_frame_, odom_frame_);
      pnh.param("base_frame", base_frame_, base_frame_);
      pnh.param("map_frame", map_frame_, map_frame_);
      pnh.param("publish_initial_pose", publish_initial_pose_, publish_initial_pose_);
      pnh.param("initial_pose_sigma_m", initial_pose_sigma_m_, initial_pose_sigma_m_);
      pnh.param("initial_pose_sigma_rad", initial_pose_sigma_rad_, initial_pose_sigma_rad_);
      if (!(frame_rate_hz_ > 0.0 && frame_rate_hz_ <= 1000.0))
        throw std::invalid_argument("~frame_rate_hz must be within (0, 1000]");
      if (!(physics_rate_hz_ >= frame_rate_hz_ && physics_rate_hz_ <= 1000.0))
        throw std::invalid_argument("~physics_rate_hz must be within [frame_rate_hz, 1000]");
      if (!(real_time_factor_ >= 0.0 && std::isfinite(real_time_factor_)))
        throw std::invalid_argument("~real_time_factor must be >= 0 (0: as fast as possible)");
      if (publish_clock_ && !ros::Time::isSimTime())
        throw std::invalid_argument("~publish_clock needs /use_sim_time set to true");
      for (const std::string* frame : { &odom_frame_, &base_frame_, &map_frame_ })
        if (frame->empty() || (*frame)[0] == '/')
          throw std::invalid_argument("~odom_frame, ~base_frame and ~map_frame must be frame ids without a leading '/'");
      if (!(std::isfinite(initial_pose_sigma_m_) && initial_pose_sigma_m_ > 0.0))
        throw std::invalid_argument("~initial_pose_sigma_m must be positive");
      if (!(std::isfinite(initial_pose_sigma_rad_) && initial_pose_sigma_rad_ > 0.0))
        throw std::invalid_argument("~initial_pose_sigma_rad must be positive");

      simulator_ = std::make_unique<TrinocularSimulator>(world, sensor_config, headKinematicsFromUrdf(urdf),
                                                         static_cast<std::uint64_t>(seed));
      head_ = std::make_unique<PanTiltHead>(pan_limits, tilt_limits);
      base_ = std::make_unique<DiffDriveBase>(world, base_config, world->start);
      start_pose_ = world->start;
      NODELET_INFO("simulating '%s': physics %.1f Hz, frames %.1f Hz, %dx%d, %d stripes, seed %d%s; base: "
                   "%.2f m/s, %.2f rad/s, radius %.2f m, odometry scale error %.3f, odom seed %d",
                   world_file.c_str(), physics_rate_hz_, frame_rate_hz_, sensor_config.width_px,
                   sensor_config.height_px, sensor_config.stripe_count, seed, publish_clock_ ? ", driving /clock" : "",
                   base_config.max_linear_speed_m_s, base_config.max_angular_speed_rad_s, base_config.robot_radius_m,
                   base_config.odom_scale_error, static_cast<int>(base_config.seed));
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("simulator not started: %s", e.what());
      return;
    }

    toMsg(simulator_->stereoCalibration().left, simulator_->stereoCalibration().R_left,
          simulator_->stereoCalibration().P_left, &left_info_);
    toMsg(simulator_->stereoCalibration().right, simulator_->stereoCalibration().R_right,
          simulator_->stereoCalibration().P_right, &right_info_);
    left_info_.header.frame_id = "left_camera_optical_frame";
    right_info_.header.frame_id = "right_camera_optical_frame";

    start_time_ = publish_clock_ ? ros::Time(1.0) : ros::Time::now();
    sim_now_s_ = start_time_.toSec();

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("simulated_robot");
    updater_->add("base", this, &SimulatorNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->update(); });

    pan_sub_ = nh.subscribe<std_msgs::Float64>("head/pan/command", 1,
                                               guard_->member("head/pan/command", &SimulatorNodelet::panCommand, this));
    tilt_sub_ = nh.subscribe<std_msgs::Float64>("head/tilt/command", 1,
                                                guard_->member("head/tilt/command",
                                                               &SimulatorNodelet::tiltCommand, this));
    cmd_vel_sub_ = nh.subscribe<geometry_msgs::Twist>("cmd_vel", 1,
                                                      guard_->member("cmd_vel", &SimulatorNodelet::cmdVel, this));
    set_pose_sub_ = pnh.subscribe<geometry_msgs::Pose2D>("set_pose", 1,
                                                         guard_->member("set_pose", &SimulatorNodelet::setPose, this));
    if (publish_clock_)
      clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 1);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 10);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    true_pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("sim/true_pose", 10);
    contact_pub_ = nh.advertise<std_msgs::Bool>("sim/contact", 1, true);
    if (publish_initial_pose_)
      initial_pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("initialpose", 1, true);
    left_image_pub_ = nh.advertise<sensor_msgs::Image>("trinocular/left/image_raw", 2);
    right_image_pub_ = nh.advertise<sensor_msgs::Image>("trinocular/right/image_raw", 2);
    left_info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("trinocular/left/camera_info", 2);
    right_info_pub_ = nh.advertise<sensor_msgs::CameraInfo>("trinocular/right/camera_info", 2);
    depth_pub_ = nh.advertise<sensor_msgs::Image>("trinocular/left/depth_true", 2);
    projector_pub_ = nh.advertise<ProjectorInfo>("trinocular/projector_info", 1, true);
    auto projector = boost::make_shared<ProjectorInfo>();
    toMsg(simulator_->projectorCalibration(), projector.get());
    projector->header.frame_id = "projector_optical_frame";
    projector->header.stamp = ros::Time::now();
    projector_pub_.publish(projector);
    auto contact = boost::make_shared<std_msgs::Bool>();
    contact->data = false;
    contact_pub_.publish(contact);

    running_ = true;
    loop_ = std::thread(&SimulatorNodelet::run, this);
  }

  void panCommand(const std_msgs::Float64::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!std::isfinite(msg->data) || !head_->commandPan(msg->data))
      NODELET_WARN_THROTTLE(1.0, "pan command %.3f rad clamped to [%.3f, %.3f]", msg->data, head_->panLimits().min_rad,
                            head_->panLimits().max_rad);
  }

  void tiltCommand(const std_msgs::Float64::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!std::isfinite(msg->data) || !head_->commandTilt(msg->data))
      NODELET_WARN_THROTTLE(1.0, "tilt command %.3f rad clamped to [%.3f, %.3f]", msg->data,
                            head_->tiltLimits().min_rad, head_->tiltLimits().max_rad);
  }

  // Velocity command: linear.x [m/s] and angular.z [rad/s]; DiffDriveBase clamps it and times it out.
  void cmdVel(const geometry_msgs::Twist::ConstPtr& msg)
  {
    const geometry_msgs::Vector3 &l = msg->linear, &a = msg->angular;
    if (!std::isfinite(l.x) || !std::isfinite(l.y) || !std::isfinite(l.z) || !std::isfinite(a.x) ||
        !std::isfinite(a.y) || !std::isfinite(a.z))
    {
      NODELET_ERROR_THROTTLE(1.0, "cmd_vel ignored: non-finite value in linear (%g, %g, %g) angular (%g, %g, %g)",
                             l.x, l.y, l.z, a.x, a.y, a.z);
      cmd_health_.drop("non-finite cmd_vel");
      return;
    }
    if (l.y != 0.0 || l.z != 0.0 || a.x != 0.0 || a.y != 0.0)
      NODELET_WARN_THROTTLE(5.0, "cmd_vel: a differential-drive base uses only linear.x and angular.z; "
                                 "linear.y %g, linear.z %g, angular.x %g, angular.y %g ignored",
                            l.y, l.z, a.x, a.y);
    bool within_limits = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      within_limits = base_->command(l.x, a.z, sim_now_s_);
    }
    if (!within_limits)
      NODELET_WARN_THROTTLE(5.0, "cmd_vel (%.3f m/s, %.3f rad/s) clamped to the limits (%.3f m/s, %.3f rad/s)", l.x,
                            a.z, base_->config().max_linear_speed_m_s, base_->config().max_angular_speed_rad_s);
    cmd_health_.accept();
  }

  // A kidnap, for tests and experiments: puts the robot at x, y [m], heading theta [rad] in the world frame.
  // The odometry does not see it (odom and the odom -> base_link tf stay), the base stops.
  void setPose(const geometry_msgs::Pose2D::ConstPtr& msg)
  {
    if (!std::isfinite(msg->x) || !std::isfinite(msg->y) || !std::isfinite(msg->theta))
    {
      NODELET_ERROR_THROTTLE(1.0, "~set_pose: non-finite pose ignored");
      return;
    }
    double clearance = 0.0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      base_->teleport(Pose2D{ msg->x, msg->y, msg->theta });
      clearance = base_->clearance();
    }
    if (clearance < 0.0)
      NODELET_WARN("~set_pose (%.3f, %.3f, %.3f): the footprint overlaps a solid by %.3f m; the base can only back "
                   "out of it",
                   msg->x, msg->y, msg->theta, -clearance);
  }

  // The simulation loop. Each step advances head and base by 1 / physics_rate_hz and publishes time, joints,
  // odometry and poses; a stereo pair is rendered whenever the simulated time reaches the next frame time.
  void run()
  {
    const double dt_s = 1.0 / physics_rate_hz_;
    const double frame_period_s = 1.0 / frame_rate_hz_;
    const ros::WallTime wall_start = ros::WallTime::now();
    ros::WallTime wall_due = wall_start;
    ros::Time sim_time = start_time_;
    std::uint64_t steps = 0;
    double next_frame_s = 0.0;  // simulated time since start_time_ of the next stereo pair
    bool last_contact = false;
    bool first_step = true;
    while (running_ && ros::ok())
    {
      // Simulated time is exact multiples of dt when driving /clock; otherwise the wall clock's elapsed time.
      double step_s = dt_s;
      if (publish_clock_)
      {
        ++steps;
        sim_time = start_time_ + ros::Duration(static_cast<double>(steps) * dt_s);
      }
      else
      {
        const ros::Time now = ros::Time::now();
        step_s = std::max(0.0, (now - sim_time).toSec());  // a clock stepping back holds the robot still
        sim_time = std::max(now, sim_time);
      }
      Snapshot state;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        head_->step(step_s);
        sim_now_s_ = sim_time.toSec();
        base_->step(step_s, sim_now_s_);
        state.true_pose = base_->truePose();
        state.odom_pose = base_->odomPose();
        state.v_m_s = base_->linearVelocity();
        state.w_rad_s = base_->angularVelocity();
        state.odom_covariance = base_->odometryCovariance();
        state.in_contact = base_->inContact();
        state.contact_reason = base_->contactReason();
        state.pan = head_->pan();
        state.tilt = head_->tilt();
        state.pan_velocity = head_->panVelocity();
        state.tilt_velocity = head_->tiltVelocity();
      }
      if (publish_clock_)
      {
        auto clock = boost::make_shared<rosgraph_msgs::Clock>();
        clock->clock = sim_time;
        clock_pub_.publish(clock);
      }
      publishState(sim_time, state);
      if (first_step && publish_initial_pose_)
        publishInitialPose(sim_time);
      first_step = false;
      if (state.in_contact != last_contact)
      {
        if (state.in_contact)
          NODELET_WARN_THROTTLE(1.0, "base stopped: %s", state.contact_reason.c_str());
        auto contact = boost::make_shared<std_msgs::Bool>();
        contact->data = state.in_contact;
        contact_pub_.publish(contact);
        last_contact = state.in_contact;
      }

      // 1 us of slack for the rounding of steps * dt against multiples of the frame period.
      const double elapsed_s = (sim_time - start_time_).toSec();
      const bool images_wanted = left_image_pub_.getNumSubscribers() > 0 || right_image_pub_.getNumSubscribers() > 0;
      if (elapsed_s + 1e-6 >= next_frame_s)
      {
        if (images_wanted)
          guard_->run("render", [&] { publishImages(sim_time, state); });  // the loop thread must not die
        // Frames missed while the loop lagged (wall clock) are skipped, not rendered in a burst.
        while (next_frame_s <= elapsed_s + 1e-6)
          next_frame_s += frame_period_s;
      }

      // Pace the loop: wall time follows simulated time at real_time_factor.
      if (publish_clock_ && real_time_factor_ > 0.0)
      {
        const ros::WallTime due(wall_start.toSec() + elapsed_s / real_time_factor_);
        const ros::WallDuration wait = due - ros::WallTime::now();
        if (wait > ros::WallDuration(0))
          wait.sleep();
      }
      else if (publish_clock_ && !images_wanted)
      {
        // real_time_factor 0 with nobody watching the images: a step costs almost nothing, so running flat out
        // would spin a core for an idle robot. A quarter step of sleep runs such a sim at about 4x real time,
        // fast enough for driving tests and cheap when idle.
        ros::WallDuration(0.25 * dt_s).sleep();
      }
      else if (!publish_clock_)
      {
        // Wall clock: one step per period; after a lag (a slow render) the schedule restarts from now.
        wall_due += ros::WallDuration(dt_s);
        const ros::WallTime now = ros::WallTime::now();
        if (wall_due < now)
          wall_due = now;
        else
          (wall_due - now).sleep();
      }
    }
  }

  void publishState(const ros::Time& stamp, const Snapshot& state)
  {
    auto joints = boost::make_shared<sensor_msgs::JointState>();
    joints->header.stamp = stamp;
    joints->name = { "pan_joint", "tilt_joint" };
    joints->position = { state.pan, state.tilt };
    joints->velocity = { state.pan_velocity, state.tilt_velocity };
    joint_pub_.publish(joints);

    auto true_pose = boost::make_shared<geometry_msgs::PoseStamped>();
    true_pose->header.stamp = stamp;
    true_pose->header.frame_id = map_frame_;
    true_pose->pose.position.x = state.true_pose.x_m;
    true_pose->pose.position.y = state.true_pose.y_m;
    true_pose->pose.orientation = yawToMsg(state.true_pose.yaw_rad);
    true_pose_pub_.publish(true_pose);

    auto odom = boost::make_shared<nav_msgs::Odometry>();
    odom->header.stamp = stamp;
    odom->header.frame_id = odom_frame_;
    odom->child_frame_id = base_frame_;
    odom->pose.pose.position.x = state.odom_pose.x_m;
    odom->pose.pose.position.y = state.odom_pose.y_m;
    odom->pose.pose.orientation = yawToMsg(state.odom_pose.yaw_rad);
    // Row-major 6x6 over (x, y, z, roll, pitch, yaw): the noise model's error for x, y, yaw
    // (DiffDriveBase::odometryCovariance, growing with the distance travelled).
    odom->pose.covariance[0] = state.odom_covariance(0, 0);
    odom->pose.covariance[7] = state.odom_covariance(1, 1);
    odom->pose.covariance[14] = odom->pose.covariance[21] = odom->pose.covariance[28] = kPlanarVariance;
    odom->pose.covariance[35] = state.odom_covariance(2, 2);
    odom->twist.twist.linear.x = state.v_m_s;
    odom->twist.twist.angular.z = state.w_rad_s;
    // The twist is the base's true velocity; what a wheel odometry would get wrong about it is the
    // systematic part of the noise model: the scale error on v and the heading drift per metre on w.
    const DiffDriveBaseConfig& c = base_->config();
    odom->twist.covariance[0] = std::pow(c.odom_scale_error * state.v_m_s, 2) + kPlanarVariance;
    odom->twist.covariance[7] = odom->twist.covariance[14] = odom->twist.covariance[21] =
        odom->twist.covariance[28] = kPlanarVariance;
    odom->twist.covariance[35] = std::pow(c.odom_heading_bias_rad_per_m * state.v_m_s, 2) + kPlanarVariance;
    odom_pub_.publish(odom);

    geometry_msgs::TransformStamped tf;
    tf.header = odom->header;
    tf.child_frame_id = base_frame_;
    tf.transform.translation.x = state.odom_pose.x_m;
    tf.transform.translation.y = state.odom_pose.y_m;
    tf.transform.rotation = odom->pose.pose.orientation;
    tf_broadcaster_.sendTransform(tf);
  }

  // The world's start pose as an operator's "2D Pose Estimate" would give it, for the localization.
  void publishInitialPose(const ros::Time& stamp)
  {
    auto pose = boost::make_shared<geometry_msgs::PoseWithCovarianceStamped>();
    pose->header.stamp = stamp;
    pose->header.frame_id = map_frame_;
    pose->pose.pose.position.x = start_pose_.x_m;
    pose->pose.pose.position.y = start_pose_.y_m;
    pose->pose.pose.orientation = yawToMsg(start_pose_.yaw_rad);
    // As RViz fills it: x, y and yaw only.
    pose->pose.covariance[0] = pose->pose.covariance[7] = initial_pose_sigma_m_ * initial_pose_sigma_m_;
    pose->pose.covariance[35] = initial_pose_sigma_rad_ * initial_pose_sigma_rad_;
    initial_pose_pub_.publish(pose);
  }

  // Renders and publishes a stereo pair (from the true pose) when anyone listens.
  void publishImages(const ros::Time& stamp, const Snapshot& state)
  {
    const auto make_image = [&](const sensor_msgs::CameraInfo& info, const std::string& encoding, int cv_type,
                                cv::Mat* view) {
      auto image = boost::make_shared<sensor_msgs::Image>();
      image->header.stamp = stamp;
      image->header.frame_id = info.header.frame_id;
      image->width = info.width;
      image->height = info.height;
      image->encoding = encoding;
      image->step = info.width * static_cast<std::uint32_t>(CV_ELEM_SIZE(cv_type));
      image->data.resize(static_cast<std::size_t>(image->step) * info.height);
      // Render straight into the message's buffer.
      *view = cv::Mat(static_cast<int>(info.height), static_cast<int>(info.width), cv_type, image->data.data());
      return image;
    };
    namespace enc = sensor_msgs::image_encodings;
    cv::Mat left_view, right_view, depth_view;
    auto left = make_image(left_info_, enc::MONO8, CV_8UC1, &left_view);
    auto right = make_image(right_info_, enc::MONO8, CV_8UC1, &right_view);
    // Ground truth for evaluation: the left camera's true depth (REP 118, metres).
    const bool want_depth = depth_pub_.getNumSubscribers() > 0;
    auto depth = want_depth ? make_image(left_info_, enc::TYPE_32FC1, CV_32FC1, &depth_view) : nullptr;
    simulator_->render(state.true_pose, state.pan, state.tilt, &left_view, &right_view,
                       want_depth ? &depth_view : nullptr);

    auto left_info = boost::make_shared<sensor_msgs::CameraInfo>(left_info_);
    auto right_info = boost::make_shared<sensor_msgs::CameraInfo>(right_info_);
    left_info->header.stamp = stamp;
    right_info->header.stamp = stamp;
    left_info_pub_.publish(left_info);
    right_info_pub_.publish(right_info);
    left_image_pub_.publish(left);
    right_image_pub_.publish(right);
    if (depth)
      depth_pub_.publish(depth);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    Pose2D truth, odom, drift;
    double distance = 0.0, v = 0.0, w = 0.0;
    bool in_contact = false;
    std::string reason;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      truth = base_->truePose();
      odom = base_->odomPose();
      drift = base_->odometryDrift();
      distance = base_->distanceTravelled();
      v = base_->linearVelocity();
      w = base_->angularVelocity();
      in_contact = base_->inContact();
      reason = base_->contactReason();
    }
    if (in_contact)
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "in contact: " + reason);
    else
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, v != 0.0 || w != 0.0 ? "driving" : "at rest");
    cmd_health_.report(&status);
    status.add("distance travelled [m]", distance);
    status.add("odometry position error since start or set_pose [m]", std::hypot(drift.x_m, drift.y_m));
    status.add("odometry heading error since start or set_pose [deg]", drift.yaw_rad * 180.0 / M_PI);
    status.addf("true pose in " + map_frame_ + " (x [m], y [m], yaw [rad])", "%.3f %.3f %.3f", truth.x_m, truth.y_m,
                truth.yaw_rad);
    status.addf("odometric pose in " + odom_frame_ + " (x [m], y [m], yaw [rad])", "%.3f %.3f %.3f", odom.x_m,
                odom.y_m, odom.yaw_rad);
    status.add("linear velocity [m/s]", v);
    status.add("angular velocity [rad/s]", w);
  }

  // Configuration, fixed after onInit.
  std::unique_ptr<TrinocularSimulator> simulator_;  // used by the loop thread only
  double frame_rate_hz_ = 5.0;
  double physics_rate_hz_ = 50.0;
  bool publish_clock_ = false;
  double real_time_factor_ = 1.0;
  std::string odom_frame_ = "odom";
  std::string base_frame_ = "base_link";
  std::string map_frame_ = "map";
  bool publish_initial_pose_ = true;
  double initial_pose_sigma_m_ = 0.05;
  double initial_pose_sigma_rad_ = 0.05;
  Pose2D start_pose_;
  ros::Time start_time_;
  sensor_msgs::CameraInfo left_info_, right_info_;

  // Threading: mutex_ guards head_, base_ and sim_now_s_, shared by the subscriber callbacks (manager threads),
  // the diagnostics timer and the loop thread. Publishing happens outside the lock.
  std::mutex mutex_;
  std::unique_ptr<PanTiltHead> head_;
  std::unique_ptr<DiffDriveBase> base_;
  double sim_now_s_ = 0.0;  // simulated time of the last step [s], the time stamp of velocity commands
  InputHealth cmd_health_;

  std::atomic<bool> running_{ false };
  std::thread loop_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  ros::Subscriber pan_sub_, tilt_sub_, cmd_vel_sub_, set_pose_sub_;
  ros::Publisher clock_pub_, joint_pub_, odom_pub_, true_pose_pub_, contact_pub_, initial_pose_pub_;
  ros::Publisher left_image_pub_, right_image_pub_, left_info_pub_, right_info_pub_, projector_pub_, depth_pub_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::SimulatorNodelet, nodelet::Nodelet)
