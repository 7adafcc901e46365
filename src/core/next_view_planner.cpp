#include "trinocular_nbv/core/next_view_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace trinocular_nbv
{

namespace
{
using Clock = std::chrono::steady_clock;

double millisecondsSince(Clock::time_point start)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string prefixed(const std::string& block, const std::string& reason)
{
  return reason.empty() ? reason : block + "." + reason;
}
}  // namespace

std::string NextViewPlannerConfig::validate() const
{
  for (const std::string& reason : { prefixed("generation", generation.validate()),
                                     prefixed("navigation", navigation.validate()),
                                     prefixed("prediction", prediction.validate()),
                                     prefixed("decision", decision.validate()) })
    if (!reason.empty())
      return reason;
  if (!(std::isfinite(min_gain_cells) && min_gain_cells >= 0.0))
    return "min_gain_cells must be zero or positive";
  if (!(std::isfinite(heading_step_rad) && heading_step_rad > 0.0))
    return "heading_step_rad must be positive";
  if (heading_tries < 0)
    return "heading_tries must be zero or positive";
  return "";
}

std::string toString(PlanStatus status)
{
  switch (status)
  {
    case PlanStatus::kPlanned:
      return "planned";
    case PlanStatus::kComplete:
      return "complete";
    case PlanStatus::kNoCandidate:
      return "no candidate";
  }
  return "unknown";
}

NextViewPlanner::NextViewPlanner(const NextViewPlannerConfig& config)
  : config_(config), generator_(config.generation), decision_(config.decision)
{
  const std::string reason = config_.validate();
  if (!reason.empty())
    throw std::invalid_argument("NextViewPlanner: " + reason);
  workspace_ = std::make_unique<Workspace>(config_.navigation);
}

ViewPlan NextViewPlanner::plan(const PlanningGrid& grid, const Pose2D& robot, const PlanRequest& request) const
{
  const Clock::time_point start = Clock::now();
  if (!(std::isfinite(robot.x_m) && std::isfinite(robot.y_m) && std::isfinite(robot.yaw_rad)))
    throw std::invalid_argument("NextViewPlanner::plan: the robot pose is not finite");
  CandidateSet set = generator_.generate(grid, robot);
  ViewPlan result = evaluate(grid, robot, request, std::move(set.candidates));
  result.segments = std::move(set.segments);
  result.lines = std::move(set.lines);
  result.planning_time_ms = millisecondsSince(start);
  return result;
}

ViewPlan NextViewPlanner::evaluate(const PlanningGrid& grid, const Pose2D& robot, const PlanRequest& request,
                                   std::vector<CandidateView> candidates) const
{
  const Clock::time_point start = Clock::now();
  if (!(std::isfinite(robot.x_m) && std::isfinite(robot.y_m) && std::isfinite(robot.yaw_rad)))
    throw std::invalid_argument("NextViewPlanner::evaluate: the robot pose is not finite");
  const std::optional<Eigen::Vector2d>& target = request.target;
  if (target && !target->allFinite())
    throw std::invalid_argument("NextViewPlanner::evaluate: the target is not finite");
  for (const Eigen::Vector2d& p : request.blacklist)
    if (!p.allFinite())
      throw std::invalid_argument("NextViewPlanner::evaluate: a blacklist position is not finite");
  if (!(std::isfinite(request.blacklist_radius_m) && request.blacklist_radius_m >= 0.0))
    throw std::invalid_argument("NextViewPlanner::evaluate: the blacklist radius must be zero or positive");

  ViewPlan result;
  result.candidates = std::move(candidates);

  // The kept workspace, or a fresh one while another call uses it.
  std::unique_lock<std::mutex> lock(workspace_->mutex, std::try_to_lock);
  std::unique_ptr<Workspace> own;
  if (!lock.owns_lock())
    own = std::make_unique<Workspace>(config_.navigation);
  Workspace& work = own ? *own : *workspace_;

  Clock::time_point positioning_start = Clock::now();
  GridNavigator& navigator = work.navigator;
  navigator.setMap(grid);
  const Eigen::Vector2d robot_m(robot.x_m, robot.y_m);
  navigator.setRobot(robot_m);
  result.positioning_time_ms += millisecondsSince(positioning_start);

  const Clock::time_point prediction_start = Clock::now();
  const ViewPredictor predictor(config_.prediction, grid.resolution_m);
  predictor.prepare(grid, &work.prediction_grid);
  const PredictionGrid& prediction_grid = work.prediction_grid;
  result.prediction_time_ms += millisecondsSince(prediction_start);
  // The default wedge (pan +-2.7 rad) leaves a 0.6 deg sliver, 3 cm at 3 m: less than a cell, so turning
  // the heading would gain nothing.
  const double blind_rad = 2.0 * M_PI - config_.prediction.fov_rad - 2.0 * config_.prediction.pan_half_range_rad;
  const bool full_circle = blind_rad * config_.prediction.max_range_m < grid.resolution_m;

  double best_gain = 0.0;
  bool any_positioned = false;
  for (CandidateView& candidate : result.candidates)
  {
    if (request.localization_only && candidate.kind != CandidateKind::kLocalization)
    {
      candidate.rejected = true;
      candidate.rejection = "a localization view was requested";
      continue;
    }
    const auto blacklisted = [&](const Pose2D& pose) {
      const Eigen::Vector2d position(pose.x_m, pose.y_m);
      return std::any_of(request.blacklist.begin(), request.blacklist.end(),
                         [&](const Eigen::Vector2d& p) { return (p - position).norm() <= request.blacklist_radius_m; });
    };
    if (blacklisted(candidate.pose))
    {
      candidate.rejected = true;
      candidate.rejection = "blacklisted (navigation aborted or a view taken near here)";
      continue;
    }
    positioning_start = Clock::now();
    const Positioning positioning = navigator.checkPositioning(candidate.pose);
    result.positioning_time_ms += millisecondsSince(positioning_start);
    if (!positioning.accepted)
    {
      candidate.rejected = true;
      candidate.rejection = positioning.rejection;
      continue;
    }
    // Positioning may shift a candidate into a blacklisted place.
    if (blacklisted(positioning.pose))
    {
      candidate.rejected = true;
      candidate.rejection = "blacklisted after positioning (navigation aborted or a view taken near here)";
      continue;
    }
    any_positioned = true;
    candidate.pose = positioning.pose;
    candidate.path_length_m = positioning.path_length_m;

    const Clock::time_point predict = Clock::now();
    candidate.gain_cells = predictor.gain(prediction_grid, candidate.pose);
    for (int k = 1; !full_circle && k <= config_.heading_tries; ++k)
      for (const double sign : { -1.0, 1.0 })
      {
        Pose2D turned = candidate.pose;
        turned.yaw_rad = std::remainder(turned.yaw_rad + sign * k * config_.heading_step_rad, 2.0 * M_PI);
        const double gain = predictor.gain(prediction_grid, turned);
        if (gain > candidate.gain_cells)
        {
          candidate.gain_cells = gain;
          candidate.pose = turned;
        }
      }
    result.prediction_time_ms += millisecondsSince(predict);
    best_gain = std::max(best_gain, candidate.gain_cells);

    // A localization view re-registers a pose odometry alone carried: the nearer it is, the better, whatever
    // the target (on the office, views towards E sent the robot back 5 m to a room corner after every miss).
    candidate.target_distance_m = target && !request.localization_only ?
                                      (Eigen::Vector2d(candidate.pose.x_m, candidate.pose.y_m) - *target).norm() :
                                      candidate.path_length_m;
  }

  result.chosen = decision_.decide(&result.candidates);
  if (!any_positioned || !result.chosen)
    result.status = PlanStatus::kNoCandidate;
  else if (best_gain <= config_.min_gain_cells && !request.localization_only)
  {
    result.status = PlanStatus::kComplete;
    result.chosen.reset();
  }
  else
  {
    result.status = PlanStatus::kPlanned;
    const CandidateView& chosen = result.candidates[*result.chosen];
    double length_m = 0.0;
    std::string error;
    navigator.planPath(robot_m, Eigen::Vector2d(chosen.pose.x_m, chosen.pose.y_m), &result.path_m, &length_m,
                       &error);
  }
  result.planning_time_ms = millisecondsSince(start);
  return result;
}

}  // namespace trinocular_nbv
