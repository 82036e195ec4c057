// The LTI sandbox's laws against independent references: norm-optimal ILC
// with Q = I, R = S = 0 reaches zero error in one trial, its error norm
// sequence is non-increasing on the nominal plant (a theorem), its trial-2
// error equals a dense lifted solve built here from impulse responses; the
// exact plant inverse converges in one trial; the gradient step equals the
// dense G^T e; the PD law with kp = 1/(CB) on a first-order plant zeroes one
// more sample per trial (I - kp G is nilpotent).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/studies/lti_sandbox.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;
constexpr double kPi = std::numbers::pi;

// sin^2 bump on [t0, t1] (fraction of the trial), at rest before and after.
Eigen::VectorXd Bump(Eigen::Index n, double t0, double t1, double height) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(n);
    if (t > t0 && t < t1) r(k) = height * std::pow(std::sin(kPi * (t - t0) / (t1 - t0)), 2);
  }
  return r;
}

StateSpace Discrete(Eigen::MatrixXd a, Eigen::MatrixXd b, Eigen::MatrixXd c, Eigen::MatrixXd d,
                    double ts = 0.01) {
  StateSpace sys;
  sys.A = std::move(a);
  sys.B = std::move(b);
  sys.C = std::move(c);
  sys.D = std::move(d);
  sys.sample_time = ts;
  return sys;
}

// A non-minimum-phase SISO plant: (z - 1.5)(z - 0.3) / ((z - 0.8)(z - 0.5 +- 0.3j)) / 2.
StateSpace NonMinimumPhase() {
  TransferFunction tf;
  tf.numerator = Eigen::Vector3d(0.5, -0.9, 0.225);  // 0.5 (z^2 - 1.8 z + 0.45)
  tf.denominator =
      Eigen::Vector4d(1.0, -0.8 - 1.0, 0.34 + 0.8, -0.8 * 0.34);  // (z - 0.8)(z^2 - z + 0.34)
  tf.sample_time = 0.01;
  return ToStateSpace(tf);
}

// A 2 x 2 plant with relative degree 1 and CB of full rank.
StateSpace Mimo() {
  Eigen::MatrixXd a(3, 3), b(3, 2), c(2, 3);
  a << 0.9, 0.1, 0.0, -0.1, 0.8, 0.05, 0.0, 0.0, 0.7;
  b << 1.0, 0.0, 0.2, 0.5, 0.0, 1.0;
  c << 1.0, 0.0, 0.5, 0.0, 1.0, -0.3;
  return Discrete(a, b, c, Eigen::MatrixXd::Zero(2, 2));
}

LtiSandboxConfig Config(const StateSpace& plant, const Eigen::MatrixXd& reference, int trials) {
  LtiSandboxConfig config;
  config.plant = plant;
  config.model = plant;
  config.reference = reference;
  for (Eigen::Index i = 0; i < plant.inputs(); ++i) config.correction_inputs.push_back(i);
  config.trials = trials;
  return config;
}

// Column i is the response to a unit impulse at sample i: the dense lifted G
// of a SISO system, by simulation (not by LiftedSystem).
Eigen::MatrixXd DenseByImpulses(const StateSpace& sys, Eigen::Index n) {
  Eigen::MatrixXd g(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 1);
    u(i, 0) = 1.0;
    g.col(i) = Simulate(sys, u).col(0);
  }
  return g;
}

TEST(LtiSandboxLaws, NormOptimalWithoutInputWeightsReachesZeroErrorInOneTrial) {
  const Eigen::Index n = 200;
  Eigen::MatrixXd r(n, 2);
  r.col(0) = Bump(n, 0.1, 0.6, 1.0);
  r.col(1) = Bump(n, 0.3, 0.9, -0.5);
  for (NormOptimalBackend backend : {NormOptimalBackend::kRiccati, NormOptimalBackend::kCholmod,
                                     NormOptimalBackend::kDenseReference}) {
    LtiSandboxConfig config = Config(Mimo(), r, 3);
    config.reference_inputs = {0, 1};  // the correction is added to the reference
    config.law.kind = SandboxLawKind::kNormOptimal;
    config.law.Q = Eigen::Matrix2d::Identity();
    config.law.solver.backend = backend;
    const LtiSandboxResult result = RunLtiSandbox(config);
    ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
    ASSERT_EQ(result.errors.size(), 3u);
    EXPECT_GT(result.summary.error_norms(0), 1.0);
    // Relative degree 1: sample 0 cannot be changed (and is 0 for this r).
    for (int j = 1; j < 3; ++j) {
      EXPECT_LT(result.errors[j].bottomRows(n - 1).cwiseAbs().maxCoeff(),
                1e-9 * result.summary.error_norms(0))
          << ToString(backend) << " trial " << j;
    }
  }
}

TEST(LtiSandboxLaws, NormOptimalErrorNormIsMonotoneOnTheNominalPlant) {
  const Eigen::Index n = 300;
  Eigen::MatrixXd r(n, 1);
  r.col(0) = Bump(n, 0.05, 0.7, 1.0);
  LtiSandboxConfig config = Config(NonMinimumPhase(), r, 12);
  config.law.kind = SandboxLawKind::kNormOptimal;
  config.law.Q = Eigen::MatrixXd::Identity(1, 1);
  config.law.S = 0.05 * Eigen::MatrixXd::Identity(1, 1);
  const LtiSandboxResult result = RunLtiSandbox(config);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  const Eigen::VectorXd& norms = result.summary.error_norms;
  for (Eigen::Index j = 1; j < norms.size(); ++j) {
    EXPECT_LE(norms(j), norms(j - 1) * (1.0 + 1e-12)) << "trial " << j;
  }
  // It learns: a non-minimum-phase plant converges slowly, but it does.
  EXPECT_LT(norms(norms.size() - 1), 0.5 * norms(0));
  // error_rms is the norm over sqrt(N p).
  EXPECT_NEAR(result.summary.error_rms(3), norms(3) / std::sqrt(300.0), 1e-15);
}

TEST(LtiSandboxLaws, NormOptimalSecondTrialEqualsDenseLiftedSolve) {
  const Eigen::Index n = 40;
  const StateSpace plant = NonMinimumPhase();
  Eigen::MatrixXd r(n, 1);
  r.col(0) = Bump(n, 0.1, 0.8, 1.0);
  LtiSandboxConfig config = Config(plant, r, 2);
  const double q = 2.0, rw = 0.01, sw = 0.1;
  config.law.kind = SandboxLawKind::kNormOptimal;
  config.law.Q = q * Eigen::MatrixXd::Identity(1, 1);
  config.law.R = rw * Eigen::MatrixXd::Identity(1, 1);
  config.law.S = sw * Eigen::MatrixXd::Identity(1, 1);
  const LtiSandboxResult result = RunLtiSandbox(config);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();

  // Independent: e_0 = r - G r... here reference_inputs is empty, so e_0 = r.
  const Eigen::MatrixXd g = DenseByImpulses(plant, n);
  const Eigen::Index s = 1;  // relative degree of the plant (D = 0, CB != 0)
  ASSERT_NE(g(1, 0), 0.0);
  const Eigen::VectorXd e0 = r.col(0);
  const Eigen::MatrixXd gf = g.block(s, 0, n - s, n - s);  // weighted outputs x free inputs
  const Eigen::MatrixXd h =
      q * gf.transpose() * gf + (rw + sw) * Eigen::MatrixXd::Identity(n - s, n - s);
  const Eigen::VectorXd du = h.llt().solve(q * gf.transpose() * e0.tail(n - s));
  Eigen::VectorXd u1 = Eigen::VectorXd::Zero(n);
  u1.head(n - s) = du;
  const Eigen::VectorXd e1 = e0 - g * u1;
  EXPECT_TRUE(CompareMatrices(result.corrections[1].col(0), u1, 1e-10, Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(result.errors[1].col(0), e1, 1e-10, Tolerance::kRelative));
}

TEST(LtiSandboxLaws, ExactPlantInverseConvergesInOneTrial) {
  // A 5 Hz servo (minimum phase after ZOH at 100 Hz: its sampling zero is
  // inside the unit circle), closed loop: the correction adds to the reference.
  const double wb = 2 * kPi * 5.0;
  const StateSpace plant =
      Discretize(ToStateSpace(TransferFunction{Eigen::VectorXd::Constant(1, wb * wb),
                                               Eigen::Vector3d(1.0, 2 * 0.7 * wb, wb * wb), 0.0}),
                 0.01);
  ASSERT_LT(Zeros(plant).cwiseAbs().maxCoeff(), 1.0);
  const Eigen::Index n = 300;
  Eigen::MatrixXd r(n, 1);
  r.col(0) = Bump(n, 0.1, 0.7, 1.0);
  LtiSandboxConfig config = Config(plant, r, 3);
  config.reference_inputs = {0};
  config.law.kind = SandboxLawKind::kPlantInverse;
  config.law.q_filter.kind = QFilterKind::kNone;  // Q = 1: the exact inverse alone
  config.law.inversion.method = InversionMethod::kExact;
  config.law.inversion.extension = EndExtension::kHold;
  const LtiSandboxResult result = RunLtiSandbox(config);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  EXPECT_GT(result.summary.error_norms(0), 0.1);
  EXPECT_LT(result.summary.error_norms(1), 1e-9 * result.summary.error_norms(0));
  EXPECT_LT(result.summary.error_norms(2), 1e-9 * result.summary.error_norms(0));
  // The frequency-domain factor of an exact inverse with Q = 1 is |1 - 1| = 0.
  EXPECT_LT(result.summary.frequency_factor, 1e-9);
}

TEST(LtiSandboxLaws, GradientStepIsTheDenseAdjoint) {
  const Eigen::Index n = 50;
  const StateSpace plant = NonMinimumPhase();
  Eigen::MatrixXd r(n, 1);
  r.col(0) = Bump(n, 0.1, 0.8, 1.0);
  LtiSandboxConfig config = Config(plant, r, 6);
  config.law.kind = SandboxLawKind::kGradient;
  const Eigen::MatrixXd g = DenseByImpulses(plant, n);
  const double sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(g).singularValues()(0);
  config.law.step = 1.0 / (sigma * sigma);
  const LtiSandboxResult result = RunLtiSandbox(config);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  const Eigen::VectorXd u1 = config.law.step * g.transpose() * r.col(0);
  EXPECT_TRUE(CompareMatrices(result.corrections[1].col(0), u1, 1e-12, Tolerance::kRelative));
  // The lifted factor: on the free inputs (all but the last) T = I - step
  // G_f^T G_f, sigma_max = 1 - step sigma_min(G_f)^2.
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(g.leftCols(n - 1)).singularValues();
  EXPECT_NEAR(result.summary.lifted_factor, 1.0 - config.law.step * sv(n - 2) * sv(n - 2), 1e-8);
  // 0 < step < 2 / sigma^2: |e_{j+1}| <= |e_j|.
  const Eigen::VectorXd& norms = result.summary.error_norms;
  for (Eigen::Index j = 1; j < norms.size(); ++j) EXPECT_LT(norms(j), norms(j - 1));
}

TEST(LtiSandboxLaws, PdWithDeadbeatGainZeroesOneMoreSamplePerTrial) {
  // y[k+1] = 0.9 y[k] + 0.5 u[k]: CB = 0.5, kp = 2 makes I - kp G strictly
  // lower triangular, so after trial j the first j + 1 errors are zero
  // (sample 0 is zero from the start, r[0] = 0).
  const StateSpace plant =
      Discrete(Eigen::MatrixXd::Constant(1, 1, 0.9), Eigen::MatrixXd::Constant(1, 1, 0.5),
               Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const Eigen::Index n = 20;
  Eigen::MatrixXd r(n, 1);
  for (Eigen::Index k = 0; k < n; ++k) r(k, 0) = std::sin(0.3 * static_cast<double>(k));
  LtiSandboxConfig config = Config(plant, r, 6);
  config.law.kind = SandboxLawKind::kPd;
  config.law.kp = Eigen::MatrixXd::Constant(1, 1, 2.0);
  config.law.kd = Eigen::MatrixXd::Zero(1, 1);
  const LtiSandboxResult result = RunLtiSandbox(config);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  for (int j = 1; j < 6; ++j) {
    EXPECT_LT(result.errors[j].topRows(j + 1).cwiseAbs().maxCoeff(), 1e-12) << "trial " << j;
    EXPECT_GT(std::abs(result.errors[j](j + 1, 0)), 1e-3) << "trial " << j;
  }
  // Lifted factor: I - kp S G (S the one-step preview) on the first N - 1
  // inputs, against the dense SVD.
  const Eigen::MatrixXd g = DenseByImpulses(plant, n);
  Eigen::MatrixXd t = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index k = 0; k + 1 < n; ++k) t.row(k) -= 2.0 * g.row(k + 1);
  const double sigma =
      Eigen::JacobiSVD<Eigen::MatrixXd>(t.topLeftCorner(n - 1, n - 1)).singularValues()(0);
  EXPECT_NEAR(result.summary.lifted_factor / sigma, 1.0, 1e-8);
  // With kd the update is u_1[k] = kp e_0[k+1] + kd (e_0[k+1] - e_0[k]).
  config.law.kd = Eigen::MatrixXd::Constant(1, 1, 0.4);
  config.trials = 2;
  const LtiSandboxResult with_kd = RunLtiSandbox(config);
  Eigen::VectorXd u1 = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k + 1 < n; ++k)
    u1(k) = 2.0 * r(k + 1, 0) + 0.4 * (r(k + 1, 0) - r(k, 0));
  EXPECT_TRUE(CompareMatrices(with_kd.corrections[1].col(0), u1, 1e-14));
}

TEST(LtiSandboxLaws, ConstrainedNormOptimalRespectsTheInputBound) {
  const Eigen::Index n = 60;
  Eigen::MatrixXd r(n, 1);
  r.col(0) = Bump(n, 0.1, 0.8, 1.0);
  LtiSandboxConfig config = Config(NonMinimumPhase(), r, 3);
  config.law.kind = SandboxLawKind::kConstrainedNormOptimal;
  config.law.solver.backend = NormOptimalBackend::kIpopt;
  config.law.Q = Eigen::MatrixXd::Identity(1, 1);
  config.law.S = 1e-3 * Eigen::MatrixXd::Identity(1, 1);
  config.law.constraints.u_min = Eigen::VectorXd::Constant(1, -0.25);
  config.law.constraints.u_max = Eigen::VectorXd::Constant(1, 0.25);
  const LtiSandboxResult result = RunLtiSandbox(config);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  ASSERT_EQ(result.summary.updates.size(), 2u);
  for (const auto& u : result.corrections) EXPECT_LE(u.cwiseAbs().maxCoeff(), 0.25 + 1e-7);
  // The unconstrained law needs more than the bound allows.
  config.law.kind = SandboxLawKind::kNormOptimal;
  config.law.solver.backend = NormOptimalBackend::kRiccati;
  config.law.constraints = {};
  const LtiSandboxResult free = RunLtiSandbox(config);
  EXPECT_GT(free.corrections[1].cwiseAbs().maxCoeff(), 0.35);
  // The bound is active: the constrained correction reaches it.
  EXPECT_GT(result.corrections[1].cwiseAbs().maxCoeff(), 0.25 - 1e-6);
}

TEST(LtiSandboxLaws, ConstrainedBackendsAgree) {
  // The interior-point method (the default) and Ipopt solve the same QP in
  // every trial: the corrections agree to the solvers' tolerance.
  const Eigen::Index n = 60;
  Eigen::MatrixXd r(n, 1);
  r.col(0) = Bump(n, 0.1, 0.8, 1.0);
  LtiSandboxConfig config = Config(NonMinimumPhase(), r, 4);
  config.law.kind = SandboxLawKind::kConstrainedNormOptimal;
  config.law.Q = Eigen::MatrixXd::Identity(1, 1);
  config.law.S = 1e-3 * Eigen::MatrixXd::Identity(1, 1);
  config.law.constraints.u_min = Eigen::VectorXd::Constant(1, -0.25);
  config.law.constraints.u_max = Eigen::VectorXd::Constant(1, 0.25);
  config.law.constraints.rate_max = Eigen::VectorXd::Constant(1, 0.05);
  config.law.solver.backend = NormOptimalBackend::kInteriorPoint;
  const LtiSandboxResult ipm = RunLtiSandbox(config);
  config.law.solver.backend = NormOptimalBackend::kIpopt;
  config.law.solver.ipopt_options["bound_relax_factor"] = "0";
  config.law.solver.ipopt_tolerance = 1e-10;
  const LtiSandboxResult ipopt = RunLtiSandbox(config);
  ASSERT_TRUE(ipm.summary.IsCompleted()) << ipm.summary.BriefReport();
  ASSERT_TRUE(ipopt.summary.IsCompleted()) << ipopt.summary.BriefReport();
  ASSERT_EQ(ipm.corrections.size(), ipopt.corrections.size());
  for (std::size_t j = 1; j < ipm.corrections.size(); ++j) {
    EXPECT_LT((ipm.corrections[j] - ipopt.corrections[j]).cwiseAbs().maxCoeff(), 1e-6)
        << "trial " << j;
    EXPECT_EQ(ipm.summary.updates[j - 1].backend, NormOptimalBackend::kInteriorPoint);
    EXPECT_EQ(ipopt.summary.updates[j - 1].backend, NormOptimalBackend::kIpopt);
  }
  // The rate bound is active: some step of the correction reaches it.
  const Eigen::MatrixXd& u = ipm.corrections[1];
  const double largest_step =
      (u.bottomRows(n - 1) - u.topRows(n - 1)).maxCoeff();
  EXPECT_GT(largest_step, 0.05 - 1e-6);
  EXPECT_LT(largest_step, 0.05 + 1e-7);
}

}  // namespace
}  // namespace ilc::studies
