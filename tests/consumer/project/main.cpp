// Links ilc::design from an installed package and checks one result: a
// norm-optimal ILC update on a 2-state model (Riccati backend) against the
// closed form du = (Gw^T Gw + s I)^-1 Gw^T e built from the dense lifted
// matrix. Prints "consumer ok" only if they agree.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <iostream>
#include <string>

#include "ilc/core/errors.h"
#include "ilc/core/lti.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

int main() {
  // The core library: the documented error message format.
  const ilc::InputError error({"trial.csv", 3, "t"}, "time not increasing");
  if (std::string(error.what()) != "trial.csv:3: field 't': time not increasing") return 1;

  // x[k+1] = A x[k] + B u[k], y = x_1: C B = 0, C A B != 0, relative degree 2.
  ilc::StateSpace model;
  model.A = (Eigen::MatrixXd(2, 2) << 1.0, 0.1, -0.2, 0.9).finished();
  model.B = (Eigen::MatrixXd(2, 1) << 0.0, 0.1).finished();
  model.C = (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished();
  model.D = Eigen::MatrixXd::Zero(1, 1);
  model.sample_time = 0.01;
  const Eigen::Index n = 30;
  const ilc::design::LiftedSystem lifted(model, n);
  if (lifted.shift() != 2) {
    std::cout << "shift " << lifted.shift() << ", expected 2\n";
    return 1;
  }

  const double s = 1e-3;
  ilc::design::NormOptimalWeights weights;
  weights.Q = ilc::design::Weight::Diagonal(Eigen::VectorXd::Ones(1));
  weights.S = ilc::design::Weight::Diagonal(Eigen::VectorXd::Constant(1, s));
  ilc::design::NormOptimalIlc ilc;  // Riccati backend by default
  ilc.Setup(lifted, weights);

  Eigen::VectorXd e(n);
  for (Eigen::Index k = 0; k < n; ++k) e(k) = std::sin(0.2 * static_cast<double>(k));
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd u1;
  const ilc::design::NormOptimalSummary summary = ilc.Update(u0, e, &u1);
  if (!summary.IsSolved()) {
    std::cout << "update not solved: " << summary.BriefReport() << "\n";
    return 1;
  }

  // Closed form on the free inputs u[0..n-3] and the weighted outputs
  // y[2..n-1]; the last two inputs are left unchanged (zero).
  const Eigen::Index free = n - 2;
  const Eigen::MatrixXd gw = lifted.Dense().bottomLeftCorner(free, free);
  const Eigen::MatrixXd h = gw.transpose() * gw + s * Eigen::MatrixXd::Identity(free, free);
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(n);
  expected.head(free) = h.llt().solve(gw.transpose() * e.tail(free));
  const double difference = (u1 - expected).cwiseAbs().maxCoeff();
  const double scale = expected.cwiseAbs().maxCoeff();
  if (!(difference <= 1e-9 * scale)) {
    std::cout << "Riccati update differs from the closed form by " << difference << " (scale "
              << scale << ")\n";
    return 1;
  }
  std::cout << "norm-optimal update matches the closed form to " << difference / scale
            << " relative\n";
  std::cout << "consumer ok\n";
  return 0;
}
