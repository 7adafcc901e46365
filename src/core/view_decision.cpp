#include "trinocular_nbv/core/view_decision.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace trinocular_nbv
{

namespace
{

/// Saaty's random index RI(n), n = 1..10: the mean CI of random reciprocal matrices.
constexpr std::array<double, 10> kRandomIndex = {0.0, 0.0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45, 1.49};

bool finiteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

// ln(1 / (1 + exp(-z))) without overflow of exp or underflow of the sigmoid to 0.
double logSigmoid(double z) { return z >= 0.0 ? -std::log1p(std::exp(-z)) : z - std::log1p(std::exp(z)); }

void checkSigmoidParameters(double c, double d, const char* c_name, const char* d_name)
{
  if (!(std::isfinite(c) && c >= 0.0 && c <= 1.0))
    throw std::invalid_argument(std::string(c_name) + " must lie in [0, 1]");
  if (!(std::isfinite(d) && d > 0.0))
    throw std::invalid_argument(std::string(d_name) + " must be finite and > 0");
}

double logExpansionMembership(double gain_cells, double max_gain_cells, double c1, double d1)
{
  checkSigmoidParameters(c1, d1, "c1", "d1");
  if (!finiteNonNegative(max_gain_cells) || !finiteNonNegative(gain_cells) || gain_cells > max_gain_cells)
    throw std::invalid_argument("expansion membership needs finite 0 <= A_k <= A_max");
  const double ratio = max_gain_cells > 0.0 ? gain_cells / max_gain_cells : 0.0;
  return logSigmoid(d1 * (ratio - c1));
}

double logTargetMembership(double target_distance_m, double min_target_distance_m, double c2, double d2)
{
  checkSigmoidParameters(c2, d2, "c2", "d2");
  if (!finiteNonNegative(min_target_distance_m) || !finiteNonNegative(target_distance_m) ||
      target_distance_m < min_target_distance_m)
    throw std::invalid_argument("target membership needs finite 0 <= D_min <= D_k");
  const double ratio = target_distance_m > 0.0 ? min_target_distance_m / target_distance_m : 1.0;
  return logSigmoid(d2 * (ratio - c2));
}

std::string matrixEntry(Eigen::Index i, Eigen::Index j)
{
  std::ostringstream s;
  s << "M(" << i << "," << j << ")";
  return s.str();
}

std::string pairwiseError(const Eigen::MatrixXd& m, double max_consistency_ratio, double reciprocal_tolerance)
{
  std::ostringstream why;
  const Eigen::Index n = m.rows();
  if (!finiteNonNegative(max_consistency_ratio) || !finiteNonNegative(reciprocal_tolerance))
    return "max_consistency_ratio and reciprocal_tolerance must be finite and >= 0";
  if (m.rows() != m.cols())
  {
    why << "pairwise comparison matrix is " << m.rows() << " x " << m.cols() << ", not square";
    return why.str();
  }
  if (n < 1)
    return "pairwise comparison matrix is empty";
  if (n > static_cast<Eigen::Index>(kRandomIndex.size()))
  {
    why << "pairwise comparison matrix is " << n << " x " << n << ": Saaty's random index table ends at n = "
        << kRandomIndex.size();
    return why.str();
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      if (!(std::isfinite(m(i, j)) && m(i, j) > 0.0))
      {
        why << matrixEntry(i, j) << " = " << m(i, j) << " is not finite and > 0";
        return why.str();
      }
  for (Eigen::Index i = 0; i < n; ++i)
  {
    if (std::abs(m(i, i) - 1.0) > reciprocal_tolerance)
    {
      why << matrixEntry(i, i) << " = " << m(i, i) << ", the diagonal must be 1";
      return why.str();
    }
    // |M_ji - 1/M_ij| <= tol / M_ij, a relative tolerance on the reciprocal.
    for (Eigen::Index j = i + 1; j < n; ++j)
      if (std::abs(m(i, j) * m(j, i) - 1.0) > reciprocal_tolerance)
      {
        why << matrixEntry(j, i) << " = " << m(j, i) << " is not 1 / " << matrixEntry(i, j) << " = "
            << 1.0 / m(i, j);
        return why.str();
      }
  }
  return "";
}

}  // namespace

AhpResult ahpWeights(const Eigen::MatrixXd& pairwise, double max_consistency_ratio, double reciprocal_tolerance)
{
  AhpResult result;
  result.reason = pairwiseError(pairwise, max_consistency_ratio, reciprocal_tolerance);
  if (!result.reason.empty())
    return result;
  const Eigen::Index n = pairwise.rows();

  const Eigen::EigenSolver<Eigen::MatrixXd> solver(pairwise);
  if (solver.info() != Eigen::Success)
  {
    result.reason = "eigen decomposition of the pairwise comparison matrix failed";
    return result;
  }
  // Perron: the largest real part is the (real, simple) principal eigenvalue.
  Eigen::Index principal = 0;
  solver.eigenvalues().real().maxCoeff(&principal);
  result.lambda_max = solver.eigenvalues()(principal).real();
  const Eigen::VectorXd v = solver.eigenvectors().col(principal).real();
  result.weights = v / v.sum();
  // lambda_max >= n for an exactly reciprocal matrix (Saaty); anything below is round-off or the tolerance.
  result.consistency_index = n == 1 ? 0.0 : std::max(0.0, (result.lambda_max - n) / (n - 1.0));
  result.consistency_ratio = n <= 2 ? 0.0 : result.consistency_index / kRandomIndex[n - 1];
  result.consistent = result.consistency_ratio <= max_consistency_ratio;
  if (!result.consistent)
  {
    std::ostringstream why;
    why << "pairwise comparison matrix is inconsistent: consistency ratio " << result.consistency_ratio << " > "
        << max_consistency_ratio << " (lambda_max " << result.lambda_max << ", n " << n << ")";
    result.reason = why.str();
    return result;
  }
  result.valid = true;
  return result;
}

double expansionMembership(double gain_cells, double max_gain_cells, double c1, double d1)
{
  return std::exp(logExpansionMembership(gain_cells, max_gain_cells, c1, d1));
}

double targetMembership(double target_distance_m, double min_target_distance_m, double c2, double d2)
{
  return std::exp(logTargetMembership(target_distance_m, min_target_distance_m, c2, d2));
}

std::string toString(DecisionStrategy strategy)
{
  switch (strategy)
  {
    case DecisionStrategy::kFuzzy:
      return "fuzzy";
    case DecisionStrategy::kNearestFrontier:
      return "nearest_frontier";
    case DecisionStrategy::kGainDistance:
      return "gain_distance";
  }
  return "unknown";
}

std::optional<DecisionStrategy> strategyFromString(const std::string& name)
{
  for (DecisionStrategy s :
       {DecisionStrategy::kFuzzy, DecisionStrategy::kNearestFrontier, DecisionStrategy::kGainDistance})
    if (toString(s) == name)
      return s;
  return std::nullopt;
}

std::string ViewDecisionConfig::validate() const
{
  if (toString(strategy) == "unknown")
    return "strategy is not a DecisionStrategy";
  if (!(std::isfinite(c1) && c1 >= 0.0 && c1 <= 1.0))
    return "c1 must lie in [0, 1]";
  if (!(std::isfinite(c2) && c2 >= 0.0 && c2 <= 1.0))
    return "c2 must lie in [0, 1]";
  if (!(std::isfinite(d1) && d1 > 0.0))
    return "d1 must be finite and > 0";
  if (!(std::isfinite(d2) && d2 > 0.0))
    return "d2 must be finite and > 0";
  if (!finiteNonNegative(max_consistency_ratio))
    return "max_consistency_ratio must be finite and >= 0";
  if (pairwise_comparison)
  {
    if (pairwise_comparison->rows() != 2 || pairwise_comparison->cols() != 2)
      return "pairwise_comparison must be 2 x 2 (goals G1, G2)";
    const AhpResult ahp = ahpWeights(*pairwise_comparison, max_consistency_ratio);
    if (!ahp.valid)
      return "pairwise_comparison: " + ahp.reason;
  }
  else
  {
    if (!finiteNonNegative(w1) || !finiteNonNegative(w2))
      return "w1 and w2 must be finite and >= 0";
    if (w1 == 0.0 && w2 == 0.0)
      return "w1 and w2 must not both be 0";
  }
  if (!finiteNonNegative(lambda_per_m))
    return "lambda_per_m must be finite and >= 0";
  if (!finiteNonNegative(potential_scale_per_m) || !finiteNonNegative(gain_scale_per_cell))
    return "potential_scale_per_m and gain_scale_per_cell must be finite and >= 0";
  if (potential_scale_per_m == 0.0 && gain_scale_per_cell == 0.0)
    return "potential_scale_per_m and gain_scale_per_cell must not both be 0";
  return "";
}

ViewDecision::ViewDecision(const ViewDecisionConfig& config) : config_(config)
{
  const std::string error = config_.validate();
  if (!error.empty())
    throw std::invalid_argument("ViewDecisionConfig: " + error);
  if (config_.pairwise_comparison)
  {
    const AhpResult ahp = ahpWeights(*config_.pairwise_comparison, config_.max_consistency_ratio);
    w1_ = ahp.weights(0);
    w2_ = ahp.weights(1);
  }
  else
  {
    w1_ = config_.w1;
    w2_ = config_.w2;
  }
}

std::optional<std::size_t> ViewDecision::decide(std::vector<CandidateView>* candidates) const
{
  if (candidates == nullptr)
    throw std::invalid_argument("ViewDecision::decide: candidates is null");
  std::vector<CandidateView>& all = *candidates;

  double max_gain_cells = 0.0;
  double min_target_distance_m = std::numeric_limits<double>::infinity();
  std::vector<std::size_t> active;
  for (std::size_t k = 0; k < all.size(); ++k)
  {
    CandidateView& c = all[k];
    if (c.rejected)
      continue;
    const char* bad = !finiteNonNegative(c.gain_cells)          ? "gain_cells"
                      : !finiteNonNegative(c.target_distance_m) ? "target_distance_m"
                      : !finiteNonNegative(c.path_length_m)     ? "path_length_m"
                                                                : nullptr;
    if (bad != nullptr)
    {
      c.rejected = true;
      c.rejection = std::string("decision: ") + bad + " is not finite and >= 0";
      continue;
    }
    active.push_back(k);
    max_gain_cells = std::max(max_gain_cells, c.gain_cells);
    min_target_distance_m = std::min(min_target_distance_m, c.target_distance_m);
  }
  if (active.empty())
    return std::nullopt;

  // key: the strategy's value, larger is better; score is what the user sees.
  std::vector<double> key(all.size(), 0.0);
  for (std::size_t k : active)
  {
    CandidateView& c = all[k];
    c.mu_expansion = 0.0;
    c.mu_target = 0.0;
    switch (config_.strategy)
    {
      case DecisionStrategy::kFuzzy:
      {
        const double log_mu1 = logExpansionMembership(c.gain_cells, max_gain_cells, config_.c1, config_.d1);
        const double log_mu2 = logTargetMembership(c.target_distance_m, min_target_distance_m, config_.c2, config_.d2);
        c.mu_expansion = std::exp(log_mu1);
        c.mu_target = std::exp(log_mu2);
        // ln of min(mu1^w1, mu2^w2): ln is increasing, so the ranking is that of mu_D.
        key[k] = std::min(w1_ * log_mu1, w2_ * log_mu2);
        c.score = std::exp(key[k]);
        break;
      }
      case DecisionStrategy::kNearestFrontier:
        key[k] = -(config_.potential_scale_per_m * c.path_length_m - config_.gain_scale_per_cell * c.gain_cells);
        c.score = key[k];
        break;
      case DecisionStrategy::kGainDistance:
        key[k] = c.gain_cells > 0.0 ? std::log(c.gain_cells) - config_.lambda_per_m * c.path_length_m
                                    : -std::numeric_limits<double>::infinity();
        c.score = c.gain_cells * std::exp(-config_.lambda_per_m * c.path_length_m);
        break;
    }
  }

  const auto better = [&](std::size_t i, std::size_t j) {
    const CandidateView& a = all[i];
    const CandidateView& b = all[j];
    if (key[i] != key[j])
      return key[i] > key[j];
    if (a.gain_cells != b.gain_cells)
      return a.gain_cells > b.gain_cells;
    if (a.target_distance_m != b.target_distance_m)
      return a.target_distance_m < b.target_distance_m;
    if (a.path_length_m != b.path_length_m)
      return a.path_length_m < b.path_length_m;
    return i < j;
  };
  std::size_t best = active.front();
  for (std::size_t k : active)
    if (better(k, best))
      best = k;
  return best;
}

}  // namespace trinocular_nbv
