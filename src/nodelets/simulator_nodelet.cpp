// Simulator nodelet: a robot standing in a world file with a pan-tilt head and the active trinocular
// sensor. It owns the simulated time when asked to (~publish_clock), so runs can go faster than real time.
#include <atomic>
#include <memory>
#include <mutex>
#include <thread>

#include <geometry_msgs/Pose2D.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Float64.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2_ros/transform_broadcaster.h>

#include "trinocular_nbv/ProjectorInfo.h"
#include "trinocular_nbv/core/pan_tilt_head.h"
#include "trinocular_nbv/core/trinocular_simulator.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"

namespace trinocular_nbv
{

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
  void onInit() override
  {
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
      int seed = 1;
      pnh.param("seed", seed, seed);
      pnh.param("frame_rate_hz", frame_rate_hz_, frame_rate_hz_);
      pnh.param("publish_clock", publish_clock_, publish_clock_);
      pnh.param("real_time_factor", real_time_factor_, real_time_factor_);
      pnh.param("odom_frame", odom_frame_, odom_frame_);
      pnh.param("base_frame", base_frame_, base_frame_);
      pnh.param("map_frame", map_frame_, map_frame_);
      if (!(frame_rate_hz_ > 0.0 && frame_rate_hz_ <= 1000.0))
        throw std::invalid_argument("~frame_rate_hz must be within (0, 1000]");
      if (!(real_time_factor_ >= 0.0))
        throw std::invalid_argument("~real_time_factor must be >= 0 (0: as fast as possible)");
      if (publish_clock_ && !ros::Time::isSimTime())
        throw std::invalid_argument("~publish_clock needs /use_sim_time set to true");

      simulator_ = std::make_unique<TrinocularSimulator>(world, sensor_config, headKinematicsFromUrdf(urdf),
                                                         static_cast<std::uint64_t>(seed));
      head_ = std::make_unique<PanTiltHead>(pan_limits, tilt_limits);
      base_pose_ = world->start;
      start_pose_ = world->start;
      NODELET_INFO("simulating '%s' at %.1f Hz, %dx%d, %d stripes, seed %d%s", world_file.c_str(), frame_rate_hz_,
                   sensor_config.width_px, sensor_config.height_px, sensor_config.stripe_count, seed,
                   publish_clock_ ? ", driving /clock" : "");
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

    pan_sub_ = nh.subscribe("head/pan/command", 1, &SimulatorNodelet::panCommand, this);
    tilt_sub_ = nh.subscribe("head/tilt/command", 1, &SimulatorNodelet::tiltCommand, this);
    set_pose_sub_ = pnh.subscribe("set_pose", 1, &SimulatorNodelet::setPose, this);
    if (publish_clock_)
      clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 1);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 10);
    true_pose_pub_ = nh.advertise<geometry_msgs::PoseStamped>("sim/true_pose", 10);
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

  // Places the robot (for tests and experiments): x, y in the world frame [m], theta the heading [rad].
  void setPose(const geometry_msgs::Pose2D::ConstPtr& msg)
  {
    if (!std::isfinite(msg->x) || !std::isfinite(msg->y) || !std::isfinite(msg->theta))
    {
      NODELET_ERROR("~set_pose: non-finite pose ignored");
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    base_pose_ = Pose2D{msg->x, msg->y, msg->theta};
  }

  // The simulation loop: advances the head, then publishes time, joints, poses and one stereo pair per step.
  void run()
  {
    const double dt_s = 1.0 / frame_rate_hz_;
    ros::Time sim_time = publish_clock_ ? ros::Time(1.0) : ros::Time::now();
    const ros::WallTime wall_start = ros::WallTime::now();
    const ros::Time sim_start = sim_time;
    while (running_ && ros::ok())
    {
      Pose2D pose;
      double pan = 0.0, tilt = 0.0, pan_velocity = 0.0, tilt_velocity = 0.0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        head_->step(dt_s);
        pose = base_pose_;
        pan = head_->pan();
        tilt = head_->tilt();
        pan_velocity = head_->panVelocity();
        tilt_velocity = head_->tiltVelocity();
      }
      if (publish_clock_)
      {
        sim_time += ros::Duration(dt_s);
        auto clock = boost::make_shared<rosgraph_msgs::Clock>();
        clock->clock = sim_time;
        clock_pub_.publish(clock);
      }
      else
      {
        sim_time = ros::Time::now();
      }
      publishState(sim_time, pose, pan, tilt, pan_velocity, tilt_velocity);
      const bool rendered = publishImages(sim_time, pose, pan, tilt);

      // Pace the loop: wall time follows simulated time at real_time_factor (0: no pacing).
      if (publish_clock_ && real_time_factor_ == 0.0 && !rendered)
      {
        // Nothing to render: no reason to spin, so simulated time runs at real time.
        ros::WallDuration(dt_s).sleep();
      }
      else if (publish_clock_ && real_time_factor_ > 0.0)
      {
        const ros::WallTime due(wall_start.toSec() + (sim_time - sim_start).toSec() / real_time_factor_);
        const ros::WallDuration wait = due - ros::WallTime::now();
        if (wait > ros::WallDuration(0))
          wait.sleep();
      }
      else if (!publish_clock_)
      {
        ros::WallDuration(std::max(0.0, dt_s - (ros::Time::now() - sim_time).toSec())).sleep();
      }
    }
  }

  void publishState(const ros::Time& stamp, const Pose2D& pose, double pan, double tilt, double pan_velocity,
                    double tilt_velocity)
  {
    auto joints = boost::make_shared<sensor_msgs::JointState>();
    joints->header.stamp = stamp;
    joints->name = {"pan_joint", "tilt_joint"};
    joints->position = {pan, tilt};
    joints->velocity = {pan_velocity, tilt_velocity};
    joint_pub_.publish(joints);

    tf2::Quaternion q;
    q.setRPY(0.0, 0.0, pose.yaw_rad);
    auto true_pose = boost::make_shared<geometry_msgs::PoseStamped>();
    true_pose->header.stamp = stamp;
    true_pose->header.frame_id = map_frame_;
    true_pose->pose.position.x = pose.x_m;
    true_pose->pose.position.y = pose.y_m;
    true_pose->pose.orientation.x = q.x();
    true_pose->pose.orientation.y = q.y();
    true_pose->pose.orientation.z = q.z();
    true_pose->pose.orientation.w = q.w();
    true_pose_pub_.publish(true_pose);

    // Perfect odometry relative to the start pose while the base does not drive.
    const double c = std::cos(start_pose_.yaw_rad), s = std::sin(start_pose_.yaw_rad);
    const double dx = pose.x_m - start_pose_.x_m, dy = pose.y_m - start_pose_.y_m;
    tf2::Quaternion q_odom;
    q_odom.setRPY(0.0, 0.0, pose.yaw_rad - start_pose_.yaw_rad);
    geometry_msgs::TransformStamped odom;
    odom.header.stamp = stamp;
    odom.header.frame_id = odom_frame_;
    odom.child_frame_id = base_frame_;
    odom.transform.translation.x = c * dx + s * dy;
    odom.transform.translation.y = -s * dx + c * dy;
    odom.transform.rotation.x = q_odom.x();
    odom.transform.rotation.y = q_odom.y();
    odom.transform.rotation.z = q_odom.z();
    odom.transform.rotation.w = q_odom.w();
    tf_broadcaster_.sendTransform(odom);
  }

  // Renders and publishes a stereo pair when anyone listens; returns whether it did.
  bool publishImages(const ros::Time& stamp, const Pose2D& pose, double pan, double tilt)
  {
    if (left_image_pub_.getNumSubscribers() == 0 && right_image_pub_.getNumSubscribers() == 0)
      return false;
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
    simulator_->render(pose, pan, tilt, &left_view, &right_view, want_depth ? &depth_view : nullptr);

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
    return true;
  }

  std::unique_ptr<TrinocularSimulator> simulator_;
  // mutex_ guards head_ and base_pose_, written by subscriber callbacks and read by the loop thread.
  std::mutex mutex_;
  std::unique_ptr<PanTiltHead> head_;
  Pose2D base_pose_;
  Pose2D start_pose_;

  double frame_rate_hz_ = 5.0;
  bool publish_clock_ = false;
  double real_time_factor_ = 1.0;
  std::string odom_frame_ = "odom";
  std::string base_frame_ = "base_link";
  std::string map_frame_ = "map";
  sensor_msgs::CameraInfo left_info_, right_info_;

  std::atomic<bool> running_{false};
  std::thread loop_;
  ros::Subscriber pan_sub_, tilt_sub_, set_pose_sub_;
  ros::Publisher clock_pub_, joint_pub_, true_pose_pub_;
  ros::Publisher left_image_pub_, right_image_pub_, left_info_pub_, right_info_pub_, projector_pub_, depth_pub_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::SimulatorNodelet, nodelet::Nodelet)
