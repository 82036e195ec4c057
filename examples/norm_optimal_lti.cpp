// Norm-optimal ILC on a mass-spring-damper.
//
// The plant is m x'' + c x' + k x = F (m = 1 kg, c = 4 N s/m, k = 100 N/m),
// discretized by zero-order hold at 1 kHz; the output is the position x (m)
// and the input the force F (N). A trial of 2 s must follow a smooth 0.1 m
// move. The learning law picks, after every trial, the input change du that
// minimises
//
//   J(du) = |e_{j+1}|_Q^2 + |du|_S^2,   e_{j+1} = e_j - G du,
//
// (norm_optimal.h; G is the lifted plant). The Riccati backend solves this
// as an LQ tracking problem in O(N n^2) per trial, without forming G.
//
// The "robot" here is the model itself (no model error), so the error must
// fall monotonically; a small S gives fast learning.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "ilc/core/lti.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

int main() {
  // Continuous model, state [x, x'], then its ZOH discretization at 1 ms.
  const double m = 1.0, c = 4.0, k = 100.0, ts = 1e-3;
  ilc::StateSpace continuous;
  continuous.A = (Eigen::MatrixXd(2, 2) << 0.0, 1.0, -k / m, -c / m).finished();
  continuous.B = (Eigen::MatrixXd(2, 1) << 0.0, 1.0 / m).finished();
  continuous.C = (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished();
  continuous.D = Eigen::MatrixXd::Zero(1, 1);
  const ilc::StateSpace plant = ilc::Discretize(continuous, ts);

  // Reference: a 0.1 m cycloidal move between 0.2 s and 1.2 s, then held.
  // Its acceleration is continuous, so the force that tracks it is too.
  const Eigen::Index samples = 2000;
  Eigen::VectorXd r(samples);
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double t = static_cast<double>(i) * ts;
    const double s = std::clamp((t - 0.2) / 1.0, 0.0, 1.0);
    r(i) = 0.1 * (s - std::sin(2.0 * std::numbers::pi * s) / (2.0 * std::numbers::pi));
  }

  // The lifted system y = G u over one trial (SISO, so supervectors are the
  // sample sequences). The relative degree (1 here: C B != 0 after ZOH) is
  // detected; the first output cannot be influenced and is not weighted.
  const ilc::design::LiftedSystem lifted(plant, samples);

  // Weights: Q = 1 / m^2 on the error, S in 1 / N^2 on the trial-to-trial
  // change of the force. |G| at low frequency is 1/k = 0.01 m/N, so S = 1e-9 lets
  // the smooth part of the error fall by ~ S / (S + 1e-4) = 1e-5 per trial.
  // The last few samples learn slowly: the last outputs depend on the last
  // inputs only through |G| ~ Ts^2 / m, which S outweighs.
  ilc::design::NormOptimalWeights weights;
  weights.Q = ilc::design::Weight::Diagonal(Eigen::VectorXd::Constant(1, 1.0));
  weights.S = ilc::design::Weight::Diagonal(Eigen::VectorXd::Constant(1, 1e-9));

  ilc::design::NormOptimalOptions options;
  options.backend = ilc::design::NormOptimalBackend::kRiccati;
  options.compute_residual = true;  // certify each update independently
  ilc::design::NormOptimalIlc ilc(options);
  const ilc::design::NormOptimalSetupSummary setup = ilc.Setup(lifted, weights);
  std::printf("setup: %s\n", setup.BriefReport().c_str());

  // The learning loop: run the trial, measure the error, update the force.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(samples), y, u_next;
  const int trials = 10;
  double first = 0.0, last = 0.0, worst_residual = 0.0;
  bool monotone = true, solved = true;
  for (int j = 0; j <= trials; ++j) {
    lifted.Apply(u, &y);  // the trial: y = G u
    const Eigen::VectorXd e = r - y;
    const double norm = e.norm();
    Eigen::Index worst = 0;
    const double peak = e.cwiseAbs().maxCoeff(&worst);
    std::printf("trial %2d: |e|_2 = %.3e m, max|e| = %.3e m at t = %.3f s\n", j, norm, peak,
                static_cast<double>(worst) * ts);
    if (j == 0) first = norm;
    if (j > 0 && norm > last) monotone = false;
    last = norm;
    if (j == trials) break;
    const ilc::design::NormOptimalSummary summary = ilc.Update(u, e, &u_next);
    solved = solved && summary.IsSolved();
    worst_residual = std::max(worst_residual, summary.residual);
    u = u_next;
  }
  const double interior = (r - y).head(1900).cwiseAbs().maxCoeff();
  std::printf("last trial: max|e| = %.3e m over t < 1.9 s (the end samples learn slowly)\n",
              interior);
  std::printf("force: max|u| = %.3f N (static force k x = %.1f N)\n", u.cwiseAbs().maxCoeff(),
              k * 0.1);

  // Self-check: monotone decrease by more than 1e4 in 10 trials, below
  // 1 um before the last 0.1 s, every update solved to a relative gradient
  // below 1e-8.
  const double ratio = last / first;
  const bool ok = solved && monotone && ratio < 1e-4 && interior < 1e-6 && worst_residual < 1e-8;
  std::printf(
      "check: error norm fell from %.3e to %.3e (ratio %.1e < 1e-4), monotone %s, "
      "max|e| before 1.9 s %.1e < 1e-6, worst relative gradient %.1e < 1e-8: %s\n",
      first, last, ratio, monotone ? "yes" : "no", interior, worst_residual, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
