#pragma once
// Step-by-step simulation of a discrete LTI system with a preallocated
// workspace: the model is copied once, every step runs without allocation.
//
//   x[k+1] = A x[k] + B u[k],   y[k] = C x[k] + D u[k]
//
// The stepping code is inline so that callers (e.g. the robot simulator's
// control loop) and tests built with EIGEN_RUNTIME_NO_MALLOC can check that
// it does not allocate.

#include <Eigen/Core>
#include <utility>

#include "ilc/core/errors.h"
#include "ilc/core/lti.h"

namespace ilc {

class LtiSimulator {
 public:
  /// Copies and validates sys and sets x = 0.
  /// @throws std::invalid_argument if sys is invalid or continuous.
  explicit LtiSimulator(const StateSpace& sys) : sys_(sys) {
    ValidateStateSpace(sys_, "LtiSimulator");
    ILC_CHECK_ARGUMENT(sys_.IsDiscrete(),
                       "LtiSimulator: the system must be discrete (sample_time > 0), got "
                       "sample_time = ",
                       sys_.sample_time, "; discretize it first");
    x_ = Eigen::VectorXd::Zero(sys_.states());
    x_next_.resize(sys_.states());
    u_.resize(sys_.inputs());
    y_.resize(sys_.outputs());
  }

  const StateSpace& model() const { return sys_; }
  /// Current state x[k] (n).
  const Eigen::VectorXd& state() const { return x_; }

  /// x = 0.
  void Reset() { x_.setZero(); }
  /// x = x0 (n). @throws std::invalid_argument on a size mismatch.
  void Reset(const Eigen::Ref<const Eigen::VectorXd>& x0) {
    ILC_CHECK_ARGUMENT(x0.size() == sys_.states(), "LtiSimulator::Reset: x0 has ", x0.size(),
                       " entries, expected ", sys_.states(), " (the number of states)");
    x_ = x0;
  }

  /// One step: y = C x + D u (p), then x <- A x + B u. u has m entries.
  /// Sizes are checked only in debug builds (Eigen assertions). Pass u as a
  /// contiguous vector (e.g. a column, not a row of a column-major matrix):
  /// a strided argument makes Eigen::Ref copy it to the heap.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> y) {
    y.noalias() = sys_.C * x_;
    y.noalias() += sys_.D * u;
    x_next_.noalias() = sys_.A * x_;
    x_next_.noalias() += sys_.B * u;
    x_.swap(x_next_);
  }

  /// Runs over a whole sequence from the current state: u is N x m (row k
  /// is u[k]), y must be N x p; afterwards state() is x[N].
  /// @throws std::invalid_argument on a size mismatch.
  void Run(const Eigen::Ref<const Eigen::MatrixXd>& u, Eigen::Ref<Eigen::MatrixXd> y) {
    ILC_CHECK_ARGUMENT(u.cols() == sys_.inputs(), "LtiSimulator::Run: u is ", u.rows(), "x",
                       u.cols(), ", expected N x ", sys_.inputs(),
                       " (one row per sample, one column per input)");
    ILC_CHECK_ARGUMENT(y.rows() == u.rows() && y.cols() == sys_.outputs(),
                       "LtiSimulator::Run: y is ", y.rows(), "x", y.cols(), ", expected ", u.rows(),
                       "x", sys_.outputs());
    for (Eigen::Index k = 0; k < u.rows(); ++k) {
      u_ = u.row(k).transpose();  // contiguous copy of a strided row
      Step(u_, y_);
      y.row(k) = y_.transpose();
    }
  }

 private:
  StateSpace sys_;
  Eigen::VectorXd x_, x_next_, u_, y_;
};

}  // namespace ilc
