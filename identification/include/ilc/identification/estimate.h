#pragma once
// Types shared by the estimators' summaries.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ilc/identification/parameters.h"

namespace ilc::identification {

/// How an estimator ended. Starts as kNotRun.
enum class Termination {
  kNotRun,         ///< not started (or rejected before starting)
  kConverged,      ///< a convergence test of the solver was met
  kNoConvergence,  ///< iteration or time limit reached; estimates are the last iterate
  kFailure,        ///< numerical failure; estimates are not usable
};

/// "not run", "converged", "no convergence", "failure".
const char* ToString(Termination termination);

/// One parameter's estimate.
struct ParameterEstimate {
  std::string name;
  std::string unit;
  double estimate = 0.0;  ///< unit
  /// Standard deviation, unit; 0 for fixed parameters, NaN when the
  /// covariance could not be computed.
  double std = 0.0;
  bool fixed = false;
  /// The estimate lies on a bound (within 1e-9 relative); its std then
  /// ignores the bound.
  bool at_bound = false;
};

/// Estimates with their uncertainty, in the parameter set's order.
struct EstimatedParameters {
  std::vector<ParameterEstimate> parameters;
  Eigen::VectorXd estimates;   ///< size P
  Eigen::VectorXd std;         ///< size P, see ParameterEstimate::std
  /// P x P covariance in the parameters' units (rows and columns of fixed
  /// parameters are zero); empty when not computed.
  Eigen::MatrixXd covariance;
  /// P x P correlation cov_ij / (std_i std_j); 1 on the diagonal of free
  /// parameters, 0 for fixed ones; empty when not computed.
  Eigen::MatrixXd correlation;
  bool covariance_ok = false;

  /// The input set with `initial` replaced by the estimates, e.g. as the
  /// starting point of another estimator.
  ParameterSet ToParameterSet(const ParameterSet& description) const;

  /// One line per parameter: "name = estimate +- std unit".
  std::string Table() const;
};

}  // namespace ilc::identification
