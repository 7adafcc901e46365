// Cloud filter nodelet: transforms the triangulated cloud into ~target_frame (tf2) and filters it
// (height band, voxel grid, radius outliers; each optional).
#include <chrono>
#include <memory>
#include <mutex>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "trinocular_nbv/core/cloud_filter.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/input_health.h"

namespace trinocular_nbv
{

class CloudFilterNodelet : public nodelet::Nodelet
{
  using Cloud = sensor_msgs::PointCloud2;

  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    int max_points = static_cast<int>(max_points_);
    try
    {
      filter_ = std::make_unique<CloudFilter>(loadCloudFilterConfig(pnh));
      pnh.param("target_frame", target_frame_, target_frame_);
      pnh.param("queue_size", queue_size_, queue_size_);
      pnh.param("max_points", max_points, max_points);
      pnh.param("tf_timeout_s", tf_timeout_s_, tf_timeout_s_);
      pnh.param("lazy", lazy_, lazy_);
      if (target_frame_.empty() || target_frame_[0] == '/')
        throw std::invalid_argument("~target_frame must be a frame id without a leading '/'");
      if (queue_size_ < 1)
        throw std::invalid_argument("~queue_size must be at least 1");
      if (max_points < 1)
        throw std::invalid_argument("~max_points must be at least 1");
      if (!(tf_timeout_s_ > 0.0))
        throw std::invalid_argument("~tf_timeout_s must be positive");
      max_points_ = static_cast<std::size_t>(max_points);
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("cloud filter not started: %s", e.what());
      return;
    }
    const CloudFilterConfig& c = filter_->config();
    NODELET_INFO("filtering into '%s': height band %s [%.2f, %.2f] m, voxel %s %.3f m, outliers %s (%d within %.3f m)",
                 target_frame_.c_str(), c.height_band_enabled ? "on" : "off", c.min_height_m, c.max_height_m,
                 c.voxel_enabled ? "on" : "off", c.voxel_leaf_m, c.outlier_enabled ? "on" : "off",
                 c.outlier_min_neighbours, c.outlier_radius_m);

    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("trinocular_sensor");
    updater_->add("cloud filter", this, &CloudFilterNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->update(); });

    const ros::SubscriberStatusCallback connect = [this](const ros::SingleSubscriberPublisher&) { connectCallback(); };
    std::lock_guard<std::mutex> lock(connect_mutex_);
    filtered_pub_ = nh.advertise<Cloud>("trinocular/points_filtered", 2, connect, connect);
    if (!lazy_)
      subscribeInput();
  }

  // Subscribes to the raw cloud only while someone listens to the filtered one (when ~lazy).
  void connectCallback()
  {
    std::lock_guard<std::mutex> lock(connect_mutex_);
    if (!lazy_)
      return;
    if (filtered_pub_.getNumSubscribers() == 0)
      cloud_sub_.shutdown();
    else if (!cloud_sub_)
      subscribeInput();
  }

  void subscribeInput()
  {
    cloud_sub_ = getNodeHandle().subscribe<Cloud>("trinocular/points", queue_size_,
                                                  guard_->member("trinocular/points",
                                                                 &CloudFilterNodelet::cloudCallback, this));
  }

  void cloudCallback(const Cloud::ConstPtr& msg)
  {
    std::string error;
    bool missing_tf = false;
    try
    {
      error = process(*msg, &missing_tf);
    }
    catch (const std::exception& e)
    {
      error = std::string("exception: ") + e.what();
    }
    if (!error.empty())
    {
      // Before the first transform, a missing one is the start-up order (the camera frames appear with the first
      // joint_states), not a fault.
      if (missing_tf && !transform_seen_)
        NODELET_WARN_THROTTLE(2.0, "dropped cloud at %.3f, waiting for the first transform: %s",
                              msg->header.stamp.toSec(), error.c_str());
      else
        NODELET_ERROR_THROTTLE(2.0, "dropped cloud at %.3f: %s", msg->header.stamp.toSec(), error.c_str());
      health_.drop(error);
    }
  }

  // Returns an empty string after publishing, else why the cloud was dropped; *missing_tf tells a missing transform.
  std::string process(const Cloud& msg, bool* missing_tf)
  {
    const auto start = std::chrono::steady_clock::now();
    const std::string invalid = validateCloud(msg, max_points_);
    if (!invalid.empty())
      return "bad cloud: " + invalid;
    if (msg.width * msg.height == 0)
      return "empty cloud: no points";

    // The cloud usually trails its transform; a short wait covers the rest without queueing clouds.
    Eigen::Isometry3f T_target_source;
    try
    {
      T_target_source = tf2::transformToEigen(tf_buffer_->lookupTransform(target_frame_, msg.header.frame_id,
                                                                          msg.header.stamp,
                                                                          ros::Duration(tf_timeout_s_)))
                            .cast<float>();
    }
    catch (const tf2::TransformException& e)
    {
      *missing_tf = true;
      return "missing tf: from '" + msg.header.frame_id + "' to '" + target_frame_ + "': " + e.what();
    }
    transform_seen_ = true;

    pcl::PointCloud<StripePointXYZ> source, filtered;
    fromMsg(msg, &source);
    CloudFilterStats stats;
    filter_->filter(source, T_target_source, &filtered, &stats);
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      last_stats_ = stats;
      last_time_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    }
    if (stats.non_finite == stats.input)
      return "empty cloud: all " + std::to_string(stats.input) + " points are NaN or infinite";
    if (filtered.empty())
      return "empty cloud: no point left after filtering " + std::to_string(stats.input) + " points";

    auto out = boost::make_shared<Cloud>();
    toMsg(filtered, out.get());
    out->header.stamp = msg.header.stamp;
    out->header.frame_id = target_frame_;
    filtered_pub_.publish(out);
    health_.accept();
    return "";
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "filtering");
    health_.report(&status);
    std::lock_guard<std::mutex> lock(stats_mutex_);
    status.add("points in", last_stats_.input);
    status.add("non-finite points", last_stats_.non_finite);
    status.add("points after height band", last_stats_.height_band);
    status.add("points after voxel grid", last_stats_.voxel);
    status.add("points out", last_stats_.output);
    status.add("time per cloud [ms]", last_time_ms_);
  }

  // Configuration, fixed after onInit.
  std::unique_ptr<CloudFilter> filter_;
  std::string target_frame_ = "base_link";
  int queue_size_ = 2;
  std::size_t max_points_ = 2000000;
  double tf_timeout_s_ = 0.1;
  bool lazy_ = true;

  // Threading: cloud callbacks run one at a time (one subscription); stats_mutex_ guards the statistics read by
  // the diagnostics timer; connect_mutex_ the (un)subscription.
  std::mutex stats_mutex_, connect_mutex_;
  CloudFilterStats last_stats_;
  double last_time_ms_ = 0.0;
  InputHealth health_;
  bool transform_seen_ = false;  // a cloud's transform was found once

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  ros::Subscriber cloud_sub_;
  ros::Publisher filtered_pub_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::CloudFilterNodelet, nodelet::Nodelet)
