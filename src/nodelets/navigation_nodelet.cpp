// Navigation nodelet: a move_base-compatible action server (move_base_msgs/MoveBaseAction on `move_base`).
// Plans on the latest map with GridNavigator (A* on the cells where the round footprint fits), follows the
// plan with PathFollower (pure pursuit) by cmd_vel, replans periodically and when the map changes, and
// aborts with a reason when no path exists, the base touches something or makes no progress.
//
// Threading: every callback (action goal and preempt, map, map_updates, contact, the control timer, the
// diagnostics timer) is on the nodelet's single-threaded queue (getNodeHandle), so they never run at once and
// the goal state below needs no lock. Planning runs on planner_thread_ so a large map never stalls the control
// loop; it sees only plan_mutex_-guarded requests and results, and immutable grid snapshots.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include <actionlib/server/simple_action_server.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <map_msgs/OccupancyGridUpdate.h>
#include <move_base_msgs/MoveBaseAction.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "trinocular_nbv/core/grid_navigation.h"
#include "trinocular_nbv/core/path_follower.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/planner_conversions.h"

namespace trinocular_nbv
{
namespace
{

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0)
{
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

void requirePositive(const std::string& key, double value)
{
  if (!(std::isfinite(value) && value > 0.0))
    throw std::invalid_argument("~" + key + " must be positive");
}

// The follower's keys (config/navigation.yaml), defaults from the struct; PathFollowerConfig validates.
PathFollowerConfig loadPathFollowerConfig(const ros::NodeHandle& pnh)
{
  PathFollowerConfig c;
  pnh.param("max_linear_mps", c.max_linear_mps, c.max_linear_mps);
  pnh.param("max_angular_rps", c.max_angular_rps, c.max_angular_rps);
  pnh.param("lookahead_m", c.lookahead_m, c.lookahead_m);
  pnh.param("goal_tolerance_m", c.goal_tolerance_m, c.goal_tolerance_m);
  pnh.param("yaw_tolerance_rad", c.yaw_tolerance_rad, c.yaw_tolerance_rad);
  pnh.param("turn_in_place_rad", c.turn_in_place_rad, c.turn_in_place_rad);
  pnh.param("angular_gain_per_s", c.angular_gain_per_s, c.angular_gain_per_s);
  pnh.param("slowdown_distance_m", c.slowdown_distance_m, c.slowdown_distance_m);
  pnh.param("min_linear_mps", c.min_linear_mps, c.min_linear_mps);
  pnh.param("corner_angle_rad", c.corner_angle_rad, c.corner_angle_rad);
  pnh.param("corner_tolerance_m", c.corner_tolerance_m, c.corner_tolerance_m);
  pnh.param("leg_heading_tolerance_rad", c.leg_heading_tolerance_rad, c.leg_heading_tolerance_rad);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument("~" + error);
  return c;
}

// The footprint keys, named as in config/planner.yaml; GridNavigatorConfig validates.
GridNavigatorConfig loadGridNavigatorConfig(const ros::NodeHandle& pnh)
{
  GridNavigatorConfig c;
  pnh.param("robot_radius_m", c.robot_radius_m, c.robot_radius_m);
  pnh.param("clearance_m", c.clearance_m, c.clearance_m);
  pnh.param("unseen_is_obstacle", c.unseen_is_obstacle, c.unseen_is_obstacle);
  c.start_escape_radius_m = c.robot_radius_m + c.clearance_m;
  pnh.param("start_escape_radius_m", c.start_escape_radius_m, c.start_escape_radius_m);
  const std::string error = c.validate();
  if (!error.empty())
    throw std::invalid_argument("~" + error);
  return c;
}

// Why a goal cell is not a valid robot position, for the abort text.
std::string goalCellReason(const PlanningGrid& grid, const Eigen::Vector2d& goal_m)
{
  int ix = 0, iy = 0;
  grid.cellOf(goal_m.x(), goal_m.y(), &ix, &iy);
  if (!grid.inside(ix, iy))
    return "the goal lies outside the map";
  if (grid.occupied(ix, iy))
    return "the goal cell is occupied";
  if (grid.unseen(ix, iy))
    return "the goal cell is unseen";
  return "the goal cell is empty but the footprint does not fit there (an obstacle within robot_radius_m + "
         "clearance_m, or unseen space under it)";
}

}  // namespace

class NavigationNodelet : public nodelet::Nodelet
{
  using Server = actionlib::SimpleActionServer<move_base_msgs::MoveBaseAction>;

  struct PlanRequest
  {
    std::uint64_t goal_id = 0;
    Eigen::Vector2d start_m = Eigen::Vector2d::Zero();
    Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();
    std::shared_ptr<const PlanningGrid> grid;
  };

  struct PlanResult
  {
    std::uint64_t goal_id = 0;
    bool ok = false;
    std::vector<Eigen::Vector2d> waypoints_m;
    double length_m = 0.0;
    std::string error;
    double planning_ms = 0.0;
  };

public:
  ~NavigationNodelet() override
  {
    control_timer_.stop();
    diagnostics_timer_.stop();
    {
      std::lock_guard<std::mutex> lock(plan_mutex_);
      stopping_ = true;
    }
    plan_cv_.notify_all();
    if (planner_thread_.joinable())
      planner_thread_.join();
    if (active_)
      publishStop();
    if (server_)
      server_->shutdown();
  }

private:
  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try
    {
      follower_ = std::make_unique<PathFollower>(loadPathFollowerConfig(pnh));
      navigator_ = std::make_unique<GridNavigator>(loadGridNavigatorConfig(pnh));
      pnh.param("map_frame", map_frame_, map_frame_);
      pnh.param("base_frame", base_frame_, base_frame_);
      for (const std::string* frame : { &map_frame_, &base_frame_ })
        if (frame->empty() || (*frame)[0] == '/')
          throw std::invalid_argument("~map_frame and ~base_frame must be frame ids without a leading '/'");
      pnh.param("control_rate_hz", control_rate_hz_, control_rate_hz_);
      pnh.param("replan_rate_hz", replan_rate_hz_, replan_rate_hz_);
      pnh.param("replan_on_map", replan_on_map_, replan_on_map_);
      pnh.param("planner_patience_s", planner_patience_s_, planner_patience_s_);
      pnh.param("progress_timeout_s", progress_timeout_s_, progress_timeout_s_);
      pnh.param("progress_distance_m", progress_distance_m_, progress_distance_m_);
      pnh.param("progress_angle_rad", progress_angle_rad_, progress_angle_rad_);
      pnh.param("pose_timeout_s", pose_timeout_s_, pose_timeout_s_);
      pnh.param("tf_timeout_s", tf_timeout_s_, tf_timeout_s_);
      pnh.param("contact_topic", contact_topic_, contact_topic_);
      pnh.param("backoff_distance_m", backoff_distance_m_, backoff_distance_m_);
      pnh.param("backoff_speed_mps", backoff_speed_mps_, backoff_speed_mps_);
      double max_map_cells = static_cast<double>(max_map_cells_);
      pnh.param("max_map_cells", max_map_cells, max_map_cells);
      if (!(control_rate_hz_ >= 1.0 && control_rate_hz_ <= 100.0))
        throw std::invalid_argument("~control_rate_hz must be within [1, 100]");
      if (!(replan_rate_hz_ >= 0.0 && replan_rate_hz_ <= control_rate_hz_))
        throw std::invalid_argument("~replan_rate_hz must be within [0 (never), control_rate_hz]");
      if (!(std::isfinite(planner_patience_s_) && planner_patience_s_ >= 0.0))
        throw std::invalid_argument("~planner_patience_s must be zero or positive");
      requirePositive("progress_timeout_s", progress_timeout_s_);
      requirePositive("progress_distance_m", progress_distance_m_);
      requirePositive("progress_angle_rad", progress_angle_rad_);
      requirePositive("pose_timeout_s", pose_timeout_s_);
      requirePositive("tf_timeout_s", tf_timeout_s_);
      requirePositive("backoff_speed_mps", backoff_speed_mps_);
      if (!(std::isfinite(backoff_distance_m_) && backoff_distance_m_ >= 0.0 && backoff_distance_m_ <= 1.0))
        throw std::invalid_argument("~backoff_distance_m must be within [0 (no back-off), 1]");
      if (!(max_map_cells >= 1.0))
        throw std::invalid_argument("~max_map_cells must be at least 1");
      max_map_cells_ = static_cast<std::size_t>(max_map_cells);
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("navigation not started: %s", e.what());
      return;
    }
    const PathFollowerConfig& f = follower_->config();
    NODELET_INFO("navigating '%s' in '%s': %.2f m/s, %.2f rad/s, lookahead %.2f m, tolerances %.3f m / %.3f rad, "
                 "footprint %.2f m + %.2f m clearance, control %.1f Hz, replan %.1f Hz, contact on '%s'",
                 base_frame_.c_str(), map_frame_.c_str(), f.max_linear_mps, f.max_angular_rps, f.lookahead_m,
                 f.goal_tolerance_m, f.yaw_tolerance_rad, navigator_->config().robot_radius_m,
                 navigator_->config().clearance_m, control_rate_hz_, replan_rate_hz_,
                 contact_topic_.empty() ? "(none)" : contact_topic_.c_str());

    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_buffer_, nh);
    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 1);
    plan_pub_ = pnh.advertise<nav_msgs::Path>("plan", 1, true);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("base");
    updater_->add("navigation", this, &NavigationNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });

    planner_thread_ = std::thread([this] { planLoop(); });
    map_sub_ = nh.subscribe<nav_msgs::OccupancyGrid>("map", 1,
                                                     guard_->member("map", &NavigationNodelet::mapCallback, this));
    updates_sub_ = nh.subscribe<map_msgs::OccupancyGridUpdate>(
        "map_updates", 10, guard_->member("map_updates", &NavigationNodelet::updateCallback, this));
    if (!contact_topic_.empty())
      contact_sub_ = nh.subscribe<std_msgs::Bool>(contact_topic_, 1,
                                                  guard_->member("contact", &NavigationNodelet::contactCallback, this));
    control_timer_ = nh.createTimer(ros::Duration(1.0 / control_rate_hz_),
                                    guard_->member("control", &NavigationNodelet::control, this));
    server_ = std::make_unique<Server>(nh, "move_base", false);
    server_->registerGoalCallback(guard_->member("move_base goal", &NavigationNodelet::goalCallback, this));
    server_->registerPreemptCallback(guard_->member("move_base preempt", &NavigationNodelet::preemptCallback, this));
    server_->start();
  }

  // ---- maps ----
  void mapCallback(const nav_msgs::OccupancyGrid::ConstPtr& msg)
  {
    std::string error;
    const std::shared_ptr<PlanningGrid> grid = planningGridFromMsg(*msg, map_frame_, max_map_cells_, &error);
    if (!grid)
    {
      NODELET_ERROR_THROTTLE(5.0, "map dropped: %s", error.c_str());
      return;
    }
    grid_ = grid;
    ++map_version_;
  }

  void updateCallback(const map_msgs::OccupancyGridUpdate::ConstPtr& msg)
  {
    // Copy on write: the planning thread may be using the current snapshot.
    std::string error;
    std::shared_ptr<PlanningGrid> grid = planningGridFromUpdate(grid_, *msg, map_frame_, &error);
    if (!error.empty())
      NODELET_WARN_THROTTLE(5.0, "map update dropped: %s", error.c_str());
    if (!grid)
      return;
    grid_ = std::move(grid);
    ++map_version_;
  }

  void contactCallback(const std_msgs::Bool::ConstPtr& msg)
  {
    const bool rising = msg->data && !contact_;
    contact_ = msg->data;
    if (!rising)
      return;
    ++contacts_;
    if (active_)
      finish(Outcome::kAborted, "blocked: the base touched an obstacle ('" + contact_sub_.getTopic() + "')");
    // Back away from what was hit, so that the next goal does not start pressed against it: along the
    // direction away from the nearest cell not known empty (turning first when the base lies across it), else
    // against the last drive direction (a round base touches only while translating). A second touch ends it.
    const ros::Time now = ros::Time::now();
    const bool backing_off = !backoff_until_.isZero() || backoff_turn_until_ > now;
    backoff_until_ = ros::Time();
    backoff_turn_until_ = ros::Time();
    if (backing_off || backoff_distance_m_ <= 0.0)
    {
      publishStop();
      return;
    }
    backoff_mps_ = last_linear_mps_ > 0.0 ? -backoff_speed_mps_ : backoff_speed_mps_;
    std::string error;
    const std::optional<Pose2D> pose = robotPose(now, &error);
    const std::optional<double> away =
        pose && grid_ ? headingAwayFromObstacle(*grid_, Eigen::Vector2d(pose->x_m, pose->y_m), kBackoffSearchM)
                      : std::nullopt;
    if (away)
    {
      const double cos_off = std::cos(*away - pose->yaw_rad);
      backoff_mps_ = cos_off >= 0.0 ? backoff_speed_mps_ : -backoff_speed_mps_;
      backoff_yaw_ = cos_off >= 0.0 ? *away : *away + M_PI;
      if (std::abs(cos_off) < std::cos(kBackoffAlignRad))
        backoff_turn_until_ = now + ros::Duration(kBackoffTurnTimeoutS);
    }
    if (backoff_turn_until_.isZero())
      backoff_until_ = now + ros::Duration(backoff_distance_m_ / backoff_speed_mps_);
    NODELET_WARN("backing off %.2f m from the contact%s", backoff_distance_m_,
                 away ? ", away from the nearest occupied or unseen cell" : "");
  }

  // ---- goals ----
  void goalCallback()
  {
    if (active_)
    {
      ++preempted_;  // acceptNewGoal() sets the active goal preempted
      NODELET_INFO("goal preempted by a new goal");
    }
    const move_base_msgs::MoveBaseGoalConstPtr goal = server_->acceptNewGoal();
    ++goal_id_;
    active_ = true;
    last_state_ = "planning";
    follower_->clear();
    if (server_->isPreemptRequested())
    {
      finish(Outcome::kPreempted, "cancelled before it started");
      return;
    }
    std::string error;
    const std::optional<Pose2D> target = goalInMap(goal->target_pose, &error);
    if (!target)
    {
      finish(Outcome::kAborted, "invalid goal: " + error);
      return;
    }
    if (!grid_)
    {
      finish(Outcome::kAborted, "no map received on '" + map_sub_.getTopic() + "' yet");
      return;
    }
    goal_ = *target;
    const ros::Time now = ros::Time::now();
    goal_start_ = last_pose_time_ = last_plan_ok_ = progress_time_ = last_control_ = now;
    progress_pose_.reset();
    next_plan_ = now;  // plan at once
    NODELET_INFO("goal (%.3f, %.3f, %.3f rad) in '%s' (given in '%s')", goal_.x_m, goal_.y_m, goal_.yaw_rad,
                 map_frame_.c_str(), goal->target_pose.header.frame_id.c_str());
  }

  void preemptCallback()
  {
    // With a new goal waiting, goalCallback follows and preempts this one through acceptNewGoal().
    if (active_ && !server_->isNewGoalAvailable())
      finish(Outcome::kPreempted, "preempted by the client");
  }

  std::optional<Pose2D> goalInMap(const geometry_msgs::PoseStamped& goal, std::string* error)
  {
    const geometry_msgs::Quaternion& q = goal.pose.orientation;
    const geometry_msgs::Point& p = goal.pose.position;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(q.x) ||
        !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w))
    {
      *error = "a value is not finite";
      return std::nullopt;
    }
    tf2::Quaternion rotation(q.x, q.y, q.z, q.w);
    if (rotation.length2() < 1e-6)
    {
      *error = "the orientation quaternion has length zero";
      return std::nullopt;
    }
    rotation.normalize();
    // Planar: the goal's z axis must stay vertical (a move_base goal rotates about z only).
    if (tf2::quatRotate(rotation, tf2::Vector3(0, 0, 1)).z() < 1.0 - 1e-3)
    {
      *error = "the orientation is not a rotation about the z axis";
      return std::nullopt;
    }
    if (goal.header.frame_id.empty())
    {
      *error = "the goal has no frame_id";
      return std::nullopt;
    }
    geometry_msgs::PoseStamped in = goal, out;
    in.pose.orientation = tf2::toMsg(rotation);
    in.header.stamp = ros::Time(0);  // the latest transform, as move_base does
    try
    {
      out = tf_buffer_.transform(in, map_frame_, ros::Duration(tf_timeout_s_));
    }
    catch (const tf2::TransformException& e)
    {
      *error = "no transform from '" + goal.header.frame_id + "' to '" + map_frame_ + "': " + e.what();
      return std::nullopt;
    }
    return Pose2D{ out.pose.position.x, out.pose.position.y, tf2::getYaw(out.pose.orientation) };
  }

  // ---- control ----
  enum class Outcome
  {
    kSucceeded,
    kAborted,
    kPreempted
  };

  // Ends the active goal: the robot is stopped first.
  void finish(Outcome outcome, const std::string& text)
  {
    publishStop();
    active_ = false;
    follower_->clear();
    move_base_msgs::MoveBaseResult result;
    switch (outcome)
    {
      case Outcome::kSucceeded:
        ++succeeded_;
        NODELET_INFO("goal reached: %s", text.c_str());
        server_->setSucceeded(result, text);
        break;
      case Outcome::kAborted:
        ++aborted_;
        last_abort_reason_ = text;
        NODELET_ERROR("goal aborted: %s", text.c_str());
        server_->setAborted(result, text);
        break;
      case Outcome::kPreempted:
        ++preempted_;
        NODELET_WARN("goal preempted: %s", text.c_str());
        server_->setPreempted(result, text);
        break;
    }
    last_state_ = "idle";
  }

  void publishStop()
  {
    last_linear_mps_ = 0.0;
    cmd_pub_.publish(boost::make_shared<geometry_msgs::Twist>());
  }

  // True while backing off from a contact (a goal waits meanwhile, its progress clock held).
  bool backOff(const ros::Time& now)
  {
    if (!backoff_turn_until_.isZero())
    {
      std::string error;
      const std::optional<Pose2D> pose = robotPose(now, &error);
      const double off = pose ? std::remainder(backoff_yaw_ - pose->yaw_rad, 2.0 * M_PI) : 0.0;
      if (!pose || std::abs(off) < kBackoffAlignRad || now >= backoff_turn_until_ ||
          now < backoff_turn_until_ - ros::Duration(kBackoffTurnTimeoutS))
      {
        backoff_turn_until_ = ros::Time();  // aligned, timed out or the clock jumped: now the straight part
        backoff_until_ = now + ros::Duration(backoff_distance_m_ / backoff_speed_mps_);
      }
      else
      {
        auto twist = boost::make_shared<geometry_msgs::Twist>();
        const double max_rps = follower_->config().max_angular_rps;
        twist->angular.z = std::clamp(2.0 * off, -max_rps, max_rps);
        cmd_pub_.publish(twist);
        progress_time_ = last_pose_time_ = now;
        return true;
      }
    }
    if (backoff_until_.isZero())
      return false;
    if (now >= backoff_until_ || now < backoff_until_ - ros::Duration(backoff_distance_m_ / backoff_speed_mps_))
    {
      backoff_until_ = ros::Time();  // done, or the clock jumped back
      publishStop();
      return false;
    }
    auto twist = boost::make_shared<geometry_msgs::Twist>();
    twist->linear.x = backoff_mps_;
    cmd_pub_.publish(twist);
    progress_time_ = last_pose_time_ = now;
    return true;
  }

  std::optional<Pose2D> robotPose(const ros::Time& now, std::string* error)
  {
    try
    {
      const geometry_msgs::TransformStamped t = tf_buffer_.lookupTransform(map_frame_, base_frame_, ros::Time(0));
      const double age_s = (now - t.header.stamp).toSec();
      if (age_s > pose_timeout_s_)
      {
        *error = fmt("the robot pose in tf is %.2f s old", age_s);
        return std::nullopt;
      }
      Pose2D pose{ t.transform.translation.x, t.transform.translation.y, tf2::getYaw(t.transform.rotation) };
      if (std::isfinite(pose.x_m) && std::isfinite(pose.y_m) && std::isfinite(pose.yaw_rad))
        return pose;
      *error = "the robot pose in tf is not finite";
    }
    catch (const tf2::TransformException& e)
    {
      *error = std::string("no robot pose: ") + e.what();
    }
    return std::nullopt;
  }

  void control(const ros::TimerEvent&)
  {
    const ros::Time now = ros::Time::now();
    if (backOff(now) || !active_)
      return;
    if (now < last_control_)
    {
      finish(Outcome::kAborted, fmt("time went backwards from %.3f to %.3f s", last_control_.toSec(), now.toSec()));
      return;
    }
    last_control_ = now;

    if (std::optional<PlanResult> result = takeResult())
      if (result->goal_id == goal_id_ && !applyPlan(*result, now))
        return;

    std::string error;
    const std::optional<Pose2D> pose = robotPose(now, &error);
    if (!pose)
    {
      publishStop();
      NODELET_ERROR_THROTTLE(2.0, "not moving: %s", error.c_str());
      if ((now - last_pose_time_).toSec() > pose_timeout_s_)
        finish(Outcome::kAborted, error);
      return;
    }
    last_pose_time_ = now;

    const bool at_goal = last_state_ == "aligning" || last_state_ == "reached";
    if (!at_goal && (now >= next_plan_ || (replan_on_map_ && map_version_ != planned_map_version_)))
      requestPlan(*pose, now);

    if (!follower_->hasPath())
    {
      publishStop();  // waiting for the first plan
      progress_time_ = now;
      return;
    }
    const FollowerCommand cmd = follower_->command(*pose);
    last_state_ = toString(cmd.state);
    if (cmd.state == FollowerState::kReached)
    {
      finish(Outcome::kSucceeded, fmt("at (%.3f, %.3f, %.3f rad)", pose->x_m, pose->y_m, pose->yaw_rad) +
                                      fmt(" after %.1f s", (now - goal_start_).toSec()));
      return;
    }
    auto twist = boost::make_shared<geometry_msgs::Twist>();
    twist->linear.x = last_linear_mps_ = cmd.linear_mps;
    twist->angular.z = cmd.angular_rps;
    cmd_pub_.publish(twist);

    move_base_msgs::MoveBaseFeedback feedback;
    feedback.base_position.header.frame_id = map_frame_;
    feedback.base_position.header.stamp = now;
    toMsg(*pose, &feedback.base_position.pose);
    server_->publishFeedback(feedback);
    last_distance_m_ = cmd.distance_to_goal_m;

    // Progress: the robot moved or turned noticeably within progress_timeout_s.
    if (!progress_pose_ || std::hypot(pose->x_m - progress_pose_->x_m, pose->y_m - progress_pose_->y_m) >=
                               progress_distance_m_ ||
        std::abs(std::remainder(pose->yaw_rad - progress_pose_->yaw_rad, 2.0 * M_PI)) >= progress_angle_rad_)
    {
      progress_pose_ = *pose;
      progress_time_ = now;
    }
    else if ((now - progress_time_).toSec() > progress_timeout_s_)
    {
      finish(Outcome::kAborted,
             fmt("blocked: no progress for %.1f s (%.2f m from the goal)", progress_timeout_s_, cmd.distance_to_goal_m));
    }
  }

  // Takes a plan for the active goal; false when the goal was aborted for want of a path.
  bool applyPlan(const PlanResult& result, const ros::Time& now)
  {
    last_planning_ms_ = result.planning_ms;
    if (!result.ok)
    {
      ++plan_failures_;
      const std::string text =
          fmt("no path to (%.2f, %.2f): ", goal_.x_m, goal_.y_m) + result.error;
      if ((now - last_plan_ok_).toSec() >= planner_patience_s_)
      {
        finish(Outcome::kAborted, text);
        return false;
      }
      NODELET_WARN_THROTTLE(2.0, "%s; retrying", text.c_str());
      next_plan_ = now;  // retry at the next control step, within the patience
      return true;
    }
    last_plan_ok_ = now;
    last_plan_length_m_ = result.length_m;
    ++plans_;
    try
    {
      follower_->setPath(result.waypoints_m, goal_.yaw_rad);
    }
    catch (const std::invalid_argument& e)
    {
      finish(Outcome::kAborted, std::string("unusable plan: ") + e.what());
      return false;
    }
    auto path = boost::make_shared<nav_msgs::Path>();
    path->header.frame_id = map_frame_;
    path->header.stamp = now;
    const std::vector<Eigen::Vector2d>& w = result.waypoints_m;
    for (std::size_t i = 0; i < w.size(); ++i)
    {
      // Each pose heads along its next leg; the last one is the goal's heading, as move_base's plans end.
      const double yaw = i + 1 < w.size() ? std::atan2(w[i + 1].y() - w[i].y(), w[i + 1].x() - w[i].x()) : goal_.yaw_rad;
      geometry_msgs::PoseStamped p;
      p.header = path->header;
      toMsg(Pose2D{ w[i].x(), w[i].y(), yaw }, &p.pose);
      path->poses.push_back(p);
    }
    plan_pub_.publish(path);
    return true;
  }

  // ---- planning thread ----
  void requestPlan(const Pose2D& pose, const ros::Time& now)
  {
    {
      std::lock_guard<std::mutex> lock(plan_mutex_);
      if (plan_busy_)
        return;  // one plan at a time; the next control step asks again
      PlanRequest request;
      request.goal_id = goal_id_;
      request.start_m = Eigen::Vector2d(pose.x_m, pose.y_m);
      request.goal_m = Eigen::Vector2d(goal_.x_m, goal_.y_m);
      request.grid = grid_;
      request_ = request;
      plan_busy_ = true;
    }
    plan_cv_.notify_one();
    planned_map_version_ = map_version_;
    next_plan_ = replan_rate_hz_ > 0.0 ? now + ros::Duration(1.0 / replan_rate_hz_) : ros::TIME_MAX;
  }

  std::optional<PlanResult> takeResult()
  {
    std::lock_guard<std::mutex> lock(plan_mutex_);
    std::optional<PlanResult> result;
    result.swap(result_);
    return result;
  }

  void planLoop()
  {
    std::shared_ptr<const PlanningGrid> navigator_grid;  // the snapshot navigator_ holds
    while (true)
    {
      PlanRequest request;
      {
        std::unique_lock<std::mutex> lock(plan_mutex_);
        plan_cv_.wait(lock, [this] { return stopping_ || request_.has_value(); });
        if (stopping_)
          return;
        request = *request_;
        request_.reset();
      }
      const auto start = std::chrono::steady_clock::now();
      PlanResult result;
      result.goal_id = request.goal_id;
      try
      {
        if (request.grid != navigator_grid)
        {
          navigator_->setMap(*request.grid);  // distance transforms: the costly part, once per map
          navigator_grid = request.grid;
        }
        result.ok = navigator_->planPath(request.start_m, request.goal_m, &result.waypoints_m, &result.length_m,
                                         &result.error);
        if (!result.ok && result.error.rfind("goal is not a valid robot position", 0) == 0)
          result.error += ": " + goalCellReason(*request.grid, request.goal_m);
      }
      catch (const std::exception& e)
      {
        result.ok = false;
        result.error = std::string("planning failed: ") + e.what();
        navigator_grid.reset();
      }
      result.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      std::lock_guard<std::mutex> lock(plan_mutex_);
      result_ = std::move(result);
      plan_busy_ = false;
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    if (aborted_ > aborted_at_report_)
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "goal aborted: " + last_abort_reason_);
    else if (!grid_)
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no map yet");
    else
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, active_ ? "navigating (" + last_state_ + ")" : "idle");
    aborted_at_report_ = aborted_;
    status.add("goals succeeded", succeeded_);
    status.add("goals aborted", aborted_);
    status.add("goals preempted", preempted_);
    status.add("last abort reason", last_abort_reason_);
    status.add("state", active_ ? last_state_ : std::string("idle"));
    status.add("distance to goal [m]", active_ ? last_distance_m_ : 0.0);
    status.add("plans", plans_);
    status.add("plan failures", plan_failures_);
    status.add("last plan length [m]", last_plan_length_m_);
    status.add("last planning time [ms]", last_planning_ms_);
    status.add("contacts", contacts_);
    status.add("map cells", grid_ ? grid_->values.size() : 0);
  }

  // Configuration, fixed after onInit.
  std::string map_frame_ = "map";
  std::string base_frame_ = "base_link";
  std::string contact_topic_ = "sim/contact";
  double control_rate_hz_ = 10.0;
  double replan_rate_hz_ = 1.0;
  bool replan_on_map_ = true;
  double planner_patience_s_ = 1.0;
  double progress_timeout_s_ = 10.0;
  double progress_distance_m_ = 0.05;
  double progress_angle_rad_ = 0.2;
  double pose_timeout_s_ = 1.0;
  double tf_timeout_s_ = 0.2;
  double backoff_distance_m_ = 0.1;
  double backoff_speed_mps_ = 0.1;
  std::size_t max_map_cells_ = 25000000;  // 5000 x 5000: 250 m square at 5 cm

  tf2_ros::Buffer tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::Subscriber map_sub_, updates_sub_, contact_sub_;
  ros::Publisher cmd_pub_, plan_pub_;
  ros::Timer control_timer_;
  ros::WallTimer diagnostics_timer_;
  std::unique_ptr<Server> server_;

  // Callback state: the single-threaded queue only (see the top of the file).
  std::unique_ptr<PathFollower> follower_;
  std::shared_ptr<const PlanningGrid> grid_;
  std::uint64_t map_version_ = 0, planned_map_version_ = 0;
  bool contact_ = false;
  bool active_ = false;
  double last_linear_mps_ = 0.0;  // last commanded forward speed, for the back-off direction
  ros::Time backoff_until_;       // end of the straight part of a back-off; zero: none
  ros::Time backoff_turn_until_;  // deadline of its turn first; zero: none
  double backoff_yaw_ = 0.0;
  double backoff_mps_ = 0.0;
  static constexpr double kBackoffSearchM = 0.5;      // nearest obstacle cell searched within [m]
  static constexpr double kBackoffAlignRad = 0.35;    // turn first when the way out lies further off the axis
  static constexpr double kBackoffTurnTimeoutS = 5.0;
  std::uint64_t goal_id_ = 0;
  Pose2D goal_;
  ros::Time goal_start_, last_pose_time_, last_plan_ok_, progress_time_, last_control_, next_plan_;
  std::optional<Pose2D> progress_pose_;
  std::string last_state_ = "idle";
  double last_distance_m_ = 0.0, last_plan_length_m_ = 0.0, last_planning_ms_ = 0.0;
  std::uint64_t succeeded_ = 0, aborted_ = 0, aborted_at_report_ = 0, preempted_ = 0, plans_ = 0,
                plan_failures_ = 0, contacts_ = 0;
  std::string last_abort_reason_ = "none";

  // Shared with planner_thread_, under plan_mutex_. navigator_ belongs to that thread once it runs.
  std::unique_ptr<GridNavigator> navigator_;
  std::mutex plan_mutex_;
  std::condition_variable plan_cv_;
  std::optional<PlanRequest> request_;
  std::optional<PlanResult> result_;
  bool plan_busy_ = false;  // a request is pending or being planned
  bool stopping_ = false;
  std::thread planner_thread_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::NavigationNodelet, nodelet::Nodelet)
