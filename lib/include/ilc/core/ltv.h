#pragma once
// Discrete linear time-varying models over a finite horizon.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ilc/core/lti.h"

namespace ilc {

/// x[k+1] = A_k x[k] + B_k u[k], y[k] = C_k x[k] + D_k u[k], k = 0..N-1,
/// with sample_time > 0 (s). The dimensions are fixed over the horizon:
/// A[k] n x n, B[k] n x m, C[k] p x n, D[k] p x m, and the four sequences
/// have the same length N = samples().
struct LinearTimeVarying {
  std::vector<Eigen::MatrixXd> A, B, C, D;
  double sample_time = 0.0;  ///< s; must be > 0

  Eigen::Index samples() const { return static_cast<Eigen::Index>(A.size()); }
  /// n, m, p from the first sample (0 for an empty horizon).
  Eigen::Index states() const { return A.empty() ? 0 : A.front().rows(); }
  Eigen::Index inputs() const { return B.empty() ? 0 : B.front().cols(); }
  Eigen::Index outputs() const { return C.empty() ? 0 : C.front().rows(); }
};

/// True if the four sequences are non-empty and equally long, every matrix
/// has the sizes of sample 0, all entries are finite and sample_time > 0;
/// otherwise false and *why names the sequence, the sample and the sizes
/// (e.g. "B[3] is 2x2, expected 3x2").
bool IsValid(const LinearTimeVarying& sys, std::string* why = nullptr);

/// @throws std::invalid_argument with the message of IsValid, prefixed by `name`.
void ValidateLinearTimeVarying(const LinearTimeVarying& sys, const std::string& name = "system");

/// The LTI system repeated over `samples` samples.
/// @throws std::invalid_argument if sys is invalid or continuous, or samples < 1.
LinearTimeVarying ToLinearTimeVarying(const StateSpace& sys, Eigen::Index samples);

/// Sample k as a StateSpace (A_k, B_k, C_k, D_k, sample_time).
/// @throws std::invalid_argument if k is outside 0..N-1.
StateSpace SampleAt(const LinearTimeVarying& sys, Eigen::Index k);

/// Response to u (N x m, row k is u[k]) from x0 (n; zero if empty):
/// y (N x p, row k is y[k]). If x_final is not null it receives x[N].
/// Allocation happens once, before the time loop.
/// @throws std::invalid_argument if u does not have N rows and m columns or
///         x0 has the wrong size.
Eigen::MatrixXd Simulate(const LinearTimeVarying& sys, const Eigen::Ref<const Eigen::MatrixXd>& u,
                         const Eigen::Ref<const Eigen::VectorXd>& x0 = Eigen::VectorXd(),
                         Eigen::VectorXd* x_final = nullptr);

/// The lifted input-output map over the horizon: with stacked
/// u = [u[0]; ...; u[N-1]] (N m) and y likewise (N p),
///   y = G u + O x0,
/// G block lower-triangular (N p x N m) with blocks G_kk = D_k and
/// G_kj = C_k Phi(k, j+1) B_j for j < k, where Phi(k, j) = A_{k-1} ... A_j
/// (Phi(k, k) = I); O (N p x n) has blocks O_k = C_k Phi(k, 0).
/// For an LTI system G is the Toeplitz matrix of the Markov parameters.
struct LiftedMaps {
  Eigen::MatrixXd G;  ///< N p x N m
  Eigen::MatrixXd O;  ///< N p x n
};
LiftedMaps Lift(const LinearTimeVarying& sys);

}  // namespace ilc
