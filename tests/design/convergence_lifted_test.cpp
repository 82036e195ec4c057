// Lifted convergence checks: sigma_max(Q (I - L G)) computed matrix-free
// (power iteration and Lanczos, products by simulation) against a dense SVD
// of matrices built here from impulse responses; the restriction to the
// free inputs; the gradient law's sigma_max(I - step G^T G) = 1 - step
// sigma_min(G)^2 on the free inputs against the dense SVD.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/design/convergence.h"
#include "ilc/design/lifted.h"

namespace ilc::design {
namespace {

StateSpace FromTf(Eigen::VectorXd num, Eigen::VectorXd den, double ts = 0.01) {
  return ToStateSpace(TransferFunction{std::move(num), std::move(den), ts});
}

// 0.5 (z - 1.5)(z - 0.3) / ((z - 0.8)(z^2 - z + 0.34)): non-minimum phase, r = 1.
StateSpace Plant() {
  return FromTf(Eigen::Vector3d(0.5, -0.9, 0.225), Eigen::Vector4d(1.0, -1.8, 1.14, -0.272));
}

// A causal first-order low-pass Q(z) = 0.4 z / (z - 0.6), DC gain 1, D != 0.
StateSpace LowPass() { return FromTf(Eigen::Vector2d(0.4, 0.0), Eigen::Vector2d(1.0, -0.6)); }

// Lower-triangular Toeplitz matrix of the impulse response, by simulation.
Eigen::MatrixXd DenseByImpulses(const StateSpace& sys, Eigen::Index n) {
  Eigen::MatrixXd g(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 1);
    u(i, 0) = 1.0;
    g.col(i) = Simulate(sys, u).col(0);
  }
  return g;
}

// L e [k] = gamma e[k + 1]: a one-step preview (sparse).
Eigen::SparseMatrix<double> Preview(Eigen::Index n, double gamma) {
  Eigen::SparseMatrix<double> l(n, n);
  for (Eigen::Index k = 0; k + 1 < n; ++k) l.insert(k, k + 1) = gamma;
  l.makeCompressed();
  return l;
}

TEST(ConvergenceLifted, SparseSigmaMaxMatchesDenseSvd) {
  const Eigen::Index n = 40;
  const double gamma = 1.2;  // about 1 / CB = 1 / 0.5 would be deadbeat; keep it general
  const LiftedSystem g(Plant(), n), q(LowPass(), n);
  const LinearOperator t = IterationOperator(LinearOperator::FromLifted(q),
                                             LinearOperator::FromSparse(Preview(n, gamma)),
                                             LinearOperator::FromLifted(g));
  const Eigen::MatrixXd gd = DenseByImpulses(Plant(), n), qd = DenseByImpulses(LowPass(), n);
  const Eigen::MatrixXd ld = Eigen::MatrixXd(Preview(n, gamma));
  const Eigen::MatrixXd td = qd * (Eigen::MatrixXd::Identity(n, n) - ld * gd);
  const double reference = Eigen::JacobiSVD<Eigen::MatrixXd>(td).singularValues()(0);

  SpectralNormOptions lanczos;
  const SpectralNormSummary a = SpectralNorm(t, lanczos);
  ASSERT_TRUE(a.IsConverged()) << a.BriefReport();
  EXPECT_NEAR(a.sigma_max / reference, 1.0, 1e-8) << a.BriefReport();
  // Its right singular vector: |T v| = sigma |v|.
  Eigen::VectorXd tv;
  t.apply(a.right_vector, &tv);
  EXPECT_NEAR(tv.norm() / reference, 1.0, 1e-8);

  SpectralNormOptions power;
  power.method = SpectralNormMethod::kPower;
  power.max_products = 20000;
  const SpectralNormSummary b = SpectralNorm(t, power);
  ASSERT_TRUE(b.IsConverged()) << b.BriefReport();
  EXPECT_NEAR(b.sigma_max / reference, 1.0, 1e-8) << b.BriefReport();
  EXPECT_LT(a.products, b.products);
  // The operator's dense form is the matrix built from impulses.
  EXPECT_LT((t.ToDense() - td).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ConvergenceLifted, MimoLiftedOperatorMatchesDenseSvd) {
  // 2 x 2, relative degree 1; L = gamma G^T (the gradient law), Q = I.
  StateSpace sys;
  sys.A = (Eigen::Matrix3d() << 0.9, 0.1, 0.0, -0.1, 0.8, 0.05, 0.0, 0.0, 0.7).finished();
  sys.B = (Eigen::Matrix<double, 3, 2>() << 1.0, 0.0, 0.2, 0.5, 0.0, 1.0).finished();
  sys.C = (Eigen::Matrix<double, 2, 3>() << 1.0, 0.0, 0.5, 0.0, 1.0, -0.3).finished();
  sys.D = Eigen::Matrix2d::Zero();
  sys.sample_time = 0.01;
  const Eigen::Index n = 25;
  const LiftedSystem lifted(sys, n);
  const LinearOperator g = LinearOperator::FromLifted(lifted);
  const Eigen::MatrixXd gd = lifted.Dense();
  const double sigma_g = Eigen::JacobiSVD<Eigen::MatrixXd>(gd).singularValues()(0);
  const double step = 1.0 / (sigma_g * sigma_g);
  const LinearOperator l = Combine(step, LinearOperator::FromMatrix(gd.transpose()), 0.0,
                                   LinearOperator::FromMatrix(gd.transpose()));
  const LinearOperator t = IterationOperator(LinearOperator{}, l, g);
  // The last s m = 2 inputs change no output: T = I there. On the others
  // T = I - step G_f^T G_f, whose sigma_max is 1 - step sigma_min(G_f)^2.
  const Eigen::Index free = 2 * (n - 1);
  const LinearOperator restricted = RestrictToFreeInputs(t, 2);
  const SpectralNormSummary full = SpectralNorm(t);
  EXPECT_NEAR(full.sigma_max, 1.0, 1e-10);
  const SpectralNormSummary s = SpectralNorm(restricted);
  const Eigen::MatrixXd gf = gd.leftCols(free);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(gf).singularValues();
  const double expected = 1.0 - step * sv(sv.size() - 1) * sv(sv.size() - 1);
  ASSERT_TRUE(s.IsConverged()) << s.BriefReport();
  EXPECT_NEAR(s.sigma_max / expected, 1.0, 1e-8) << s.BriefReport();
  EXPECT_LT(s.sigma_max, 1.0);
}

TEST(ConvergenceLifted, WorstOverASetOfPlants) {
  const Eigen::Index n = 30;
  std::vector<LinearOperator> plants;
  std::vector<double> dense;
  const LinearOperator l = LinearOperator::FromSparse(Preview(n, 1.5));
  for (double gain : {0.6, 1.0, 1.6}) {
    StateSpace p = Plant();
    p.C *= gain;
    plants.push_back(LinearOperator::FromLifted(LiftedSystem(p, n)));
    const Eigen::MatrixXd td =
        (Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(Preview(n, 1.5)) * DenseByImpulses(p, n))
            .topLeftCorner(n - 1, n - 1);
    dense.push_back(Eigen::JacobiSVD<Eigen::MatrixXd>(td).singularValues()(0));
  }
  const LiftedConvergenceReport report = LiftedConvergence(LinearOperator{}, l, plants, 1);
  ASSERT_EQ(report.estimates.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(report.estimates[i].sigma_max / dense[i], 1.0, 1e-8) << i;
  }
  const auto worst = std::max_element(dense.begin(), dense.end()) - dense.begin();
  EXPECT_EQ(report.worst_index, static_cast<std::size_t>(worst));
  EXPECT_NEAR(report.worst, dense[static_cast<std::size_t>(worst)], 1e-8 * report.worst);
}

TEST(ConvergenceLifted, BadArgumentsAreRefused) {
  const LinearOperator a = LinearOperator::FromMatrix(Eigen::MatrixXd::Identity(3, 2));
  const LinearOperator b = LinearOperator::FromMatrix(Eigen::MatrixXd::Identity(3, 3));
  EXPECT_THROW(Compose(a, b), std::invalid_argument);
  EXPECT_THROW(SpectralNorm(LinearOperator{}), std::invalid_argument);
  EXPECT_THROW(RestrictToFreeInputs(b, 3), std::invalid_argument);
  SpectralNormOptions bad;
  bad.tolerance = 0.5;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("tolerance"), std::string::npos);
  const SpectralNormSummary zero =
      SpectralNorm(LinearOperator::FromMatrix(Eigen::MatrixXd::Zero(4, 4)));
  EXPECT_EQ(zero.termination, SpectralNormSummary::Termination::kZeroOperator);
  EXPECT_EQ(zero.sigma_max, 0.0);
}

}  // namespace
}  // namespace ilc::design
