// View acquisition nodelet: the AcquireView action. At a standstill the head pans through a range in steps;
// the filtered cloud of every view, moved by its tf at its stamp, goes into one LocalMap in the odom frame.
// Works with any head that follows Float64 joint commands and publishes joint_states.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <memory>
#include <mutex>
#include <stdexcept>

#include <actionlib/server/simple_action_server.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Float64.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <urdf/model.h>

#include "trinocular_nbv/AcquireViewAction.h"
#include "trinocular_nbv/LocalMap.h"
#include "trinocular_nbv/core/pan_tilt_head.h"
#include "trinocular_nbv/core/view_sweep.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/input_health.h"

namespace trinocular_nbv
{
namespace
{

// Ends a sweep: preempted by the client, or aborted with the reason.
struct SweepStopped : std::runtime_error
{
  SweepStopped(const std::string& reason, bool preempted_by_client)
      : std::runtime_error(reason), preempted(preempted_by_client)
  {
  }
  bool preempted;
};

JointLimits urdfLimits(const urdf::Model& model, const std::string& joint_name)
{
  const urdf::JointConstSharedPtr joint = model.getJoint(joint_name);
  if (!joint)
    throw std::invalid_argument("robot_description has no joint '" + joint_name + "'");
  if (joint->type != urdf::Joint::REVOLUTE || !joint->limits || !(joint->limits->lower <= joint->limits->upper))
    throw std::invalid_argument("robot_description: '" + joint_name + "' must be revolute with lower <= upper");
  return JointLimits{joint->limits->lower, joint->limits->upper, joint->limits->velocity};
}

void requireFrame(const std::string& key, const std::string& frame)
{
  if (frame.empty() || frame[0] == '/')
    throw std::invalid_argument("~" + key + " must be a non-empty frame id without a leading '/'");
}

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0)
{
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

}  // namespace

class ViewAcquisitionNodelet : public nodelet::Nodelet
{
  using Cloud = sensor_msgs::PointCloud2;

public:
  ~ViewAcquisitionNodelet() override
  {
    stopping_ = true;
    cv_.notify_all();
    if (server_)
      server_->shutdown();  // joins the execute thread, which sees stopping_
  }

private:
  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      std::string urdf_xml;
      urdf::Model model;
      if (!nh.getParam("robot_description", urdf_xml) || !model.initString(urdf_xml))
        throw std::invalid_argument("robot_description is missing or does not parse as URDF");
      pnh.param("pan_joint", pan_joint_, pan_joint_);
      pnh.param("tilt_joint", tilt_joint_, tilt_joint_);
      pan_limits_ = urdfLimits(model, pan_joint_);
      tilt_limits_ = urdfLimits(model, tilt_joint_);
      ViewSweepConfig& c = config_;
      c.pan_min_rad = pan_limits_.min_rad;
      c.pan_max_rad = pan_limits_.max_rad;
      pnh.param("pan_min_rad", c.pan_min_rad, c.pan_min_rad);
      pnh.param("pan_max_rad", c.pan_max_rad, c.pan_max_rad);
      pnh.param("pan_step_rad", c.pan_step_rad, c.pan_step_rad);
      pnh.param("tilt_rad", c.tilt_rad, c.tilt_rad);
      pnh.param("settle_tolerance_rad", c.settle_tolerance_rad, c.settle_tolerance_rad);
      pnh.param("settle_time_s", c.settle_time_s, c.settle_time_s);
      pnh.param("clouds_per_view", c.clouds_per_view, c.clouds_per_view);
      pnh.param("view_timeout_s", c.view_timeout_s, c.view_timeout_s);
      pnh.param("empty_view_frames", c.empty_view_frames, c.empty_view_frames);
      pnh.param("tf_timeout_s", c.tf_timeout_s, c.tf_timeout_s);
      pnh.param("return_pan_rad", c.return_pan_rad, c.return_pan_rad);
      pnh.param("max_base_motion_m", c.max_base_motion_m, c.max_base_motion_m);
      pnh.param("max_base_motion_rad", c.max_base_motion_rad, c.max_base_motion_rad);
      const std::string invalid = c.validate(pan_limits_, tilt_limits_);
      if (!invalid.empty())
        throw std::invalid_argument("~" + invalid);
      pnh.param("odom_frame", odom_frame_, odom_frame_);
      pnh.param("base_frame", base_frame_, base_frame_);
      pnh.param("sensor_frame", sensor_frame_, sensor_frame_);
      requireFrame("odom_frame", odom_frame_);
      requireFrame("base_frame", base_frame_);
      requireFrame("sensor_frame", sensor_frame_);
      int max_points = static_cast<int>(max_points_);
      pnh.param("max_points", max_points, max_points);
      if (max_points < 1)
        throw std::invalid_argument("~max_points must be at least 1");
      max_points_ = static_cast<std::size_t>(max_points);
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("view acquisition not started: %s", e.what());
      return;
    }
    NODELET_INFO(
        "default sweep: pan [%.3f, %.3f] rad in %zu views (step <= %.3f rad), tilt %.3f rad, %d cloud(s) "
        "per view, local map in '%s' from '%s', rays from '%s'",
        config_.pan_min_rad, config_.pan_max_rad,
        panPlan(config_.pan_min_rad, config_.pan_max_rad, config_.pan_step_rad).size(), config_.pan_step_rad,
        config_.tilt_rad, config_.clouds_per_view, odom_frame_.c_str(), base_frame_.c_str(), sensor_frame_.c_str());

    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("pan_tilt_head");
    updater_->add("view acquisition", this, &ViewAcquisitionNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    // force_update: update() waits for its next ROS-time period, which never comes after time went backwards.
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });

    pan_pub_ = nh.advertise<std_msgs::Float64>("head/pan/command", 1);
    tilt_pub_ = nh.advertise<std_msgs::Float64>("head/tilt/command", 1);
    local_map_pub_ = nh.advertise<LocalMap>("local_map", 1);
    local_map_cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("local_map/cloud", 1);
    joint_sub_ = nh.subscribe<sensor_msgs::JointState>("joint_states", 50,
                                                       guard_->member("joint_states",
                                                                      &ViewAcquisitionNodelet::jointStates, this));
    server_ = std::make_unique<actionlib::SimpleActionServer<AcquireViewAction>>(
        nh, "acquire_view",
        [this](const AcquireViewGoalConstPtr& goal)
        {
          if (!guard_->run("acquire_view", [&] { execute(*goal); }) && server_->isActive())
            server_->setAborted(AcquireViewResult(), "an exception ended the sweep (see the log and diagnostics)");
        },
        false);
    server_->start();
  }

  // Stores the head's state; the settling is judged by the execute thread.
  void jointStates(const sensor_msgs::JointState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool with_velocity = msg->velocity.size() == msg->name.size();
    for (std::size_t i = 0; i < msg->name.size() && i < msg->position.size(); ++i)
    {
      const double speed = with_velocity ? std::abs(msg->velocity[i]) : -1.0;
      if (msg->name[i] == pan_joint_)
      {
        head_.pan_rad = msg->position[i];
        head_.pan_speed_rad_s = speed;
        have_pan_ = true;
      }
      else if (msg->name[i] == tilt_joint_)
      {
        head_.tilt_rad = msg->position[i];
        head_.tilt_speed_rad_s = speed;
        have_tilt_ = true;
      }
    }
    if (!have_pan_ || !have_tilt_)
      return;
    // Some drivers leave the stamp empty; then the reception time stands for it.
    const ros::Time stamp = msg->header.stamp.isZero() ? ros::Time::now() : msg->header.stamp;
    head_.time_s = stamp.toSec();
    head_samples_.emplace_back(stamp, head_);
    if (head_samples_.size() > 200)
      head_samples_.pop_front();
    cv_.notify_all();
  }

  // Camera frames taken during a sweep: frames without a cloud tell an empty view from a dead chain.
  void frameCallback(const sensor_msgs::CameraInfo::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    frame_stamps_.push_back(msg->header.stamp);
    if (frame_stamps_.size() > static_cast<std::size_t>(config_.empty_view_frames) + 2)
      frame_stamps_.pop_front();
    cv_.notify_all();
  }

  void cloudCallback(const Cloud::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    clouds_.push_back(msg);
    if (clouds_.size() > static_cast<std::size_t>(config_.clouds_per_view) + 2)
      clouds_.pop_front();
    cv_.notify_all();
  }

  void execute(const AcquireViewGoal& goal)
  {
    const auto wall_start = std::chrono::steady_clock::now();
    AcquireViewResult result;
    std::string message;
    bool succeeded = false, preempted = false;
    try
    {
      // pan_step_rad = 0 asks for the defaults.
      const bool defaults = goal.pan_step_rad == 0.0;
      const double pan_min = defaults ? config_.pan_min_rad : goal.pan_min_rad;
      const double pan_max = defaults ? config_.pan_max_rad : goal.pan_max_rad;
      const double tilt = defaults ? config_.tilt_rad : goal.tilt_rad;
      const double step = defaults ? config_.pan_step_rad : goal.pan_step_rad;
      const std::string invalid = sweepRangeError(pan_min, pan_max, step, tilt, pan_limits_, tilt_limits_);
      if (!invalid.empty())
        throw SweepStopped("invalid goal: " + invalid, false);
      last_now_ = ros::Time::now();
      sweep(panPlan(pan_min, pan_max, step), tilt, &result);
      message = result.message;
      succeeded = true;
    }
    catch (const SweepStopped& e)
    {
      message = e.what();
      preempted = e.preempted;
    }
    cloud_sub_.shutdown();  // the sensing chain idles between sweeps
    frame_sub_.shutdown();
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      last_sweep_wall_s_ = wall_s;
      if (succeeded)
      {
        ++sweeps_done_;
        last_views_ = result.views;
        last_points_ = result.points;
      }
      else if (preempted)
      {
        ++sweeps_preempted_;
      }
      else
      {
        ++sweeps_aborted_;
        last_abort_reason_ = message;
      }
    }
    result.message = message;
    if (succeeded)
    {
      NODELET_INFO("sweep done in %.1f s (wall): %s", wall_s, message.c_str());
      server_->setSucceeded(result, message);
    }
    else if (preempted)
    {
      NODELET_WARN("sweep preempted: %s", message.c_str());
      server_->setPreempted(result, message);
    }
    else
    {
      NODELET_ERROR("sweep aborted: %s", message.c_str());
      server_->setAborted(result, message);
    }
  }

  // Takes the views of the plan, publishes the local map and returns the head; throws SweepStopped.
  void sweep(const std::vector<double>& plan, double tilt, AcquireViewResult* result)
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      clouds_.clear();
      frame_stamps_.clear();
    }
    cloud_sub_ = getNodeHandle().subscribe<Cloud>("trinocular/points_filtered", config_.clouds_per_view + 2,
                                                  guard_->member("trinocular/points_filtered",
                                                                 &ViewAcquisitionNodelet::cloudCallback, this));
    frame_sub_ = getNodeHandle().subscribe<sensor_msgs::CameraInfo>(
        "trinocular/left/camera_info", config_.empty_view_frames + 2,
        guard_->member("trinocular/left/camera_info", &ViewAcquisitionNodelet::frameCallback, this));
    std::size_t empty_views = 0;
    std::unique_ptr<LocalMapAssembler> assembler;
    Eigen::Isometry3d T_odom_local = Eigen::Isometry3d::Identity();
    ros::Time capture_stamp;
    for (std::size_t v = 0; v < plan.size(); ++v)
    {
      const ros::Time settled = moveHead(plan[v], tilt);
      const std::size_t points_before = assembler ? assembler->points() : 0;
      for (int c = 0; c < config_.clouds_per_view; ++c)
      {
        const Capture capture = nextCapture(settled, plan[v]);
        const ros::Time& stamp = capture.stamp;
        const Eigen::Isometry3d T_odom_base = lookup(base_frame_, stamp);
        if (!assembler)
        {
          T_odom_local = T_odom_base;
          capture_stamp = stamp;
          assembler = std::make_unique<LocalMapAssembler>(T_odom_local);
        }
        const PlanarMotion motion = planarMotion(T_odom_local, T_odom_base);
        if (motion.distance_m > config_.max_base_motion_m || motion.yaw_rad > config_.max_base_motion_rad)
          throw SweepStopped(
              fmt("robot moved %.3f m and %.3f rad since the first view", motion.distance_m, motion.yaw_rad) +
                  fmt(" (limits %.3f m, %.3f rad)", config_.max_base_motion_m, config_.max_base_motion_rad),
              false);
        if (c == 0)
          assembler->beginView(lookup(sensor_frame_, stamp).translation());
        if (!capture.cloud)
        {
          ++empty_views;
          NODELET_WARN_THROTTLE(5.0, "view at pan %.3f rad: no cloud after %d camera frames, an empty view "
                                     "(nothing within the sensor's range?)",
                                plan[v], config_.empty_view_frames);
          break;
        }
        if (capture.cloud->width * capture.cloud->height > 0)
        {
          pcl::PointCloud<StripePointXYZ> points;
          fromMsg(*capture.cloud, &points);
          assembler->addCloud(points, lookup(capture.cloud->header.frame_id, stamp));
        }
      }
      AcquireViewFeedback feedback;
      feedback.view = static_cast<std::uint32_t>(v + 1);
      feedback.views = static_cast<std::uint32_t>(plan.size());
      feedback.pan_rad = plan[v];
      feedback.points = static_cast<std::uint32_t>(assembler->points() - points_before);
      server_->publishFeedback(feedback);
    }
    cloud_sub_.shutdown();
    frame_sub_.shutdown();

    auto local_map = boost::make_shared<LocalMap>();
    toMsg(assembler->frames(), local_map.get());
    local_map->header.frame_id = odom_frame_;
    local_map->header.stamp = capture_stamp;
    local_map->pose = tf2::toMsg(T_odom_local);
    local_map->cloud.header.frame_id = base_frame_;
    local_map->cloud.header.stamp = capture_stamp;
    local_map_pub_.publish(local_map);
    // The local map's own cloud for RViz, shared, not copied: the aliasing pointer keeps the map alive.
    if (local_map_cloud_pub_.getNumSubscribers() > 0)
      local_map_cloud_pub_.publish(boost::shared_ptr<const sensor_msgs::PointCloud2>(local_map, &local_map->cloud));
    result->stamp = capture_stamp;
    result->views = static_cast<std::uint32_t>(plan.size());
    result->points = static_cast<std::uint32_t>(assembler->points());
    result->message = std::to_string(result->points) + " points in " + std::to_string(result->views) + " views";
    if (result->points == 0)
      result->message += " (every view was empty: nothing within the sensor's range)";
    else if (empty_views > 0)
      result->message += " (" + std::to_string(empty_views) + " without a cloud)";
    if (assembler->nonFinite() > 0)
      result->message += ", " + std::to_string(assembler->nonFinite()) + " non-finite points dropped";

    // The map is out; a head that does not come back is worth a note, not a failed sweep.
    try
    {
      moveHead(config_.return_pan_rad, tilt);
    }
    catch (const SweepStopped& e)
    {
      result->message += std::string("; head not back at the return pan: ") + e.what();
    }
  }

  // Ends a wait early: shutdown, preemption or time going backwards.
  void checkRunning()
  {
    if (stopping_ || !ros::ok())
      throw SweepStopped("shutting down", false);
    if (server_->isPreemptRequested())
      throw SweepStopped("preempted by the client", true);
    const ros::Time now = ros::Time::now();
    if (now < last_now_)
      throw SweepStopped(
          fmt("time went backwards from %.3f to %.3f s (a bag replayed in a loop?)", last_now_.toSec(), now.toSec()),
          false);
    last_now_ = now;
  }

  WaitDeadline deadline(double timeout_s) const
  {
    return WaitDeadline(timeout_s, ros::Time::now().toSec(), ros::WallTime::now().toSec());
  }

  bool expired(WaitDeadline* deadline) const
  {
    return deadline->expired(ros::Time::now().toSec(), ros::WallTime::now().toSec());
  }

  // Commands the head and waits until joint_states shows it at rest there; returns the stamp of that reading.
  ros::Time moveHead(double pan, double tilt)
  {
    auto pan_msg = boost::make_shared<std_msgs::Float64>();
    auto tilt_msg = boost::make_shared<std_msgs::Float64>();
    pan_msg->data = pan;
    tilt_msg->data = tilt;
    std::unique_lock<std::mutex> lock(mutex_);
    // Only readings after the command count: the head must be seen at rest after it was told to move.
    head_samples_.clear();
    pan_pub_.publish(pan_msg);
    tilt_pub_.publish(tilt_msg);
    SettleDetector detector(pan, tilt, config_.settle_tolerance_rad, config_.settle_time_s);
    WaitDeadline until = deadline(config_.view_timeout_s);
    bool any = false;
    HeadSample last;
    while (true)
    {
      while (!head_samples_.empty())
      {
        const std::pair<ros::Time, HeadSample> sample = head_samples_.front();
        head_samples_.pop_front();
        any = true;
        last = sample.second;
        if (detector.add(sample.second))
          return sample.first;
      }
      checkRunning();
      if (expired(&until))
      {
        if (!any)
          throw SweepStopped("no joint_states with '" + pan_joint_ + "' and '" + tilt_joint_ + "'" +
                                 fmt(" within %.1f s", config_.view_timeout_s),
                             false);
        throw SweepStopped(fmt("head did not settle at pan %.3f, tilt %.3f rad", pan, tilt) +
                               fmt(" within %.1f s (last at pan %.3f, tilt %.3f rad)", config_.view_timeout_s,
                                   last.pan_rad, last.tilt_rad),
                           false);
      }
      cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }

  /// A cloud for a view, or none (an empty view) at the stamp of the frame that decided it.
  struct Capture
  {
    Cloud::ConstPtr cloud;
    ros::Time stamp;
  };

  // The next valid cloud stamped after `after`, or none once empty_view_frames camera frames stamped after it
  // passed without one; invalid clouds are dropped with a diagnostic.
  Capture nextCapture(const ros::Time& after, double pan)
  {
    std::unique_lock<std::mutex> lock(mutex_);
    WaitDeadline until = deadline(config_.view_timeout_s);
    while (true)
    {
      while (!clouds_.empty())
      {
        const Cloud::ConstPtr cloud = clouds_.front();
        clouds_.pop_front();
        // Every bad cloud is reported, also one that came too early to be used.
        const std::string invalid = validateCloud(*cloud, max_points_);
        if (!invalid.empty())
        {
          NODELET_ERROR_THROTTLE(2.0, "dropped cloud at %.3f: bad cloud: %s", cloud->header.stamp.toSec(),
                                 invalid.c_str());
          health_.drop("bad cloud: " + invalid);
          continue;
        }
        if (cloud->header.stamp > after)
        {
          health_.accept();
          return Capture{ cloud, cloud->header.stamp };
        }
      }
      const auto frames_after = std::count_if(frame_stamps_.begin(), frame_stamps_.end(),
                                              [&](const ros::Time& stamp) { return stamp > after; });
      if (frames_after >= config_.empty_view_frames)
        return Capture{ nullptr, frame_stamps_.back() };
      checkRunning();
      if (expired(&until))
        throw SweepStopped(
            "no cloud on '" + cloud_sub_.getTopic() + "'" +
                fmt(" within %.1f s after the head settled at pan %.3f rad", config_.view_timeout_s, pan),
            false);
      cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }

  // Pose of `frame` in the odom frame at `stamp`, waiting up to ~tf_timeout_s for it.
  Eigen::Isometry3d lookup(const std::string& frame, const ros::Time& stamp)
  {
    WaitDeadline until = deadline(config_.tf_timeout_s);
    std::string error;
    while (!tf_buffer_->canTransform(odom_frame_, frame, stamp, &error))
    {
      checkRunning();
      if (expired(&until))
        throw SweepStopped("missing tf from '" + frame + "' to '" + odom_frame_ + "'" +
                               fmt(" at %.3f s within %.2f s: ", stamp.toSec(), config_.tf_timeout_s) + error,
                           false);
      error.clear();
      ros::WallDuration(0.005).sleep();
    }
    try
    {
      return tf2::transformToEigen(tf_buffer_->lookupTransform(odom_frame_, frame, stamp));
    }
    catch (const tf2::TransformException& e)
    {
      throw SweepStopped("missing tf from '" + frame + "' to '" + odom_frame_ + "': " + e.what(), false);
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (sweeps_aborted_ > sweeps_aborted_at_report_)
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "sweep aborted: " + last_abort_reason_);
    else
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "ready");
    sweeps_aborted_at_report_ = sweeps_aborted_;
    health_.report(&status);
    status.add("sweeps done", sweeps_done_);
    status.add("sweeps aborted", sweeps_aborted_);
    status.add("sweeps preempted", sweeps_preempted_);
    status.add("last abort reason", last_abort_reason_);
    status.add("views of the last local map", last_views_);
    status.add("points of the last local map", last_points_);
    status.add("last sweep wall time [s]", last_sweep_wall_s_);
  }

  // Configuration, fixed after onInit.
  ViewSweepConfig config_;
  JointLimits pan_limits_, tilt_limits_;
  std::string pan_joint_ = "pan_joint", tilt_joint_ = "tilt_joint";
  std::string odom_frame_ = "odom", base_frame_ = "base_link", sensor_frame_ = "left_camera_optical_frame";
  std::size_t max_points_ = 2000000;

  // Threading: joint_states, cloud and camera_info callbacks (manager threads) only append to head_samples_ /
  // clouds_ / frame_stamps_ under mutex_ and notify cv_; the execute callback (actionlib's thread) consumes
  // them and alone touches last_now_, cloud_sub_ and frame_sub_. stats_mutex_ guards the counters read by the diagnostics timer.
  std::mutex mutex_;
  std::condition_variable cv_;
  HeadSample head_;
  bool have_pan_ = false, have_tilt_ = false;
  std::deque<std::pair<ros::Time, HeadSample>> head_samples_;
  std::deque<Cloud::ConstPtr> clouds_;
  std::deque<ros::Time> frame_stamps_;
  ros::Time last_now_;
  std::atomic<bool> stopping_{false};

  std::mutex stats_mutex_;
  std::uint64_t sweeps_done_ = 0, sweeps_aborted_ = 0, sweeps_preempted_ = 0, sweeps_aborted_at_report_ = 0;
  std::string last_abort_reason_ = "none";
  std::uint32_t last_views_ = 0, last_points_ = 0;
  double last_sweep_wall_s_ = 0.0;
  InputHealth health_;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  ros::Subscriber joint_sub_, cloud_sub_, frame_sub_;
  ros::Publisher pan_pub_, tilt_pub_, local_map_pub_, local_map_cloud_pub_;
  std::unique_ptr<actionlib::SimpleActionServer<AcquireViewAction>> server_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::ViewAcquisitionNodelet, nodelet::Nodelet)
