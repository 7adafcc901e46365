// Exploration nodelet: the mission of the paper's Fig. 5b as the `explore` action. At every stop it takes a
// view (AcquireView), waits for its registration, checks the budgets and the target, asks the planner for
// the next view (planner/plan) and drives there through a move_base-compatible action.
//
// Threading: the mission runs in the action server's execute thread and may block there (action and
// service calls); the subscription, pause/resume and timer callbacks only exchange state under mutex_, so
// no other callback of the manager ever waits for the mission.
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>

#include <actionlib/client/simple_action_client.h>
#include <actionlib/server/simple_action_server.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <move_base_msgs/MoveBaseAction.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2/utils.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "trinocular_nbv/AcquireViewAction.h"
#include "trinocular_nbv/ExploreAction.h"
#include "trinocular_nbv/PlanView.h"
#include "trinocular_nbv/RegistrationReport.h"
#include "trinocular_nbv/core/exploration_progress.h"
#include "trinocular_nbv/core/grid_navigation.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/planner_conversions.h"

namespace trinocular_nbv
{

class ExplorationNodelet : public nodelet::Nodelet
{
  using AcquireClient = actionlib::SimpleActionClient<AcquireViewAction>;
  using MoveBaseClient = actionlib::SimpleActionClient<move_base_msgs::MoveBaseAction>;
  using Server = actionlib::SimpleActionServer<ExploreAction>;

public:
  ~ExplorationNodelet() override
  {
    shutting_down_ = true;
    if (server_)
      server_->shutdown();
  }

private:
  /// How a wait for an action ended.
  enum class Outcome
  {
    kSucceeded,
    kAborted,
    kCancelled,  // the exploration was cancelled (preempted) meanwhile
    kTimedOut,
    kLegEnded,   // a drive stopped to localize: after max_leg_m or a pause
    kServerLost  // move_base went away during a goal and did not come back
  };

  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param("map_frame", map_frame_, map_frame_);
    pnh.param("base_frame", base_frame_, base_frame_);
    pnh.param("robot_radius_m", navigation_config_.robot_radius_m, navigation_config_.robot_radius_m);
    pnh.param("clearance_m", navigation_config_.clearance_m, navigation_config_.clearance_m);
    pnh.param("view_timeout_s", view_timeout_s_, view_timeout_s_);
    pnh.param("navigation_timeout_s", navigation_timeout_s_, navigation_timeout_s_);
    pnh.param("blacklist_radius_m", blacklist_radius_m_, blacklist_radius_m_);
    pnh.param("max_consecutive_aborts", max_consecutive_aborts_, max_consecutive_aborts_);
    pnh.param("server_timeout_s", server_timeout_s_, server_timeout_s_);
    pnh.param("max_leg_m", max_leg_m_, max_leg_m_);
    pnh.param("lost_timeout_s", lost_timeout_s_, lost_timeout_s_);
    const std::string reason = navigation_config_.validate();
    if (!reason.empty() || map_frame_.empty() || base_frame_.empty() || !(view_timeout_s_ > 0.0) ||
        !(navigation_timeout_s_ > 0.0) || !(server_timeout_s_ > 0.0) || !(lost_timeout_s_ > 0.0) ||
        !(blacklist_radius_m_ > 0.0) ||
        max_consecutive_aborts_ < 1 || !(max_leg_m_ >= 0.0) || !std::isfinite(max_leg_m_))
    {
      NODELET_FATAL("exploration not started: invalid parameters (%s; timeouts, blacklist_radius_m and "
                    "max_consecutive_aborts must be positive, frames non-empty, max_leg_m >= 0)",
                    reason.empty() ? "footprint ok" : reason.c_str());
      return;
    }
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_buffer_, nh);
    // An action client waits for a valid time when it is made. Under simulated time the clock comes from the
    // simulator, which the manager may load after this nodelet: made here, they would block that load for ever.
    clients_timer_ = nh.createWallTimer(ros::WallDuration(0.1), [this](const ros::WallTimerEvent&) {
      guard_->run("action clients", [this] {
        if (clientsReady())
          clients_timer_.stop();
      });
    });
    plan_client_ = nh.serviceClient<PlanView>("planner/plan");
    state_pub_ = pnh.advertise<std_msgs::String>("state", 1, true);
    progress_pub_ = pnh.advertise<std_msgs::String>("progress", 10);
    map_sub_ = nh.subscribe<nav_msgs::OccupancyGrid>("map", 1,
                                                     guard_->member("map", &ExplorationNodelet::mapCallback, this));
    report_sub_ = nh.subscribe<RegistrationReport>("registration_report", 10,
                                                   guard_->member("registration_report",
                                                                  &ExplorationNodelet::reportCallback, this));
    // The operator's answer to a lost localization, as RViz's "2D Pose Estimate" sends it.
    initial_pose_sub_ = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        "initialpose", 1, guard_->member("initialpose", &ExplorationNodelet::initialPoseCallback, this));
    pause_srv_ = pnh.advertiseService("pause", &ExplorationNodelet::pauseService, this);
    resume_srv_ = pnh.advertiseService("resume", &ExplorationNodelet::resumeService, this);
    server_ = std::make_unique<Server>(
        nh, "explore",
        [this](const ExploreGoalConstPtr& goal)
        {
          if (!guard_->run("explore", [&] { execute(goal); }) && server_->isActive())
          {
            ExploreResult result;
            result.reason = ExploreResult::FAILED;
            result.message = "an exception ended the exploration (see the log and diagnostics)";
            server_->setAborted(result, result.message);
          }
        },
        false);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("exploration");
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    server_->start();
    publishState("idle");
    NODELET_INFO("exploration ready: action 'explore', views by 'acquire_view', plans by 'planner/plan', driving by "
                 "'move_base' in '%s'",
                 map_frame_.c_str());
  }

  void mapCallback(const nav_msgs::OccupancyGrid::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    map_ = msg;
  }

  void reportCallback(const RegistrationReport::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reports_[msg->header.stamp] = msg;
    while (reports_.size() > 50)
      reports_.erase(reports_.begin());
    report_arrived_.notify_all();
  }

  void initialPoseCallback(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr&)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_initial_pose_ = ros::Time::now();
  }

  bool pauseService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response)
  {
    paused_ = true;
    response.success = server_->isActive();
    response.message = response.success ? "pausing after the current step" : "no exploration is running";
    return true;
  }

  bool resumeService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response)
  {
    paused_ = false;
    response.success = true;
    response.message = "resumed";
    return true;
  }

  void publishState(const std::string& state)
  {
    auto msg = boost::make_shared<std_msgs::String>();
    msg->data = state;
    state_pub_.publish(msg);
    feedback_.state = state;
    if (server_ && server_->isActive())
      server_->publishFeedback(feedback_);
  }

  std::optional<Pose2D> robotPose()
  {
    try
    {
      const geometry_msgs::TransformStamped t =
          tf_buffer_.lookupTransform(map_frame_, base_frame_, ros::Time(0), ros::Duration(0.2));
      return Pose2D{ t.transform.translation.x, t.transform.translation.y, tf2::getYaw(t.transform.rotation) };
    }
    catch (const tf2::TransformException& e)
    {
      NODELET_WARN_THROTTLE(5.0, "no robot pose in '%s': %s", map_frame_.c_str(), e.what());
      return std::nullopt;
    }
  }

  /// Blocks while paused (the mission pauses between steps); false when cancelled meanwhile. `was_paused`
  /// tells whether it held: the robot may have been carried meanwhile.
  bool waitWhilePaused(bool* was_paused = nullptr)
  {
    if (was_paused)
      *was_paused = paused_;
    if (paused_)
      publishState("paused");
    while (paused_ && ros::ok() && !shutting_down_)
    {
      if (server_->isPreemptRequested())
        return false;
      ros::WallDuration(0.1).sleep();
    }
    return !server_->isPreemptRequested();
  }

  /// While the localization is lost, a plan would map and drive from a wrong pose: holds the robot until an
  /// initial pose arrives (the localization takes it too), a cancel, or lost_timeout_s. Returns how the
  /// exploration ends, or nothing to go on.
  std::optional<ExplorationEnd> waitWhileLost(const RegistrationReport& report, std::string* error)
  {
    NODELET_ERROR("localization lost (%u local maps in a row contradicted the map): planning paused until an initial "
                  "pose arrives on initialpose (at most %.0f s)",
                  report.consecutive_misfits, lost_timeout_s_);
    publishState("paused: localization lost");
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(lost_timeout_s_);
    while (ros::ok() && !shutting_down_)
    {
      if (server_->isPreemptRequested())
        return ExplorationEnd::kCancelled;
      if (initialPoseSince(report.header.stamp))
      {
        NODELET_INFO("initial pose received: exploring on");
        return std::nullopt;
      }
      if (ros::WallTime::now() > deadline)
      {
        *error = "localization lost and no initial pose within lost_timeout_s";
        return ExplorationEnd::kFailed;
      }
      ros::WallDuration(0.1).sleep();
    }
    return ExplorationEnd::kCancelled;
  }

  /// An initial pose arrived after `stamp`, the local map that made the localization lost: also one sent
  /// while its report was on the way, which the localization took after the loss.
  bool initialPoseSince(const ros::Time& stamp)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_initial_pose_ > stamp;
  }

  /// The acquisition refuses a base that moves during its sweep, and navigation backs off from a contact
  /// after it aborted the goal: waits until the robot pose has held still for kStillS of ROS time (at most
  /// kStillTimeoutS of wall time; the acquisition then says why it could not sweep).
  void waitUntilStill()
  {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(kStillTimeoutS);
    std::optional<Pose2D> held = robotPose();
    ros::Time since = ros::Time::now();
    while (ros::ok() && !shutting_down_ && !server_->isPreemptRequested() && ros::WallTime::now() < deadline)
    {
      ros::WallDuration(0.05).sleep();
      const std::optional<Pose2D> pose = robotPose();
      const ros::Time now = ros::Time::now();
      const bool moved = !pose || !held || std::hypot(pose->x_m - held->x_m, pose->y_m - held->y_m) > 0.002 ||
                         std::abs(std::remainder(pose->yaw_rad - held->yaw_rad, 2.0 * M_PI)) > 0.005;
      if (moved || now < since)  // moving, or the clock jumped back
      {
        held = pose;
        since = now;
      }
      else if (now - since >= ros::Duration(kStillS))
        return;
    }
  }

  /// Takes one view and waits for its registration report.
  Outcome scan(RegistrationReport::ConstPtr* report, std::string* error, bool leg_stop = false)
  {
    waitUntilStill();
    // A stop on the way sweeps as a view does: narrower sweeps registered worse (5 cm off beside an obstacle).
    publishState(leg_stop ? "localizing" : "scanning");
    acquire_->sendGoal(AcquireViewGoal());  // zero: the acquisition's full default sweep
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(view_timeout_s_);
    while (!acquire_->waitForResult(ros::Duration(0.1)))
    {
      if (server_->isPreemptRequested() || shutting_down_)
      {
        acquire_->cancelGoal();
        return Outcome::kCancelled;
      }
      if (ros::WallTime::now() > deadline)
      {
        acquire_->cancelGoal();
        *error = "the view took longer than view_timeout_s";
        return Outcome::kTimedOut;
      }
    }
    if (acquire_->getState() != actionlib::SimpleClientGoalState::SUCCEEDED)
    {
      *error = "the view failed: " + acquire_->getState().getText();
      return Outcome::kAborted;
    }
    const ros::Time stamp = acquire_->getResult()->stamp;
    std::unique_lock<std::mutex> lock(mutex_);
    if (!report_arrived_.wait_for(lock, std::chrono::duration<double>(view_timeout_s_),
                                  [&] { return reports_.count(stamp) > 0 || shutting_down_; }) ||
        shutting_down_)
    {
      *error = "no registration report for the view";
      return Outcome::kTimedOut;
    }
    *report = reports_.at(stamp);
    driven_since_scan_m_ = 0.0;
    return Outcome::kSucceeded;
  }

  /// Drives to pose through move_base, counting the path; cancels on preemption. Stops (kLegEnded) once
  /// max_leg_m was driven since the last scan (odometry drifts between registrations) and after a pause (the
  /// robot may have been carried while it held, which odometry does not see).
  /// A move_base that goes away mid-goal (killed, restarted) is waited for up to server_timeout_s and given the
  /// goal again: its loss is no fault of the goal, so it is not blacklisted (kServerLost when it stays away).
  Outcome navigate(const Pose2D& goal_pose, ExplorationProgress* progress, std::string* error)
  {
    std::optional<Pose2D> last = robotPose();
    move_base_msgs::MoveBaseGoal goal;
    goal.target_pose.header.frame_id = map_frame_;
    goal.target_pose.header.stamp = ros::Time::now();
    toMsg(goal_pose, &goal.target_pose.pose);
    feedback_.current_goal = goal.target_pose;
    move_base_->sendGoal(goal);
    ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(navigation_timeout_s_);
    int resends = 0;
    while (true)
    {
      if (move_base_->waitForResult(ros::Duration(0.1)))
      {
        // LOST: a restarted move_base answered with a status that no longer holds our goal.
        if (move_base_->getState() != actionlib::SimpleClientGoalState::LOST || resends >= kMaxGoalResends)
          break;
        ++resends;
        NODELET_WARN("move_base lost the goal (%.2f, %.2f), restarted meanwhile? Sent again (%d of %d)",
                     goal_pose.x_m, goal_pose.y_m, resends, kMaxGoalResends);
        move_base_->sendGoal(goal);
        continue;
      }
      if (!move_base_->isServerConnected())
      {
        const ros::WallTime gone = ros::WallTime::now();
        const Outcome back = waitForNavigation();
        if (back != Outcome::kSucceeded)
        {
          *error = "move_base went away during the goal and was not back within server_timeout_s";
          return back;
        }
        deadline += ros::WallTime::now() - gone;
        NODELET_WARN("move_base is back after %.1f s: goal (%.2f, %.2f) sent again",
                     (ros::WallTime::now() - gone).toSec(), goal_pose.x_m, goal_pose.y_m);
        publishState("navigating");
        move_base_->sendGoal(goal);
        continue;
      }
      if (const std::optional<Pose2D> pose = robotPose())
      {
        progress->addPosition(Eigen::Vector2d(pose->x_m, pose->y_m));
        if (last)
          driven_since_scan_m_ += std::hypot(pose->x_m - last->x_m, pose->y_m - last->y_m);
        last = pose;
        if (max_leg_m_ > 0.0 && driven_since_scan_m_ > max_leg_m_ &&
            std::hypot(goal_pose.x_m - pose->x_m, goal_pose.y_m - pose->y_m) > 0.5 * max_leg_m_ &&
            clearOfObstacles(*pose))
        {
          move_base_->cancelGoal();
          move_base_->waitForResult(ros::Duration(2.0));
          return Outcome::kLegEnded;
        }
      }
      feedback_.path_length_m = progress->pathLengthM();
      if (server_->isPreemptRequested() || shutting_down_)
      {
        move_base_->cancelGoal();
        return Outcome::kCancelled;
      }
      if (paused_)
      {
        move_base_->cancelGoal();
        return waitWhilePaused() ? Outcome::kLegEnded : Outcome::kCancelled;
      }
      if (ros::WallTime::now() > deadline)
      {
        move_base_->cancelGoal();
        *error = "navigation took longer than navigation_timeout_s";
        return Outcome::kTimedOut;
      }
    }
    if (const std::optional<Pose2D> pose = robotPose())
      progress->addPosition(Eigen::Vector2d(pose->x_m, pose->y_m));
    if (move_base_->getState() == actionlib::SimpleClientGoalState::SUCCEEDED)
      return Outcome::kSucceeded;
    *error = move_base_->getState().toString() + ": " + move_base_->getState().getText();
    return Outcome::kAborted;
  }

  /// Waits, with a throttled warning, for a move_base that went away; kServerLost after server_timeout_s.
  Outcome waitForNavigation()
  {
    publishState("waiting for navigation");
    NODELET_WARN("move_base went away during a goal: waiting for it (at most %.0f s, server_timeout_s)",
                 server_timeout_s_);
    const ros::WallTime start = ros::WallTime::now();
    ros::WallTime next_warning = start + ros::WallDuration(5.0);
    while (!move_base_->isServerConnected())
    {
      if (server_->isPreemptRequested() || shutting_down_ || !ros::ok())
        return Outcome::kCancelled;
      const ros::WallTime now = ros::WallTime::now();
      if (now > start + ros::WallDuration(server_timeout_s_))
        return Outcome::kServerLost;
      if (now > next_warning)
      {
        NODELET_WARN("still waiting for move_base (%.0f of %.0f s)", (now - start).toSec(), server_timeout_s_);
        next_warning = now + ros::WallDuration(5.0);
      }
      ros::WallDuration(0.2).sleep();
    }
    return Outcome::kSucceeded;
  }

  /// No occupied cell of the latest map within kLegStopClearanceM: a stop on the way waits for open space,
  /// since a sweep beside an obstacle, closer than the sensor's range begins, gave wrong points behind it.
  bool clearOfObstacles(const Pose2D& pose)
  {
    nav_msgs::OccupancyGrid::ConstPtr map;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      map = map_;
    }
    if (!map || !(map->info.resolution > 0.0f) ||
        map->data.size() != static_cast<std::size_t>(map->info.width) * map->info.height)
      return true;
    const nav_msgs::MapMetaData& info = map->info;
    const double res = info.resolution;
    const int cx = static_cast<int>(std::floor((pose.x_m - info.origin.position.x) / res));
    const int cy = static_cast<int>(std::floor((pose.y_m - info.origin.position.y) / res));
    const int reach = static_cast<int>(std::ceil(kLegStopClearanceM / res));
    for (int iy = std::max(0, cy - reach); iy <= std::min(static_cast<int>(info.height) - 1, cy + reach); ++iy)
      for (int ix = std::max(0, cx - reach); ix <= std::min(static_cast<int>(info.width) - 1, cx + reach); ++ix)
        if (map->data[static_cast<std::size_t>(iy) * info.width + ix] >= 50 &&
            std::hypot((ix + 0.5) * res + info.origin.position.x - pose.x_m,
                       (iy + 0.5) * res + info.origin.position.y - pose.y_m) < kLegStopClearanceM)
          return false;
    return true;
  }

  /// scan(), tried again up to kViewRetries times: a sweep can fail once for a passing cause (a transform late on a
  /// loaded machine).
  Outcome scanWithRetries(RegistrationReport::ConstPtr* report, std::string* error, bool leg_stop)
  {
    Outcome scanned = scan(report, error, leg_stop);
    for (int retry = 1; retry <= kViewRetries && scanned != Outcome::kSucceeded && scanned != Outcome::kCancelled;
         ++retry)
    {
      NODELET_WARN("%s failed (%s): trying again (%d of %d)", leg_stop ? "localization stop" : "view", error->c_str(),
                   retry, kViewRetries);
      scanned = scan(report, error, leg_stop);
    }
    return scanned;
  }

  /// A sweep on a long drive: its local map is registered and mapped as a view's, but it is no
  /// planned view (not counted, not blacklisted). Sets localization_only when the registration was rejected
  /// and the one before it too (odometry alone over one leg stays within a few centimetres; asking for a
  /// localization view at every rejected stop sent the robot back and forth between a localization view and
  /// the goal beyond the stop); returns how the exploration ends when the sweep could not be taken.
  std::optional<ExplorationEnd> stopOnTheWay(bool* localization_only, std::string* error)
  {
    RegistrationReport::ConstPtr report;
    const Outcome scanned = scanWithRetries(&report, error, true);
    if (scanned == Outcome::kCancelled)
      return ExplorationEnd::kCancelled;
    if (scanned != Outcome::kSucceeded)
      return ExplorationEnd::kFailed;
    feedback_.localization_stops = ++localization_stops_;
    *localization_only = !report->accepted && last_registration_rejected_;
    last_registration_rejected_ = !report->accepted;
    NODELET_INFO("localization stop %u: %s", localization_stops_,
                 report->accepted ? "registered" : ("not registered: " + report->reason).c_str());
    if (report->lost)
    {
      *localization_only = false;  // the initial pose is the operator's word
      return waitWhileLost(*report, error);
    }
    return std::nullopt;
  }

  /// Makes the action clients once ROS time is valid; true when they exist.
  bool clientsReady()
  {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    if (!acquire_ && ros::Time::isValid())
    {
      acquire_ = std::make_unique<AcquireClient>(getNodeHandle(), "acquire_view", true);
      move_base_ = std::make_unique<MoveBaseClient>(getNodeHandle(), "move_base", true);
    }
    return acquire_ != nullptr;
  }

  /// Waits for acquire_view, move_base and planner/plan, warning every few seconds while one is missing (a
  /// real robot's move_base may come up after us). On a time-out `missing` names the absent ones.
  Outcome waitForServers(std::string* missing)
  {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(server_timeout_s_);
    while (true)
    {
      missing->clear();
      const auto note = [&](bool up, const char* name) {
        if (!up)
          *missing += std::string(missing->empty() ? "" : ", ") + name;
      };
      if (clientsReady())
      {
        note(acquire_->isServerConnected(), "acquire_view");
        note(move_base_->isServerConnected(), "move_base");
      }
      else
      {
        note(false, "a valid time (no /clock yet)");
      }
      note(plan_client_.exists(), "planner/plan");
      if (missing->empty())
        return Outcome::kSucceeded;
      if (server_->isPreemptRequested() || shutting_down_ || !ros::ok())
        return Outcome::kCancelled;
      if (ros::WallTime::now() > deadline)
        return Outcome::kTimedOut;
      NODELET_WARN_THROTTLE(5.0, "waiting for %s (at most %.0f s, server_timeout_s)", missing->c_str(),
                            server_timeout_s_);
      ros::WallDuration(0.2).sleep();
    }
  }

  /// True when the target's cell is known-empty with room for the robot and reachable from the robot.
  bool targetReachable(const Eigen::Vector2d& target, const Pose2D& robot)
  {
    nav_msgs::OccupancyGrid::ConstPtr map;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      map = map_;
    }
    PlanningGrid grid;
    if (!map || !fromMsg(*map, 25000000, &grid).empty())
      return false;
    GridNavigator navigator(navigation_config_);
    navigator.setMap(grid);
    navigator.setRobot(Eigen::Vector2d(robot.x_m, robot.y_m));
    return navigator.checkPositioning(Pose2D{ target.x(), target.y(), 0.0 }).accepted;
  }

  void finish(ExplorationEnd end, const std::string& message, const ExplorationProgress& progress)
  {
    ExploreResult result;
    result.reason = static_cast<std::uint8_t>(end);
    result.message = toString(end) + (message.empty() ? "" : ": " + message);
    result.views = progress.views();
    result.path_length_m = progress.pathLengthM();
    result.localization_stops = localization_stops_;
    NODELET_INFO("exploration ended: %s after %u views (and %u localization stops) and %.2f m",
                 result.message.c_str(), result.views, result.localization_stops, result.path_length_m);
    publishState("idle");
    if (end == ExplorationEnd::kCancelled)
      server_->setPreempted(result, result.message);
    else if (end == ExplorationEnd::kFailed)
      server_->setAborted(result, result.message);
    else
      server_->setSucceeded(result, result.message);
  }

  void execute(const ExploreGoalConstPtr& goal)
  {
    paused_ = false;
    feedback_ = ExploreFeedback();
    localization_stops_ = 0;
    driven_since_scan_m_ = 0.0;
    ExplorationBudgets budgets;
    budgets.max_views = goal->max_views;
    budgets.max_path_length_m = goal->max_path_length_m;
    budgets.max_time_s = goal->max_time_s;
    std::optional<ExplorationProgress> started;
    try
    {
      started.emplace(budgets, ros::Time::now().toSec());
    }
    catch (const std::exception& e)
    {
      finish(ExplorationEnd::kFailed, e.what(), ExplorationProgress(ExplorationBudgets(), 0.0));
      return;
    }
    ExplorationProgress& progress = *started;
    const std::optional<Eigen::Vector2d> target =
        goal->has_target ? std::optional<Eigen::Vector2d>(Eigen::Vector2d(goal->target.x, goal->target.y)) :
                           std::nullopt;
    std::vector<Eigen::Vector2d> boundary;
    for (const geometry_msgs::Point32& p : goal->boundary.points)
      boundary.emplace_back(p.x, p.y);
    if ((target && !target->allFinite()) ||
        std::any_of(boundary.begin(), boundary.end(), [](const Eigen::Vector2d& p) { return !p.allFinite(); }))
    {
      finish(ExplorationEnd::kFailed, "the target or the boundary is not finite", progress);
      return;
    }
    std::string missing;
    const Outcome servers = waitForServers(&missing);
    if (servers == Outcome::kCancelled)
    {
      finish(ExplorationEnd::kCancelled, "", progress);
      return;
    }
    if (servers != Outcome::kSucceeded)
    {
      finish(ExplorationEnd::kFailed,
             missing + " not available after " + std::to_string(static_cast<int>(server_timeout_s_)) + " s", progress);
      return;
    }
    const std::optional<Pose2D> start = robotPose();
    if (!start)
    {
      finish(ExplorationEnd::kFailed, "no robot pose in " + map_frame_, progress);
      return;
    }
    NODELET_INFO("exploring: %s (%.2f, %.2f), budgets %u views, %.1f m, %.0f s (0: none)%s",
                 target ? "target" : "full exploration from", target ? target->x() : start->x_m,
                 target ? target->y() : start->y_m, goal->max_views, goal->max_path_length_m, goal->max_time_s,
                 goal->return_home ? ", then home" : "");

    const auto end = [&](ExplorationEnd why, const std::string& message) {
      if (goal->return_home && why != ExplorationEnd::kCancelled && why != ExplorationEnd::kFailed)
      {
        publishState("returning home");
        std::string error;
        Outcome home = Outcome::kLegEnded;
        bool localization_only = false;
        while (home == Outcome::kLegEnded)
        {
          home = navigate(*start, &progress, &error);
          if (home == Outcome::kLegEnded && stopOnTheWay(&localization_only, &error))
            break;
        }
        if (home == Outcome::kCancelled)
          why = ExplorationEnd::kCancelled;
        else if (!error.empty())
          NODELET_WARN("could not return home: %s", error.c_str());
      }
      finish(why, message, progress);
    };

    bool localization_only = false;
    bool scan_here = true;
    int consecutive_aborts = 0;
    last_registration_rejected_ = false;
    double path_at_last_view_m = 0.0;
    while (ros::ok() && !shutting_down_)
    {
      bool was_paused = false;
      if (!waitWhilePaused(&was_paused))
        return end(ExplorationEnd::kCancelled, "");
      if (was_paused && !scan_here)
      {
        // Carried while paused, perhaps: registered where it stands before planning from there.
        std::string error;
        if (const std::optional<ExplorationEnd> ended = stopOnTheWay(&localization_only, &error))
          return end(*ended, *ended == ExplorationEnd::kFailed ? error : "");
      }
      if (scan_here)
      {
        RegistrationReport::ConstPtr report;
        std::string error;
        const Outcome scanned = scanWithRetries(&report, &error, false);
        if (scanned == Outcome::kCancelled)
          return end(ExplorationEnd::kCancelled, "");
        if (scanned != Outcome::kSucceeded)
          return end(ExplorationEnd::kFailed, error);
        progress.addView();
        // A view is not taken twice from one place: what it could not see from here (beyond the prediction's
        // optimism) it will not see on a second try either, and the loop would never end.
        if (const std::optional<Pose2D> here = robotPose())
          progress.blacklist(Eigen::Vector2d(here->x_m, here->y_m));
        localization_only = last_registration_rejected_ = !report->accepted;
        path_at_last_view_m = progress.pathLengthM();
        if (report->lost)
        {
          std::string error;
          if (const std::optional<ExplorationEnd> ended = waitWhileLost(*report, &error))
            return end(*ended, error);
          continue;  // a view from the given pose
        }
        if (!report->accepted)
          NODELET_WARN("view %u not registered (%s): asking for a localization view", progress.views(),
                       report->reason.c_str());
      }
      scan_here = true;
      feedback_.views = progress.views();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (map_)
        {
          PlanningGrid grid;
          if (fromMsg(*map_, 25000000, &grid).empty())
            feedback_.known_area_m2 = knownEmptyAreaM2(grid);
        }
      }
      if (const std::optional<ExplorationEnd> exhausted = progress.exhausted(ros::Time::now().toSec()))
        return end(*exhausted, "");

      const std::optional<Pose2D> robot = robotPose();
      if (!robot)
        return end(ExplorationEnd::kFailed, "lost the robot pose");
      if (target && targetReachable(*target, *robot))
      {
        publishState("going to target");
        std::string error;
        const double heading = std::atan2(target->y() - robot->y_m, target->x() - robot->x_m);
        const Outcome reached = navigate(Pose2D{ target->x(), target->y(), heading }, &progress, &error);
        if (reached == Outcome::kCancelled)
          return end(ExplorationEnd::kCancelled, "");
        if (reached == Outcome::kServerLost)
          return end(ExplorationEnd::kFailed, error);
        if (reached == Outcome::kSucceeded)
          return end(ExplorationEnd::kTargetReached, "");
        if (reached == Outcome::kLegEnded)
        {
          if (const std::optional<ExplorationEnd> ended = stopOnTheWay(&localization_only, &error))
            return end(*ended, *ended == ExplorationEnd::kFailed ? error : "");
          scan_here = false;
          continue;
        }
        NODELET_WARN("the target is known but navigation failed (%s): exploring on", error.c_str());
        progress.blacklist(*target);
      }

      publishState("planning");
      PlanView plan;
      plan.request.localization_only = localization_only;
      plan.request.has_target = target.has_value();
      if (target)
      {
        plan.request.target.x = target->x();
        plan.request.target.y = target->y();
      }
      plan.request.blacklist_radius_m = blacklist_radius_m_;
      for (const Eigen::Vector2d& p : progress.blacklisted())
      {
        geometry_msgs::Point point;
        point.x = p.x();
        point.y = p.y();
        plan.request.blacklist.push_back(point);
      }
      std::optional<Pose2D> view;
      for (int attempt = 0; attempt < 20 && !view; ++attempt)
      {
        if (!plan_client_.call(plan))
          return end(ExplorationEnd::kFailed, "planner/plan failed");
        if (plan.response.message == "complete")
          return end(ExplorationEnd::kComplete, target ? "the target was not reached" : "");
        if (!plan.response.success)
        {
          if (localization_only)
          {
            plan.request.localization_only = localization_only = false;
            continue;
          }
          return end(ExplorationEnd::kNoReachableView, plan.response.message);
        }
        const geometry_msgs::Point& p = plan.response.goal.pose.position;
        if (insidePolygon(boundary, Eigen::Vector2d(p.x, p.y)))
          view = toPose2D(plan.response.goal.pose);
        else
          plan.request.blacklist.push_back(p);  // outside the boundary: the next best
      }
      if (!view)
        return end(ExplorationEnd::kNoReachableView, "every view lies outside the boundary");

      const ViewCandidateArray& candidates = plan.response.candidates;
      const bool chosen_listed = candidates.chosen >= 0 &&
                                 static_cast<std::size_t>(candidates.chosen) < candidates.candidates.size();
      const double planned_path_m =
          chosen_listed && std::isfinite(candidates.candidates[candidates.chosen].path_length_m) ?
              candidates.candidates[candidates.chosen].path_length_m :
              0.0;
      char line[256];
      std::snprintf(line, sizeof(line),
                    "view %u: known %.1f m^2, path %.2f m, decision %.1f ms over %zu candidates; next (%.2f, %.2f)",
                    progress.views(), feedback_.known_area_m2, progress.pathLengthM(), candidates.planning_time_ms,
                    candidates.candidates.size(), view->x_m, view->y_m);
      NODELET_INFO("%s", line);
      auto progress_msg = boost::make_shared<std_msgs::String>();
      progress_msg->data = line;
      progress_pub_.publish(progress_msg);

      publishState("navigating");
      std::string error;
      const Outcome driven = navigate(*view, &progress, &error);
      if (driven == Outcome::kCancelled)
        return end(ExplorationEnd::kCancelled, "");
      if (driven == Outcome::kServerLost)
        return end(ExplorationEnd::kFailed, error);
      if (driven == Outcome::kLegEnded)
      {
        // Localized on the way: plan again from here, with what this stop mapped.
        if (const std::optional<ExplorationEnd> ended = stopOnTheWay(&localization_only, &error))
          return end(*ended, *ended == ExplorationEnd::kFailed ? error : "");
        // Plans that keep changing their minds (goals in turn, none reached) would drive for ever: a goal
        // not reached after twice its path and two legs more since the last view is dropped.
        const double driven_m = progress.pathLengthM() - path_at_last_view_m;
        if (driven_m > 2.0 * (planned_path_m + max_leg_m_))
        {
          NODELET_WARN("%.1f m driven since the last view and (%.2f, %.2f), %.1f m away when planned, not reached: "
                       "blacklisted", driven_m, view->x_m, view->y_m, planned_path_m);
          progress.blacklist(Eigen::Vector2d(view->x_m, view->y_m));
          path_at_last_view_m = progress.pathLengthM();
        }
        scan_here = false;
        continue;
      }
      if (driven != Outcome::kSucceeded)
      {
        // Aborted (not preempted): never again, and the next best without a new view.
        NODELET_WARN("navigation to (%.2f, %.2f) failed (%s): blacklisted", view->x_m, view->y_m, error.c_str());
        progress.blacklist(Eigen::Vector2d(view->x_m, view->y_m));
        scan_here = false;
        if (++consecutive_aborts >= max_consecutive_aborts_)
          return end(ExplorationEnd::kNoReachableView, "navigation aborted " + std::to_string(consecutive_aborts) +
                                                           " goals in a row");
        // From a pose the last local map did not confirm, aborts may come from the pose (a kidnap, a slip)
        // rather than from the goals: a local map where the robot stands registers it again or finds it lost.
        if (last_registration_rejected_)
          if (const std::optional<ExplorationEnd> ended = stopOnTheWay(&localization_only, &error))
            return end(*ended, *ended == ExplorationEnd::kFailed ? error : "");
        continue;
      }
      consecutive_aborts = 0;
    }
    finish(ExplorationEnd::kCancelled, "shutting down", progress);
  }

  std::string map_frame_ = "map";
  std::string base_frame_ = "base_link";
  GridNavigatorConfig navigation_config_;
  double view_timeout_s_ = 120.0;
  double navigation_timeout_s_ = 300.0;
  static constexpr int kViewRetries = 2;
  static constexpr double kStillS = 0.5;  // ROS time
  static constexpr double kStillTimeoutS = 15.0;  // wall time
  static constexpr int kMaxGoalResends = 3;  // for goals a restarted move_base lost
  static constexpr double kLegStopClearanceM = 0.6;
  double server_timeout_s_ = 60.0;  // wall time
  double max_leg_m_ = 1.2;
  double lost_timeout_s_ = 300.0;  // wall time
  // The mission's (execute thread only).
  double driven_since_scan_m_ = 0.0;
  std::uint32_t localization_stops_ = 0;
  double blacklist_radius_m_ = 0.5;
  int max_consecutive_aborts_ = 5;
  bool last_registration_rejected_ = false;  // the latest view's or stop's

  tf2_ros::Buffer tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<AcquireClient> acquire_;
  std::unique_ptr<MoveBaseClient> move_base_;
  ros::ServiceClient plan_client_;
  ros::Publisher state_pub_, progress_pub_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
  ros::WallTimer clients_timer_;  // until clientsReady()
  std::mutex clients_mutex_;      // guards the making of acquire_ and move_base_, which then never change
  ros::Subscriber map_sub_, report_sub_, initial_pose_sub_;
  ros::ServiceServer pause_srv_, resume_srv_;
  std::unique_ptr<Server> server_;
  ExploreFeedback feedback_;  // mission thread only
  std::atomic<bool> paused_{ false };
  std::atomic<bool> shutting_down_{ false };
  ros::Time last_initial_pose_;  // ROS time at which the latest initialpose arrived

  std::mutex mutex_;  // guards map_, reports_ and last_initial_pose_
  std::condition_variable report_arrived_;
  nav_msgs::OccupancyGrid::ConstPtr map_;
  std::map<ros::Time, RegistrationReport::ConstPtr> reports_;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::ExplorationNodelet, nodelet::Nodelet)
