#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/candidate_generator.h"
#include "trinocular_nbv/core/grid_navigation.h"
#include "trinocular_nbv/core/planning_grid.h"
#include "trinocular_nbv/core/candidate_view.h"
#include "trinocular_nbv/core/view_decision.h"
#include "trinocular_nbv/core/view_predictor.h"
#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief Settings of the whole generate-and-test planner: one block per step, plus the stopping rule.
struct NextViewPlannerConfig
{
  CandidateGeneratorConfig generation;  ///< step 1
  /// Step 2. Views prefer positions with only known-empty cells within 0.55 m (view_clearance_m): the sweep pans
  /// the sensor (about 0.1 m off the pan axis) all round, and a surface nearer than the triangulation's nearest
  /// depth (0.4 m) gives no points of its own but stripes matched to wrong planes. The mapper drops the directions
  /// of mapped ones (OccupancyMapperConfig::blind_range_m); unseen ones it cannot know, so they count as much.
  GridNavigatorConfig navigation = []
  {
    GridNavigatorConfig c;
    c.view_clearance_m = 0.55;
    return c;
  }();
  ViewPredictorConfig prediction;       ///< step 3
  ViewDecisionConfig decision;          ///< step 4
  /// Exploration is complete when no positioned candidate would reveal more than this; 40 cells of 5 cm
  /// are 0.1 m^2 [cells]
  double min_gain_cells = 40.0;
  /// When the predicted wedge misses more than a cell at range, headings phi +- k * heading_step_rad,
  /// k = 1..heading_tries, are tried too and the one seeing most is kept [rad]
  double heading_step_rad = 0.35;
  int heading_tries = 2;

  /// @brief Empty when valid, else the reason (each block's own validate() included).
  std::string validate() const;
};

/// @brief Outcome of one plan() call.
enum class PlanStatus
{
  kPlanned,     ///< a view was chosen
  kComplete,    ///< no positioned candidate reveals more than min_gain_cells
  kNoCandidate  ///< no candidate could be positioned and reached
};

/// @brief "planned", "complete" or "no candidate".
std::string toString(PlanStatus status);

/// @brief What a caller may add to a plan request.
struct PlanRequest
{
  std::optional<Eigen::Vector2d> target;  ///< the target E, if any [m, map frame]
  bool localization_only = false;         ///< consider only localization candidates (after a rejected registration)
  std::vector<Eigen::Vector2d> blacklist;  ///< candidates near these positions are rejected (aborted goals) [m]
  double blacklist_radius_m = 0.5;         ///< how near [m]
};

/// @brief One decision and everything behind it, for the goal, the markers and the report.
struct ViewPlan
{
  PlanStatus status = PlanStatus::kNoCandidate;
  std::vector<CandidateView> candidates;  ///< every candidate, rejected ones with their reason
  std::optional<std::size_t> chosen;      ///< index into candidates when status is kPlanned
  std::vector<BoundarySegment> segments;  ///< the occlusion-boundary segments the candidates came from
  std::vector<LineFeature> lines;         ///< the mapped line features of the localization candidates
  std::vector<Eigen::Vector2d> path_m;    ///< path from the robot to the chosen view, when one was chosen [m]
  double planning_time_ms = 0.0;          ///< wall time of plan() [ms]
  double positioning_time_ms = 0.0;       ///< of which positioning: distance fields, reachability, shifts [ms]
  double prediction_time_ms = 0.0;        ///< of which sensor data prediction [ms]
};

/**
 * @brief The paper's generate-and-test next-view planner (ALGORITHM.md section 4, Fig. 6).
 *
 * 1. Generate S = S_m U S_l (CandidateGenerator).
 * 2. Check positioning (GridNavigator): the footprint on known-empty cells with clearance, nearby positions
 *    tried, then reachability through known-empty space; the path length is kept.
 * 3. Predict A_k (ViewPredictor) from each positioned candidate; when the sensor wedge misses more than a
 *    cell at range, nearby headings are tried and the best kept.
 * 4. D_k. With a target E it is the straight-line distance from the candidate to E: E normally lies in
 *    unseen space, through which no path is known, and the paper's goal G2 is to get near E, not to
 *    travel little. Without a target (full exploration), and in a localization-only plan, it is the path
 *    length from the robot, so G2 then prefers views that are cheap to reach.
 * 5. Decide (ViewDecision): the fuzzy Bellman-Zadeh decision or a baseline.
 *
 * Thread-safe: plan() and evaluate() are const and their results depend on their arguments alone. The memory of
 * the navigation and prediction grids is kept for the next call (a decision on an 800 x 800 map would otherwise
 * fault in tens of megabytes of fresh pages); a call made while another uses it works in memory of its own.
 */
class NextViewPlanner
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit NextViewPlanner(const NextViewPlannerConfig& config = NextViewPlannerConfig());

  /**
   * @brief Plans the next view.
   * @param[in] grid the current map
   * @param[in] robot the robot's pose [m, rad, map frame]
   * @param[in] request target, blacklist, localization only
   * @throws std::invalid_argument on a malformed grid, a non-finite pose, target or blacklist entry, a
   * negative blacklist radius, or a sensor range of more than 1000 prediction cells at the grid's resolution
   * (prediction.max_range_m / (resolution_m * prediction.coarsening); raise coarsening)
   */
  ViewPlan plan(const PlanningGrid& grid, const Pose2D& robot, const PlanRequest& request = PlanRequest()) const;

  /**
   * @brief Steps 2 to 5 on given candidates (plan() without generation), for benchmarks and for callers with
   * candidates of their own; the plan's segments and lines stay empty.
   * @throws std::invalid_argument as plan()
   */
  ViewPlan evaluate(const PlanningGrid& grid, const Pose2D& robot, const PlanRequest& request,
                    std::vector<CandidateView> candidates) const;

  const NextViewPlannerConfig& config() const { return config_; }

private:
  /// The memory one evaluate() call works in.
  struct Workspace
  {
    explicit Workspace(const GridNavigatorConfig& config) : navigator(config) {}
    std::mutex mutex;  ///< held by the call using it
    GridNavigator navigator;
    PredictionGrid prediction_grid;
  };

  NextViewPlannerConfig config_;
  CandidateGenerator generator_;
  ViewDecision decision_;
  std::unique_ptr<Workspace> workspace_;  ///< kept between calls
};

}  // namespace trinocular_nbv
