#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <vector>

#include "trinocular_nbv/core/grid_navigation.h"
#include "trinocular_nbv/core/next_view_planner.h"

namespace trinocular_nbv
{
namespace
{
constexpr double kRes = 0.05;

/// A 10 m x 6 m grid: a known room [0.5, 4.5] x [0.5, 5.5] with walls, a 1 m door in its right wall at
/// y 2.5..3.5; everything right of the room is unseen, except, if explored, a second room up to x 9.
PlanningGrid roomWithDoor(bool right_room_known)
{
  PlanningGrid grid;
  grid.width = 200;
  grid.height = 120;
  grid.resolution_m = kRes;
  grid.values.assign(static_cast<std::size_t>(grid.width) * grid.height, -1);
  const auto set = [&](double x0, double y0, double x1, double y1, int8_t v) {
    for (int iy = 0; iy < grid.height; ++iy)
      for (int ix = 0; ix < grid.width; ++ix)
      {
        const double x = grid.centreX(ix), y = grid.centreY(iy);
        if (x >= x0 && x <= x1 && y >= y0 && y <= y1)
          grid.values[grid.index(ix, iy)] = v;
      }
  };
  const double right = right_room_known ? 9.0 : 4.5;
  set(0.5, 0.5, right, 5.5, 0);
  set(0.4, 0.4, right + 0.1, 0.5, 100);   // bottom wall
  set(0.4, 5.5, right + 0.1, 5.6, 100);   // top wall
  set(0.4, 0.4, 0.5, 5.6, 100);           // left wall
  set(4.5, 0.4, 4.6, 2.5, 100);           // right wall below the door
  set(4.5, 3.5, 4.6, 5.6, 100);           // right wall above the door
  if (right_room_known)
    set(right, 0.4, right + 0.1, 5.6, 100);
  return grid;
}

TEST(NextViewPlanner, ChoosesAReachableCollisionFreeViewThatRevealsSomething)
{
  const PlanningGrid grid = roomWithDoor(false);
  const NextViewPlanner planner;
  const Pose2D robot{ 1.5, 3.0, 0.0 };
  const ViewPlan plan = planner.plan(grid, robot);
  ASSERT_EQ(plan.status, PlanStatus::kPlanned);
  ASSERT_TRUE(plan.chosen.has_value());
  const CandidateView& chosen = plan.candidates[*plan.chosen];
  EXPECT_FALSE(chosen.rejected);
  EXPECT_GT(chosen.gain_cells, planner.config().min_gain_cells);
  EXPECT_TRUE(std::isfinite(chosen.path_length_m));

  GridNavigator navigator(planner.config().navigation);
  navigator.setMap(grid);
  EXPECT_TRUE(navigator.validAt(chosen.pose.x_m, chosen.pose.y_m)) << "footprint on known-empty cells, clear of walls";
  ASSERT_GE(plan.path_m.size(), 2u);
  EXPECT_NEAR(plan.path_m.back().x(), chosen.pose.x_m, 1e-9);
  EXPECT_NEAR(plan.path_m.back().y(), chosen.pose.y_m, 1e-9);
  EXPECT_FALSE(plan.segments.empty());
  EXPECT_GT(plan.planning_time_ms, 0.0);
  EXPECT_LE(plan.prediction_time_ms, plan.planning_time_ms);

  std::size_t positioned = 0;
  for (const CandidateView& c : plan.candidates)
  {
    if (c.rejected)
    {
      EXPECT_FALSE(c.rejection.empty());
      continue;
    }
    ++positioned;
    EXPECT_LE(c.score, chosen.score);
    EXPECT_NEAR(c.target_distance_m, c.path_length_m, 1e-9) << "full exploration: D_k is the path length";
  }
  EXPECT_GE(positioned, 2u);
}

TEST(NextViewPlanner, AFullyKnownClosedRoomIsComplete)
{
  PlanningGrid grid = roomWithDoor(true);
  // Close the map: unseen cells outside the walls are occupied, as a mapped building's walls would be thick.
  for (int8_t& v : grid.values)
    if (v < 0)
      v = 100;
  const ViewPlan plan = NextViewPlanner().plan(grid, Pose2D{ 1.5, 3.0, 0.0 });
  EXPECT_EQ(plan.status, PlanStatus::kComplete);
  EXPECT_FALSE(plan.chosen.has_value());
}

TEST(NextViewPlanner, AnEnclosedRobotHasNoCandidate)
{
  PlanningGrid grid = roomWithDoor(false);
  // A cage of walls 0.8 m around the robot: every candidate outside it is unreachable.
  for (int iy = 0; iy < grid.height; ++iy)
    for (int ix = 0; ix < grid.width; ++ix)
    {
      const double d = std::max(std::abs(grid.centreX(ix) - 2.0), std::abs(grid.centreY(iy) - 3.0));
      if (d >= 0.8 && d <= 0.9)
        grid.values[grid.index(ix, iy)] = 100;
    }
  const ViewPlan plan = NextViewPlanner().plan(grid, Pose2D{ 2.0, 3.0, 0.0 });
  EXPECT_NE(plan.status, PlanStatus::kPlanned);
  EXPECT_FALSE(plan.chosen.has_value());
  for (const CandidateView& c : plan.candidates)
    if (!c.rejected)
    {
      EXPECT_LE(c.gain_cells, NextViewPlannerConfig().min_gain_cells) << "only candidates inside the cage remain";
    }
}

TEST(NextViewPlanner, TheTargetWeightPullsTheViewTowardsTheTarget)
{
  const PlanningGrid grid = roomWithDoor(false);
  const Pose2D robot{ 1.5, 3.0, 0.0 };
  const Eigen::Vector2d target(8.0, 3.0);
  const auto chosen = [&](double w1, double w2) {
    NextViewPlannerConfig config;
    config.decision.w1 = w1;
    config.decision.w2 = w2;
    PlanRequest request;
    request.target = target;
    const ViewPlan plan = NextViewPlanner(config).plan(grid, robot, request);
    EXPECT_EQ(plan.status, PlanStatus::kPlanned);
    for (const CandidateView& c : plan.candidates)
      if (!c.rejected)
      {
        EXPECT_NEAR(c.target_distance_m, (Eigen::Vector2d(c.pose.x_m, c.pose.y_m) - target).norm(), 1e-9)
            << "with a target, D_k is the straight line to it";
      }
    return plan.candidates.at(plan.chosen.value());
  };
  const CandidateView expansion = chosen(0.9, 0.1);
  const CandidateView approach = chosen(0.1, 0.9);
  EXPECT_LE(approach.target_distance_m, expansion.target_distance_m);
  EXPECT_GE(expansion.gain_cells, approach.gain_cells);
}

TEST(NextViewPlanner, LocalizationOnlyKeepsLocalizationCandidates)
{
  const PlanningGrid grid = roomWithDoor(false);
  PlanRequest request;
  request.localization_only = true;
  const ViewPlan plan = NextViewPlanner().plan(grid, Pose2D{ 1.5, 3.0, 0.0 }, request);
  ASSERT_TRUE(plan.chosen.has_value()) << "the room's corners give localization views";
  EXPECT_EQ(plan.candidates[*plan.chosen].kind, CandidateKind::kLocalization);
  for (const CandidateView& c : plan.candidates)
    if (c.kind == CandidateKind::kMapExpansion)
    {
      EXPECT_TRUE(c.rejected);
    }
}

TEST(NextViewPlanner, ALocalizationViewIsJudgedByItsPathNotByTheTarget)
{
  const PlanningGrid grid = roomWithDoor(false);
  PlanRequest request;
  request.localization_only = true;
  request.target = Eigen::Vector2d(8.0, 3.0);
  const ViewPlan plan = NextViewPlanner().plan(grid, Pose2D{ 1.5, 3.0, 0.0 }, request);
  ASSERT_TRUE(plan.chosen.has_value());
  for (const CandidateView& c : plan.candidates)
    if (!c.rejected)
    {
      EXPECT_DOUBLE_EQ(c.target_distance_m, c.path_length_m);
    }
}

TEST(NextViewPlanner, BlacklistedPlacesAreNotChosenAgain)
{
  const PlanningGrid grid = roomWithDoor(false);
  const NextViewPlanner planner;
  const Pose2D robot{ 1.5, 3.0, 0.0 };
  const ViewPlan first = planner.plan(grid, robot);
  ASSERT_TRUE(first.chosen.has_value());
  const CandidateView& aborted = first.candidates[*first.chosen];
  PlanRequest request;
  request.blacklist = { Eigen::Vector2d(aborted.pose.x_m, aborted.pose.y_m) };
  request.blacklist_radius_m = 0.5;
  const ViewPlan second = planner.plan(grid, robot, request);
  ASSERT_TRUE(second.chosen.has_value());
  const CandidateView& next = second.candidates[*second.chosen];
  EXPECT_GT(std::hypot(next.pose.x_m - aborted.pose.x_m, next.pose.y_m - aborted.pose.y_m), 0.5);
  EXPECT_LE(next.score, aborted.score) << "the next best, not a better one";
  bool any_blacklisted = false;
  for (const CandidateView& c : second.candidates)
    any_blacklisted |= c.rejected && c.rejection.find("blacklisted") != std::string::npos;
  EXPECT_TRUE(any_blacklisted);
}

TEST(NextViewPlanner, APositionedViewIsBlacklistedWhereItEndsUp)
{
  const PlanningGrid grid = roomWithDoor(false);
  const NextViewPlanner planner;
  const Pose2D robot{ 1.5, 3.0, 0.0 };
  CandidateView against_wall;
  against_wall.pose = Pose2D{ 0.6, 3.0, 0.0 };  // the footprint overlaps the left wall: positioning shifts it
  const ViewPlan free_plan = planner.evaluate(grid, robot, PlanRequest(), { against_wall });
  ASSERT_FALSE(free_plan.candidates.at(0).rejected) << free_plan.candidates.at(0).rejection;
  const Pose2D shifted = free_plan.candidates.at(0).pose;
  ASSERT_GT(std::hypot(shifted.x_m - 0.6, shifted.y_m - 3.0), 0.1);

  PlanRequest request;
  request.blacklist = { Eigen::Vector2d(shifted.x_m, shifted.y_m) };
  request.blacklist_radius_m = 0.05;  // the shifted pose only, not the given one
  const ViewPlan plan = planner.evaluate(grid, robot, request, { against_wall });
  EXPECT_TRUE(plan.candidates.at(0).rejected);
  EXPECT_NE(plan.candidates.at(0).rejection.find("after positioning"), std::string::npos)
      << plan.candidates.at(0).rejection;
  EXPECT_FALSE(plan.chosen.has_value());
}

TEST(NextViewPlanner, RefusesInvalidInput)
{
  NextViewPlannerConfig config;
  config.min_gain_cells = -1.0;
  EXPECT_THROW(NextViewPlanner{ config }, std::invalid_argument);
  config = NextViewPlannerConfig();
  config.decision.w1 = config.decision.w2 = 0.0;
  EXPECT_THROW(NextViewPlanner{ config }, std::invalid_argument);
  const NextViewPlanner planner;
  const PlanningGrid grid = roomWithDoor(false);
  const Pose2D robot{ 1.5, 3.0, 0.0 };
  EXPECT_THROW(planner.plan(grid, Pose2D{ std::nan(""), 3.0, 0.0 }), std::invalid_argument);
  PlanRequest request;
  request.target = Eigen::Vector2d(INFINITY, 0.0);
  EXPECT_THROW(planner.plan(grid, robot, request), std::invalid_argument);
  request = PlanRequest();
  request.blacklist = { Eigen::Vector2d(NAN, 0.0) };
  EXPECT_THROW(planner.plan(grid, robot, request), std::invalid_argument);
  request = PlanRequest();
  request.blacklist_radius_m = -1.0;
  EXPECT_THROW(planner.plan(grid, robot, request), std::invalid_argument);
  PlanningGrid malformed = grid;
  malformed.values.pop_back();
  EXPECT_THROW(planner.plan(malformed, robot), std::invalid_argument);
}

// A planner keeps its navigation and prediction memory between calls: calls on other maps in between, and a call
// made while another holds that memory, must not change a plan.
TEST(NextViewPlanner, KeptMemoryDoesNotChangeThePlans)
{
  const PlanningGrid small = roomWithDoor(false);
  const PlanningGrid explored = roomWithDoor(true);
  PlanningGrid large = explored;
  large.width = explored.width + 60;  // unseen space on the right: another size and another Dijkstra window
  large.values.assign(static_cast<std::size_t>(large.width) * large.height, -1);
  for (int iy = 0; iy < large.height; ++iy)
    for (int ix = 0; ix < explored.width; ++ix)
      large.values[large.index(ix, iy)] = explored.values[explored.index(ix, iy)];
  const Pose2D robot{ 1.5, 3.0, 0.0 };
  const auto same = [](const ViewPlan& a, const ViewPlan& b)
  {
    if (a.status != b.status || a.chosen != b.chosen || a.candidates.size() != b.candidates.size() ||
        a.path_m != b.path_m)
      return false;
    for (std::size_t k = 0; k < a.candidates.size(); ++k)
    {
      const CandidateView &p = a.candidates[k], &q = b.candidates[k];
      if (p.pose.x_m != q.pose.x_m || p.pose.y_m != q.pose.y_m || p.pose.yaw_rad != q.pose.yaw_rad ||
          p.gain_cells != q.gain_cells || p.path_length_m != q.path_length_m || p.rejected != q.rejected)
        return false;
    }
    return true;
  };
  const ViewPlan small_fresh = NextViewPlanner().plan(small, robot);
  const ViewPlan large_fresh = NextViewPlanner().plan(large, robot);
  ASSERT_EQ(small_fresh.status, PlanStatus::kPlanned);
  ASSERT_FALSE(same(small_fresh, large_fresh));  // the maps differ enough to tell

  const NextViewPlanner planner;
  EXPECT_TRUE(same(planner.plan(large, robot), large_fresh));
  EXPECT_TRUE(same(planner.plan(small, robot), small_fresh));
  EXPECT_TRUE(same(planner.plan(large, robot), large_fresh));
  const Pose2D elsewhere{ 3.0, 2.0, 1.0 };
  EXPECT_TRUE(same(planner.plan(large, elsewhere), NextViewPlanner().plan(large, elsewhere)));

  // Concurrent calls: one works in the kept memory, the others in their own.
  std::vector<ViewPlan> plans(4);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < plans.size(); ++t)
    threads.emplace_back([&, t] { plans[t] = planner.plan(t % 2 ? small : large, robot); });
  for (std::thread& thread : threads)
    thread.join();
  for (std::size_t t = 0; t < plans.size(); ++t)
    EXPECT_TRUE(same(plans[t], t % 2 ? small_fresh : large_fresh)) << "thread " << t;
}

}  // namespace
}  // namespace trinocular_nbv
