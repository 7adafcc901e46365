// Localization nodelet: registers each local map against the global map (core class Localizer: MRPT ICP from
// the odometry guess, acceptance tests) and broadcasts map -> odom (REP 105).
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "trinocular_nbv/LocalMap.h"
#include "trinocular_nbv/RegistrationReport.h"
#include "trinocular_nbv/core/local_map.h"
#include "trinocular_nbv/core/localizer.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/input_health.h"

namespace trinocular_nbv
{
namespace
{
// Variance of z, roll and pitch, which a planar registration does not estimate.
constexpr double kNotEstimatedVariance = 1e6;
constexpr double kDeg = 180.0 / M_PI;

// The 6x6 row-major covariance over (x, y, z, roll, pitch, yaw) from the planar one over (x, y, yaw).
void toCovariance6(const Eigen::Matrix3d& planar, boost::array<double, 36>* out)
{
  out->fill(0.0);
  const int index[3] = {0, 1, 5};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      (*out)[6 * index[i] + index[j]] = planar(i, j);
  (*out)[14] = (*out)[21] = (*out)[28] = kNotEstimatedVariance;
}

// The `map` topic: the centres of its occupied cells (the ICP reference until this nodelet has registered
// points of its own), and its extent for the initial pose check.
struct GlobalMap
{
  std::shared_ptr<const std::vector<Eigen::Vector2d>> points = std::make_shared<const std::vector<Eigen::Vector2d>>();
  Pose2D origin;  // pose of the grid's corner cell (0, 0) in the map frame
  double width_m = 0.0, height_m = 0.0;

  nav_msgs::OccupancyGrid::ConstPtr grid;  // the message itself, not a copy

  /// True within margin_m of the grid's bounds.
  bool contains(double x_m, double y_m, double margin_m) const
  {
    const Pose2D p = composePoses(invertPose(origin), Pose2D{x_m, y_m, 0.0});
    return p.x_m >= -margin_m && p.x_m <= width_m + margin_m && p.y_m >= -margin_m && p.y_m <= height_m + margin_m;
  }

  /// True when the cell containing (x, y) is observed free (0).
  bool isFree(double x_m, double y_m) const
  {
    if (!grid)
      return false;
    const Pose2D p = composePoses(invertPose(origin), Pose2D{x_m, y_m, 0.0});
    const double resolution = grid->info.resolution;
    const auto col = static_cast<long>(std::floor(p.x_m / resolution));
    const auto row = static_cast<long>(std::floor(p.y_m / resolution));
    if (col < 0 || row < 0 || col >= static_cast<long>(grid->info.width) || row >= static_cast<long>(grid->info.height))
      return false;
    return grid->data[static_cast<std::size_t>(row) * grid->info.width + static_cast<std::size_t>(col)] == 0;
  }
};
}  // namespace

class LocalizationNodelet : public nodelet::Nodelet
{
  using PoseStamped = geometry_msgs::PoseWithCovarianceStamped;

  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::vector<double> initial_pose{0.0, 0.0, 0.0};
    try
    {
      LocalizerConfig config;
      config.registration = loadLocalMapRegistrationConfig(pnh);
      pnh.param("min_obstacle_height_m", config.min_obstacle_height_m, config.min_obstacle_height_m);
      pnh.param("max_obstacle_height_m", config.max_obstacle_height_m, config.max_obstacle_height_m);
      pnh.param("scan_cell_m", config.scan_cell_m, config.scan_cell_m);
      pnh.param("min_cell_points", config.min_cell_points, config.min_cell_points);
      pnh.param("misfit_min_free_fraction", config.misfit_min_free_fraction, config.misfit_min_free_fraction);
      pnh.param("misfit_margin_m", config.misfit_margin_m, config.misfit_margin_m);
      pnh.param("lost_after_misfits", config.lost_after_misfits, config.lost_after_misfits);
      pnh.param("map_frame", map_frame_, map_frame_);
      pnh.param("odom_frame", odom_frame_, odom_frame_);
      pnh.param("base_frame", base_frame_, base_frame_);
      pnh.param("initial_pose", initial_pose, initial_pose);
      pnh.param("tf_rate_hz", tf_rate_hz_, tf_rate_hz_);
      pnh.param("transform_tolerance_s", transform_tolerance_s_, transform_tolerance_s_);
      pnh.param("max_points", max_points_, max_points_);
      pnh.param("reference_radius_m", reference_radius_m_, reference_radius_m_);
      pnh.param("reference_min_views", reference_min_views_, reference_min_views_);
      pnh.param("reference_cell_m", reference_cell_m_, reference_cell_m_);
      for (const std::string* frame : {&map_frame_, &odom_frame_, &base_frame_})
        if (frame->empty() || (*frame)[0] == '/')
          throw std::invalid_argument(
              "~map_frame, ~odom_frame and ~base_frame must be frame ids without a leading '/'");
      if (map_frame_ == odom_frame_ || odom_frame_ == base_frame_)
        throw std::invalid_argument("~map_frame, ~odom_frame and ~base_frame must differ");
      if (initial_pose.size() != 3 || !std::isfinite(initial_pose[0]) || !std::isfinite(initial_pose[1]) ||
          !std::isfinite(initial_pose[2]))
        throw std::invalid_argument("~initial_pose must be three finite numbers [x_m, y_m, yaw_rad]");
      if (!(std::isfinite(tf_rate_hz_) && tf_rate_hz_ > 0.0))
        throw std::invalid_argument("~tf_rate_hz must be positive");
      if (!(std::isfinite(transform_tolerance_s_) && transform_tolerance_s_ >= 0.0))
        throw std::invalid_argument("~transform_tolerance_s must be zero or positive");
      if (!(std::isfinite(reference_radius_m_) && reference_radius_m_ > 0.0))
        throw std::invalid_argument("~reference_radius_m must be positive");
      if (reference_min_views_ < 1)
        throw std::invalid_argument("~reference_min_views must be at least 1");
      if (!(std::isfinite(reference_cell_m_) && reference_cell_m_ > 0.0))
        throw std::invalid_argument("~reference_cell_m must be positive");
      if (max_points_ < 1)
        throw std::invalid_argument("~max_points must be at least 1");
      localizer_ = std::make_unique<Localizer>(config);
      reference_ = ObstaclePointMap(reference_cell_m_);
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("localization not started: %s", e.what());
      return;
    }
    const LocalizerConfig& c = localizer_->config();
    NODELET_INFO(
        "localizing in '%s' (odom '%s', base '%s'): obstacle band [%.2f, %.2f] m, scan cell %.3f m, "
        "min goodness %.2f, min matched %d, max correction %.2f m / %.1f deg, min eigenvalue %.3f",
        map_frame_.c_str(), odom_frame_.c_str(), base_frame_.c_str(), c.min_obstacle_height_m, c.max_obstacle_height_m,
        c.scan_cell_m, c.registration.min_goodness, c.registration.min_matched_points, c.registration.max_correction_m,
        c.registration.max_correction_rad * kDeg, c.registration.min_information_eigenvalue);
    // Stamp 0: resolved against the latest odom -> base transform.
    pending_initial_ = PendingPose{Pose2D{initial_pose[0], initial_pose[1], initial_pose[2]}, ros::Time(),
                                   Eigen::Matrix3d::Zero(), "~initial_pose"};

    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("localization");
    updater_->add("localization", this, &LocalizationNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->update(); });

    // Not lazy: map -> odom is needed whether or not anyone listens to the reports.
    report_pub_ = nh.advertise<RegistrationReport>("registration_report", 5);
    pose_pub_ = nh.advertise<PoseStamped>("localized_pose", 5);
    map_sub_ = nh.subscribe<nav_msgs::OccupancyGrid>("map", 1,
                                                     guard_->member("map", &LocalizationNodelet::mapCallback, this));
    initial_pose_sub_ = nh.subscribe<PoseStamped>("initialpose", 2,
                                                  guard_->member("initialpose",
                                                                 &LocalizationNodelet::initialPoseCallback, this));
    local_map_sub_ = nh.subscribe<LocalMap>("local_map", 5,
                                            guard_->member("local_map", &LocalizationNodelet::localMapCallback, this));
    tf_timer_ = nh.createTimer(ros::Duration(1.0 / tf_rate_hz_),
                               guard_->member("tick", &LocalizationNodelet::tick, this));
  }

  void localMapCallback(const LocalMap::ConstPtr& msg)
  {
    std::string error = validateLocalMap(*msg, static_cast<std::size_t>(max_points_));
    if (error.empty() && msg->header.frame_id != odom_frame_)
      error = "frame '" + msg->header.frame_id + "' is not the odom frame '" + odom_frame_ + "'";
    if (!error.empty())
    {
      NODELET_ERROR_THROTTLE(1.0, "dropped local map at %.3f: bad local map: %s", msg->header.stamp.toSec(),
                             error.c_str());
      health_.drop("bad local map: " + error);
      return;
    }
    health_.accept();
    double last_s = 0.0;
    if (localizer_->checkStamp(msg->header.stamp.toSec(), &last_s))
    {
      clearReference();
      NODELET_WARN(
          "time went backwards: local map at %.3f is older than the last one at %.3f; state reset to the "
          "initial pose",
          msg->header.stamp.toSec(), last_s);
    }
    std::vector<MapFrame> frames;
    std::size_t non_finite = 0;
    fromMsg(*msg, &frames, &non_finite);
    if (non_finite > 0)
      NODELET_WARN_THROTTLE(1.0, "local map at %.3f: dropped %zu non-finite points", msg->header.stamp.toSec(),
                            non_finite);
    const Pose2D odom_base = toPose2D(msg->pose);
    const LocalizationResult result = localizer_->localize(frames, odom_base, referenceNear(odom_base));
    if (result.registration.accepted)
    {
      const LocalizerConfig& c = localizer_->config();
      const std::vector<MapFrame> frames_map = transformFrames(frames, result.pose_map_base);
      std::lock_guard<std::mutex> lock(map_mutex_);
      reference_.insert(frames_map, c.min_obstacle_height_m, c.max_obstacle_height_m,
                        static_cast<std::size_t>(c.min_cell_points));
      last_accepted_stamp_ = msg->header.stamp;
    }
    publish(*msg, result);
  }

  // The ICP reference around the odometry guess: the registered obstacle points of earlier local maps that
  // face the guess and lie in cells the map does not hold free, or, before there are any, the occupied
  // cells of the `map` topic (e.g. a map made earlier); with the map's free space.
  RegistrationReference referenceNear(const Pose2D& odom_base)
  {
    Pose2D map_from_odom;
    localizer_->mapFromOdom(&map_from_odom);
    const Pose2D guess = composePoses(map_from_odom, odom_base);
    const Eigen::Vector2d centre(guess.x_m, guess.y_m);
    const Eigen::Vector2d radius = Eigen::Vector2d::Constant(reference_radius_m_);
    std::lock_guard<std::mutex> lock(map_mutex_);
    RegistrationReference reference;
    // A copy: its grid is shared and immutable, while map_ may be replaced during the registration.
    reference.is_free = [map = map_](const Eigen::Vector2d& p) { return map.isFree(p.x(), p.y()); };
    if (!reference_.empty())
    {
      // Cells seen by two views, unless the map is still too young to have enough of them.
      RegistrationReference facing = reference_.referenceFacing(centre, reference_radius_m_, reference_min_views_);
      if (facing.points_map.size() < 4 * static_cast<std::size_t>(localizer_->config().registration.min_matched_points))
        facing = reference_.referenceFacing(centre, reference_radius_m_);
      // A reference point in a cell the map has since seen free was a wrong stereo match (or moved away).
      for (std::size_t i = 0; i < facing.points_map.size(); ++i)
        if (!map_.isFree(facing.points_map[i].x(), facing.points_map[i].y()))
        {
          reference.points_map.push_back(facing.points_map[i]);
          reference.normals_map.push_back(facing.normals_map[i]);
        }
      return reference;
    }
    for (const Eigen::Vector2d& p : *map_.points)
      if (((p - centre).array().abs() <= radius.array()).all())
        reference.points_map.push_back(p);
    return reference;
  }

  void publish(const LocalMap& msg, const LocalizationResult& result)
  {
    const RegistrationResult& r = result.registration;
    auto report = boost::make_shared<RegistrationReport>();
    report->header.stamp = msg.header.stamp;
    report->header.frame_id = map_frame_;
    report->accepted = r.accepted;
    report->reason = r.reason;
    report->bootstrap = result.bootstrap;
    report->free_fraction_at_guess = result.free_fraction_at_guess;
    report->misfit = result.misfit;
    report->consecutive_misfits = static_cast<std::uint32_t>(result.consecutive_misfits);
    report->lost = result.lost;
    toMsg(result.pose_map_base, &report->pose.pose);
    toCovariance6(result.covariance, &report->pose.covariance);
    toMsg(result.guess_map_base, &report->guess);
    report->goodness = r.goodness;
    report->matched_points = static_cast<std::uint32_t>(r.matched_points);
    report->local_points = static_cast<std::uint32_t>(result.local_points);
    report->map_points = static_cast<std::uint32_t>(result.map_points);
    for (int i = 0; i < 3; ++i)
      report->information_eigenvalues[i] = r.information_eigenvalues(i);
    report->constrains_all_dof = r.constrains_all_dof;
    report->correction_m = r.correction_m;
    report->correction_rad = r.correction_rad;
    report->rms_residual_m = r.rms_residual_m;
    report->iterations = static_cast<std::uint32_t>(r.iterations);
    if (r.accepted)
    {
      auto pose = boost::make_shared<PoseStamped>();
      pose->header = report->header;
      pose->pose = report->pose;
      pose_pub_.publish(pose);
    }
    report_pub_.publish(report);

    const double stamp_s = msg.header.stamp.toSec();
    if (result.bootstrap)
      NODELET_INFO(
          "local map at %.3f accepted at its odometry pose (%.3f, %.3f, %.1f deg): the global map is empty "
          "(bootstrap), %zu points",
          stamp_s, result.pose_map_base.x_m, result.pose_map_base.y_m, result.pose_map_base.yaw_rad * kDeg,
          result.local_points);
    else if (r.accepted)
      NODELET_INFO(
          "local map at %.3f registered at (%.3f, %.3f, %.1f deg): correction %.3f m / %.2f deg, goodness "
          "%.3f, %d matched points, smallest eigenvalue %.3f",
          stamp_s, result.pose_map_base.x_m, result.pose_map_base.y_m, result.pose_map_base.yaw_rad * kDeg,
          r.correction_m, r.correction_rad * kDeg, r.goodness, r.matched_points, r.information_eigenvalues(0));
    else if (result.lost)
      NODELET_ERROR("local map at %.3f rejected: LOST, %d local maps in a row contradicted the map (kidnapped?); "
                    "the pose is not trusted until one fits again or an initial pose is given: %s",
                    stamp_s, result.consecutive_misfits, r.reason.c_str());
    else if (result.misfit)
      NODELET_WARN("local map at %.3f rejected, odometry kept; a misfit (%d in a row, %.2f of its points deep in "
                   "free space at the guess): %s",
                   stamp_s, result.consecutive_misfits, result.free_fraction_at_guess, r.reason.c_str());
    else
      NODELET_WARN("local map at %.3f rejected, odometry kept: %s", stamp_s, r.reason.c_str());

    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++(r.accepted ? accepted_ : rejected_);
    rejected_since_report_ = rejected_since_report_ || !r.accepted;
    last_ = result;
  }

  void mapCallback(const nav_msgs::OccupancyGrid::ConstPtr& msg)
  {
    const nav_msgs::MapMetaData& info = msg->info;
    std::string error;
    if (msg->header.frame_id != map_frame_)
      error = "frame '" + msg->header.frame_id + "' is not the map frame '" + map_frame_ + "'";
    else if (!(std::isfinite(info.resolution) && info.resolution > 0.0f))
      error = "resolution must be positive";
    else if (msg->data.size() != static_cast<std::size_t>(info.width) * info.height)
      error = std::to_string(msg->data.size()) + " cells for " + std::to_string(info.width) + " x " +
              std::to_string(info.height);
    else
      error = validatePose(info.origin);
    if (!error.empty())
    {
      NODELET_ERROR_THROTTLE(1.0, "dropped map: bad map: %s", error.c_str());
      health_.drop("bad map: " + error);
      return;
    }
    GlobalMap map;
    map.origin = toPose2D(info.origin);
    map.width_m = info.width * static_cast<double>(info.resolution);
    map.height_m = info.height * static_cast<double>(info.resolution);
    auto points = std::make_shared<std::vector<Eigen::Vector2d>>();
    for (std::uint32_t row = 0; row < info.height; ++row)
      for (std::uint32_t col = 0; col < info.width; ++col)
        if (msg->data[static_cast<std::size_t>(row) * info.width + col] == 100)
        {
          const Pose2D centre =
              composePoses(map.origin, Pose2D{(col + 0.5) * info.resolution, (row + 0.5) * info.resolution, 0.0});
          points->emplace_back(centre.x_m, centre.y_m);
        }
    const bool emptied = points->empty();
    map.points = std::move(points);
    map.grid = msg;
    std::lock_guard<std::mutex> lock(map_mutex_);
    map_ = std::move(map);
    // An empty map newer than our last registration: the mapper was reset, so our reference goes too.
    if (emptied && !reference_.empty() && msg->header.stamp >= last_accepted_stamp_)
    {
      reference_.clear();
      NODELET_INFO("the global map was emptied (reset): registration reference cleared");
    }
  }

  void clearReference()
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    reference_.clear();
    last_accepted_stamp_ = ros::Time();
  }

  void initialPoseCallback(const PoseStamped::ConstPtr& msg)
  {
    const geometry_msgs::Pose& pose = msg->pose.pose;
    std::string error = validatePose(pose);
    if (msg->header.frame_id != map_frame_)
      error = "frame '" + msg->header.frame_id + "' is not the map frame '" + map_frame_ + "'";
    for (double v : msg->pose.covariance)
      if (error.empty() && !std::isfinite(v))
        error = "covariance is not finite";
    if (error.empty())
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      // A robot exploring may stand on ground it has not mapped yet (beyond its last view), not far off.
      if (!map_.points->empty() && !map_.contains(pose.position.x, pose.position.y, kInitialPoseMarginM))
        error = "(" + std::to_string(pose.position.x) + ", " + std::to_string(pose.position.y) +
                ") is more than " + std::to_string(kInitialPoseMarginM) + " m outside the map's bounds";
    }
    if (!error.empty())
    {
      NODELET_ERROR("initial pose ignored: %s", error.c_str());
      health_.drop("bad initial pose: " + error);
      return;
    }
    Eigen::Matrix3d covariance;
    const int index[3] = {0, 1, 5};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        covariance(i, j) = msg->pose.covariance[6 * index[i] + index[j]];
    std::lock_guard<std::mutex> lock(initial_mutex_);
    pending_initial_ = PendingPose{toPose2D(pose), msg->header.stamp, covariance, "initialpose"};
    resolveInitialPose();
  }

  // map -> odom from the pending initial pose once the odometry at its stamp is known (initial_mutex_ held).
  void resolveInitialPose()
  {
    if (!pending_initial_)
      return;
    geometry_msgs::TransformStamped odom_base;
    try
    {
      odom_base = tf_buffer_->lookupTransform(odom_frame_, base_frame_, pending_initial_->stamp);
    }
    catch (const tf2::TransformException& e)
    {
      // A pose older than our tf buffer (e.g. latched before we subscribed) is taken with the latest odometry,
      // as amcl does: exact while the robot has not moved since.
      if (pending_initial_->stamp.isZero() || !tf_buffer_->canTransform(odom_frame_, base_frame_, ros::Time(0)) ||
          tf_buffer_->lookupTransform(odom_frame_, base_frame_, ros::Time(0)).header.stamp < pending_initial_->stamp)
      {
        NODELET_WARN_THROTTLE(2.0, "initial pose pending: missing tf from '%s' to '%s' at %.3f: %s",
                              odom_frame_.c_str(), base_frame_.c_str(), pending_initial_->stamp.toSec(), e.what());
        return;
      }
      odom_base = tf_buffer_->lookupTransform(odom_frame_, base_frame_, ros::Time(0));
      NODELET_WARN("initial pose at %.3f is older than the odometry in the tf buffer: taken with the odometry at %.3f",
                   pending_initial_->stamp.toSec(), odom_base.header.stamp.toSec());
    }
    geometry_msgs::Pose odom_pose;
    odom_pose.position.x = odom_base.transform.translation.x;
    odom_pose.position.y = odom_base.transform.translation.y;
    odom_pose.orientation = odom_base.transform.rotation;
    const Pose2D& p = pending_initial_->map_base;
    localizer_->setInitialPose(p, toPose2D(odom_pose), pending_initial_->covariance);
    Pose2D map_from_odom;
    localizer_->mapFromOdom(&map_from_odom);
    NODELET_INFO("initial pose (%.3f, %.3f, %.1f deg) from %s: map -> odom (%.3f, %.3f, %.1f deg)", p.x_m, p.y_m,
                 p.yaw_rad * kDeg, pending_initial_->source.c_str(), map_from_odom.x_m, map_from_odom.y_m,
                 map_from_odom.yaw_rad * kDeg);
    pending_initial_.reset();
  }

  void tick(const ros::TimerEvent&)
  {
    const ros::Time now = ros::Time::now();
    // A timer catching up after a jump of simulated time fires several times at one instant; one broadcast
    // per instant, or tf2 warns of repeated data.
    if (now == last_tick_)
      return;
    if (now < last_tick_)
    {
      localizer_->reset();
      clearReference();
      NODELET_WARN("time went backwards from %.3f to %.3f: state reset to the initial pose", last_tick_.toSec(),
                   now.toSec());
    }
    last_tick_ = now;
    {
      std::lock_guard<std::mutex> lock(initial_mutex_);
      resolveInitialPose();
    }
    Pose2D map_from_odom;
    if (!localizer_->mapFromOdom(&map_from_odom))
      return;
    geometry_msgs::Pose pose;
    toMsg(map_from_odom, &pose);
    geometry_msgs::TransformStamped tf;
    // Future-dated like amcl's, so that lookups up to transform_tolerance_s ahead of this tick succeed.
    tf.header.stamp = now + ros::Duration(transform_tolerance_s_);
    tf.header.frame_id = map_frame_;
    tf.child_frame_id = odom_frame_;
    tf.transform.translation.x = pose.position.x;
    tf.transform.translation.y = pose.position.y;
    tf.transform.rotation = pose.orientation;
    tf_broadcaster_->sendTransform(tf);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    Pose2D map_from_odom;
    if (localizer_->mapFromOdom(&map_from_odom))
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, "localized");
    else
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                     "waiting for the initial pose (tf " + odom_frame_ + " -> " + base_frame_ + ")");
    health_.report(&status);
    std::lock_guard<std::mutex> lock(stats_mutex_);
    if (rejected_since_report_ || (rejected_ + accepted_ > 0 && !last_.registration.accepted))
      status.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN,
                          "registration rejected: " + last_.registration.reason);
    rejected_since_report_ = false;
    // The localizer's state, not the last report's: an initial pose or a reset clears it.
    int misfits = 0;
    if (localizer_->lost(&misfits))
      status.mergeSummary(diagnostic_msgs::DiagnosticStatus::ERROR,
                          "LOST: " + std::to_string(misfits) +
                              " local maps in a row contradicted the map; give an initial pose (initialpose)");
    status.add("consecutive misfits", misfits);
    status.add("accepted registrations", accepted_);
    status.add("rejected registrations", rejected_);
    status.add("last reason", last_.registration.reason);
    status.add("last bootstrap", last_.bootstrap);
    status.add("last goodness", last_.registration.goodness);
    status.add("last matched points", last_.registration.matched_points);
    status.add("last smallest information eigenvalue", last_.registration.information_eigenvalues(0));
    status.add("last correction [m]", last_.registration.correction_m);
    status.add("last correction [deg]", last_.registration.correction_rad * kDeg);
    status.add("last local / map points",
               std::to_string(last_.local_points) + " / " + std::to_string(last_.map_points));
    status.addf("map -> odom (x [m], y [m], yaw [deg])", "%.3f %.3f %.2f", map_from_odom.x_m, map_from_odom.y_m,
                map_from_odom.yaw_rad * kDeg);
  }

  struct PendingPose
  {
    Pose2D map_base;
    ros::Time stamp;  // zero: the latest odometry
    Eigen::Matrix3d covariance;
    std::string source;
  };

  static constexpr double kInitialPoseMarginM = 5.0;

  // Configuration, fixed after onInit.
  std::unique_ptr<Localizer> localizer_;  // thread-safe itself
  std::string map_frame_ = "map", odom_frame_ = "odom", base_frame_ = "base_link";
  double tf_rate_hz_ = 20.0;
  double transform_tolerance_s_ = 0.1;
  int max_points_ = 2000000;
  double reference_radius_m_ = 5.0;
  int reference_min_views_ = 2;
  double reference_cell_m_ = 0.05;

  // Threading: the callbacks of the subscriptions and the timer may run concurrently (manager threads), each
  // subscription's one at a time. map_mutex_ guards map_ (the ICP works on a copy of its points pointer, not under
  // the lock) and reference_; initial_mutex_ the pending initial pose; stats_mutex_ the statistics read by the diagnostics.
  std::mutex map_mutex_, initial_mutex_, stats_mutex_;
  GlobalMap map_;
  ObstaclePointMap reference_{0.05};  // registered obstacle points, the ICP reference
  ros::Time last_accepted_stamp_;
  std::optional<PendingPose> pending_initial_;
  ros::Time last_tick_;  // the timer's only
  std::uint64_t accepted_ = 0, rejected_ = 0;
  bool rejected_since_report_ = false;
  LocalizationResult last_;
  InputHealth health_;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  ros::Subscriber local_map_sub_, map_sub_, initial_pose_sub_;
  ros::Publisher report_pub_, pose_pub_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
  ros::Timer tf_timer_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::LocalizationNodelet, nodelet::Nodelet)
