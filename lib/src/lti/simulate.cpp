// Time-domain responses of discrete systems and Markov parameters.
#include <algorithm>

#include "ilc/core/errors.h"
#include "ilc/core/lti.h"
#include "ilc/core/lti_simulator.h"

namespace ilc {

Eigen::MatrixXd Simulate(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& u,
                         const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::VectorXd* x_final) {
  ValidateStateSpace(sys, "Simulate");
  ILC_CHECK_ARGUMENT(sys.IsDiscrete(),
                     "Simulate: the system must be discrete (sample_time > 0), "
                     "got a continuous one; discretize it first");
  ILC_CHECK_ARGUMENT(u.cols() == sys.inputs(), "Simulate: u is ", u.rows(), "x", u.cols(),
                     ", expected N x ", sys.inputs(),
                     " (one row per sample, one column per input)");
  ILC_CHECK_ARGUMENT(x0.size() == 0 || x0.size() == sys.states(), "Simulate: x0 has ", x0.size(),
                     " entries, expected ", sys.states(), " (the number of states) or none");
  LtiSimulator simulator(sys);
  if (x0.size() > 0) simulator.Reset(x0);
  Eigen::MatrixXd y(u.rows(), sys.outputs());
  simulator.Run(u, y);
  if (x_final != nullptr) *x_final = simulator.state();
  return y;
}

std::vector<Eigen::MatrixXd> MarkovParameters(const StateSpace& sys, int K) {
  ValidateStateSpace(sys, "MarkovParameters");
  ILC_CHECK_ARGUMENT(K >= 0, "MarkovParameters: K = ", K, ", expected K >= 0");
  std::vector<Eigen::MatrixXd> h;
  h.reserve(static_cast<std::size_t>(K) + 1);
  h.push_back(sys.D);
  Eigen::MatrixXd AkB = sys.B;  // A^(k-1) B
  for (int k = 1; k <= K; ++k) {
    h.push_back(sys.C * AkB);
    if (k < K) AkB = sys.A * AkB;
  }
  return h;
}

int RelativeDegree(const StateSpace& sys, double tolerance) {
  ValidateStateSpace(sys, "RelativeDegree");
  ILC_CHECK_ARGUMENT(tolerance >= 0.0 && tolerance < 1.0, "RelativeDegree: tolerance = ", tolerance,
                     ", expected 0 <= tolerance < 1");
  const int n = static_cast<int>(sys.states());
  const std::vector<Eigen::MatrixXd> h = MarkovParameters(sys, n);
  double largest = 0.0;
  for (const Eigen::MatrixXd& hk : h) largest = std::max(largest, hk.norm());
  ILC_CHECK_ARGUMENT(largest > 0.0, "RelativeDegree: the Markov parameters h_0..h_", n,
                     " are all zero, so the transfer function is zero and has no relative degree");
  for (int k = 0; k <= n; ++k) {
    if (h[static_cast<std::size_t>(k)].norm() > tolerance * largest) return k;
  }
  return n;  // unreachable: the largest one passes the test
}

}  // namespace ilc
