#pragma once
// Wiring a ParameterSet into a ceres::Problem (private to ilc::identification).

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include <Eigen/Core>

#include "ilc/identification/parameters.h"

namespace ilc::identification::internal {

/// Adds `block` (size set.size(), holding scaled values z = p / scale) to
/// `problem`:
/// - fixed parameters are held by a ceres::SubsetManifold (the whole block
///   is made constant when every parameter is fixed);
/// - finite bounds become SetParameterLowerBound / SetParameterUpperBound
///   on z (lower / scale, upper / scale);
/// - priors of free parameters become one ceres::NormalPrior residual
///   block r_k = (z_j s_j - mean_k) / std_k, multiplied by `prior_weight`.
/// Returns the prior's residual block id, or nullptr when there is none.
ceres::ResidualBlockId AddParameterBlock(const ParameterSet& set,
                                         const Eigen::Ref<const Eigen::VectorXd>& scale,
                                         double* block, ceres::Problem* problem,
                                         double prior_weight = 1.0);

}  // namespace ilc::identification::internal
