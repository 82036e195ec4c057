// Constrained norm-optimal ILC (Ipopt): optimality certificates, bounds
// respected, infeasibility as an outcome, warm starts.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "eigen_compare.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

namespace ilc::design {
namespace {

using Termination = NormOptimalSummary::Termination;

// A lightly damped second-order plant (two masses, force -> position),
// discretised at 1 kHz: C B = 0, relative degree 2.
StateSpace TwoInputPlant() {
  StateSpace s;
  s.A = (Eigen::MatrixXd(4, 4) << 0.99, 0.01, 0.0, 0.0,  //
         -0.2, 0.97, 0.05, 0.0,                          //
         0.0, 0.0, 0.98, 0.02,                           //
         0.03, 0.0, -0.3, 0.96)
            .finished();
  s.B = (Eigen::MatrixXd(4, 2) << 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.01, 0.08).finished();
  s.C = (Eigen::MatrixXd(2, 4) << 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0).finished();
  s.D = Eigen::MatrixXd::Zero(2, 2);
  s.sample_time = 1e-3;
  return s;
}

Eigen::VectorXd Reference(Eigen::Index N) {
  Eigen::VectorXd r(N * 2);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(N);
    r[2 * k] = std::sin(2.0 * M_PI * t);
    r[2 * k + 1] = 0.5 * std::sin(4.0 * M_PI * t) + 0.2;
  }
  return r;
}

struct Trial {
  Eigen::VectorXd u, y, e;
};

Trial RunTrial(const LiftedSystem& sys, const Eigen::VectorXd& u, const Eigen::VectorXd& r) {
  Trial t;
  t.u = u;
  sys.Apply(u, &t.y);
  t.e = r - t.y;
  return t;
}

NormOptimalWeights Weights() {
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::Vector2d(1.0, 1.0));
  w.S = Weight::Diagonal(Eigen::Vector2d(1e-3, 1e-3));
  return w;
}

NormOptimalOptions IpoptOptions() {
  NormOptimalOptions o;
  o.backend = NormOptimalBackend::kIpopt;
  return o;
}

// grad J/2 on the free inputs from the dense lifted matrices (independent
// of the sparse formulation Ipopt solves).
Eigen::VectorXd Gradient(const LiftedSystem& sys, const NormOptimalWeights& w,
                         const Eigen::VectorXd& du, const Eigen::VectorXd& e) {
  const Eigen::Index N = sys.samples(), m = sys.inputs(), p = sys.outputs(), s = sys.shift();
  const Eigen::MatrixXd Gw = sys.Dense().block(s * p, 0, (N - s) * p, (N - s) * m);
  Eigen::VectorXd qe = e.tail((N - s) * p) - Gw * du;
  for (Eigen::Index k = 0; k < N - s; ++k)
    qe.segment(k * p, p) = w.Q.At(k) * qe.segment(k * p, p).eval();
  Eigen::VectorXd grad = -Gw.transpose() * qe;
  for (Eigen::Index i = 0; i < N - s; ++i)
    grad.segment(i * m, m) += w.S.At(i) * du.segment(i * m, m);
  return grad;
}

// Box constraints with a sizeable active set: the KKT certificate of the
// returned point (projected gradient) holds, computed independently.
TEST(NormOptimalConstrained, BoxSolutionSatisfiesKktCertificate) {
  const Eigen::Index N = 150;
  const LiftedSystem sys(TwoInputPlant(), N);
  const NormOptimalWeights w = Weights();
  NormOptimalConstraints box;
  box.u_min = Eigen::Vector2d(-5.0, -3.0);
  box.u_max = Eigen::Vector2d(5.0, 3.0);
  NormOptimalIlc ilc(IpoptOptions());
  ilc.Setup(sys, w, box);
  const Eigen::VectorXd r = Reference(N);
  const Trial t0 = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), r);
  Eigen::VectorXd u1;
  ::testing::internal::CaptureStdout();
  const NormOptimalSummary summary = ilc.Update(t0.u, t0.e, &u1);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");  // Ipopt prints nothing
  ASSERT_EQ(summary.termination, Termination::kSolved) << summary.BriefReport();
  EXPECT_EQ(summary.ipopt.status_name, "SUCCESS");
  EXPECT_GT(summary.iterations, 0);
  EXPECT_LT(summary.dual_infeasibility, 1e-6);
  EXPECT_LT(summary.primal_infeasibility, 1e-8);

  const Eigen::Index s = sys.shift(), free = (N - s) * 2;
  const Eigen::VectorXd du = (u1 - t0.u).head(free);
  const Eigen::VectorXd grad = Gradient(sys, w, du, t0.e);
  const double scale = Gradient(sys, w, 0 * du, t0.e).cwiseAbs().maxCoeff();
  // Approximate KKT with the gradient as the bound multiplier: stationarity
  // is exact, so check feasibility, the multiplier's sign and complementarity
  // grad_i * (distance to the bound it pushes against) <= tol.
  int active = 0;
  for (Eigen::Index i = 0; i < free; ++i) {
    const Eigen::Index c = i % 2;
    const double lower_gap = u1[i] - box.u_min[c], upper_gap = box.u_max[c] - u1[i];
    ASSERT_GE(lower_gap, -1e-8) << i;
    ASSERT_GE(upper_gap, -1e-8) << i;
    const double tol = 1e-8 * scale * (box.u_max[c] - box.u_min[c]);
    if (grad[i] >= 0.0) {
      EXPECT_LE(grad[i] * lower_gap, tol) << i << " u " << u1[i] << " grad " << grad[i];
    } else {
      EXPECT_LE(-grad[i] * upper_gap, tol) << i << " u " << u1[i] << " grad " << grad[i];
    }
    active += std::min(lower_gap, upper_gap) < 1e-6;
  }
  // The bounds matter: between 10 % and 60 % of the inputs are at a bound.
  EXPECT_GT(active, free / 10);
  EXPECT_LT(active, free * 6 / 10);
}

// The block-condensed QP gives the unconstrained optimum when the bounds
// are inactive, for every block size (one sample per block, a size that
// does not divide the trial, the default 2 n / m, one block for the whole
// trial), on an LTI plant with input delay 3 and relative degree 2 with S
// and R, and on an LTV plant: compared with the Riccati law.
TEST(NormOptimalConstrained, BlockSizesGiveTheRiccatiOptimumWithInactiveBounds) {
  const Eigen::Index N = 137;
  LiftedSystemOptions delayed;
  delayed.input_delay = 3;
  LtvSystem ltv;
  ltv.sample_time = 1e-3;
  const StateSpace plant = TwoInputPlant();
  for (Eigen::Index k = 0; k < N; ++k) {
    const double phase = 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(N);
    ltv.A.push_back(plant.A * (1.0 - 0.02 * std::sin(phase)));
    ltv.B.push_back(plant.B * (1.0 + 0.3 * std::cos(phase)));
    ltv.C.push_back(plant.C);
    ltv.D.push_back(plant.D);
  }
  const std::vector<LiftedSystem> systems = {LiftedSystem(plant, N, delayed), LiftedSystem(ltv)};
  NormOptimalWeights w = Weights();
  w.R = Weight::Diagonal(Eigen::Vector2d(2e-4, 5e-4));
  NormOptimalConstraints wide;
  wide.u_min = Eigen::Vector2d(-1e3, -1e3);
  wide.u_max = Eigen::Vector2d(1e3, 1e3);
  wide.rate_max = Eigen::Vector2d(1e3, 1e3);
  for (const LiftedSystem& sys : systems) {
    Eigen::VectorXd u0(N * 2);
    for (Eigen::Index i = 0; i < N * 2; ++i) u0[i] = 0.3 * std::sin(0.05 * static_cast<double>(i));
    const Trial t = RunTrial(sys, u0, Reference(N));
    NormOptimalOptions riccati_options;
    NormOptimalIlc riccati(riccati_options);
    riccati.Setup(sys, w);
    Eigen::VectorXd expected;
    ASSERT_TRUE(riccati.Update(t.u, t.e, &expected).IsSolved());
    for (const int block : {1, 9, 0, 1000}) {
      NormOptimalOptions o = IpoptOptions();
      o.ipopt_block_samples = block;
      NormOptimalIlc ilc(o);
      ilc.Setup(sys, w, wide);
      Eigen::VectorXd u1;
      const NormOptimalSummary summary = ilc.Update(t.u, t.e, &u1);
      ASSERT_TRUE(summary.IsSolved()) << "block " << block << ": " << summary.BriefReport();
      EXPECT_TRUE(
          ::ilc::testing::CompareMatrices(u1, expected, 1e-8, ::ilc::testing::Tolerance::kRelative))
          << "block " << block << ", delay " << sys.input_delay();
    }
  }
}

// With active box, rate and output bounds every block size reaches the same
// constrained optimum (the KKT certificate above holds for the default).
TEST(NormOptimalConstrained, BlockSizesAgreeWithActiveBounds) {
  const Eigen::Index N = 101;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-4.0, -2.5);
  c.u_max = Eigen::Vector2d(4.0, 2.5);
  c.rate_min = Eigen::Vector2d(-0.6, -0.3);
  c.rate_max = Eigen::Vector2d(0.6, 0.3);
  c.y_max = Eigen::Vector2d(0.4, std::numeric_limits<double>::infinity());
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  Eigen::VectorXd reference_u;
  for (const int block : {1, 0, 7, 200}) {
    NormOptimalOptions o = IpoptOptions();
    o.ipopt_block_samples = block;
    NormOptimalIlc ilc(o);
    ilc.Setup(sys, Weights(), c);
    Eigen::VectorXd u1;
    const NormOptimalSummary summary = ilc.Update(t.u, t.e, t.y, &u1);
    ASSERT_TRUE(summary.IsSolved()) << "block " << block << ": " << summary.BriefReport();
    EXPECT_LT(summary.primal_infeasibility, 1e-8) << "block " << block;
    Eigen::VectorXd y1;
    sys.Apply(u1, &y1);
    for (Eigen::Index k = sys.shift(); k < N; ++k) {
      EXPECT_LE(y1[2 * k], 0.4 + 1e-7) << "block " << block << " sample " << k;
    }
    EXPECT_GT(y1(Eigen::seq(0, Eigen::last, 2)).maxCoeff(), 0.4 - 1e-3) << "block " << block;
    EXPECT_LE(u1.cwiseAbs().maxCoeff(), 4.0 + 1e-7) << "block " << block;
    double largest_rate = 0.0;
    for (Eigen::Index k = 0; k + 1 < N; ++k) {
      largest_rate = std::max(largest_rate, std::abs(u1[(k + 1) * 2] - u1[k * 2]));
      EXPECT_LE(std::abs(u1[(k + 1) * 2 + 1] - u1[k * 2 + 1]), 0.3 + 1e-7) << "block " << block;
    }
    EXPECT_LE(largest_rate, 0.6 + 1e-7) << "block " << block;
    EXPECT_GT(largest_rate, 0.6 - 1e-3) << "block " << block;  // active
    if (block == 1) {
      reference_u = u1;
    } else {
      EXPECT_TRUE(::ilc::testing::CompareMatrices(u1, reference_u, 1e-6,
                                                  ::ilc::testing::Tolerance::kRelative))
          << "block " << block;
    }
  }
}

// Rate and output bounds are respected by u_{j+1} and the predicted output
// y_{j+1} = y_j + G du.
TEST(NormOptimalConstrained, RateAndOutputBoundsAreRespected) {
  const Eigen::Index N = 120;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.rate_min = Eigen::Vector2d(-0.5, -0.2);
  c.rate_max = Eigen::Vector2d(0.5, 0.2);
  const double inf = std::numeric_limits<double>::infinity();
  c.y_min = Eigen::Vector2d(-inf, -0.1);
  c.y_max = Eigen::Vector2d(0.8, inf);  // clips the first output's peaks at 0.8
  NormOptimalIlc ilc(IpoptOptions());
  ilc.Setup(sys, Weights(), c);
  const Eigen::VectorXd r = Reference(N);
  Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), r);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd u_next;
    const NormOptimalSummary summary = ilc.Update(t.u, t.e, t.y, &u_next);
    ASSERT_EQ(summary.termination, Termination::kSolved) << summary.BriefReport();
    t = RunTrial(sys, u_next, r);
    for (Eigen::Index k = 0; k + 1 < N; ++k) {
      for (int ch = 0; ch < 2; ++ch) {
        const double rate = u_next[(k + 1) * 2 + ch] - u_next[k * 2 + ch];
        EXPECT_GE(rate, c.rate_min[ch] - 1e-7) << "trial " << trial << " sample " << k;
        EXPECT_LE(rate, c.rate_max[ch] + 1e-7) << "trial " << trial << " sample " << k;
      }
    }
    for (Eigen::Index k = sys.shift(); k < N; ++k) {
      EXPECT_LE(t.y[2 * k], 0.8 + 1e-7) << "trial " << trial << " sample " << k;
      EXPECT_GE(t.y[2 * k + 1], -0.1 - 1e-7) << "trial " << trial << " sample " << k;
    }
  }
  // The output bound is active: the first output reaches it somewhere.
  EXPECT_GT(t.y(Eigen::seq(0, Eigen::last, 2)).maxCoeff(), 0.8 - 1e-3);
}

// Output bounds that the input bounds cannot reach: an outcome, not a crash,
// and the message names the output bounds.
TEST(NormOptimalConstrained, InfeasibleOutputBoundsAreReported) {
  const Eigen::Index N = 60;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-0.01, -0.01);
  c.u_max = Eigen::Vector2d(0.01, 0.01);
  c.y_min = Eigen::Vector2d(0.5, -1.0);  // y >= 0.5 with |u| <= 0.01 is impossible
  NormOptimalIlc ilc(IpoptOptions());
  ilc.Setup(sys, Weights(), c);
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  Eigen::VectorXd u_next;
  const NormOptimalSummary summary = ilc.Update(t.u, t.e, t.y, &u_next);
  EXPECT_EQ(summary.termination, Termination::kInfeasible) << summary.BriefReport();
  EXPECT_EQ(summary.ipopt.status_name, "LOCAL_INFEASIBILITY");
  // The Mehrotra attempt stops early instead of running to max_iter = 500
  // before the filter re-solve that reports the infeasibility.
  EXPECT_LT(summary.iterations, 500) << summary.BriefReport();
  EXPECT_NE(summary.message.find("output bounds y_min/y_max"), std::string::npos)
      << summary.message;
  EXPECT_TRUE(::ilc::testing::CompareMatrices(u_next, t.u, 0.0));  // u_{j+1} = u_j
}

// A rate bound that cannot bridge to the inputs kept fixed at the end of
// the trial: the message names the rate bounds.
TEST(NormOptimalConstrained, InfeasibleRateBoundsAreReported) {
  const Eigen::Index N = 40;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-1.0, -1.0);
  c.u_max = Eigen::Vector2d(1.0, 1.0);
  c.rate_min = Eigen::Vector2d(-0.1, -0.1);
  c.rate_max = Eigen::Vector2d(0.1, 0.1);
  NormOptimalIlc ilc(IpoptOptions());
  ilc.Setup(sys, Weights(), c);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(N * 2);
  u.tail(2 * sys.shift()).setConstant(10.0);  // the kept last input jumps to 10
  const Trial t = RunTrial(sys, u, Reference(N));
  Eigen::VectorXd u_next;
  const NormOptimalSummary summary = ilc.Update(t.u, t.e, &u_next);
  EXPECT_EQ(summary.termination, Termination::kInfeasible) << summary.BriefReport();
  EXPECT_NE(summary.message.find("rate bounds rate_min/rate_max"), std::string::npos)
      << summary.message;
}

// On the second trial a warm start from the previous solution and its
// multipliers needs fewer Ipopt iterations than a cold start, for the same
// answer.
TEST(NormOptimalConstrained, WarmStartNeedsFewerIterations) {
  const Eigen::Index N = 150;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints box;
  box.u_min = Eigen::Vector2d(-3.0, -1.8);
  box.u_max = Eigen::Vector2d(3.0, 1.8);
  NormOptimalOptions cold_options = IpoptOptions();
  cold_options.ipopt_warm_start = false;
  NormOptimalIlc warm(IpoptOptions()), cold(cold_options);
  warm.Setup(sys, Weights(), box);
  cold.Setup(sys, Weights(), box);
  const Eigen::VectorXd r = Reference(N);
  const Trial t0 = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), r);
  Eigen::VectorXd u1, u1_cold, u2_warm, u2_cold;
  const NormOptimalSummary first = warm.Update(t0.u, t0.e, &u1);
  cold.Update(t0.u, t0.e, &u1_cold);
  ASSERT_TRUE(first.IsSolved());
  EXPECT_FALSE(first.ipopt.warm_started);
  const Trial t1 = RunTrial(sys, u1, r);
  const NormOptimalSummary ws = warm.Update(t1.u, t1.e, &u2_warm);
  const NormOptimalSummary cs = cold.Update(t1.u, t1.e, &u2_cold);
  ASSERT_TRUE(ws.IsSolved()) << ws.BriefReport();
  ASSERT_TRUE(cs.IsSolved()) << cs.BriefReport();
  EXPECT_TRUE(ws.ipopt.warm_started);
  EXPECT_FALSE(cs.ipopt.warm_started);
  EXPECT_LT(ws.iterations, cs.iterations) << ws.BriefReport() << "\n" << cs.BriefReport();
  EXPECT_TRUE(::ilc::testing::CompareMatrices(u2_warm, u2_cold, 1e-4,
                                              ::ilc::testing::Tolerance::kRelative));
}

}  // namespace
}  // namespace ilc::design
