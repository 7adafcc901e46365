#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "trinocular_nbv/core/candidate_view.h"

namespace trinocular_nbv
{

/// @brief Largest relative deviation |M_ij * M_ji - 1| (and |M_ii - 1|) accepted by ahpWeights() by default;
/// 1/3 written as 0.3333 passes, 0.33 does not.
constexpr double kAhpReciprocalTolerance = 1e-3;

/// @brief Saaty's largest accepted consistency ratio.
constexpr double kAhpMaxConsistencyRatio = 0.1;

/// @brief Outcome of ahpWeights().
struct AhpResult
{
  /// Well formed and consistent; when false, reason says why
  bool valid = false;
  /// consistency_ratio <= the threshold; the numbers below are filled whenever the matrix is well formed
  bool consistent = false;
  std::string reason;          ///< empty when valid
  Eigen::VectorXd weights;     ///< principal eigenvector, all entries > 0, summing to 1
  double lambda_max = 0.0;     ///< principal (Perron) eigenvalue, >= n for a reciprocal matrix
  double consistency_index = 0.0;  ///< CI = (lambda_max - n) / (n - 1); 0 for n = 1
  double consistency_ratio = 0.0;  ///< CR = CI / RI(n), Saaty's random index; 0 for n <= 2
};

/**
 * @brief Saaty's analytic hierarchy process: goal weights from a pairwise comparison matrix.
 *
 * M_ij = alpha_i / alpha_j is the importance of goal i over goal j. The matrix must be square, 1 <= n <= 10
 * (Saaty's random index table RI(n) = 0, 0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45, 1.49 ends there),
 * with finite entries > 0, a unit diagonal and M_ji = 1 / M_ij, both within reciprocal_tolerance
 * (relative). The weights are the principal eigenvector normalised to sum 1 (a positive matrix: Perron's
 * root is real, simple and the largest in modulus, its eigenvector positive).
 * @param[in] pairwise the comparison matrix
 * @param[in] max_consistency_ratio largest accepted CR; a larger CR is refused, with the CR in the reason
 * @param[in] reciprocal_tolerance accepted relative deviation of the diagonal and the reciprocals
 */
AhpResult ahpWeights(const Eigen::MatrixXd& pairwise, double max_consistency_ratio = kAhpMaxConsistencyRatio,
                     double reciprocal_tolerance = kAhpReciprocalTolerance);

/**
 * @brief Membership of the map-expansion goal G1: A_k / A_max > C1 (ALGORITHM.md section 4),
 * mu_G1 = 1 / (1 + exp(-d1 * (A_k / A_max - C1))).
 *
 * A_max = 0 (no candidate reveals anything) gives the ratio 0: no candidate meets the goal, all get the
 * same membership and the decision falls to the other goal and the tie-break.
 * @param[in] gain_cells A_k [cells], finite, in [0, max_gain_cells]
 * @param[in] max_gain_cells A_max over the candidates [cells], finite, >= 0
 * @param[in] c1 threshold C1 of the ratio, in [0, 1]
 * @param[in] d1 sensitivity d1, finite, > 0
 * @return mu_G1 in [0, 1]
 * @throws std::invalid_argument on inputs outside these ranges
 */
double expansionMembership(double gain_cells, double max_gain_cells, double c1, double d1);

/**
 * @brief Membership of the reach-the-target goal G2: D_min / D_k > C2 (ALGORITHM.md section 4),
 * mu_G2 = 1 / (1 + exp(-d2 * (D_min / D_k - C2))).
 *
 * D_k = 0 (the candidate stands at the target) gives the ratio 1, whatever D_min (then 0 as well).
 * D_min = 0 < D_k gives the ratio 0, the limit of D_min / D_k as D_min goes to 0: a candidate at the target
 * beats every other one on this goal as much as the sigmoid allows.
 * @param[in] target_distance_m D_k [m], finite, >= min_target_distance_m
 * @param[in] min_target_distance_m D_min over the candidates [m], finite, >= 0
 * @param[in] c2 threshold C2 of the ratio, in [0, 1]
 * @param[in] d2 sensitivity d2, finite, > 0
 * @return mu_G2 in [0, 1]
 * @throws std::invalid_argument on inputs outside these ranges
 */
double targetMembership(double target_distance_m, double min_target_distance_m, double c2, double d2);

/// @brief How the next view is chosen among the candidates.
enum class DecisionStrategy
{
  kFuzzy,            ///< the paper: Bellman-Zadeh decision over G1 (expansion) and G2 (target)
  kNearestFrontier,  ///< baseline, Yamauchi's frontier exploration as explore_lite scores it
  kGainDistance      ///< baseline, Gonzalez-Banos & Latombe: gain discounted by path length
};

/// @brief "fuzzy", "nearest_frontier" or "gain_distance".
std::string toString(DecisionStrategy strategy);
/// @brief Inverse of toString(); empty for an unknown name.
std::optional<DecisionStrategy> strategyFromString(const std::string& name);

/// @brief Settings of the view decision (ALGORITHM.md section 4, step 4, and the two baselines).
struct ViewDecisionConfig
{
  DecisionStrategy strategy = DecisionStrategy::kFuzzy;  ///< which rule picks the view
  double c1 = 0.5;  ///< C1, threshold of A_k / A_max in G1, in [0, 1]
  double c2 = 0.5;  ///< C2, threshold of D_min / D_k in G2, in [0, 1]
  double d1 = 10.0;  ///< sensitivity of mu_G1 (the paper plots 5, 10, 20), > 0
  double d2 = 10.0;  ///< sensitivity of mu_G2 (the paper plots 5, 10, 20), > 0
  double w1 = 0.5;   ///< weight (exponent) of G1, >= 0; ignored when pairwise_comparison is set
  double w2 = 0.5;   ///< weight (exponent) of G2, >= 0, not both 0; ignored when pairwise_comparison is set
  /// AHP comparison of (G1, G2), 2 x 2, M_12 = importance of expansion over target; when set, the weights
  /// are its principal eigenvector (ahpWeights()) instead of w1, w2
  std::optional<Eigen::MatrixXd> pairwise_comparison;
  double max_consistency_ratio = kAhpMaxConsistencyRatio;  ///< largest accepted AHP consistency ratio, >= 0
  /// kGainDistance: score A_k * exp(-lambda L_k); 0.5 per m halves the worth of a view every 1.4 m of path
  /// (Gonzalez-Banos & Latombe leave lambda to the user; this is our choice for rooms of a few metres) [1/m]
  double lambda_per_m = 0.5;
  /// kNearestFrontier: explore_lite's cost potential_scale * distance - gain_scale * size
  /// (m-explore, explore/src/frontier_search.cpp, FrontierSearch::frontierCost; both terms there also carry
  /// the map resolution, a common factor that changes no choice). Its distance is the straight line to the
  /// frontier's nearest cell; we use the path length L_k, Yamauchi's nearest reachable frontier, and A_k for
  /// its frontier size. 3.0 is the value in explore_lite's shipped explore.launch (its code default is
  /// 1e-3) [1/m]
  double potential_scale_per_m = 3.0;
  /// kNearestFrontier: weight of A_k in the cost. explore_lite's size counts frontier cells (a length),
  /// A_k counts visible unseen cells (an area, hundreds of cells), so explore_lite's gain_scale 1.0 would
  /// swamp the distance. 0 gives Yamauchi's rule, the nearest frontier, ties to the larger gain [1/cell]
  double gain_scale_per_cell = 0.0;

  /// @brief Empty when valid, else the reason naming the field.
  std::string validate() const;
};

/**
 * @brief Picks the next view among the evaluated candidates (ALGORITHM.md section 4, step 4).
 *
 * kFuzzy: mu_D(k) = min(mu_G1(k)^w1, mu_G2(k)^w2) with A_max and D_min taken over the candidates still in
 * play; the largest mu_D wins. Candidates are ranked by log mu_D = min(w1 ln mu_G1, w2 ln mu_G2), computed
 * with a stable log-sigmoid, so no membership underflows to 0 and a common positive factor on (w1, w2) scales
 * every key alike: the choice does not change.
 * kNearestFrontier: score = -(potential_scale_per_m * L_k - gain_scale_per_cell * A_k), the negated
 * explore_lite cost; the largest score (lowest cost) wins.
 * kGainDistance: score = A_k * exp(-lambda_per_m * L_k), ranked by ln A_k - lambda L_k (no underflow ties).
 *
 * Tie-break, the same for every strategy: equal keys go to the larger A_k, then the smaller D_k, then the
 * shorter L_k, then the lower index. Keys are compared exactly (no tolerance), so the ranking is a strict
 * total order. Its first key agrees with a goal, which keeps the fuzzy choice monotone in the weights even at
 * ties (the proof is in the gtest ViewDecision.WeightMonotonicity).
 *
 * Thread-compatible: decide() is const and may run concurrently on different candidate vectors.
 */
class ViewDecision
{
public:
  /// @throws std::invalid_argument when the config is invalid
  explicit ViewDecision(const ViewDecisionConfig& config = ViewDecisionConfig());

  /**
   * @brief Scores the candidates and picks one.
   *
   * Already rejected candidates are skipped and left as they are. A candidate whose gain_cells,
   * target_distance_m or path_length_m is not finite or negative is rejected here (every strategy's
   * tie-break reads all three), with the field in its rejection. The others get score and, under kFuzzy,
   * mu_expansion and mu_target (both 0 under the baselines, which do not use them).
   * @param[in,out] candidates the evaluated candidates
   * @return index of the chosen candidate; empty when every candidate is rejected or there is none
   * @throws std::invalid_argument when candidates is null
   */
  std::optional<std::size_t> decide(std::vector<CandidateView>* candidates) const;

  double w1() const { return w1_; }  ///< the weight of G1 in use (from the AHP matrix if one is set)
  double w2() const { return w2_; }  ///< the weight of G2 in use (from the AHP matrix if one is set)
  const ViewDecisionConfig& config() const { return config_; }  ///< the validated settings

private:
  ViewDecisionConfig config_;
  double w1_ = 0.5;
  double w2_ = 0.5;
};

}  // namespace trinocular_nbv
