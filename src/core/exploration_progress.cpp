#include "trinocular_nbv/core/exploration_progress.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace trinocular_nbv
{

std::string toString(ExplorationEnd end)
{
  switch (end)
  {
    case ExplorationEnd::kTargetReached:
      return "target reached";
    case ExplorationEnd::kComplete:
      return "complete";
    case ExplorationEnd::kNoReachableView:
      return "no reachable view";
    case ExplorationEnd::kViewBudget:
      return "view budget";
    case ExplorationEnd::kPathBudget:
      return "path budget";
    case ExplorationEnd::kTimeBudget:
      return "time budget";
    case ExplorationEnd::kCancelled:
      return "cancelled";
    case ExplorationEnd::kFailed:
      return "failed";
  }
  return "unknown";
}

ExplorationProgress::ExplorationProgress(const ExplorationBudgets& budgets, double start_time_s)
  : budgets_(budgets), start_time_s_(start_time_s)
{
  if (!(std::isfinite(budgets.max_path_length_m) && budgets.max_path_length_m >= 0.0 &&
        std::isfinite(budgets.max_time_s) && budgets.max_time_s >= 0.0 && std::isfinite(start_time_s)))
    throw std::invalid_argument("ExplorationProgress: budgets must be zero (none) or positive, the start finite");
}

void ExplorationProgress::addPosition(const Eigen::Vector2d& position_m, double max_step_m)
{
  if (!position_m.allFinite())
    return;
  if (last_position_m_)
  {
    const double step = (position_m - *last_position_m_).norm();
    if (step <= max_step_m)
      path_length_m_ += step;
  }
  last_position_m_ = position_m;
}

std::optional<ExplorationEnd> ExplorationProgress::exhausted(double now_s) const
{
  if (budgets_.max_views > 0 && views_ >= budgets_.max_views)
    return ExplorationEnd::kViewBudget;
  if (budgets_.max_path_length_m > 0.0 && path_length_m_ >= budgets_.max_path_length_m)
    return ExplorationEnd::kPathBudget;
  if (budgets_.max_time_s > 0.0 && now_s - start_time_s_ >= budgets_.max_time_s)
    return ExplorationEnd::kTimeBudget;
  return std::nullopt;
}

double knownEmptyAreaM2(const PlanningGrid& grid)
{
  const auto empty = std::count_if(grid.values.begin(), grid.values.end(), [](int8_t v) { return v >= 0 && v < 50; });
  return static_cast<double>(empty) * grid.resolution_m * grid.resolution_m;
}

bool insidePolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point)
{
  if (polygon.size() < 3)
    return true;
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++)
  {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > point.y()) != (b.y() > point.y()) &&
        point.x() < a.x() + (point.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
      inside = !inside;
  }
  return inside;
}

}  // namespace trinocular_nbv
