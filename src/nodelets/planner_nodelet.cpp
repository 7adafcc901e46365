// Planner nodelet: the next-view planner (NextViewPlanner) on the latest map, from the robot's pose in tf.
// Plans on ~plan (and, with ~plan_on_map, on every new map); publishes the goal, the pan command for it,
// every candidate, markers and a status.
//
// Threading: the manager may run the map, update, target, reconfigure and service callbacks at once. They
// share state_mutex_; a plan works on immutable snapshots (the grid and the planner are shared_ptrs to
// const, replaced whole), so a long plan never holds the lock and never blocks the map callbacks.
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>

#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <map_msgs/OccupancyGridUpdate.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "trinocular_nbv/PlanView.h"
#include "trinocular_nbv/PlannerConfig.h"
#include "trinocular_nbv/ViewCandidateArray.h"
#include "trinocular_nbv/core/next_view_planner.h"
#include "trinocular_nbv/ros/callback_guard.h"
#include "trinocular_nbv/ros/config_loaders.h"
#include "trinocular_nbv/ros/conversions.h"
#include "trinocular_nbv/ros/planner_conversions.h"

namespace trinocular_nbv
{

class PlannerNodelet : public nodelet::Nodelet
{
public:
  ~PlannerNodelet() override
  {
    for (ros::Subscriber* sub : { &map_sub_, &updates_sub_, &target_sub_ })
      sub->shutdown();
    for (ros::ServiceServer* server : { &plan_srv_, &reset_srv_ })
      server->shutdown();
    diagnostics_timer_.stop();
    plan_timer_.stop();
  }

private:
  void onInit() override
  {
    guard_ = std::make_unique<CallbackGuard>(getName());
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    NextViewPlannerConfig config;
    try
    {
      config = loadNextViewPlannerConfig(pnh);
      planner_ = std::make_shared<const NextViewPlanner>(config);
      pnh.param("map_frame", map_frame_, map_frame_);
      pnh.param("base_frame", base_frame_, base_frame_);
      pnh.param("plan_on_map", plan_on_map_, plan_on_map_);
      int max_markers = static_cast<int>(max_markers_);
      double max_map_cells = static_cast<double>(max_map_cells_);
      pnh.param("max_markers", max_markers, max_markers);
      pnh.param("max_map_cells", max_map_cells, max_map_cells);
      if (map_frame_.empty() || map_frame_[0] == '/' || base_frame_.empty() || base_frame_[0] == '/')
        throw std::invalid_argument("~map_frame and ~base_frame must be frame ids without a leading '/'");
      if (max_markers < 1 || !(max_map_cells >= 1.0))
        throw std::invalid_argument("~max_markers and ~max_map_cells must be at least 1");
      max_markers_ = static_cast<std::size_t>(max_markers);
      max_map_cells_ = static_cast<std::size_t>(max_map_cells);
      loadTarget(pnh);
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("planner not started: %s", e.what());
      return;
    }
    NODELET_INFO("planning in '%s' for '%s': strategy %s, w1 %.2f, w2 %.2f, robot radius %.2f m, sensor %.1f m over "
                 "%.0f deg, %s",
                 map_frame_.c_str(), base_frame_.c_str(), toString(config.decision.strategy).c_str(),
                 planner_->config().decision.w1, planner_->config().decision.w2, config.navigation.robot_radius_m,
                 config.prediction.max_range_m,
                 std::min(360.0, (config.prediction.fov_rad + 2.0 * config.prediction.pan_half_range_rad) * 180.0 / M_PI),
                 target_ ? "target given" : target_polar_ ? "target relative to the start" : "full exploration");

    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(tf_buffer_, nh);
    goal_pub_ = pnh.advertise<geometry_msgs::PoseStamped>("goal", 1, true);
    pan_pub_ = pnh.advertise<std_msgs::Float64>("pan_command", 1, true);
    candidates_pub_ = pnh.advertise<ViewCandidateArray>("candidates", 1, true);
    markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 1, true);
    status_pub_ = pnh.advertise<std_msgs::String>("status", 1, true);

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("planner");
    updater_->add("planner", this, &PlannerNodelet::diagnose);
    updater_->add("callbacks", guard_.get(), &CallbackGuard::report);
    diagnostics_timer_ =
        nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });

    // The server calls back at once with the ~ parameters: the loaded values, so nothing changes then.
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<PlannerConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](PlannerConfig& c, uint32_t) { reconfigure(c); });

    map_sub_ = nh.subscribe<nav_msgs::OccupancyGrid>("map", 1,
                                                     guard_->member("map", &PlannerNodelet::mapCallback, this));
    updates_sub_ = nh.subscribe<map_msgs::OccupancyGridUpdate>(
        "map_updates", 10, guard_->member("map_updates", &PlannerNodelet::updateCallback, this));
    target_sub_ = nh.subscribe<geometry_msgs::PoseStamped>("target", 1,
                                                           guard_->member("target",
                                                                          &PlannerNodelet::targetCallback, this));
    plan_srv_ = pnh.advertiseService("plan", &PlannerNodelet::planService, this);
    reset_srv_ = pnh.advertiseService("reset", &PlannerNodelet::resetService, this);
  }

  void loadTarget(const ros::NodeHandle& pnh)
  {
    std::vector<double> target;
    pnh.param("target", target, target);
    double range_m = std::nan(""), bearing_rad = 0.0;
    pnh.param("target_range_m", range_m, range_m);
    pnh.param("target_bearing_rad", bearing_rad, bearing_rad);
    if (!target.empty())
    {
      if (target.size() != 2 || !std::isfinite(target[0]) || !std::isfinite(target[1]))
        throw std::invalid_argument("~target must be [x, y] in the map frame");
      target_ = Eigen::Vector2d(target[0], target[1]);
    }
    else if (std::isfinite(range_m))
    {
      if (!(range_m >= 0.0) || !std::isfinite(bearing_rad))
        throw std::invalid_argument("~target_range_m must be >= 0 and ~target_bearing_rad finite");
      target_polar_ = Eigen::Vector2d(range_m, bearing_rad);
    }
  }

  void reconfigure(const PlannerConfig& c)
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    NextViewPlannerConfig config = planner_->config();
    ViewDecisionConfig& d = config.decision;
    const std::optional<DecisionStrategy> strategy = strategyFromString(c.strategy);
    if (!strategy)
    {
      NODELET_ERROR("reconfigure refused: strategy '%s' is not fuzzy, nearest_frontier or gain_distance",
                    c.strategy.c_str());
      return;
    }
    d.strategy = *strategy;
    d.w1 = c.w1;
    d.w2 = c.w2;
    d.c1 = c.c1;
    d.c2 = c.c2;
    d.d1 = c.d1;
    d.d2 = c.d2;
    d.lambda_per_m = c.lambda_per_m;
    config.min_gain_cells = c.min_gain_cells;
    try
    {
      planner_ = std::make_shared<const NextViewPlanner>(config);
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("reconfigure refused: %s", e.what());
      return;
    }
    NODELET_INFO("reconfigured: strategy %s, w1 %.2f, w2 %.2f, C1 %.2f, C2 %.2f, d1 %.1f, d2 %.1f", c.strategy.c_str(),
                 planner_->config().decision.w1, planner_->config().decision.w2, d.c1, d.c2, d.d1, d.d2);
  }

  void mapCallback(const nav_msgs::OccupancyGrid::ConstPtr& msg)
  {
    std::string error;
    const std::shared_ptr<PlanningGrid> grid = planningGridFromMsg(*msg, map_frame_, max_map_cells_, &error);
    if (!grid)
    {
      NODELET_ERROR_THROTTLE(5.0, "map dropped: %s", error.c_str());
      return;
    }
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      grid_ = grid;
      map_stamp_ = msg->header.stamp;
    }
    if (plan_on_map_)
      plan_timer_ = getNodeHandle().createTimer(
          ros::Duration(0.0), [this](const ros::TimerEvent&) { guard_->run("plan", [this] { planNow(); }); }, true);
  }

  void updateCallback(const map_msgs::OccupancyGridUpdate::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    std::string error;
    std::shared_ptr<PlanningGrid> grid = planningGridFromUpdate(grid_, *msg, map_frame_, &error);
    if (!error.empty())
      NODELET_WARN_THROTTLE(5.0, "map update dropped: %s", error.c_str());
    if (!grid)
      return;
    grid_ = std::move(grid);
    map_stamp_ = msg->header.stamp;
  }

  void targetCallback(const geometry_msgs::PoseStamped::ConstPtr& msg)
  {
    geometry_msgs::PoseStamped in_map;
    try
    {
      in_map = tf_buffer_.transform(*msg, map_frame_, ros::Duration(0.2));
    }
    catch (const tf2::TransformException& e)
    {
      NODELET_ERROR_THROTTLE(5.0, "target dropped: no transform from '%s' to '%s': %s", msg->header.frame_id.c_str(),
                             map_frame_.c_str(), e.what());
      return;
    }
    const Eigen::Vector2d target(in_map.pose.position.x, in_map.pose.position.y);
    if (!target.allFinite())
    {
      NODELET_ERROR_THROTTLE(5.0, "target dropped: not finite");
      return;
    }
    std::lock_guard<std::mutex> lock(state_mutex_);
    target_ = target;
    NODELET_INFO("target (%.2f, %.2f) in '%s'", target.x(), target.y(), map_frame_.c_str());
  }

  std::optional<Pose2D> robotPose(std::string* error)
  {
    try
    {
      const geometry_msgs::TransformStamped t =
          tf_buffer_.lookupTransform(map_frame_, base_frame_, ros::Time(0), ros::Duration(0.5));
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

  void planNow()
  {
    PlanView::Response response;
    plan(PlanView::Request(), &response);
  }

  bool planService(PlanView::Request& request, PlanView::Response& response)
  {
    plan(request, &response);
    return true;
  }

  void plan(const PlanView::Request& service_request, PlanView::Response* response)
  {
    PlanRequest request;
    request.localization_only = service_request.localization_only;
    if (service_request.blacklist_radius_m > 0.0)
      request.blacklist_radius_m = service_request.blacklist_radius_m;
    for (const geometry_msgs::Point& p : service_request.blacklist)
      request.blacklist.emplace_back(p.x, p.y);
    std::shared_ptr<const PlanningGrid> grid;
    std::shared_ptr<const NextViewPlanner> planner;
    ros::Time map_stamp;
    std::string error;
    const std::optional<Pose2D> robot = robotPose(&error);
    std::optional<Eigen::Vector2d> target;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      grid = grid_;
      planner = planner_;
      map_stamp = map_stamp_;
      if (robot && !start_)
        start_ = robot;
      if (!target_ && target_polar_ && start_)
        target_ = Eigen::Vector2d(start_->x_m, start_->y_m) +
                  (*target_polar_)(0) * Eigen::Vector2d(std::cos(start_->yaw_rad + (*target_polar_)(1)),
                                                        std::sin(start_->yaw_rad + (*target_polar_)(1)));
      target = target_;
    }
    if (service_request.has_target)
      target = Eigen::Vector2d(service_request.target.x, service_request.target.y);
    if (!grid || !robot)
    {
      response->success = false;
      response->message = !grid ? "no map yet" : error;
      NODELET_WARN_THROTTLE(5.0, "not planning: %s", response->message.c_str());
      return;
    }

    ViewPlan plan;
    try
    {
      request.target = target;
      plan = planner->plan(*grid, *robot, request);
    }
    catch (const std::exception& e)
    {
      response->success = false;
      response->message = std::string("planning failed: ") + e.what();
      NODELET_ERROR_THROTTLE(5.0, "%s", response->message.c_str());
      return;
    }

    std_msgs::Header header;
    header.frame_id = map_frame_;
    header.stamp = map_stamp;
    auto candidates = boost::make_shared<ViewCandidateArray>();
    candidates->header = header;
    toMsg(plan, candidates.get());
    candidates->strategy = toString(planner->config().decision.strategy);
    ViewDecision weights(planner->config().decision);
    candidates->w1 = weights.w1();
    candidates->w2 = weights.w2();
    response->candidates = *candidates;
    response->success = plan.status == PlanStatus::kPlanned;
    response->message = toString(plan.status);

    if (plan.chosen)
    {
      const CandidateView& view = plan.candidates[*plan.chosen];
      // The robot arrives heading along the path's last leg; the head pans from there to the view's heading,
      // so the base need not turn in place when the pan range reaches.
      double arrival = robot->yaw_rad;
      if (plan.path_m.size() >= 2)
      {
        const Eigen::Vector2d leg = plan.path_m.back() - plan.path_m[plan.path_m.size() - 2];
        arrival = std::atan2(leg.y(), leg.x());
      }
      const double half_range = planner->config().prediction.pan_half_range_rad;
      double pan = std::remainder(view.pose.yaw_rad - arrival, 2.0 * M_PI);
      if (std::abs(pan) > half_range)
      {
        arrival = view.pose.yaw_rad;
        pan = 0.0;
      }
      response->goal.header = header;
      toMsg(Pose2D{ view.pose.x_m, view.pose.y_m, arrival }, &response->goal.pose);
      response->pan_rad = pan;
      goal_pub_.publish(boost::make_shared<geometry_msgs::PoseStamped>(response->goal));
      auto pan_msg = boost::make_shared<std_msgs::Float64>();
      pan_msg->data = pan;
      pan_pub_.publish(pan_msg);
    }
    auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
    toMarkers(plan, planner->config().prediction, header, max_markers_, markers.get());
    markers_pub_.publish(markers);
    candidates_pub_.publish(candidates);
    auto status = boost::make_shared<std_msgs::String>();
    status->data = response->message;
    status_pub_.publish(status);

    std::size_t rejected = 0;
    for (const CandidateView& c : plan.candidates)
      rejected += c.rejected ? 1 : 0;
    NODELET_INFO("plan: %s, %zu candidates (%zu rejected), %.1f ms (positioning %.1f ms, prediction %.1f ms); goal "
                 "(%.2f, %.2f), pan %.2f rad",
                 response->message.c_str(), plan.candidates.size(), rejected, plan.planning_time_ms,
                 plan.positioning_time_ms, plan.prediction_time_ms, response->goal.pose.position.x,
                 response->goal.pose.position.y, response->pan_rad);
    std::lock_guard<std::mutex> lock(state_mutex_);
    last_status_ = response->message;
    last_candidates_ = plan.candidates.size();
    last_planning_ms_ = plan.planning_time_ms;
    ++plans_;
  }

  bool resetService(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& response)
  {
    auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
    visualization_msgs::Marker clear;
    clear.header.frame_id = map_frame_;
    clear.action = visualization_msgs::Marker::DELETEALL;
    markers->markers.push_back(clear);
    markers_pub_.publish(markers);
    std::lock_guard<std::mutex> lock(state_mutex_);
    grid_.reset();
    start_.reset();
    last_status_ = "reset";
    response.success = true;
    response.message = "map, start and markers cleared";
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status)
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (!grid_)
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no map yet");
    else if (last_status_ == "no candidate")
      status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no candidate could be positioned and reached");
    else
      status.summary(diagnostic_msgs::DiagnosticStatus::OK, last_status_.empty() ? "ready" : last_status_);
    status.add("plans", plans_);
    status.add("last candidates", last_candidates_);
    status.add("last planning time [ms]", last_planning_ms_);
    status.add("map cells", grid_ ? grid_->values.size() : 0);
  }

  std::string map_frame_ = "map";
  std::string base_frame_ = "base_link";
  bool plan_on_map_ = false;
  std::size_t max_markers_ = 300;
  std::size_t max_map_cells_ = 25000000;  // 5000 x 5000: 250 m square at 5 cm

  tf2_ros::Buffer tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<CallbackGuard> guard_;  // exceptions stop at the nodelet boundary
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<PlannerConfig>> reconfigure_;
  ros::Subscriber map_sub_, updates_sub_, target_sub_;
  ros::Publisher goal_pub_, pan_pub_, candidates_pub_, markers_pub_, status_pub_;
  ros::ServiceServer plan_srv_, reset_srv_;
  ros::WallTimer diagnostics_timer_;
  ros::Timer plan_timer_;

  std::mutex state_mutex_;  // guards everything below
  std::shared_ptr<const NextViewPlanner> planner_;
  std::shared_ptr<const PlanningGrid> grid_;
  ros::Time map_stamp_;
  std::optional<Pose2D> start_;
  std::optional<Eigen::Vector2d> target_;
  std::optional<Eigen::Vector2d> target_polar_;  // (range, bearing) from the start, until the start is known
  std::string last_status_;
  std::size_t last_candidates_ = 0;
  double last_planning_ms_ = 0.0;
  int plans_ = 0;
};

}  // namespace trinocular_nbv

PLUGINLIB_EXPORT_CLASS(trinocular_nbv::PlannerNodelet, nodelet::Nodelet)
