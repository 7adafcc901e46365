// The planner's parameters as loadNextViewPlannerConfig() reads them (config/planner.yaml's keys), each its
// default, a multiple of it, an extreme or raw bytes, and the AHP matrix: NextViewPlannerConfig::validate() and
// the planner's constructor refuse a bad set with std::invalid_argument; a set they accept must plan on a small
// map (a room, half seen) without a crash, a sanitizer report or a goal with non-finite values, or refuse the map
// for the one documented reason that depends on it (a sensor range over 1000 prediction cells of its resolution).
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "fuzz_input.h"
#include "trinocular_nbv/core/next_view_planner.h"
#include "trinocular_nbv/core/view_decision.h"

namespace trinocular_nbv
{
namespace fuzz
{
namespace
{

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double fuzzed(FuzzInput* in, double default_value)
{
  const double factors[] = { 1.0, 0.0, 0.5, 2.0, 10.0, 1e3, -1.0, 1e-9 };
  const double extremes[] = { kNaN, kInf, -kInf, 1e300, -1e-300, 0.0 };
  const uint8_t how = in->take<uint8_t>();
  if (how < 160)
    return default_value;
  if (how < 224)
    return default_value * factors[how % 8];
  if (how < 240)
    return extremes[how % 6];
  return in->take<double>();
}

int fuzzedInt(FuzzInput* in, int default_value)
{
  const uint8_t how = in->take<uint8_t>();
  if (how < 160)
    return default_value;
  return static_cast<int>(in->take<int16_t>());
}

void fuzzList(FuzzInput* in, std::vector<double>* values)
{
  if (in->take<uint8_t>() < 200)
    return;
  values->resize(in->take<uint8_t>() % 5);
  for (double& v : *values)
    v = fuzzed(in, 1.0);
}

PlanningGrid halfSeenRoom()
{
  PlanningGrid grid;
  grid.width = grid.height = 80;  // 4 m
  grid.origin_x_m = grid.origin_y_m = -2.0;
  grid.values.assign(static_cast<std::size_t>(grid.width) * grid.height, -1);
  for (int iy = 0; iy < grid.height; ++iy)
    for (int ix = 0; ix < grid.width / 2; ++ix)
    {
      const bool wall = ix == 0 || iy == 0 || iy == grid.height - 1;
      grid.values[grid.index(ix, iy)] = wall ? 100 : 0;
    }
  return grid;
}

}  // namespace
}  // namespace fuzz
}  // namespace trinocular_nbv

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size)
{
  using namespace trinocular_nbv;
  using fuzz::fuzzed;
  fuzz::FuzzInput in(data, size);
  NextViewPlannerConfig c;
  ViewDecisionConfig& d = c.decision;
  const DecisionStrategy strategies[] = { DecisionStrategy::kFuzzy, DecisionStrategy::kNearestFrontier,
                                          DecisionStrategy::kGainDistance };
  d.strategy = in.pick(strategies);
  for (double* v : { &d.w1, &d.w2, &d.c1, &d.c2, &d.d1, &d.d2, &d.lambda_per_m, &d.potential_scale_per_m,
                     &d.gain_scale_per_cell, &d.max_consistency_ratio })
    *v = fuzzed(&in, *v);
  if (in.take<uint8_t>() >= 128)
  {
    Eigen::MatrixXd m(2, 2);
    m << fuzzed(&in, 1.0), fuzzed(&in, 3.0), fuzzed(&in, 1.0 / 3.0), fuzzed(&in, 1.0);
    const AhpResult ahp = ahpWeights(m, d.max_consistency_ratio);
    if (ahp.valid)
    {
      fuzz::require(ahp.weights.allFinite() && (ahp.weights.array() >= 0.0).all());
      d.pairwise_comparison = m;
    }
  }
  GridNavigatorConfig& n = c.navigation;
  for (double* v : { &n.robot_radius_m, &n.clearance_m, &n.max_shift_m, &n.shift_step_m, &n.view_clearance_m })
    *v = fuzzed(&in, *v);
  ViewPredictorConfig& p = c.prediction;
  for (double* v : { &p.max_range_m, &p.min_range_m, &p.fov_rad, &p.pan_half_range_rad })
    *v = fuzzed(&in, *v);
  p.coarsening = fuzz::fuzzedInt(&in, p.coarsening);
  CandidateGeneratorConfig& g = c.generation;
  g.max_range_m = p.max_range_m;
  g.fov_rad = std::min(2.0 * M_PI, p.fov_rad + 2.0 * p.pan_half_range_rad);
  g.min_segment_cells = fuzz::fuzzedInt(&in, g.min_segment_cells);
  for (double* v : { &g.max_segment_extent_m, &g.min_line_length_m, &g.min_line_angle_rad, &g.min_visible_length_m,
                     &g.lattice_spacing_m, &g.lattice_radius_m })
    *v = fuzzed(&in, *v);
  fuzz::fuzzList(&in, &g.standoff_distances_m);
  fuzz::fuzzList(&in, &g.corner_standoff_distances_m);
  g.max_localization_candidates = fuzz::fuzzedInt(&in, g.max_localization_candidates);
  c.min_gain_cells = fuzzed(&in, c.min_gain_cells);
  c.heading_step_rad = fuzzed(&in, c.heading_step_rad);
  c.heading_tries = fuzz::fuzzedInt(&in, c.heading_tries);

  if (!c.validate().empty())
    return 0;
  std::unique_ptr<NextViewPlanner> planner;
  try
  {
    planner = std::make_unique<NextViewPlanner>(c);
  }
  catch (const std::invalid_argument&)
  {
    return 0;
  }
  static const PlanningGrid grid = fuzz::halfSeenRoom();
  ViewPlan plan;
  try
  {
    plan = planner->plan(grid, Pose2D{ -1.0, 0.0, 0.0 }, PlanRequest());
  }
  catch (const std::invalid_argument&)
  {
    // The one refusal that depends on the map: more than 1000 prediction cells of range on this grid.
    fuzz::require(c.prediction.max_range_m / (grid.resolution_m * c.prediction.coarsening) > 1000.0);
    return 0;
  }
  if (plan.chosen)
  {
    const Pose2D& goal = plan.candidates.at(*plan.chosen).pose;
    fuzz::require(std::isfinite(goal.x_m) && std::isfinite(goal.y_m) && std::isfinite(goal.yaw_rad));
  }
  return 0;
}
