#include "trinocular_nbv/core/path_follower.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

namespace trinocular_nbv
{
namespace
{

// Within this fraction of goal_tolerance_m the goal counts as reached even while still ahead.
constexpr double kFineFraction = 0.2;

double wrapAngle(double a)
{
  return std::remainder(a, 2.0 * M_PI);
}

double clampAbs(double value, double limit)
{
  return std::max(-limit, std::min(limit, value));
}

bool positiveFinite(double value)
{
  return std::isfinite(value) && value > 0.0;
}

}  // namespace

std::string PathFollowerConfig::validate() const
{
  if (!positiveFinite(max_linear_mps))
    return "max_linear_mps must be positive";
  if (!positiveFinite(max_angular_rps))
    return "max_angular_rps must be positive";
  if (!positiveFinite(lookahead_m))
    return "lookahead_m must be positive";
  if (!positiveFinite(goal_tolerance_m))
    return "goal_tolerance_m must be positive";
  if (!(positiveFinite(yaw_tolerance_rad) && yaw_tolerance_rad < M_PI))
    return "yaw_tolerance_rad must be in (0, pi)";
  if (!(positiveFinite(turn_in_place_rad) && turn_in_place_rad <= M_PI))
    return "turn_in_place_rad must be in (0, pi]";
  if (!positiveFinite(angular_gain_per_s))
    return "angular_gain_per_s must be positive";
  if (!(std::isfinite(slowdown_distance_m) && slowdown_distance_m >= 0.0))
    return "slowdown_distance_m must be zero or positive";
  if (!(std::isfinite(min_linear_mps) && min_linear_mps >= 0.0 && min_linear_mps <= max_linear_mps))
    return "min_linear_mps must be in [0, max_linear_mps]";
  if (!(std::isfinite(corner_angle_rad) && corner_angle_rad >= 0.0 && corner_angle_rad <= M_PI))
    return "corner_angle_rad must be in [0, pi] (pi: no corners)";
  if (!(positiveFinite(corner_tolerance_m) && corner_tolerance_m <= lookahead_m))
    return "corner_tolerance_m must be in (0, lookahead_m]";
  if (!(positiveFinite(leg_heading_tolerance_rad) && leg_heading_tolerance_rad <= turn_in_place_rad))
    return "leg_heading_tolerance_rad must be in (0, turn_in_place_rad]";
  return "";
}

std::string toString(FollowerState state)
{
  switch (state)
  {
    case FollowerState::kIdle:
      return "idle";
    case FollowerState::kFollowing:
      return "following";
    case FollowerState::kTurning:
      return "turning";
    case FollowerState::kAligning:
      return "aligning";
    case FollowerState::kReached:
      return "reached";
  }
  return "unknown";
}

PathFollower::PathFollower(const PathFollowerConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("path follower: " + error);
}

void PathFollower::setPath(const std::vector<Eigen::Vector2d>& waypoints_m, double goal_yaw_rad)
{
  if (waypoints_m.empty())
    throw std::invalid_argument("path follower: the path has no waypoint");
  if (!std::isfinite(goal_yaw_rad))
    throw std::invalid_argument("path follower: the goal heading is not finite");
  for (const Eigen::Vector2d& p : waypoints_m)
    if (!p.allFinite())
      throw std::invalid_argument("path follower: a waypoint is not finite");

  const bool same_goal = !path_.empty() && (path_.back() - waypoints_m.back()).norm() <= config_.goal_tolerance_m &&
                         std::abs(wrapAngle(goal_yaw_rad - goal_yaw_rad_)) <= config_.yaw_tolerance_rad;
  if (!same_goal)
  {
    turning_ = aligning_ = reached_ = false;
    onto_leg_ = true;
  }
  // A replan to the same goal keeps turning_ and onto_leg_: the new path starts where the robot is turning.
  next_corner_ = 0;
  path_ = waypoints_m;
  goal_yaw_rad_ = goal_yaw_rad;
  arc_m_.assign(path_.size(), 0.0);
  for (std::size_t i = 1; i < path_.size(); ++i)
    arc_m_[i] = arc_m_[i - 1] + (path_[i] - path_[i - 1]).norm();
  // Corners: the turn between the directions into and out of a waypoint, over segments of non-zero length.
  corner_arcs_m_.clear();
  std::optional<Eigen::Vector2d> incoming;
  for (std::size_t i = 0; i + 1 < path_.size(); ++i)
  {
    const Eigen::Vector2d d = path_[i + 1] - path_[i];
    if (d.norm() <= 1e-9)
      continue;
    const Eigen::Vector2d out = d.normalized();
    if (incoming)
    {
      const double turn = std::atan2(incoming->x() * out.y() - incoming->y() * out.x(), incoming->dot(out));
      if (std::abs(turn) > config_.corner_angle_rad)
        corner_arcs_m_.push_back(arc_m_[i]);
    }
    incoming = out;
  }
  segment_ = 0;
  progress_m_ = 0.0;
}

void PathFollower::clear()
{
  path_.clear();
  arc_m_.clear();
  corner_arcs_m_.clear();
  segment_ = 0;
  progress_m_ = 0.0;
  next_corner_ = 0;
  turning_ = aligning_ = reached_ = onto_leg_ = false;
}

Eigen::Vector2d PathFollower::pointAt(double s_m) const
{
  if (s_m <= 0.0 || path_.size() == 1)
    return path_.front();
  if (s_m >= arc_m_.back())
    return path_.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(arc_m_.begin(), arc_m_.end(), s_m) - arc_m_.begin());
  // arc_m_[i - 1] <= s_m < arc_m_[i]
  const double length = arc_m_[i] - arc_m_[i - 1];
  const double t = length > 0.0 ? (s_m - arc_m_[i - 1]) / length : 0.0;
  return path_[i - 1] + t * (path_[i] - path_[i - 1]);
}

FollowerCommand PathFollower::command(const Pose2D& pose)
{
  if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.yaw_rad))
    throw std::invalid_argument("path follower: the robot pose is not finite");
  FollowerCommand cmd;
  if (path_.empty())
    return cmd;

  const Eigen::Vector2d p(pose.x_m, pose.y_m);
  const Eigen::Vector2d& goal = path_.back();
  cmd.distance_to_goal_m = (goal - p).norm();

  // Projection, searched forward from the last one over a window of the path, so a path passing near itself
  // is not short-cut to its later part.
  double s_m = 0.0;
  if (path_.size() == 1)
  {
    cmd.remaining_path_m = cmd.distance_to_goal_m;
  }
  else
  {
    const double window_m = 2.0 * config_.lookahead_m + 1.0;
    double best_d2 = std::numeric_limits<double>::infinity();
    std::size_t best_segment = segment_;
    double best_s = progress_m_;
    double best_side = 0.0;
    for (std::size_t i = segment_; i + 1 < path_.size(); ++i)
    {
      if (i > segment_ && arc_m_[i] > progress_m_ + window_m)
        break;
      const Eigen::Vector2d a = path_[i];
      const Eigen::Vector2d ab = path_[i + 1] - a;
      const double length2 = ab.squaredNorm();
      const double t = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
      const Eigen::Vector2d q = a + t * ab;
      const double d2 = (p - q).squaredNorm();
      if (d2 < best_d2)
      {
        best_d2 = d2;
        best_segment = i;
        best_s = arc_m_[i] + t * std::sqrt(length2);
        const Eigen::Vector2d r = p - q;
        best_side = ab.x() * r.y() - ab.y() * r.x();
      }
    }
    segment_ = best_segment;
    progress_m_ = best_s;
    s_m = best_s;
    cmd.remaining_path_m = arc_m_.back() - s_m;
    cmd.cross_track_m = std::copysign(std::sqrt(best_d2), best_side);
  }

  if (reached_ && cmd.distance_to_goal_m > 2.0 * config_.goal_tolerance_m)
    reached_ = false;
  if (aligning_ && cmd.distance_to_goal_m > 2.0 * config_.goal_tolerance_m)
    aligning_ = false;  // pushed off the goal: drive back
  // On the last stretch only (a path that passes near its own end must not stop there at full speed), and
  // once the goal is no longer ahead: stopping where the tolerance is first met would leave the whole
  // tolerance as error, for any odometry or localization error to add to.
  const Eigen::Vector2d to_goal = goal - p;
  const double goal_ahead_m = std::cos(pose.yaw_rad) * to_goal.x() + std::sin(pose.yaw_rad) * to_goal.y();
  if (!aligning_ && cmd.distance_to_goal_m <= config_.goal_tolerance_m &&
      cmd.remaining_path_m <= config_.lookahead_m &&
      (goal_ahead_m <= 0.0 || cmd.distance_to_goal_m <= kFineFraction * config_.goal_tolerance_m))
    aligning_ = true;
  if (reached_)
  {
    cmd.state = FollowerState::kReached;
    cmd.heading_error_rad = wrapAngle(goal_yaw_rad_ - pose.yaw_rad);
    return cmd;
  }
  if (aligning_)
  {
    const double error = wrapAngle(goal_yaw_rad_ - pose.yaw_rad);
    cmd.heading_error_rad = error;
    if (std::abs(error) <= config_.yaw_tolerance_rad)
    {
      reached_ = true;
      cmd.state = FollowerState::kReached;
      return cmd;
    }
    cmd.state = FollowerState::kAligning;
    cmd.angular_rps = clampAbs(config_.angular_gain_per_s * error, config_.max_angular_rps);
    return cmd;
  }

  // The next corner not yet reached, else the end: the lookahead point stops there and the speed falls to it.
  while (next_corner_ < corner_arcs_m_.size() && corner_arcs_m_[next_corner_] <= s_m + config_.corner_tolerance_m)
  {
    ++next_corner_;
    onto_leg_ = true;
  }
  const bool before_corner = next_corner_ < corner_arcs_m_.size();
  const double stop_s_m = before_corner ? corner_arcs_m_[next_corner_] : path_.size() > 1 ? arc_m_.back() : 0.0;

  // The lookahead point in the robot's frame.
  const Eigen::Vector2d target = pointAt(std::min(s_m + config_.lookahead_m, stop_s_m));
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Eigen::Vector2d d = target - p;
  const double lx = c * d.x() + s * d.y();
  const double ly = -s * d.x() + c * d.y();
  const double l2 = lx * lx + ly * ly;
  const double alpha = l2 > 0.0 ? std::atan2(ly, lx) : 0.0;
  cmd.heading_error_rad = alpha;

  if (onto_leg_)
  {
    turning_ = std::abs(alpha) > config_.leg_heading_tolerance_rad;
    onto_leg_ = turning_;
  }
  else if (std::abs(alpha) > config_.turn_in_place_rad)
  {
    turning_ = true;
  }
  else if (turning_ && std::abs(alpha) < 0.5 * config_.turn_in_place_rad)
  {
    turning_ = false;
  }
  if (turning_)
  {
    cmd.state = FollowerState::kTurning;
    cmd.angular_rps = clampAbs(config_.angular_gain_per_s * alpha, config_.max_angular_rps);
    return cmd;
  }

  cmd.state = FollowerState::kFollowing;
  const double to_go_m =
      before_corner ? stop_s_m - s_m : std::max(cmd.remaining_path_m, cmd.distance_to_goal_m);
  double v = config_.max_linear_mps;
  if (config_.slowdown_distance_m > 0.0)
    v = std::max(config_.min_linear_mps, std::min(v, config_.max_linear_mps * to_go_m / config_.slowdown_distance_m));
  const double curvature = l2 > 0.0 ? 2.0 * ly / l2 : 0.0;
  double w = v * curvature;
  // Slower, not a straighter arc: the robot keeps to the arc through the lookahead point.
  if (std::abs(w) > config_.max_angular_rps)
  {
    v = config_.max_angular_rps / std::abs(curvature);
    w = std::copysign(config_.max_angular_rps, curvature);
  }
  cmd.linear_mps = v;
  cmd.angular_rps = w;
  return cmd;
}

}  // namespace trinocular_nbv
