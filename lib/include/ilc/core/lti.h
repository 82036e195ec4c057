#pragma once
// Linear time-invariant models (SISO and MIMO).

#include <Eigen/Core>

namespace ilc {

/// x' = A x + B u, y = C x + D u (continuous, sample_time == 0) or
/// x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] (discrete, sample_time > 0, seconds).
/// Sizes: A n x n, B n x m, C p x n, D p x m.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  double sample_time = 0.0;  ///< s; 0 means continuous time

  Eigen::Index states() const { return A.rows(); }
  Eigen::Index inputs() const { return B.cols(); }
  Eigen::Index outputs() const { return C.rows(); }
  bool IsDiscrete() const { return sample_time > 0.0; }
};

}  // namespace ilc
