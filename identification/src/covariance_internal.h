#pragma once
// Parameter covariance shared by the estimators (private to
// ilc::identification): the Gauss-Newton covariance of a parameter block,
// the coloured-noise sandwich of output_error.h's file comment, the spread
// over disjoint segments, and the step from a covariance to the
// EstimatedParameters table.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ilc/identification/estimate.h"
#include "ilc/identification/parameters.h"

namespace ilc::identification::internal {

/// Where a residual row of an output-error problem comes from: experiment,
/// sample and output channel, or sample -1 for a continuity row.
struct ResidualRow {
  std::size_t experiment = 0;
  Eigen::Index sample = -1;
  int channel = 0;
};

/// Gauss-Newton covariance (J^T J)^-1 of the scaled parameter block `z`
/// (size P) of `problem`, P x P (zero rows and columns for the parameters a
/// SubsetManifold holds). `algorithm` as ceres::Covariance::Options. False
/// when the Jacobian is rank deficient.
bool GaussNewtonCovariance(ceres::Problem* problem, const double* z, int P,
                           ceres::CovarianceAlgorithmType algorithm, int num_threads,
                           Eigen::MatrixXd* cov_z);

/// The Gauss-Newton covariance of the scaled parameters when J^T J is
/// singular along nuisance variables only: `jacobian` has the free scaled
/// parameters' `free.size()` columns first, then the node states. With the
/// columns scaled to unit norm, the eigenvectors of J^T J whose eigenvalues
/// are below 1e-12 of the largest are its null space; when each of them
/// has a parameter part below 1e-6 (an initial state that the data do not
/// see, e.g. a velocity that decays within a sample) the parameters'
/// block of the pseudo-inverse is their covariance (P x P, zero for the
/// fixed ones). False when the null space touches a parameter.
bool NullSpaceCovariance(const ceres::CRSMatrix& jacobian, const std::vector<int>& free, int P,
                         Eigen::MatrixXd* cov_z, int* null_dimension);

/// An autoregressive model of one residual channel from its sample
/// autocovariance acov[0..]: Levinson-Durbin for the orders 0..max_order,
/// the order by Akaike's criterion n ln(sigma_p^2) + 2 p, and the model's
/// autocovariance gamma(l) (the sample values up to the order, then the AR
/// recursion) out to the lag where |gamma| < 1e-3 gamma(0), at most max_lag.
std::vector<double> AutoregressiveAutocovariance(const std::vector<double>& acov, Eigen::Index n,
                                                 int max_order, int max_lag);

/// The inputs of ColoredNoiseCovariance: the residual vector and Jacobian
/// of every variable (columns: the free scaled parameters first, then the
/// node states), the number of prior rows at its top, the origin of every
/// further row, the free parameter indices, sizes.
struct SandwichInputs {
  const ceres::CRSMatrix* jacobian = nullptr;
  const std::vector<double>* residuals = nullptr;
  Eigen::Index prior_rows = 0;
  const std::vector<ResidualRow>* origin = nullptr;
  std::vector<int> free;
  int parameters = 0;  ///< P
  int outputs = 0;     ///< O
  std::vector<Eigen::Index> samples;  ///< per experiment
  int bandwidth = 0;   ///< 0: from the AR model
};

/// CovarianceModel::kColoredNoise (output_error.h): the covariance of the
/// scaled parameters z (P x P, zero for fixed ones). False if J^T J is
/// singular.
bool ColoredNoiseCovariance(const SandwichInputs& in, Eigen::MatrixXd* cov_z, int* bandwidth_used);

/// Fills r->std, r->correlation and r->parameters from r->estimates and,
/// when r->covariance_ok, r->covariance (NaN std for the free parameters
/// when a requested covariance failed).
void FinishEstimates(const ParameterSet& set, bool covariance_requested, EstimatedParameters* r);

/// Spread of estimates over disjoint segments: the sample standard
/// deviation of the segment estimates (rows: segments, columns: P) divided
/// by sqrt(segments), the error bar of the whole-log estimate if the
/// segments are independent and each is as informative as the log's share.
Eigen::VectorXd SegmentSpread(const Eigen::Ref<const Eigen::MatrixXd>& segment_estimates);

}  // namespace ilc::identification::internal
