#pragma once

#include <string>

#include "trinocular_nbv/core/world.h"

namespace trinocular_nbv
{

/// @brief Why a candidate view was generated (ALGORITHM.md section 4, step 1).
enum class CandidateKind
{
  kMapExpansion,  ///< from the occlusion boundary (the paper's S_m)
  kLocalization   ///< keeps at least two mapped, non-parallel structures in view (the paper's S_l)
};

/**
 * @brief One candidate view and everything the planner learned about it, so a user can see why it was or
 * was not chosen. Filled step by step: generation sets pose and kind, positioning may move it or reject it,
 * prediction sets the gain, evaluation the distances, the decision the memberships.
 */
struct CandidateView
{
  Pose2D pose;  ///< robot position and sensor heading phi (yaw_rad) [m, rad, map frame]
  CandidateKind kind = CandidateKind::kMapExpansion;
  double gain_cells = 0.0;         ///< A_k: unseen and occlusion-boundary cells predicted visible [cells]
  double target_distance_m = 0.0;  ///< D_k: distance to the target E, else the path length (NextViewPlanner) [m]
  double path_length_m = 0.0;      ///< length of the path from the robot through known-empty space [m]
  double mu_expansion = 0.0;       ///< mu_G1, membership of the map-expansion goal, in [0, 1]
  double mu_target = 0.0;          ///< mu_G2, membership of the reach-the-target goal, in [0, 1]
  double score = 0.0;              ///< mu_D for the fuzzy strategy, the baseline's score otherwise
  bool rejected = false;           ///< dropped before or during the decision
  std::string rejection;           ///< why, when rejected
};

}  // namespace trinocular_nbv
