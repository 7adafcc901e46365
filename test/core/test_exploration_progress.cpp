#include <gtest/gtest.h>

#include <cmath>

#include "trinocular_nbv/core/exploration_progress.h"

namespace trinocular_nbv
{
namespace
{

TEST(ExplorationProgress, NoBudgetNeverRunsOut)
{
  ExplorationProgress progress(ExplorationBudgets(), 10.0);
  for (int i = 0; i < 1000; ++i)
  {
    progress.addView();
    progress.addPosition(Eigen::Vector2d(0.5 * i, 0.0));
  }
  EXPECT_FALSE(progress.exhausted(1e9).has_value());
  EXPECT_EQ(progress.views(), 1000u);
  EXPECT_NEAR(progress.pathLengthM(), 0.5 * 999, 1e-9);
}

TEST(ExplorationProgress, EachBudgetRunsOutAtItsLimit)
{
  ExplorationBudgets views;
  views.max_views = 3;
  ExplorationProgress by_views(views, 0.0);
  by_views.addView();
  by_views.addView();
  EXPECT_FALSE(by_views.exhausted(0.0).has_value());
  by_views.addView();
  EXPECT_EQ(by_views.exhausted(0.0), ExplorationEnd::kViewBudget);

  ExplorationBudgets path;
  path.max_path_length_m = 2.0;
  ExplorationProgress by_path(path, 0.0);
  by_path.addPosition(Eigen::Vector2d(0.0, 0.0));
  by_path.addPosition(Eigen::Vector2d(0.6, 0.8));  // 1 m
  EXPECT_FALSE(by_path.exhausted(0.0).has_value());
  by_path.addPosition(Eigen::Vector2d(0.0, 0.0));  // 2 m
  EXPECT_EQ(by_path.exhausted(0.0), ExplorationEnd::kPathBudget);

  ExplorationBudgets time;
  time.max_time_s = 60.0;
  ExplorationProgress by_time(time, 100.0);
  EXPECT_FALSE(by_time.exhausted(159.9).has_value());
  EXPECT_EQ(by_time.exhausted(160.0), ExplorationEnd::kTimeBudget);
}

TEST(ExplorationProgress, JumpsAndNonFinitePositionsAreNotDriven)
{
  ExplorationProgress progress(ExplorationBudgets(), 0.0);
  progress.addPosition(Eigen::Vector2d(0.0, 0.0));
  progress.addPosition(Eigen::Vector2d(0.3, 0.0));
  progress.addPosition(Eigen::Vector2d(NAN, 0.0));
  progress.addPosition(Eigen::Vector2d(3.3, 0.0));  // a 3 m relocalization jump
  progress.addPosition(Eigen::Vector2d(3.5, 0.0));
  EXPECT_NEAR(progress.pathLengthM(), 0.5, 1e-9);
}

TEST(ExplorationProgress, RefusesNegativeBudgets)
{
  ExplorationBudgets budgets;
  budgets.max_path_length_m = -1.0;
  EXPECT_THROW(ExplorationProgress(budgets, 0.0), std::invalid_argument);
  budgets = ExplorationBudgets();
  budgets.max_time_s = NAN;
  EXPECT_THROW(ExplorationProgress(budgets, 0.0), std::invalid_argument);
}

TEST(ExplorationProgress, KnownAreaAndPolygon)
{
  PlanningGrid grid;
  grid.width = 4;
  grid.height = 2;
  grid.resolution_m = 0.5;
  grid.values = { -1, 0, 0, 100, 0, 20, -1, 100 };
  EXPECT_DOUBLE_EQ(knownEmptyAreaM2(grid), 4 * 0.25);

  const std::vector<Eigen::Vector2d> l_shape = { { 0, 0 }, { 2, 0 }, { 2, 1 }, { 1, 1 }, { 1, 2 }, { 0, 2 } };
  EXPECT_TRUE(insidePolygon(l_shape, Eigen::Vector2d(0.5, 1.5)));
  EXPECT_TRUE(insidePolygon(l_shape, Eigen::Vector2d(1.5, 0.5)));
  EXPECT_FALSE(insidePolygon(l_shape, Eigen::Vector2d(1.5, 1.5)));
  EXPECT_FALSE(insidePolygon(l_shape, Eigen::Vector2d(-0.1, 0.5)));
  EXPECT_TRUE(insidePolygon({}, Eigen::Vector2d(1e6, 1e6))) << "no boundary";
}

}  // namespace
}  // namespace trinocular_nbv
