#include "trinocular_nbv/core/view_decision.h"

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

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

CandidateView candidate(double gain_cells, double target_distance_m, double path_length_m = 1.0)
{
  CandidateView c;
  c.gain_cells = gain_cells;
  c.target_distance_m = target_distance_m;
  c.path_length_m = path_length_m;
  return c;
}

ViewDecisionConfig fuzzy(double w1, double w2)
{
  ViewDecisionConfig c;
  c.w1 = w1;
  c.w2 = w2;
  return c;
}

Eigen::MatrixXd matrix(std::initializer_list<std::initializer_list<double>> rows)
{
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& row : rows)
  {
    Eigen::Index j = 0;
    for (double v : row)
      m(i, j++) = v;
    ++i;
  }
  return m;
}

double sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

TEST(ViewDecision, ConfigDefaultsAndValidation)
{
  ViewDecisionConfig c;
  EXPECT_EQ(c.validate(), "");
  EXPECT_EQ(c.strategy, DecisionStrategy::kFuzzy);
  EXPECT_DOUBLE_EQ(c.c1, 0.5);
  EXPECT_DOUBLE_EQ(c.c2, 0.5);
  EXPECT_DOUBLE_EQ(c.d1, 10.0);
  EXPECT_DOUBLE_EQ(c.d2, 10.0);
  EXPECT_DOUBLE_EQ(c.w1, 0.5);
  EXPECT_DOUBLE_EQ(c.w2, 0.5);
  EXPECT_DOUBLE_EQ(c.max_consistency_ratio, 0.1);

  const auto refused = [](const ViewDecisionConfig& bad, const std::string& field) {
    const std::string why = bad.validate();
    EXPECT_NE(why.find(field), std::string::npos) << "'" << why << "' should name " << field;
    EXPECT_THROW(ViewDecision{bad}, std::invalid_argument) << field;
  };
  c = ViewDecisionConfig();
  c.c1 = 1.5;
  refused(c, "c1");
  c = ViewDecisionConfig();
  c.c2 = kNan;
  refused(c, "c2");
  c = ViewDecisionConfig();
  c.d1 = 0.0;
  refused(c, "d1");
  c = ViewDecisionConfig();
  c.d2 = kInf;
  refused(c, "d2");
  c = fuzzy(0.0, 0.0);
  refused(c, "both be 0");
  c = fuzzy(-0.1, 0.5);
  refused(c, "w1");
  c = ViewDecisionConfig();
  c.lambda_per_m = -1.0;
  refused(c, "lambda_per_m");
  c = ViewDecisionConfig();
  c.potential_scale_per_m = 0.0;
  refused(c, "potential_scale_per_m");
  c = ViewDecisionConfig();
  c.pairwise_comparison = matrix({{1, 2, 3}, {0.5, 1, 2}, {1.0 / 3, 0.5, 1}});
  refused(c, "2 x 2");
  c.pairwise_comparison = matrix({{1, 3}, {0.5, 1}});
  refused(c, "pairwise_comparison");
  c = ViewDecisionConfig();
  c.max_consistency_ratio = -0.1;
  refused(c, "max_consistency_ratio");

  // With a matrix, w1 and w2 are ignored: zeros there are fine.
  c = fuzzy(0.0, 0.0);
  c.pairwise_comparison = matrix({{1, 3}, {1.0 / 3, 1}});
  EXPECT_EQ(c.validate(), "");
  const ViewDecision d(c);
  EXPECT_NEAR(d.w1(), 0.75, 1e-12);
  EXPECT_NEAR(d.w2(), 0.25, 1e-12);
}

TEST(ViewDecision, StrategyNamesRoundTrip)
{
  for (DecisionStrategy s :
       {DecisionStrategy::kFuzzy, DecisionStrategy::kNearestFrontier, DecisionStrategy::kGainDistance})
    EXPECT_EQ(strategyFromString(toString(s)), s);
  EXPECT_EQ(toString(DecisionStrategy::kNearestFrontier), "nearest_frontier");
  EXPECT_FALSE(strategyFromString("Fuzzy").has_value());
}

TEST(Ahp, TwoByTwoWeights)
{
  const AhpResult r = ahpWeights(matrix({{1, 3}, {1.0 / 3, 1}}));
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_TRUE(r.consistent);
  ASSERT_EQ(r.weights.size(), 2);
  EXPECT_NEAR(r.weights(0), 0.75, 1e-12);
  EXPECT_NEAR(r.weights(1), 0.25, 1e-12);
  EXPECT_NEAR(r.lambda_max, 2.0, 1e-12);
  EXPECT_NEAR(r.consistency_index, 0.0, 1e-12);
  EXPECT_EQ(r.consistency_ratio, 0.0);  // n <= 2: always consistent

  // 1/4 written to the tolerance (|4 * 0.2500001 - 1| = 4e-7) still passes; w = (0.8, 0.2).
  const AhpResult q = ahpWeights(matrix({{1, 4}, {0.2500001, 1}}));
  ASSERT_TRUE(q.valid) << q.reason;
  EXPECT_NEAR(q.weights(0), 0.8, 1e-6);

  const AhpResult one = ahpWeights(matrix({{1}}));
  ASSERT_TRUE(one.valid) << one.reason;
  EXPECT_NEAR(one.weights(0), 1.0, 1e-15);
  EXPECT_EQ(one.consistency_ratio, 0.0);
}

TEST(Ahp, ConsistentMatricesHaveZeroRatio)
{
  // M_ij = alpha_i / alpha_j: rank one, lambda_max = n, the weights are alpha / sum(alpha).
  for (const std::vector<double>& alpha : {std::vector<double>{4, 2, 1}, std::vector<double>{1, 2, 3, 5}})
  {
    const Eigen::Index n = static_cast<Eigen::Index>(alpha.size());
    Eigen::MatrixXd m(n, n);
    double sum = 0.0;
    for (Eigen::Index i = 0; i < n; ++i)
    {
      sum += alpha[i];
      for (Eigen::Index j = 0; j < n; ++j)
        m(i, j) = alpha[i] / alpha[j];
    }
    const AhpResult r = ahpWeights(m);
    ASSERT_TRUE(r.valid) << r.reason;
    for (Eigen::Index i = 0; i < n; ++i)
      EXPECT_NEAR(r.weights(i), alpha[i] / sum, 1e-12) << i;
    EXPECT_NEAR(r.lambda_max, static_cast<double>(n), 1e-10);
    EXPECT_NEAR(r.consistency_ratio, 0.0, 1e-10);
  }
}

TEST(Ahp, InconsistentThreeByThreeRefused)
{
  // For a 3 x 3 reciprocal matrix with a = M12, b = M13, c = M23, det(M - lambda I) = 0 reads
  // mu^3 - 3 mu = r + 1/r with mu = lambda - 1, r = a c / b; mu = s + 1/s with s = r^(1/3) solves it, so
  // lambda_max = 1 + r^(1/3) + r^(-1/3), and the eigenvector equals the rows' geometric means (n = 3).
  //
  // a = 3, c = 3, b = 1 (1 beats 2 and 2 beats 3 threefold, yet 1 ties 3): r = 9, r^(1/3) = 2.080084,
  // lambda_max = 1 + 2.080084 + 0.480750 = 3.560834, CI = 0.560834 / 2 = 0.280417, CR = CI / 0.58 = 0.483477.
  // Row geometric means 3^(1/3), 1, 3^(-1/3) = 1.442250, 1, 0.693361 (sum 3.135611):
  // w = 0.459958, 0.318917, 0.221125.
  const Eigen::MatrixXd m = matrix({{1, 3, 1}, {1.0 / 3, 1, 3}, {1, 1.0 / 3, 1}});
  AhpResult r = ahpWeights(m);
  EXPECT_FALSE(r.valid);
  EXPECT_FALSE(r.consistent);
  EXPECT_NE(r.reason.find("0.483"), std::string::npos) << r.reason;
  EXPECT_NEAR(r.lambda_max, 3.560834, 1e-6);
  EXPECT_NEAR(r.consistency_index, 0.280417, 1e-6);
  EXPECT_NEAR(r.consistency_ratio, 0.483477, 1e-6);
  ASSERT_EQ(r.weights.size(), 3);
  EXPECT_NEAR(r.weights(0), 0.459958, 1e-6);
  EXPECT_NEAR(r.weights(1), 0.318917, 1e-6);
  EXPECT_NEAR(r.weights(2), 0.221125, 1e-6);
  // The threshold is configurable.
  r = ahpWeights(m, 0.5);
  EXPECT_TRUE(r.valid) << r.reason;

  // Circulant (1, 2, 1/2): lambda_max = 1 + 2 + 1/2 = 3.5 (eigenvector (1, 1, 1)), CI = 0.25,
  // CR = 0.25 / 0.58 = 0.431034; equal weights.
  r = ahpWeights(matrix({{1, 2, 0.5}, {0.5, 1, 2}, {2, 0.5, 1}}));
  EXPECT_FALSE(r.valid);
  EXPECT_NEAR(r.lambda_max, 3.5, 1e-9);
  EXPECT_NEAR(r.consistency_ratio, 0.431034, 1e-6);
  for (Eigen::Index i = 0; i < 3; ++i)
    EXPECT_NEAR(r.weights(i), 1.0 / 3.0, 1e-9);

  // Nearly consistent a = 2, b = 3, c = 2: r = 4/3, r^(1/3) = 1.100642, lambda_max = 3.009203,
  // CR = 0.004601 / 0.58 = 0.007933 <= 0.1: accepted. Geometric means 6^(1/3), 1, 6^(-1/3):
  // w = 0.539615, 0.296961, 0.163424.
  r = ahpWeights(matrix({{1, 2, 3}, {0.5, 1, 2}, {1.0 / 3, 0.5, 1}}));
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_NEAR(r.lambda_max, 3.009203, 1e-6);
  EXPECT_NEAR(r.consistency_ratio, 0.007933, 1e-6);
  EXPECT_NEAR(r.weights(0), 0.539615, 1e-6);
  EXPECT_NEAR(r.weights(1), 0.296961, 1e-6);
  EXPECT_NEAR(r.weights(2), 0.163424, 1e-6);
}

TEST(Ahp, InvalidMatricesRefused)
{
  const auto refused = [](const Eigen::MatrixXd& m, const std::string& words) {
    const AhpResult r = ahpWeights(m);
    EXPECT_FALSE(r.valid);
    EXPECT_NE(r.reason.find(words), std::string::npos) << "'" << r.reason << "' should say " << words;
  };
  refused(matrix({{1, 3}, {0.5, 1}}), "is not 1 /");               // non-reciprocal
  refused(matrix({{1, 3}, {0.33, 1}}), "is not 1 /");              // 1/3 written too coarsely
  refused(matrix({{1, 0}, {0, 1}}), "not finite and > 0");        // zero
  refused(matrix({{1, -2}, {-0.5, 1}}), "not finite and > 0");    // negative
  refused(matrix({{1, kNan}, {1, 1}}), "not finite and > 0");     // NaN
  refused(matrix({{1, kInf}, {0, 1}}), "not finite and > 0");     // infinite
  refused(matrix({{2, 1}, {1, 1}}), "diagonal");                  // diagonal not 1
  refused(matrix({{1, 2, 3}, {0.5, 1, 2}}), "not square");        // 2 x 3
  refused(Eigen::MatrixXd(0, 0), "empty");
  refused(Eigen::MatrixXd::Ones(11, 11), "random index");        // beyond Saaty's table
  EXPECT_TRUE(ahpWeights(Eigen::MatrixXd::Ones(10, 10)).valid);
  EXPECT_FALSE(ahpWeights(matrix({{1, 3}, {1.0 / 3, 1}}), -1.0).valid);
}

TEST(ViewDecision, MembershipsAtKnownPoints)
{
  // The ratio at the threshold gives 0.5, whatever d.
  for (double d : {5.0, 10.0, 20.0})
  {
    EXPECT_NEAR(expansionMembership(500.0, 1000.0, 0.5, d), 0.5, 1e-15);
    EXPECT_NEAR(targetMembership(4.0, 2.0, 0.5, d), 0.5, 1e-15);
    EXPECT_NEAR(expansionMembership(300.0, 1000.0, 0.3, d), 0.5, 1e-15);
  }
  // Ratio 0.7, C = 0.5: 1 / (1 + exp(-0.2 d)) = 0.731059 (d = 5), 0.880797 (d = 10), 0.982014 (d = 20).
  const double expected[] = {0.7310585786, 0.8807970780, 0.9820137900};
  const double ds[] = {5.0, 10.0, 20.0};
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(expansionMembership(700.0, 1000.0, 0.5, ds[i]), expected[i], 1e-10) << ds[i];
    EXPECT_NEAR(targetMembership(1.0, 0.7, 0.5, ds[i]), expected[i], 1e-10) << ds[i];
    // Mirror point, ratio 0.3: 1 - value.
    EXPECT_NEAR(expansionMembership(300.0, 1000.0, 0.5, ds[i]), 1.0 - expected[i], 1e-10) << ds[i];
  }
  // Larger gain, larger membership; larger distance, smaller membership.
  EXPECT_LT(expansionMembership(400.0, 1000.0, 0.5, 10.0), expansionMembership(600.0, 1000.0, 0.5, 10.0));
  EXPECT_GT(targetMembership(3.0, 2.0, 0.5, 10.0), targetMembership(5.0, 2.0, 0.5, 10.0));
}

TEST(ViewDecision, MembershipEdgeCases)
{
  // A_max = 0: nothing revealed, ratio 0 for every candidate.
  EXPECT_NEAR(expansionMembership(0.0, 0.0, 0.5, 10.0), sigmoid(-5.0), 1e-15);
  // D_k = 0: at the target, ratio 1 (D_min is then 0 too).
  EXPECT_NEAR(targetMembership(0.0, 0.0, 0.5, 10.0), sigmoid(5.0), 1e-15);
  // D_min = 0 < D_k: ratio 0, the limit of D_min / D_k.
  EXPECT_NEAR(targetMembership(3.0, 0.0, 0.5, 10.0), sigmoid(-5.0), 1e-15);
  EXPECT_NEAR(targetMembership(3.0, 1e-9, 0.5, 10.0), sigmoid(-5.0), 1e-8);  // continuous there
  // Steep sigmoids saturate without NaN.
  EXPECT_EQ(expansionMembership(0.0, 1.0, 0.5, 1e6), 0.0);
  EXPECT_EQ(expansionMembership(1.0, 1.0, 0.5, 1e6), 1.0);

  EXPECT_THROW(expansionMembership(2.0, 1.0, 0.5, 10.0), std::invalid_argument);  // A_k > A_max
  EXPECT_THROW(expansionMembership(-1.0, 1.0, 0.5, 10.0), std::invalid_argument);
  EXPECT_THROW(expansionMembership(kNan, 1.0, 0.5, 10.0), std::invalid_argument);
  EXPECT_THROW(expansionMembership(1.0, kInf, 0.5, 10.0), std::invalid_argument);
  EXPECT_THROW(expansionMembership(1.0, 2.0, 1.5, 10.0), std::invalid_argument);
  EXPECT_THROW(targetMembership(1.0, 2.0, 0.5, 10.0), std::invalid_argument);  // D_k < D_min
  EXPECT_THROW(targetMembership(kInf, 2.0, 0.5, 10.0), std::invalid_argument);
  EXPECT_THROW(targetMembership(3.0, 2.0, 0.5, 0.0), std::invalid_argument);
  EXPECT_THROW(targetMembership(3.0, 2.0, 0.5, kNan), std::invalid_argument);
}

// Six candidates on a gain / distance trade-off and one rejected candidate that, were it counted, would set
// both A_max and D_min (and win). Expected values from mu_D = min(mu1^w1, mu2^w2), C = 0.5, d = 10,
// A_max = 1000, D_min = 1.5:
//   k   A     D     mu1       mu2       (0.8,0.2)  (0.5,0.5)  (0.2,0.8)
//   0   250   3.5   0.075858  0.328653  0.127058   0.275424   0.410572
//   1   100   4.25  0.017986  0.186853  0.040175   0.134113   0.261337
//   2   300   1.5   0.119203  0.993307  0.182402   0.345258   0.653518 <- (0.2,0.8)
//   3    50   1.75  0.010987  0.972653  0.027083   0.104819   0.405672
//   4   400   3.75  0.268941  0.268941  0.349725   0.518596 <- 0.349725
//   5  1000   5.5   0.993307  0.093407  0.622409 <- 0.305626   0.150073
std::vector<CandidateView> tradeOffTable()
{
  std::vector<CandidateView> t = {candidate(250, 3.5),  candidate(100, 4.25), candidate(300, 1.5),
                                  candidate(50, 1.75),  candidate(400, 3.75), candidate(1000, 5.5),
                                  candidate(5000, 0.5)};
  t.back().rejected = true;
  t.back().rejection = "positioning: no free pose";
  return t;
}

TEST(ViewDecision, FuzzyWinnerFollowsTheWeights)
{
  struct Case
  {
    double w1, w2;
    std::size_t winner;
    double score;
  };
  for (const Case& c : {Case{0.8, 0.2, 5, 0.622409}, Case{0.5, 0.5, 4, 0.518596}, Case{0.2, 0.8, 2, 0.653518}})
  {
    std::vector<CandidateView> t = tradeOffTable();
    const auto chosen = ViewDecision(fuzzy(c.w1, c.w2)).decide(&t);
    ASSERT_TRUE(chosen.has_value());
    EXPECT_EQ(*chosen, c.winner) << c.w1 << ", " << c.w2;
    EXPECT_NEAR(t[*chosen].score, c.score, 1e-6);
    EXPECT_NEAR(t[5].mu_expansion, 0.993307, 1e-6);
    EXPECT_NEAR(t[5].mu_target, 0.093407, 1e-6);
    EXPECT_NEAR(t[0].mu_target, 0.328653, 1e-6);
    for (std::size_t k = 0; k + 1 < t.size(); ++k)
    {
      EXPECT_NEAR(t[k].score, std::min(std::pow(t[k].mu_expansion, c.w1), std::pow(t[k].mu_target, c.w2)), 1e-12);
      EXPECT_LE(t[k].score, t[*chosen].score);
    }
    // The rejected candidate is untouched.
    EXPECT_TRUE(t[6].rejected);
    EXPECT_EQ(t[6].rejection, "positioning: no free pose");
    EXPECT_EQ(t[6].score, 0.0);
  }

  // The same weights from AHP matrices: [[1, 4], [1/4, 1]] gives (0.8, 0.2), its transpose (0.2, 0.8).
  ViewDecisionConfig ahp;
  ahp.pairwise_comparison = matrix({{1, 4}, {0.25, 1}});
  std::vector<CandidateView> t = tradeOffTable();
  EXPECT_EQ(ViewDecision(ahp).decide(&t), std::optional<std::size_t>(5));
  ahp.pairwise_comparison = matrix({{1, 0.25}, {4, 1}});
  t = tradeOffTable();
  EXPECT_EQ(ViewDecision(ahp).decide(&t), std::optional<std::size_t>(2));
}

TEST(ViewDecision, LogDomainRanksSaturatedMemberships)
{
  // d = 5000: both candidates have mu_D = exp(-1000) and exp(-750), 0 in double. The log keys -1000 and -750
  // still rank them; a linear min would tie and hand the choice to the larger gain (candidate 0).
  ViewDecisionConfig c;
  c.d1 = c.d2 = 5000.0;
  std::vector<CandidateView> t = {candidate(1000, 10.0), candidate(200, 1.0)};
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(1));
  EXPECT_EQ(t[0].score, 0.0);
  EXPECT_FALSE(std::isnan(t[1].score));
}

std::vector<CandidateView> randomTable(std::mt19937* rng)
{
  // Coarse values, so equal gains, equal distances and D_min = 0 (a candidate at the target) all occur.
  std::uniform_int_distribution<int> size(1, 10), gain(0, 20), distance(0, 40), path(0, 20);
  std::vector<CandidateView> t(static_cast<std::size_t>(size(*rng)));
  for (CandidateView& c : t)
    c = candidate(50.0 * gain(*rng), 0.25 * distance(*rng), 0.5 * path(*rng));
  return t;
}

TEST(ViewDecision, ScalingBothWeightsKeepsTheChoice)
{
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> weight(0.0, 1.0);
  int changes_with_ratio = 0;
  for (int trial = 0; trial < 2000; ++trial)
  {
    std::vector<CandidateView> t = randomTable(&rng);
    const double w1 = weight(rng), w2 = weight(rng) + 1e-3;
    std::vector<CandidateView> copy = t;
    const auto base = ViewDecision(fuzzy(w1, w2)).decide(&copy);
    for (double s : {0.01, 0.37, 3.0, 1000.0})
    {
      copy = t;
      EXPECT_EQ(ViewDecision(fuzzy(s * w1, s * w2)).decide(&copy), base) << trial << " scale " << s;
    }
    copy = t;
    if (ViewDecision(fuzzy(w2, w1)).decide(&copy) != base)
      ++changes_with_ratio;
  }
  // The property is not vacuous: changing the ratio of the weights does change the choice.
  EXPECT_GT(changes_with_ratio, 100);
}

// Claim: raising w1 (w2 fixed) never lowers the chosen A_k; raising w2 (w1 fixed) never raises the chosen D_k.
// Proof. The decision minimises f_k = max(w1 a_k, w2 b_k), a_k = -ln mu_G1(k) >= 0 (non-increasing in A_k),
// b_k = -ln mu_G2(k) >= 0 (non-decreasing in D_k), with ties settled by one fixed total order, larger A first.
// Let k* win at w1, k' at w1' > w1, and A' < A*, so a' >= a*; c = w2 b. If f_k*(w1') = c*, then
// f_k'(w1) <= f_k'(w1') <= c* <= f_k*(w1): k' beats k* at w1, or ties at both weights with the order favouring
// each once - impossible. Otherwise f_k*(w1') = w1' a* <= w1' a' <= f_k'(w1'), a tie the order gives to k*
// (larger A). For w2 the first branch is the same; in the second, k' ties k* at w2' with b' = b*, and either
// c' <= c* (then k' also ties or wins at w2: impossible as before) or c' > c*, so a' > a*, A' < A* and the
// order gives the tie to k*. So both hold exactly, ties included, for this tie-break (and would for one that
// puts smaller D first); in floating point they rest on w * ln mu rounding monotonically, which IEEE
// multiplication does, and on ln mu being monotone in A and D, which libm's exp and log1p are in practice.
TEST(ViewDecision, WeightMonotonicity)
{
  std::mt19937 rng(7);
  int gain_rises = 0, distance_falls = 0;
  for (int trial = 0; trial < 1000; ++trial)
  {
    const std::vector<CandidateView> t = randomTable(&rng);
    double last_gain = -1.0;
    for (int step = 0; step <= 40; ++step)
    {
      std::vector<CandidateView> copy = t;
      const auto k = ViewDecision(fuzzy(0.05 * step, 0.5)).decide(&copy);
      ASSERT_TRUE(k.has_value());
      EXPECT_GE(copy[*k].gain_cells, last_gain) << "trial " << trial << " w1 " << 0.05 * step;
      if (last_gain >= 0.0 && copy[*k].gain_cells > last_gain)
        ++gain_rises;
      last_gain = copy[*k].gain_cells;
    }
    double last_distance = kInf;
    for (int step = 0; step <= 40; ++step)
    {
      std::vector<CandidateView> copy = t;
      const auto k = ViewDecision(fuzzy(0.5, 0.05 * step)).decide(&copy);
      ASSERT_TRUE(k.has_value());
      EXPECT_LE(copy[*k].target_distance_m, last_distance) << "trial " << trial << " w2 " << 0.05 * step;
      if (last_distance < kInf && copy[*k].target_distance_m < last_distance)
        ++distance_falls;
      last_distance = copy[*k].target_distance_m;
    }
  }
  // The weights do move the choice, so the checks above had something to catch.
  EXPECT_GT(gain_rises, 200);
  EXPECT_GT(distance_falls, 200);
}

// Five candidates (A [cells], D [m], L [m]) for the baselines; a rejected one that would win every rule.
std::vector<CandidateView> baselineTable()
{
  std::vector<CandidateView> t = {candidate(1000, 5.0, 6.0), candidate(400, 3.0, 2.0), candidate(150, 2.0, 0.8),
                                  candidate(600, 4.0, 3.0), candidate(80, 1.0, 0.8), candidate(2000, 0.5, 0.1)};
  t.back().rejected = true;
  return t;
}

TEST(ViewDecision, NearestFrontierBaseline)
{
  ViewDecisionConfig c;
  c.strategy = DecisionStrategy::kNearestFrontier;
  // Defaults (potential 3 per m, gain 0): the shortest path; 2 and 4 tie at 0.8 m, the larger gain (2) wins.
  std::vector<CandidateView> t = baselineTable();
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(2));
  EXPECT_NEAR(t[2].score, -2.4, 1e-12);
  EXPECT_NEAR(t[0].score, -18.0, 1e-12);
  EXPECT_EQ(t[2].mu_expansion, 0.0);
  EXPECT_EQ(t[2].mu_target, 0.0);

  // explore_lite's trade-off, cost = 3 L - 0.02 A: 18-20=-2, 6-8=-2, 2.4-3=-0.6, 9-12=-3, 2.4-1.6=0.8; 3 wins.
  c.gain_scale_per_cell = 0.02;
  t = baselineTable();
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(3));
  EXPECT_NEAR(t[3].score, 3.0, 1e-9);
  EXPECT_NEAR(t[4].score, -0.8, 1e-9);
}

TEST(ViewDecision, GainDistanceBaseline)
{
  ViewDecisionConfig c;
  c.strategy = DecisionStrategy::kGainDistance;
  // lambda 0.5 per m: A exp(-L / 2) = 49.79, 147.15, 100.55, 133.88, 53.63; 1 wins.
  std::vector<CandidateView> t = baselineTable();
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(1));
  EXPECT_NEAR(t[1].score, 400.0 * std::exp(-1.0), 1e-9);
  EXPECT_NEAR(t[0].score, 1000.0 * std::exp(-3.0), 1e-9);
  // lambda 0: the largest gain.
  c.lambda_per_m = 0.0;
  t = baselineTable();
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(0));
  // lambda 3: 1000 e^-18, 400 e^-6 = 0.99, 150 e^-2.4 = 13.6, 600 e^-9, 80 e^-2.4 = 7.3; 2 wins.
  c.lambda_per_m = 3.0;
  t = baselineTable();
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(2));
}

TEST(ViewDecision, TieBreakIsLargerGainThenNearerTargetThenShorterPathThenIndex)
{
  ViewDecisionConfig c;
  c.strategy = DecisionStrategy::kNearestFrontier;  // key = -3 L: equal paths tie
  std::vector<CandidateView> t = {candidate(100, 2.0, 1.0), candidate(200, 3.0, 1.0), candidate(200, 2.5, 1.0),
                                  candidate(200, 2.5, 1.0)};
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(2));  // larger A, then smaller D, then index
  t = {candidate(100, 2.0, 1.0), candidate(100, 2.0, 1.0)};
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(0));

  // Fuzzy with A_max = 0: mu_G1 is the same for all and caps every mu_D, so the nearest target wins the tie.
  t = {candidate(0, 3.0), candidate(0, 1.0), candidate(0, 2.0)};
  EXPECT_EQ(ViewDecision().decide(&t), std::optional<std::size_t>(1));
  EXPECT_EQ(t[0].score, t[1].score);
  EXPECT_NEAR(t[1].mu_expansion, sigmoid(-5.0), 1e-15);

  // Gain-distance with no gain anywhere: every key is -inf, the nearest target wins, then the shorter path.
  c.strategy = DecisionStrategy::kGainDistance;
  t = {candidate(0, 3.0, 1.0), candidate(0, 1.0, 4.0), candidate(0, 1.0, 2.0)};
  EXPECT_EQ(ViewDecision(c).decide(&t), std::optional<std::size_t>(2));

  // Without full ties, the order of the candidates does not matter.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial)
  {
    std::vector<CandidateView> table = randomTable(&rng);
    for (std::size_t k = 0; k < table.size(); ++k)
      table[k].pose.x_m = static_cast<double>(k);  // identity
    for (DecisionStrategy s :
         {DecisionStrategy::kFuzzy, DecisionStrategy::kNearestFrontier, DecisionStrategy::kGainDistance})
    {
      ViewDecisionConfig cfg;
      cfg.strategy = s;
      std::vector<CandidateView> a = table;
      const auto ka = ViewDecision(cfg).decide(&a);
      std::vector<CandidateView> b(table.rbegin(), table.rend());
      const auto kb = ViewDecision(cfg).decide(&b);
      ASSERT_TRUE(ka && kb);
      const CandidateView& wa = a[*ka];
      const CandidateView& wb = b[*kb];
      // Either the same candidate, or one indistinguishable from it (a full tie).
      EXPECT_TRUE(wa.pose.x_m == wb.pose.x_m ||
                  (wa.gain_cells == wb.gain_cells && wa.target_distance_m == wb.target_distance_m &&
                   wa.path_length_m == wb.path_length_m))
          << "trial " << trial << " " << toString(s);
    }
  }
}

TEST(ViewDecision, RejectedCandidatesAreNeverChosen)
{
  for (DecisionStrategy s :
       {DecisionStrategy::kFuzzy, DecisionStrategy::kNearestFrontier, DecisionStrategy::kGainDistance})
  {
    ViewDecisionConfig c;
    c.strategy = s;
    const ViewDecision decision(c);

    std::vector<CandidateView> t = baselineTable();
    const auto k = decision.decide(&t);
    ASSERT_TRUE(k.has_value());
    EXPECT_NE(*k, 5u) << toString(s);

    // Bad inputs are rejected here, with the field named, and the others still decide.
    t = {candidate(kNan, 1.0), candidate(100, kInf), candidate(100, 1.0, -1.0), candidate(100, 2.0, 3.0),
         candidate(5000, 0.1, 0.1)};
    t[4].rejected = true;
    EXPECT_EQ(decision.decide(&t), std::optional<std::size_t>(3)) << toString(s);
    EXPECT_TRUE(t[0].rejected);
    EXPECT_NE(t[0].rejection.find("gain_cells"), std::string::npos);
    EXPECT_NE(t[1].rejection.find("target_distance_m"), std::string::npos);
    EXPECT_NE(t[2].rejection.find("path_length_m"), std::string::npos);
    EXPECT_FALSE(t[3].rejected);

    // All rejected, or nothing at all: no choice.
    t = baselineTable();
    for (CandidateView& v : t)
      v.rejected = true;
    EXPECT_FALSE(decision.decide(&t).has_value());
    t = {candidate(kNan, 1.0)};
    EXPECT_FALSE(decision.decide(&t).has_value());
    t.clear();
    EXPECT_FALSE(decision.decide(&t).has_value());
    EXPECT_THROW(decision.decide(nullptr), std::invalid_argument);
  }
}

}  // namespace
}  // namespace trinocular_nbv
