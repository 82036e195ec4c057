// Constrained norm-optimal ILC by the interior-point backend: the same
// problems solved by Ipopt (objective and input agree), the unconstrained
// problem against the Riccati law, KKT conditions from the dense lifted
// matrices, infeasibility detected by both, bad input refused by name.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <iomanip>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "eigen_compare.h"
#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

namespace ilc::design {
namespace {

using Termination = NormOptimalSummary::Termination;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The two-mass plant of norm_optimal_constrained_test.cpp (relative degree 2).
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

// The plant with A and B varying along the trial.
LtvSystem VaryingPlant(Eigen::Index N) {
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
  return ltv;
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

// S = 1e-2: with S = 1e-3 the rate-bounded problems are so flat that
// Ipopt's solution (at tol 1e-12) differed from the interior-point one by
// 1e-4 of max |u| while its objective was 2e-11 higher.
NormOptimalWeights StifferWeights() {
  NormOptimalWeights w = Weights();
  w.S = Weight::Diagonal(Eigen::Vector2d(1e-2, 1e-2));
  return w;
}

NormOptimalOptions Options(NormOptimalBackend backend) {
  NormOptimalOptions o;
  o.backend = backend;
  // Ipopt at 1e-10 still differed from its 1e-12 solution by 1e-5 in u on
  // the rate problem below; the interior-point method at its default 1e-10
  // by 6e-8.
  o.ipopt_tolerance = 1e-12;
  o.ipm_tolerance = 1e-12;
  // Ipopt relaxes the bounds by 1e-8 of their size by default, which lowers
  // its objective below the true constrained optimum by about that much.
  o.ipopt_options["bound_relax_factor"] = "0";
  return o;
}

// J(u1) = sum_{k >= s} |e_j[k] - (G du)[k]|_Q^2 + |du|_S^2 + |u1|_R^2 on the
// free inputs, from the lifted model alone.
double Cost(const LiftedSystem& sys, const NormOptimalWeights& w, const Trial& t,
            const Eigen::VectorXd& u1) {
  const Eigen::Index N = sys.samples(), m = sys.inputs(), p = sys.outputs(), s = sys.shift();
  Eigen::VectorXd du = u1 - t.u, dy;
  du.tail(s * m).setZero();
  sys.Apply(du, &dy);
  double J = 0.0;
  for (Eigen::Index k = s; k < N; ++k) {
    const Eigen::VectorXd next = t.e.segment(k * p, p) - dy.segment(k * p, p);
    J += next.dot(w.Q.At(k) * next);
  }
  for (Eigen::Index i = 0; i < N - s; ++i) {
    const auto dui = du.segment(i * m, m);
    if (!w.S.IsZero()) J += dui.dot(w.S.At(i) * dui);
    if (!w.R.IsZero()) J += u1.segment(i * m, m).dot(w.R.At(i) * u1.segment(i * m, m));
  }
  return J;
}

// Share of the box bounds active at u (free inputs).
double ActiveBoxFraction(const NormOptimalConstraints& c, const Eigen::VectorXd& u,
                         Eigen::Index free) {
  Eigen::Index active = 0;
  for (Eigen::Index i = 0; i < free; ++i) {
    const Eigen::Index ch = i % 2;
    const double tol = 1e-6 * (c.u_max[ch] - c.u_min[ch]);
    active += u[i] <= c.u_min[ch] + tol || u[i] >= c.u_max[ch] - tol;
  }
  return static_cast<double>(active) / static_cast<double>(free);
}

struct Solved {
  NormOptimalSummary summary;
  Eigen::VectorXd u1;
};

Solved SolveWith(NormOptimalBackend backend, const LiftedSystem& sys, const NormOptimalWeights& w,
                 const NormOptimalConstraints& c, const Trial& t) {
  NormOptimalIlc ilc(Options(backend));
  ilc.Setup(sys, w, c);
  Solved out;
  out.summary = c.HasOutputBounds() ? ilc.Update(t.u, t.e, t.y, &out.u1) : ilc.Update(t.u, t.e, &out.u1);
  return out;
}

// Both backends on one problem: objective to 1e-8 relative (J computed
// here from the lifted model) and u_{j+1} to 1e-6 of its largest entry.
void ExpectAgreement(const LiftedSystem& sys, const NormOptimalWeights& w,
                     const NormOptimalConstraints& c, const Trial& t, const std::string& what) {
  const Solved ipm = SolveWith(NormOptimalBackend::kInteriorPoint, sys, w, c, t);
  const Solved ipopt = SolveWith(NormOptimalBackend::kIpopt, sys, w, c, t);
  ASSERT_TRUE(ipm.summary.IsSolved()) << what << ": " << ipm.summary.BriefReport() << " dual "
                                      << ipm.summary.dual_infeasibility << " primal "
                                      << ipm.summary.primal_infeasibility << " comp "
                                      << ipm.summary.interior_point.complementarity;
  ASSERT_TRUE(ipopt.summary.IsSolved()) << what << ": " << ipopt.summary.BriefReport();
  const double j_ipm = Cost(sys, w, t, ipm.u1), j_ipopt = Cost(sys, w, t, ipopt.u1);
  EXPECT_NEAR(j_ipm, j_ipopt, 1e-8 * std::abs(j_ipopt)) << what;
  EXPECT_LE(j_ipm, j_ipopt * (1.0 + 1e-8)) << what;
  const double scale = ipopt.u1.cwiseAbs().maxCoeff();
  EXPECT_LE((ipm.u1 - ipopt.u1).cwiseAbs().maxCoeff(), 1e-6 * scale)
      << what << "\n" << ipm.summary.BriefReport() << "\n" << ipopt.summary.BriefReport() << "\nJ "
      << std::setprecision(16) << j_ipm << " " << j_ipopt;
  // The reported objectives are the same function (J/2 minus a constant).
  EXPECT_NEAR(ipm.summary.interior_point.objective, ipopt.summary.ipopt.objective,
              1e-8 * std::abs(ipopt.summary.ipopt.objective))
      << what;
  EXPECT_GT(ipm.summary.iterations, 0) << what;
  EXPECT_LT(ipm.summary.iterations, 60) << what << ": " << ipm.summary.BriefReport();
}

// Box bounds with 20-40 % active, LTI, N = 1000.
TEST(NormOptimalInteriorPoint, BoxBoundsAgreeWithIpopt) {
  const Eigen::Index N = 1000;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints box;
  box.u_min = Eigen::Vector2d(-4.0, -2.0);
  box.u_max = Eigen::Vector2d(4.0, 2.0);
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  ExpectAgreement(sys, Weights(), box, t, "box");
  const Solved ipm = SolveWith(NormOptimalBackend::kInteriorPoint, sys, Weights(), box, t);
  const double active = ActiveBoxFraction(box, ipm.u1, (N - sys.shift()) * 2);
  EXPECT_GT(active, 0.2);
  EXPECT_LT(active, 0.4);
}

// Rate bounds with box bounds, and output bounds, with input delay 3 and
// R != 0, LTI.
TEST(NormOptimalInteriorPoint, RateAndOutputBoundsAgreeWithIpopt) {
  const Eigen::Index N = 400;
  LiftedSystemOptions delayed;
  delayed.input_delay = 3;
  const LiftedSystem sys(TwoInputPlant(), N, delayed);
  NormOptimalWeights w = StifferWeights();
  w.R = Weight::Diagonal(Eigen::Vector2d(2e-4, 5e-4));
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-4.0, -2.5);
  c.u_max = Eigen::Vector2d(4.0, 2.5);
  c.rate_min = Eigen::Vector2d(-0.15, -0.08);
  c.rate_max = Eigen::Vector2d(0.15, 0.08);
  Eigen::VectorXd u0(N * 2);
  for (Eigen::Index i = 0; i < N * 2; ++i) u0[i] = 0.3 * std::sin(0.05 * static_cast<double>(i));
  const Trial t = RunTrial(sys, u0, Reference(N));
  ExpectAgreement(sys, w, c, t, "rate");
  c.y_max = Eigen::Vector2d(0.8, kInf);
  c.y_min = Eigen::Vector2d(-kInf, -0.1);
  ExpectAgreement(sys, w, c, t, "rate and output");
}

// LTV plant with time-varying weights and all three kinds of bounds.
TEST(NormOptimalInteriorPoint, LtvWithTimeVaryingWeightsAgreesWithIpopt) {
  const Eigen::Index N = 300;
  const LiftedSystem sys(VaryingPlant(N));
  Eigen::MatrixXd q(2, N), s(2, N);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double phase = static_cast<double>(k) / static_cast<double>(N);
    q.col(k) << 1.0 + 0.5 * std::sin(6.0 * phase), 2.0 - std::cos(3.0 * phase);
    s.col(k) << 1e-2 * (1.0 + phase), 2e-2;
  }
  NormOptimalWeights w;
  w.Q = Weight::DiagonalPerSample(q);
  w.S = Weight::DiagonalPerSample(s);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-3.0, -1.5);
  c.u_max = Eigen::Vector2d(3.0, 1.5);
  c.rate_max = Eigen::Vector2d(0.2, 0.1);
  c.y_max = Eigen::Vector2d(0.85, kInf);
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  ExpectAgreement(sys, w, c, t, "ltv");
}

// N = 1e4 with box and rate bounds.
TEST(NormOptimalInteriorPoint, LongTrialAgreesWithIpopt) {
  const Eigen::Index N = 10'000;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-4.0, -2.0);
  c.u_max = Eigen::Vector2d(4.0, 2.0);
  c.rate_max = Eigen::Vector2d(0.02, 0.01);
  c.rate_min = -c.rate_max;
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  // S = 0.1: at S = 1e-2 Ipopt's u (tol 1e-12) was 5e-5 of max |u| from the
  // interior-point one, whose objective was 2e-12 lower.
  NormOptimalWeights w = Weights();
  w.S = Weight::Diagonal(Eigen::Vector2d(0.1, 0.1));
  ExpectAgreement(sys, w, c, t, "N = 1e4");
}

// Without constraints the interior-point backend is one Riccati solve:
// the same u_{j+1} as the Riccati law, for LTI with delay and LTV.
TEST(NormOptimalInteriorPoint, UnconstrainedEqualsRiccati) {
  const Eigen::Index N = 257;
  LiftedSystemOptions delayed;
  delayed.input_delay = 2;
  NormOptimalWeights w = Weights();
  w.R = Weight::Diagonal(Eigen::Vector2d(1e-4, 3e-4));
  for (const LiftedSystem& sys : {LiftedSystem(TwoInputPlant(), N, delayed),
                                  LiftedSystem(VaryingPlant(N))}) {
    const Trial t = RunTrial(sys, 0.1 * Eigen::VectorXd::Ones(N * 2), Reference(N));
    NormOptimalIlc riccati(Options(NormOptimalBackend::kRiccati));
    riccati.Setup(sys, w);
    NormOptimalIlc ipm(Options(NormOptimalBackend::kInteriorPoint));
    ipm.Setup(sys, w);
    Eigen::VectorXd expected, u1;
    ASSERT_TRUE(riccati.Update(t.u, t.e, &expected).IsSolved());
    const NormOptimalSummary summary = ipm.Update(t.u, t.e, &u1);
    ASSERT_TRUE(summary.IsSolved()) << summary.BriefReport();
    EXPECT_TRUE(::ilc::testing::CompareMatrices(u1, expected, 1e-10,
                                                ::ilc::testing::Tolerance::kRelative));
  }
}

// KKT conditions from the dense lifted matrices: stationarity with the
// gradient as the bound multiplier, feasibility, sign and complementarity.
TEST(NormOptimalInteriorPoint, BoxSolutionSatisfiesKkt) {
  const Eigen::Index N = 150;
  const LiftedSystem sys(TwoInputPlant(), N);
  const NormOptimalWeights w = Weights();
  NormOptimalConstraints box;
  box.u_min = Eigen::Vector2d(-5.0, -3.0);
  box.u_max = Eigen::Vector2d(5.0, 3.0);
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  const Solved ipm = SolveWith(NormOptimalBackend::kInteriorPoint, sys, w, box, t);
  ASSERT_TRUE(ipm.summary.IsSolved()) << ipm.summary.BriefReport();
  const Eigen::Index s = sys.shift(), free = (N - s) * 2, p = 2;
  const Eigen::MatrixXd Gw = sys.Dense().block(s * p, 0, (N - s) * p, free);
  const Eigen::VectorXd du = (ipm.u1 - t.u).head(free);
  const Eigen::VectorXd ew = t.e.tail((N - s) * p);
  const Eigen::VectorXd grad = -Gw.transpose() * (ew - Gw * du) + 1e-3 * du;
  const double scale = (Gw.transpose() * ew).cwiseAbs().maxCoeff();
  int active = 0;
  for (Eigen::Index i = 0; i < free; ++i) {
    const Eigen::Index c = i % 2;
    const double lower_gap = ipm.u1[i] - box.u_min[c], upper_gap = box.u_max[c] - ipm.u1[i];
    ASSERT_GE(lower_gap, 0.0) << i;  // strictly interior iterates
    ASSERT_GE(upper_gap, 0.0) << i;
    const double tol = 1e-8 * scale * (box.u_max[c] - box.u_min[c]);
    if (grad[i] >= 0.0) {
      EXPECT_LE(grad[i] * lower_gap, tol) << i;
    } else {
      EXPECT_LE(-grad[i] * upper_gap, tol) << i;
    }
    // Stationarity off the bounds.
    if (std::min(lower_gap, upper_gap) > 1e-3) {
      EXPECT_LE(std::abs(grad[i]), 1e-8 * scale) << i;
    }
    active += std::min(lower_gap, upper_gap) < 1e-6;
  }
  EXPECT_GT(active, free / 10);
  EXPECT_LT(active, free * 6 / 10);
}

// Output bounds the input bounds cannot reach: both backends report
// kInfeasible, u_{j+1} = u_j, the message names the output bounds.
TEST(NormOptimalInteriorPoint, InfeasibleOutputBoundsDetectedByBoth) {
  const Eigen::Index N = 60;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-0.01, -0.01);
  c.u_max = Eigen::Vector2d(0.01, 0.01);
  c.y_min = Eigen::Vector2d(0.5, -1.0);
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  for (const NormOptimalBackend backend :
       {NormOptimalBackend::kInteriorPoint, NormOptimalBackend::kIpopt}) {
    const Solved out = SolveWith(backend, sys, Weights(), c, t);
    EXPECT_EQ(out.summary.termination, Termination::kInfeasible) << out.summary.BriefReport();
    EXPECT_NE(out.summary.message.find("output bounds y_min/y_max"), std::string::npos)
        << out.summary.message;
    EXPECT_TRUE(::ilc::testing::CompareMatrices(out.u1, t.u, 0.0));
  }
  const Solved ipm = SolveWith(NormOptimalBackend::kInteriorPoint, sys, Weights(), c, t);
  EXPECT_EQ(ipm.summary.interior_point.status_name, "INFEASIBLE");
  EXPECT_LT(ipm.summary.iterations, 100);
}

// Rate bounds that cannot reach the kept last inputs: both report it; the
// interior-point message names the channel and the sample.
TEST(NormOptimalInteriorPoint, InfeasibleRateBoundsDetectedByBoth) {
  const Eigen::Index N = 40;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-1.0, -1.0);
  c.u_max = Eigen::Vector2d(1.0, 1.0);
  c.rate_min = Eigen::Vector2d(-0.1, -0.1);
  c.rate_max = Eigen::Vector2d(0.1, 0.1);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(N * 2);
  u.tail(2 * sys.shift()).setConstant(10.0);
  const Trial t = RunTrial(sys, u, Reference(N));
  for (const NormOptimalBackend backend :
       {NormOptimalBackend::kInteriorPoint, NormOptimalBackend::kIpopt}) {
    const Solved out = SolveWith(backend, sys, Weights(), c, t);
    EXPECT_EQ(out.summary.termination, Termination::kInfeasible) << out.summary.BriefReport();
    EXPECT_NE(out.summary.message.find("rate bounds rate_min/rate_max"), std::string::npos)
        << out.summary.message;
  }
  const Solved ipm = SolveWith(NormOptimalBackend::kInteriorPoint, sys, Weights(), c, t);
  EXPECT_NE(ipm.summary.message.find("channel 0 has no value at input sample 38"),
            std::string::npos)
      << ipm.summary.message;
}

// A feasible but tight problem is not reported infeasible: output bounds
// just inside what the input bounds can reach.
TEST(NormOptimalInteriorPoint, TightButFeasibleIsSolved) {
  const Eigen::Index N = 200;
  const LiftedSystem sys(TwoInputPlant(), N);
  NormOptimalConstraints c;
  c.u_min = Eigen::Vector2d(-2.0, -2.0);
  c.u_max = Eigen::Vector2d(2.0, 2.0);
  c.y_max = Eigen::Vector2d(0.3, 0.3);
  c.y_min = Eigen::Vector2d(-0.3, -0.3);
  const Trial t = RunTrial(sys, Eigen::VectorXd::Zero(N * 2), Reference(N));
  ExpectAgreement(sys, Weights(), c, t, "tight");
}

// Warm start over a learning loop: fewer iterations than cold, same answer.
TEST(NormOptimalInteriorPoint, WarmStartNeedsFewerIterations) {
  const Eigen::Index N = 500;
  const LiftedSystem sys(TwoInputPlant(), N);
  StateSpace off = TwoInputPlant();
  off.B *= 1.1;
  const LiftedSystem plant(off, N);
  NormOptimalConstraints box;
  box.u_min = Eigen::Vector2d(-3.0, -1.8);
  box.u_max = Eigen::Vector2d(3.0, 1.8);
  NormOptimalOptions cold_options = Options(NormOptimalBackend::kInteriorPoint);
  cold_options.ipm_warm_start = false;
  NormOptimalIlc warm(Options(NormOptimalBackend::kInteriorPoint)), cold(cold_options);
  warm.Setup(sys, Weights(), box);
  cold.Setup(sys, Weights(), box);
  const Eigen::VectorXd r = Reference(N);
  Trial t = RunTrial(plant, Eigen::VectorXd::Zero(N * 2), r);
  int warm_iterations = 0, cold_iterations = 0;
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::VectorXd uw, uc;
    const NormOptimalSummary ws = warm.Update(t.u, t.e, &uw);
    const NormOptimalSummary cs = cold.Update(t.u, t.e, &uc);
    ASSERT_TRUE(ws.IsSolved()) << ws.BriefReport();
    ASSERT_TRUE(cs.IsSolved()) << cs.BriefReport();
    EXPECT_EQ(ws.interior_point.warm_started, trial > 0);
    EXPECT_FALSE(cs.interior_point.warm_started);
    if (trial > 0) {
      warm_iterations += ws.iterations;
      cold_iterations += cs.iterations;
    }
    EXPECT_LE((uw - uc).cwiseAbs().maxCoeff(), 1e-7 * uc.cwiseAbs().maxCoeff())
        << trial << "\n" << ws.BriefReport() << "\n" << cs.BriefReport();
    t = RunTrial(plant, uw, r);
  }
  EXPECT_LT(warm_iterations, cold_iterations);
}

// Bad input is refused before any solve, naming the field.
TEST(NormOptimalInteriorPoint, BadInputIsRefusedByName) {
  const Eigen::Index N = 50;
  const LiftedSystem sys(TwoInputPlant(), N);
  auto message = [&](const NormOptimalWeights& w, const NormOptimalConstraints& c) {
    try {
      NormOptimalIlc ilc(Options(NormOptimalBackend::kInteriorPoint));
      ilc.Setup(sys, w, c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  NormOptimalConstraints crossed;
  crossed.u_min = Eigen::Vector2d(-1.0, 2.0);
  crossed.u_max = Eigen::Vector2d(1.0, 1.0);
  EXPECT_NE(message(Weights(), crossed).find("u_min[1] = 2 exceeds u_max[1] = 1"),
            std::string::npos);
  NormOptimalConstraints nan;
  nan.y_max = Eigen::Vector2d(1.0, std::nan(""));
  EXPECT_NE(message(Weights(), nan).find("y_max holds NaN"), std::string::npos);
  NormOptimalWeights indefinite = Weights();
  indefinite.S = Weight::Block((Eigen::Matrix2d() << 1.0, 2.0, 2.0, 1.0).finished());
  EXPECT_NE(message(indefinite, {}).find("NormOptimalWeights.S: block at sample 0 is not positive "
                                         "semidefinite"),
            std::string::npos);
  NormOptimalWeights singular;
  singular.Q = Weight::Diagonal(Eigen::Vector2d(1.0, 0.0));
  EXPECT_NE(message(singular, crossed.u_min.size() ? NormOptimalConstraints{} : crossed)
                .find("singular at input sample"),
            std::string::npos);
  // Non-finite trial data.
  NormOptimalIlc ilc(Options(NormOptimalBackend::kInteriorPoint));
  ilc.Setup(sys, Weights());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(N * 2), e = Eigen::VectorXd::Zero(N * 2), u1;
  e[7] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ilc.Update(u, e, &u1), std::invalid_argument);
}

}  // namespace
}  // namespace ilc::design
