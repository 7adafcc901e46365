#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/planning_grid.h"

namespace trinocular_nbv
{

/// @brief Why an exploration ended (the Explore action's result codes, in the same order).
enum class ExplorationEnd
{
  kTargetReached,
  kComplete,
  kNoReachableView,
  kViewBudget,
  kPathBudget,
  kTimeBudget,
  kCancelled,
  kFailed
};

/// @brief "target reached", "complete", ... for logs and reports.
std::string toString(ExplorationEnd end);

/// @brief Limits of one exploration; 0 means no limit.
struct ExplorationBudgets
{
  unsigned max_views = 0;          ///< views taken
  double max_path_length_m = 0.0;  ///< path driven [m]
  double max_time_s = 0.0;         ///< time since the start [s]
};

/**
 * @brief The bookkeeping of one exploration: views, path length, time, the goals navigation aborted, and
 * which budget ran out. Plain state, no ROS; the exploration nodelet drives it.
 */
class ExplorationProgress
{
public:
  /// @throws std::invalid_argument when a budget is negative or not finite
  ExplorationProgress(const ExplorationBudgets& budgets, double start_time_s);

  void addView() { ++views_; }
  /// @brief Adds the distance between consecutive robot positions; a jump above max_step_m (a relocalization,
  /// a teleport) is not driven and is ignored [m]
  void addPosition(const Eigen::Vector2d& position_m, double max_step_m = 1.0);
  /// @brief Remembers a goal navigation aborted, so it is not chosen again.
  void blacklist(const Eigen::Vector2d& goal_m) { blacklist_.push_back(goal_m); }

  /// @brief The budget that ran out at now_s, if any (views first, then path, then time).
  std::optional<ExplorationEnd> exhausted(double now_s) const;

  unsigned views() const { return views_; }
  double pathLengthM() const { return path_length_m_; }
  const std::vector<Eigen::Vector2d>& blacklisted() const { return blacklist_; }

private:
  ExplorationBudgets budgets_;
  double start_time_s_;
  unsigned views_ = 0;
  double path_length_m_ = 0.0;
  std::optional<Eigen::Vector2d> last_position_m_;
  std::vector<Eigen::Vector2d> blacklist_;
};

/// @brief Known-empty area of a grid [m^2].
double knownEmptyAreaM2(const PlanningGrid& grid);

/// @brief True when point lies inside the simple polygon (even-odd rule); a polygon of fewer than 3 vertices
/// contains everything (no boundary).
bool insidePolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point);

}  // namespace trinocular_nbv
