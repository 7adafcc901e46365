#include "trinocular_nbv/core/path_follower.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace trinocular_nbv
{
namespace
{

constexpr double kControlPeriodS = 0.1;  // 10 Hz, as config/navigation.yaml
constexpr double kPhysicsStepS = 0.02;   // 50 Hz, as the simulator

double wrap(double a)
{
  return std::remainder(a, 2.0 * M_PI);
}

Pose2D pose(double x_m, double y_m, double yaw_rad)
{
  Pose2D p;
  p.x_m = x_m;
  p.y_m = y_m;
  p.yaw_rad = yaw_rad;
  return p;
}

/// Distance from p to the polyline [m].
double distanceToPath(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p)
{
  if (path.size() == 1)
    return (p - path[0]).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
  {
    const Eigen::Vector2d ab = path[i + 1] - path[i];
    const double t = ab.squaredNorm() > 0.0 ? std::clamp((p - path[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (path[i] + t * ab)).norm());
  }
  return best;
}

/// A unicycle whose velocities follow the command within acceleration limits (infinite: ideal), integrated
/// along exact arcs, like DiffDriveBase without odometry noise and solids.
struct Unicycle
{
  Pose2D pose;
  double linear_accel_mps2 = std::numeric_limits<double>::infinity();
  double angular_accel_rps2 = std::numeric_limits<double>::infinity();
  double v = 0.0, w = 0.0;

  void step(double v_goal, double w_goal, double dt)
  {
    v += std::clamp(v_goal - v, -linear_accel_mps2 * dt, linear_accel_mps2 * dt);
    w += std::clamp(w_goal - w, -angular_accel_rps2 * dt, angular_accel_rps2 * dt);
    const double dtheta = w * dt;
    const double ds = v * dt;
    if (std::abs(dtheta) < 1e-9)
    {
      pose.x_m += ds * std::cos(pose.yaw_rad + 0.5 * dtheta);
      pose.y_m += ds * std::sin(pose.yaw_rad + 0.5 * dtheta);
    }
    else
    {
      const double r = ds / dtheta;
      pose.x_m += r * (std::sin(pose.yaw_rad + dtheta) - std::sin(pose.yaw_rad));
      pose.y_m -= r * (std::cos(pose.yaw_rad + dtheta) - std::cos(pose.yaw_rad));
    }
    pose.yaw_rad = wrap(pose.yaw_rad + dtheta);
  }
};

struct FollowRun
{
  bool reached = false;
  double time_s = 0.0;
  Pose2D final_pose;
  double max_linear_mps = 0.0;       // largest |v| commanded
  double min_linear_mps = 0.0;       // smallest v commanded
  double max_angular_rps = 0.0;      // largest |w| commanded
  double max_path_distance_m = 0.0;  // farthest the robot got from the path
  std::vector<FollowerState> states;  // one per command
  std::vector<Pose2D> poses;          // one per command, before it
};

/// Follows the path from start on a unicycle until kReached or max_time_s (simulated), then 2 s more at rest
/// commands, so a robot that drifts off after "reached" shows in the final pose.
FollowRun follow(const PathFollowerConfig& config, const std::vector<Eigen::Vector2d>& path, double goal_yaw,
           const Pose2D& start, bool accel_limited = false, double max_time_s = 60.0)
{
  PathFollower follower(config);
  follower.setPath(path, goal_yaw);
  Unicycle robot;
  robot.pose = start;
  if (accel_limited)
  {
    robot.linear_accel_mps2 = 0.5;  // the simulated base's limits (config/simulator.yaml)
    robot.angular_accel_rps2 = 2.0;
  }
  FollowRun run;
  run.min_linear_mps = std::numeric_limits<double>::infinity();
  double settle_s = 0.0;
  for (double t = 0.0; t < max_time_s + 2.0; t += kControlPeriodS)
  {
    run.poses.push_back(robot.pose);
    const FollowerCommand cmd = follower.command(robot.pose);
    run.states.push_back(cmd.state);
    run.max_linear_mps = std::max(run.max_linear_mps, std::abs(cmd.linear_mps));
    run.min_linear_mps = std::min(run.min_linear_mps, cmd.linear_mps);
    run.max_angular_rps = std::max(run.max_angular_rps, std::abs(cmd.angular_rps));
    run.max_path_distance_m =
        std::max(run.max_path_distance_m, distanceToPath(path, Eigen::Vector2d(robot.pose.x_m, robot.pose.y_m)));
    if (cmd.state == FollowerState::kReached && !run.reached)
    {
      run.reached = true;
      run.time_s = t;
    }
    if (run.reached && (settle_s += kControlPeriodS) > 2.0)
      break;
    if (!run.reached && t > max_time_s)
      break;
    for (double s = 0.0; s < kControlPeriodS - 1e-9; s += kPhysicsStepS)
      robot.step(cmd.linear_mps, cmd.angular_rps, kPhysicsStepS);
  }
  run.final_pose = robot.pose;
  return run;
}

double positionError(const FollowRun& run, const Eigen::Vector2d& goal)
{
  return (Eigen::Vector2d(run.final_pose.x_m, run.final_pose.y_m) - goal).norm();
}

TEST(PathFollower, DefaultConfigIsValidAndMatchesTheBrief)
{
  const PathFollowerConfig c;
  EXPECT_EQ(c.validate(), "");
  EXPECT_DOUBLE_EQ(c.max_linear_mps, 0.3);
  EXPECT_DOUBLE_EQ(c.max_angular_rps, 1.0);
  EXPECT_DOUBLE_EQ(c.goal_tolerance_m, 0.05);
  EXPECT_NO_THROW(PathFollower{ c });
}

TEST(PathFollower, InvalidConfigIsRefusedNamingTheField)
{
  struct Case
  {
    const char* field;
    void (*set)(PathFollowerConfig*);
  };
  const Case cases[] = {
    { "max_linear_mps", [](PathFollowerConfig* c) { c->max_linear_mps = 0.0; } },
    { "max_linear_mps", [](PathFollowerConfig* c) { c->max_linear_mps = -0.1; } },
    { "max_linear_mps", [](PathFollowerConfig* c) { c->max_linear_mps = std::nan(""); } },
    { "max_angular_rps", [](PathFollowerConfig* c) { c->max_angular_rps = 0.0; } },
    { "max_angular_rps", [](PathFollowerConfig* c) { c->max_angular_rps = std::numeric_limits<double>::infinity(); } },
    { "lookahead_m", [](PathFollowerConfig* c) { c->lookahead_m = 0.0; } },
    { "goal_tolerance_m", [](PathFollowerConfig* c) { c->goal_tolerance_m = -0.05; } },
    { "yaw_tolerance_rad", [](PathFollowerConfig* c) { c->yaw_tolerance_rad = 0.0; } },
    { "yaw_tolerance_rad", [](PathFollowerConfig* c) { c->yaw_tolerance_rad = 4.0; } },
    { "turn_in_place_rad", [](PathFollowerConfig* c) { c->turn_in_place_rad = 0.0; } },
    { "turn_in_place_rad", [](PathFollowerConfig* c) { c->turn_in_place_rad = 3.5; } },
    { "angular_gain_per_s", [](PathFollowerConfig* c) { c->angular_gain_per_s = 0.0; } },
    { "slowdown_distance_m", [](PathFollowerConfig* c) { c->slowdown_distance_m = -1.0; } },
    { "min_linear_mps", [](PathFollowerConfig* c) { c->min_linear_mps = 0.5; } },
    { "min_linear_mps", [](PathFollowerConfig* c) { c->min_linear_mps = -0.01; } },
    { "corner_angle_rad", [](PathFollowerConfig* c) { c->corner_angle_rad = -0.1; } },
    { "corner_angle_rad", [](PathFollowerConfig* c) { c->corner_angle_rad = 4.0; } },
    { "corner_tolerance_m", [](PathFollowerConfig* c) { c->corner_tolerance_m = 0.0; } },
    { "corner_tolerance_m", [](PathFollowerConfig* c) { c->corner_tolerance_m = 0.5; } },
    { "leg_heading_tolerance_rad", [](PathFollowerConfig* c) { c->leg_heading_tolerance_rad = 0.0; } },
    { "leg_heading_tolerance_rad", [](PathFollowerConfig* c) { c->leg_heading_tolerance_rad = 1.0; } },
  };
  for (const Case& k : cases)
  {
    PathFollowerConfig c;
    k.set(&c);
    const std::string error = c.validate();
    EXPECT_NE(error.find(k.field), std::string::npos) << k.field << ": '" << error << "'";
    EXPECT_THROW(PathFollower{ c }, std::invalid_argument) << k.field;
  }
}

TEST(PathFollower, InvalidPathOrPoseIsRefused)
{
  PathFollower follower;
  const double nan = std::nan("");
  EXPECT_THROW(follower.setPath({}, 0.0), std::invalid_argument);
  EXPECT_THROW(follower.setPath({ Eigen::Vector2d(0, 0), Eigen::Vector2d(nan, 1) }, 0.0), std::invalid_argument);
  EXPECT_THROW(follower.setPath({ Eigen::Vector2d(1, 0) }, nan), std::invalid_argument);
  EXPECT_FALSE(follower.hasPath());
  follower.setPath({ Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0) }, 0.0);
  EXPECT_THROW(follower.setPath({}, 0.0), std::invalid_argument);
  EXPECT_EQ(follower.path().size(), 2u);  // the old path stays
  EXPECT_THROW(follower.command(pose(nan, 0.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(follower.command(pose(0.0, 0.0, std::numeric_limits<double>::infinity())), std::invalid_argument);
}

TEST(PathFollower, IdleWithoutPathAndAfterClear)
{
  PathFollower follower;
  FollowerCommand cmd = follower.command(pose(0, 0, 0));
  EXPECT_EQ(cmd.state, FollowerState::kIdle);
  EXPECT_EQ(cmd.linear_mps, 0.0);
  EXPECT_EQ(cmd.angular_rps, 0.0);
  follower.setPath({ Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0) }, 0.0);
  EXPECT_EQ(follower.command(pose(0, 0, 0)).state, FollowerState::kFollowing);
  follower.clear();
  cmd = follower.command(pose(0, 0, 0));
  EXPECT_EQ(cmd.state, FollowerState::kIdle);
  EXPECT_EQ(cmd.linear_mps, 0.0);
  EXPECT_EQ(toString(FollowerState::kAligning), "aligning");
}

TEST(PathFollower, StraightLineConvergesWithinTolerances)
{
  const PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0) };
  for (const bool accel_limited : { false, true })
  {
    const FollowRun run = follow(config, path, 0.0, pose(0, 0, 0), accel_limited);
    ASSERT_TRUE(run.reached) << "accel limited " << accel_limited;
    // It stops abeam the goal, not where the tolerance is first met.
    EXPECT_LE(positionError(run, path.back()), 0.2 * config.goal_tolerance_m);
    EXPECT_LE(std::abs(wrap(run.final_pose.yaw_rad)), config.yaw_tolerance_rad);
    EXPECT_LE(run.max_path_distance_m, 0.01);
    // 2 m at 0.3 m/s is 6.7 s; the slow-down adds some.
    EXPECT_LT(run.time_s, 12.0);
    EXPECT_NEAR(run.max_linear_mps, config.max_linear_mps, 1e-12);
  }
}

TEST(PathFollower, OffsetStartJoinsTheLine)
{
  const PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 0) };
  const FollowRun run = follow(config, path, 0.0, pose(0.0, 0.2, 0.3), true);
  ASSERT_TRUE(run.reached);
  EXPECT_LE(positionError(run, path.back()), config.goal_tolerance_m);
  // Back on the line within 1.5 m.
  double worst_m = 0.0;
  for (const Pose2D& p : run.poses)
    if (p.x_m > 1.5 && p.x_m < 2.9)
      worst_m = std::max(worst_m, std::abs(p.y_m));
  EXPECT_LT(worst_m, 0.03);
}

TEST(PathFollower, LShapedPathStaysNearTheCorner)
{
  const PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0), Eigen::Vector2d(2, 1.5) };
  for (const bool accel_limited : { false, true })
  {
    const FollowRun run = follow(config, path, M_PI / 2.0, pose(0, 0, 0), accel_limited);
    ASSERT_TRUE(run.reached) << "accel limited " << accel_limited;
    EXPECT_LE(positionError(run, path.back()), config.goal_tolerance_m);
    EXPECT_LE(std::abs(wrap(run.final_pose.yaw_rad - M_PI / 2.0)), config.yaw_tolerance_rad);
    // Plain pure pursuit would cut it by about 5 cm, the whole clearance; stopping at the corner, by about
    // corner_tolerance_m.
    EXPECT_LT(run.max_path_distance_m, config.corner_tolerance_m + 0.01) << "accel limited " << accel_limited;
    // It turned in place at the corner.
    EXPECT_NE(std::find(run.states.begin() + 1, run.states.end(), FollowerState::kTurning), run.states.end());
    EXPECT_LT(run.time_s, 25.0);
  }
}

TEST(PathFollower, ShallowBendIsNoCornerAndKeepsTheSpeed)
{
  // A 0.25 rad bend (below corner_angle_rad) at x = 1.5: followed at speed, cut by about a centimetre.
  const PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(1.5, 0),
                                           Eigen::Vector2d(1.5 + 1.5 * std::cos(0.25), 1.5 * std::sin(0.25)) };
  PathFollower follower(config);
  follower.setPath(path, 0.25);
  double slowest_mps = 1.0;
  for (const double x : { 1.3, 1.45, 1.5, 1.55 })
    slowest_mps = std::min(slowest_mps, follower.command(pose(x, 0.0, 0.0)).linear_mps);
  EXPECT_GT(slowest_mps, 0.25);
  const FollowRun run = follow(config, path, 0.25, pose(0, 0, 0), true);
  ASSERT_TRUE(run.reached);
  EXPECT_LT(run.max_path_distance_m, 0.015);
}

TEST(PathFollower, SlowsDownToACorner)
{
  const PathFollowerConfig config;
  PathFollower follower(config);
  follower.setPath({ Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0), Eigen::Vector2d(2, 2) }, 0.0);
  EXPECT_NEAR(follower.command(pose(0.5, 0.0, 0.0)).linear_mps, config.max_linear_mps, 1e-12);
  const FollowerCommand near = follower.command(pose(1.9, 0.0, 0.0));
  EXPECT_NEAR(near.linear_mps, config.max_linear_mps * 0.1 / config.slowdown_distance_m, 1e-9);
  EXPECT_NEAR(near.angular_rps, 0.0, 1e-12);  // steers to the corner, not past it
  // At the corner the lookahead point moves onto the next leg: a right angle, so it turns in place.
  const FollowerCommand at = follower.command(pose(1.99, 0.0, 0.0));
  EXPECT_EQ(at.state, FollowerState::kTurning);
  EXPECT_GT(at.angular_rps, 0.0);
}

TEST(PathFollower, GoalBehindTurnsInPlaceFirst)
{
  const PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(-1.2, 0) };
  const FollowRun run = follow(config, path, 0.0, pose(0, 0, 0), true);
  ASSERT_TRUE(run.reached);
  EXPECT_LE(positionError(run, path.back()), config.goal_tolerance_m);
  EXPECT_LE(std::abs(wrap(run.final_pose.yaw_rad)), config.yaw_tolerance_rad);  // turned back at the end
  EXPECT_GE(run.min_linear_mps, 0.0);  // never reverses
  ASSERT_FALSE(run.states.empty());
  EXPECT_EQ(run.states.front(), FollowerState::kTurning);
  // While turning the robot stays where it is (the base's deceleration aside).
  for (std::size_t i = 0; i < run.states.size() && run.states[i] == FollowerState::kTurning; ++i)
    EXPECT_LT(std::hypot(run.poses[i].x_m, run.poses[i].y_m), 0.01);
  // Then follows, then aligns to the goal heading.
  EXPECT_NE(std::find(run.states.begin(), run.states.end(), FollowerState::kFollowing), run.states.end());
  EXPECT_NE(std::find(run.states.begin(), run.states.end(), FollowerState::kAligning), run.states.end());
}

TEST(PathFollower, FinalHeadingIsHonoured)
{
  PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0.5) };
  for (const double yaw : { 0.0, M_PI / 2.0, M_PI, -2.5, 3.0 })
  {
    const FollowRun run = follow(config, path, yaw, pose(0, 0, 0.4), true);
    ASSERT_TRUE(run.reached) << "yaw " << yaw;
    EXPECT_LE(positionError(run, path.back()), config.goal_tolerance_m) << "yaw " << yaw;
    // The base's deceleration after "reached" turns it a little further.
    EXPECT_LE(std::abs(wrap(run.final_pose.yaw_rad - yaw)), config.yaw_tolerance_rad + 0.01) << "yaw " << yaw;
  }
  config.yaw_tolerance_rad = 0.01;
  const FollowRun run = follow(config, path, 1.0, pose(0, 0, 0.4), false);
  ASSERT_TRUE(run.reached);
  EXPECT_LE(std::abs(wrap(run.final_pose.yaw_rad - 1.0)), 0.01);
}

TEST(PathFollower, AlreadyAtTheGoalOnlyTurns)
{
  PathFollower follower;
  follower.setPath({ Eigen::Vector2d(1.0, 1.0) }, M_PI / 2.0);
  const FollowerCommand cmd = follower.command(pose(1.02, 1.0, 0.0));
  EXPECT_EQ(cmd.state, FollowerState::kAligning);
  EXPECT_EQ(cmd.linear_mps, 0.0);
  EXPECT_DOUBLE_EQ(cmd.angular_rps, 1.0);  // gain 2 x pi / 2, clamped
  EXPECT_EQ(follower.command(pose(1.02, 1.0, M_PI / 2.0 - 0.01)).state, FollowerState::kReached);
  // Reached is kept while the robot stays near; pushed away, it drives back.
  EXPECT_EQ(follower.command(pose(1.05, 1.0, M_PI / 2.0)).state, FollowerState::kReached);
  EXPECT_NE(follower.command(pose(1.5, 1.0, M_PI / 2.0)).state, FollowerState::kReached);
}

TEST(PathFollower, ReplanToTheSameGoalKeepsAligning)
{
  PathFollower follower;
  follower.setPath({ Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0) }, M_PI);
  // Within the tolerance but the goal still ahead: drives on to it.
  EXPECT_EQ(follower.command(pose(0.97, 0.0, 0.0)).state, FollowerState::kFollowing);
  // Abeam of it: there.
  EXPECT_EQ(follower.command(pose(1.0, 0.02, 0.0)).state, FollowerState::kAligning);
  // A replan from where the robot stands to the same goal.
  follower.setPath({ Eigen::Vector2d(1.0, 0.02), Eigen::Vector2d(1, 0) }, M_PI);
  EXPECT_EQ(follower.command(pose(1.0, 0.02, 0.5)).state, FollowerState::kAligning);
  // Another goal starts over.
  follower.setPath({ Eigen::Vector2d(1.0, 0.02), Eigen::Vector2d(2, 0) }, M_PI);
  EXPECT_NE(follower.command(pose(1.0, 0.02, 0.5)).state, FollowerState::kAligning);
}

TEST(PathFollower, ReportsCrossTrackAndRemainingPath)
{
  PathFollower follower;
  follower.setPath({ Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0), Eigen::Vector2d(2, 2) }, 0.0);
  const FollowerCommand left = follower.command(pose(1.0, 0.1, 0.0));
  EXPECT_NEAR(left.cross_track_m, 0.1, 1e-12);
  EXPECT_NEAR(left.remaining_path_m, 3.0, 1e-12);
  EXPECT_NEAR(left.distance_to_goal_m, std::hypot(1.0, 1.9), 1e-12);
  const FollowerCommand right = follower.command(pose(1.0, -0.1, 0.0));
  EXPECT_NEAR(right.cross_track_m, -0.1, 1e-12);
  // Steers back towards the path.
  EXPECT_LT(left.angular_rps, 0.0);
  EXPECT_GT(right.angular_rps, 0.0);
}

TEST(PathFollower, PathPassingNearItselfIsNotShortCut)
{
  // Out along y = 0 and back along y = 0.2: the robot at the start must follow the outbound leg, not the
  // return leg that passes 0.2 m away.
  const PathFollowerConfig config;
  const std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0), Eigen::Vector2d(2, 0.6),
                                           Eigen::Vector2d(0, 0.6) };
  const FollowRun run = follow(config, path, M_PI, pose(0, 0, 0), true);
  ASSERT_TRUE(run.reached);
  double max_x = 0.0;
  for (const Pose2D& p : run.poses)
    max_x = std::max(max_x, p.x_m);
  EXPECT_GT(max_x, 1.8);
  EXPECT_LE(positionError(run, path.back()), config.goal_tolerance_m);
}

TEST(PathFollower, CommandsStayWithinLimitsEverywhere)
{
  PathFollowerConfig config;
  config.max_linear_mps = 0.25;
  config.max_angular_rps = 0.7;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-3.0, 3.0), angle(-M_PI, M_PI);
  int commands = 0;
  for (int trial = 0; trial < 200; ++trial)
  {
    PathFollower follower(config);
    std::vector<Eigen::Vector2d> path;
    const int n = 1 + trial % 5;
    for (int i = 0; i < n; ++i)
      path.emplace_back(coord(rng), coord(rng));
    follower.setPath(path, angle(rng));
    for (int k = 0; k < 20; ++k)
    {
      const FollowerCommand cmd = follower.command(pose(coord(rng), coord(rng), angle(rng)));
      ++commands;
      ASSERT_TRUE(std::isfinite(cmd.linear_mps) && std::isfinite(cmd.angular_rps));
      EXPECT_GE(cmd.linear_mps, 0.0);
      EXPECT_LE(cmd.linear_mps, config.max_linear_mps + 1e-12);
      EXPECT_LE(std::abs(cmd.angular_rps), config.max_angular_rps + 1e-12);
      if (cmd.state == FollowerState::kTurning || cmd.state == FollowerState::kAligning ||
          cmd.state == FollowerState::kReached)
      {
        EXPECT_EQ(cmd.linear_mps, 0.0);
      }
    }
  }
  EXPECT_EQ(commands, 4000);
}

TEST(PathFollower, RandomPathsConvergeOnTheAccelerationLimitedBase)
{
  const PathFollowerConfig config;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-2.0, 2.0), angle(-M_PI, M_PI);
  for (int trial = 0; trial < 30; ++trial)
  {
    std::vector<Eigen::Vector2d> path{ Eigen::Vector2d(0, 0) };
    for (int i = 0; i < 1 + trial % 4; ++i)
      path.emplace_back(coord(rng), coord(rng));
    const double yaw = angle(rng);
    const FollowRun run = follow(config, path, yaw, pose(0, 0, angle(rng)), true, 120.0);
    ASSERT_TRUE(run.reached) << "trial " << trial;
    EXPECT_LE(positionError(run, path.back()), 0.4 * config.goal_tolerance_m) << "trial " << trial;
    EXPECT_LE(std::abs(wrap(run.final_pose.yaw_rad - yaw)), config.yaw_tolerance_rad + 0.01) << "trial " << trial;
    // Turning in place at the start and at corners keeps the robot near the path.
    EXPECT_LT(run.max_path_distance_m, 0.03) << "trial " << trial;
  }
}

}  // namespace
}  // namespace trinocular_nbv
