// Norm-optimal ILC with an actuator limit, solved by Ipopt.
//
// The mass-spring-damper of norm_optimal_lti.cpp (m = 1 kg, c = 4 N s/m,
// k = 100 N/m, 1 kHz) must make a fast 0.1 m move in 0.15 s. Following it
// exactly needs a peak force of about 22 N, but the actuator gives at most
// 15 N. The constrained law (norm_optimal.h, backend kIpopt) minimises
//
//   J(du) = |e_{j+1}|_Q^2 + |du|_S^2   subject to  -15 N <= u_j + du <= 15 N,
//
// as a sparse QP in the inputs, outputs and states, warm started from the
// previous trial. Since du = 0 is feasible, J(du) <= J(0) = |e_j|_Q^2: the
// error can only fall, down to the best the limit allows.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "ilc/core/lti.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

int main() {
  const double k = 100.0, ts = 1e-3, u_max = 15.0;
  ilc::StateSpace continuous;
  continuous.A = (Eigen::MatrixXd(2, 2) << 0.0, 1.0, -k, -4.0).finished();
  continuous.B = (Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished();
  continuous.C = (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished();
  continuous.D = Eigen::MatrixXd::Zero(1, 1);
  const ilc::design::LiftedSystem lifted(ilc::Discretize(continuous, ts), 400);

  // Reference: 0.1 m cosine ramp from 0.05 s to 0.2 s, then held (0.4 s trial).
  const Eigen::Index samples = lifted.samples();
  Eigen::VectorXd r(samples);
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double s = std::clamp((static_cast<double>(i) * ts - 0.05) / 0.15, 0.0, 1.0);
    r(i) = 0.05 * (1.0 - std::cos(std::numbers::pi * s));
  }

  ilc::design::NormOptimalWeights weights;
  weights.Q = ilc::design::Weight::Diagonal(Eigen::VectorXd::Constant(1, 1.0));   // 1/m^2
  weights.S = ilc::design::Weight::Diagonal(Eigen::VectorXd::Constant(1, 1e-8));  // 1/N^2

  // The box bound on the force, one entry per input channel.
  ilc::design::NormOptimalConstraints limits;
  limits.u_min = Eigen::VectorXd::Constant(1, -u_max);
  limits.u_max = Eigen::VectorXd::Constant(1, u_max);

  ilc::design::NormOptimalOptions options;
  options.backend = ilc::design::NormOptimalBackend::kIpopt;
  ilc::design::NormOptimalIlc ilc(options);
  std::printf("setup: %s\n", ilc.Setup(lifted, weights, limits).BriefReport().c_str());

  Eigen::VectorXd u = Eigen::VectorXd::Zero(samples), y, u_next;
  const int trials = 6;
  double first = 0.0, previous = 0.0, last = 0.0;
  bool monotone = true, solved = true;
  for (int j = 0; j <= trials; ++j) {
    lifted.Apply(u, &y);
    const Eigen::VectorXd e = r - y;
    last = e.norm();
    if (j == 0) first = last;
    // Non-increasing up to Ipopt's tolerance.
    if (j > 0 && last > previous * (1.0 + 1e-6)) monotone = false;
    previous = last;
    std::printf("trial %d: |e|_2 = %.4e m, max|u| = %.3f N\n", j, last, u.cwiseAbs().maxCoeff());
    if (j == trials) break;
    const ilc::design::NormOptimalSummary summary = ilc.Update(u, e, &u_next);
    std::printf("  ipopt: %s\n", summary.BriefReport().c_str());
    solved = solved && summary.IsSolved();
    u = u_next;
  }

  // For comparison: the same weights and trials without the bound (Riccati
  // backend): it tracks better, with a force beyond the limit.
  ilc::design::NormOptimalIlc free_ilc;
  free_ilc.Setup(lifted, weights);
  Eigen::VectorXd u_free = Eigen::VectorXd::Zero(samples);
  for (int j = 0; j < trials; ++j) {
    lifted.Apply(u_free, &y);
    free_ilc.Update(u_free, r - y, &u_next);
    u_free = u_next;
  }
  lifted.Apply(u_free, &y);
  std::printf("without the bound: |e|_2 = %.4e m, max|u| = %.3f N\n", (r - y).norm(),
              u_free.cwiseAbs().maxCoeff());

  // Self-check: every update solved, the bound respected and active, the
  // error non-increasing and reduced by more than 10.
  const double peak = u.cwiseAbs().maxCoeff();
  const bool ok = solved && monotone && peak <= u_max * (1.0 + 1e-8) &&
                  peak > u_max * (1.0 - 1e-3) && u_free.cwiseAbs().maxCoeff() > u_max &&
                  last < first / 10.0;
  std::printf(
      "check: error norm fell from %.4e to %.4e m (ratio %.1e < 0.1), monotone %s, "
      "max|u| = %.6f N <= %.0f N (active): %s\n",
      first, last, last / first, monotone ? "yes" : "no", peak, u_max, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
