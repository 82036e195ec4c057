#include "ceres_parameters.h"

#include <cmath>
#include <vector>

namespace ilc::identification::internal {

ceres::ResidualBlockId AddParameterBlock(const ParameterSet& set,
                                         const Eigen::Ref<const Eigen::VectorXd>& scale,
                                         double* block, ceres::Problem* problem,
                                         double prior_weight) {
  const int n = set.size();
  problem->AddParameterBlock(block, n);
  std::vector<int> fixed;
  for (int i = 0; i < n; ++i) {
    if (set.at(i).fixed) fixed.push_back(i);
  }
  if (static_cast<int>(fixed.size()) == n) {
    problem->SetParameterBlockConstant(block);
    return nullptr;
  }
  if (!fixed.empty()) problem->SetManifold(block, new ceres::SubsetManifold(n, fixed));
  for (int i = 0; i < n; ++i) {
    const ParameterSpec& p = set.at(i);
    if (p.fixed) continue;
    if (std::isfinite(p.lower)) problem->SetParameterLowerBound(block, i, p.lower / scale[i]);
    if (std::isfinite(p.upper)) problem->SetParameterUpperBound(block, i, p.upper / scale[i]);
  }
  std::vector<int> priors;
  for (int i : set.PriorIndices()) {
    if (!set.at(i).fixed) priors.push_back(i);
  }
  if (priors.empty()) return nullptr;
  // NormalPrior: r = A (z - b) with A(k, j) = w s_j / std_k and b_j = mean_k / s_j.
  ceres::Matrix A = ceres::Matrix::Zero(static_cast<int>(priors.size()), n);
  ceres::Vector b = ceres::Vector::Zero(n);
  for (std::size_t k = 0; k < priors.size(); ++k) {
    const int j = priors[k];
    const GaussianPrior& g = *set.at(j).prior;
    A(static_cast<int>(k), j) = prior_weight * scale[j] / g.std;
    b[j] = g.mean / scale[j];
  }
  return problem->AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, block);
}

}  // namespace ilc::identification::internal
