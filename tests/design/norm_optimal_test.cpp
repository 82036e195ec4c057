// Norm-optimal ILC: closed forms, properties and backend agreement.
#include "ilc/design/norm_optimal.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "eigen_compare.h"
#include "ilc/design/lifted.h"

namespace ilc::design {
namespace {

using ::ilc::testing::CompareMatrices;
using ::ilc::testing::Tolerance;
using Termination = NormOptimalSummary::Termination;

// Seeded random stable discrete MIMO model. rel_degree2 forces D = 0 and
// C B = 0 (relative degree 2); otherwise D is random (relative degree 0).
StateSpace RandomModel(int n, int m, int p, unsigned seed, bool rel_degree2) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal;
  auto random = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) M(i, j) = normal(gen);
    return M;
  };
  StateSpace s;
  s.A = random(n, n);
  const double radius = Eigen::EigenSolver<Eigen::MatrixXd>(s.A).eigenvalues().cwiseAbs().maxCoeff();
  s.A *= 0.9 / radius;
  s.B = random(n, m);
  s.C = random(p, n);
  s.D = random(p, m);
  if (rel_degree2) {
    // C <- C (I - B B^+): C B = 0.
    const Eigen::MatrixXd Bpinv = s.B.completeOrthogonalDecomposition().pseudoInverse();
    s.C = s.C * (Eigen::MatrixXd::Identity(n, n) - s.B * Bpinv);
    s.D.setZero();
  }
  s.sample_time = 1e-3;
  return s;
}

Eigen::VectorXd RandomVector(Eigen::Index size, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal;
  Eigen::VectorXd v(size);
  for (Eigen::Index i = 0; i < size; ++i) v[i] = normal(gen);
  return v;
}

NormOptimalWeights MimoWeights(int m, int p, double s, double r) {
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::VectorXd::LinSpaced(p, 1.0, 2.0));
  if (s > 0) w.S = Weight::Diagonal(Eigen::VectorXd::Constant(m, s));
  if (r > 0) w.R = Weight::Diagonal(Eigen::VectorXd::Constant(m, r));
  return w;
}

Eigen::VectorXd Solve(NormOptimalBackend backend, const LiftedSystem& sys,
                      const NormOptimalWeights& w, const Eigen::VectorXd& u,
                      const Eigen::VectorXd& e, NormOptimalSummary* summary_out = nullptr) {
  NormOptimalOptions options;
  options.backend = backend;
  options.compute_residual = true;
  NormOptimalIlc ilc(options);
  ilc.Setup(sys, w);
  Eigen::VectorXd u_next;
  const NormOptimalSummary summary = ilc.Update(u, e, &u_next);
  EXPECT_EQ(summary.termination, Termination::kSolved) << summary.BriefReport();
  EXPECT_LT(summary.residual, 1e-8) << summary.BriefReport();
  if (summary_out != nullptr) *summary_out = summary;
  return u_next;
}

struct BackendCase {
  const char* name;
  int n, m, p;
  bool rel_degree2;
  Eigen::Index delay;
  bool ltv;
  double s, r;
};

class BackendAgreement : public ::testing::TestWithParam<BackendCase> {};

// The same problem on every backend: Riccati, CHOLMOD and Ipopt (no
// constraints) agree with the dense lifted normal equations to 1e-8.
TEST_P(BackendAgreement, AllBackendsMatchDenseReference) {
  const BackendCase& c = GetParam();
  const Eigen::Index N = 60;
  const StateSpace model = RandomModel(c.n, c.m, c.p, 7u + static_cast<unsigned>(c.n), c.rel_degree2);
  LiftedSystemOptions lifting;
  lifting.input_delay = c.delay;
  std::unique_ptr<LiftedSystem> sys;
  if (c.ltv) {
    LtvSystem ltv;
    ltv.sample_time = model.sample_time;
    for (Eigen::Index k = 0; k < N; ++k) {
      // Slowly varying gain and pole radius along the trial.
      const double a = 0.8 + 0.2 * std::sin(0.1 * static_cast<double>(k));
      ltv.A.push_back(a * model.A);
      ltv.B.push_back((1.0 + 0.5 * std::cos(0.05 * static_cast<double>(k))) * model.B);
      ltv.C.push_back(model.C);
      ltv.D.push_back(model.D);
    }
    sys = std::make_unique<LiftedSystem>(ltv, lifting);
  } else {
    sys = std::make_unique<LiftedSystem>(model, N, lifting);
  }
  EXPECT_EQ(sys->relative_degree(), c.rel_degree2 ? 2 : 0);
  const NormOptimalWeights w = MimoWeights(c.m, c.p, c.s, c.r);
  const Eigen::VectorXd u = RandomVector(N * c.m, 11), e = RandomVector(N * c.p, 12);

  const Eigen::VectorXd ref = Solve(NormOptimalBackend::kDenseReference, *sys, w, u, e);
  const Eigen::VectorXd ric = Solve(NormOptimalBackend::kRiccati, *sys, w, u, e);
  NormOptimalSummary chol_summary;
  const Eigen::VectorXd chol = Solve(NormOptimalBackend::kCholmod, *sys, w, u, e, &chol_summary);
  const Eigen::VectorXd ipopt = Solve(NormOptimalBackend::kIpopt, *sys, w, u, e);
  EXPECT_TRUE(CompareMatrices(ric, ref, 1e-8, Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(chol, ref, 1e-8, Tolerance::kRelative)) << chol_summary.BriefReport();
  EXPECT_TRUE(CompareMatrices(ipopt, ref, 1e-6, Tolerance::kRelative));
  // The last s inputs change no error of the trial and are kept.
  const Eigen::Index s = sys->shift();
  EXPECT_TRUE(CompareMatrices(ric.tail(s * c.m), u.tail(s * c.m), 0.0));
}

INSTANTIATE_TEST_SUITE_P(
    Models, BackendAgreement,
    ::testing::Values(BackendCase{"siso_feedthrough", 3, 1, 1, false, 0, false, 0.0, 1e-3},
                      BackendCase{"mimo_feedthrough_S_R", 6, 2, 3, false, 0, false, 0.1, 0.01},
                      BackendCase{"mimo_reldeg2_delay3", 5, 2, 2, true, 3, false, 0.0, 0.0},
                      BackendCase{"mimo_reldeg2_delay1_S", 8, 3, 3, true, 1, false, 0.05, 0.0},
                      BackendCase{"ltv_reldeg2_delay2", 5, 2, 2, true, 2, true, 0.01, 0.001},
                      BackendCase{"ltv_feedthrough", 4, 2, 2, false, 0, true, 0.0, 0.01}),
    [](const ::testing::TestParamInfo<BackendCase>& info) { return std::string(info.param.name); });

// SISO FIR plant y[k] = 0.5 u[k-1] + 0.3 u[k-2] - 0.1 u[k-3] as a shift
// register: with Q = I, R = S = 0 the lifted G_w is square, lower triangular
// with 0.5 on the diagonal, so one update drives the predicted error on
// outputs 1..N-1 to zero exactly.
TEST(NormOptimal, FirPlantOneUpdateGivesZeroPredictedError) {
  StateSpace fir;
  fir.A = Eigen::MatrixXd::Zero(3, 3);
  fir.A(1, 0) = fir.A(2, 1) = 1.0;
  fir.B = Eigen::MatrixXd::Zero(3, 1);
  fir.B(0, 0) = 1.0;
  fir.C = (Eigen::MatrixXd(1, 3) << 0.5, 0.3, -0.1).finished();
  fir.D = Eigen::MatrixXd::Zero(1, 1);
  fir.sample_time = 0.01;
  const Eigen::Index N = 200;
  const LiftedSystem sys(fir, N);
  ASSERT_EQ(sys.relative_degree(), 1);
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::VectorXd::Ones(1));
  const Eigen::VectorXd u = RandomVector(N, 3), e = RandomVector(N, 4);
  for (NormOptimalBackend b : {NormOptimalBackend::kRiccati, NormOptimalBackend::kCholmod,
                               NormOptimalBackend::kDenseReference}) {
    SCOPED_TRACE(ToString(b));
    const Eigen::VectorXd u_next = Solve(b, sys, w, u, e);
    Eigen::VectorXd dy;
    sys.Apply(u_next - u, &dy);
    const Eigen::VectorXd e_next = e - dy;
    EXPECT_LT(e_next.tail(N - 1).cwiseAbs().maxCoeff(), 1e-9 * e.cwiseAbs().maxCoeff());
    EXPECT_EQ(e_next[0], e[0]);  // y[0] = 0.5 * 0 cannot be changed
  }
}

// With an exact model, Q > 0, S > 0, R = 0 the update is a contraction:
// |e_{j+1}| <= |e_j| in the Q norm every trial (Amann et al. 1996, Thm 1),
// and the error keeps falling.
TEST(NormOptimal, ErrorNormIsMonotoneWithExactModel) {
  const StateSpace model = RandomModel(6, 2, 2, 21, true);
  const Eigen::Index N = 300;
  const LiftedSystem sys(model, N);
  NormOptimalWeights w = MimoWeights(2, 2, 0.5, 0.0);
  NormOptimalIlc ilc;
  ilc.Setup(sys, w);
  const Eigen::VectorXd reference = RandomVector(N * 2, 5);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(N * 2), y, u_next;
  const Eigen::Index s = sys.shift();
  auto weighted_norm = [&](const Eigen::VectorXd& e) {
    double sum = 0.0;
    for (Eigen::Index k = s; k < N; ++k) {
      sum += e.segment(k * 2, 2).dot(w.Q.At(k) * e.segment(k * 2, 2));
    }
    return std::sqrt(sum);
  };
  sys.Apply(u, &y);
  Eigen::VectorXd e = reference - y;
  const double first = weighted_norm(e);
  double previous = first;
  for (int trial = 0; trial < 15; ++trial) {
    ASSERT_TRUE(ilc.Update(u, e, &u_next).IsSolved());
    u = u_next;
    sys.Apply(u, &y);
    e = reference - y;
    const double now = weighted_norm(e);
    EXPECT_LE(now, previous * (1.0 + 1e-12)) << "trial " << trial;
    previous = now;
  }
  EXPECT_LT(previous, 0.2 * first);
}

// The stationary-Riccati shortcut for LTI models gives the same update as
// the full backward sweep, with far fewer computed stages.
TEST(NormOptimal, StationaryRiccatiMatchesFullSweep) {
  const StateSpace model = RandomModel(6, 2, 2, 31, false);
  const Eigen::Index N = 2000;
  const LiftedSystem sys(model, N);
  const NormOptimalWeights w = MimoWeights(2, 2, 0.1, 0.01);
  const Eigen::VectorXd u = RandomVector(N * 2, 1), e = RandomVector(N * 2, 2);
  NormOptimalOptions full;
  full.riccati_stationary_tolerance = 0.0;
  NormOptimalIlc a(full), b;
  const NormOptimalSetupSummary sa = a.Setup(sys, w), sb = b.Setup(sys, w);
  EXPECT_EQ(sa.riccati_stages, N);
  EXPECT_LT(sb.riccati_stages, N / 4) << sb.BriefReport();
  Eigen::VectorXd ua, ub;
  a.Update(u, e, &ua);
  b.Update(u, e, &ub);
  EXPECT_TRUE(CompareMatrices(ub, ua, 1e-10, Tolerance::kRelative));
}

// On a long trial (no dense reference possible at reasonable cost) the two
// sparse backends, which share no code beyond the model, agree.
TEST(NormOptimal, SparseBackendsAgreeOnLongTrial) {
  const StateSpace model = RandomModel(8, 2, 2, 33, true);
  const Eigen::Index N = 5000;
  LiftedSystemOptions lifting;
  lifting.input_delay = 2;
  const LiftedSystem sys(model, N, lifting);
  const NormOptimalWeights w = MimoWeights(2, 2, 1e-2, 1e-3);
  const Eigen::VectorXd u = RandomVector(N * 2, 13), e = RandomVector(N * 2, 14);
  NormOptimalSummary chol_summary;
  const Eigen::VectorXd ric = Solve(NormOptimalBackend::kRiccati, sys, w, u, e);
  const Eigen::VectorXd chol = Solve(NormOptimalBackend::kCholmod, sys, w, u, e, &chol_summary);
  EXPECT_TRUE(CompareMatrices(chol, ric, 1e-8, Tolerance::kRelative)) << chol_summary.BriefReport();
}

// Per-sample blocks (with off-diagonal terms) agree between the sparse
// backends and the dense reference.
TEST(NormOptimal, PerSampleBlockWeights) {
  const StateSpace model = RandomModel(4, 2, 2, 41, false);
  const Eigen::Index N = 50;
  const LiftedSystem sys(model, N);
  std::vector<Eigen::MatrixXd> q, s;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(N);
    q.push_back((Eigen::Matrix2d() << 1.0 + t, 0.3, 0.3, 2.0 - t).finished());
    s.push_back((Eigen::Matrix2d() << 0.1, 0.02 * t, 0.02 * t, 0.2).finished());
  }
  NormOptimalWeights w;
  w.Q = Weight::BlockPerSample(q);
  w.S = Weight::BlockPerSample(s);
  w.R = Weight::DiagonalPerSample(Eigen::MatrixXd::Constant(2, N, 0.01));
  const Eigen::VectorXd u = RandomVector(N * 2, 8), e = RandomVector(N * 2, 9);
  const Eigen::VectorXd ref = Solve(NormOptimalBackend::kDenseReference, sys, w, u, e);
  EXPECT_TRUE(CompareMatrices(Solve(NormOptimalBackend::kRiccati, sys, w, u, e), ref, 1e-8,
                              Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(Solve(NormOptimalBackend::kCholmod, sys, w, u, e), ref, 1e-8,
                              Tolerance::kRelative));
}

// ------------------------------------------------------------ misuse

TEST(NormOptimal, MisuseThrowsClearMessages) {
  const StateSpace model = RandomModel(3, 1, 1, 51, false);
  const LiftedSystem sys(model, 20);
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::VectorXd::Ones(1));
  NormOptimalIlc ilc;
  Eigen::VectorXd out;
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([&] { ilc.Update(Eigen::VectorXd::Zero(20), Eigen::VectorXd::Zero(20), &out); })
                .find("call Setup first"),
            std::string::npos);
  ilc.Setup(sys, w);
  EXPECT_NE(message([&] { ilc.Update(Eigen::VectorXd::Zero(19), Eigen::VectorXd::Zero(20), &out); })
                .find("u_j must have N m = 20 entries (N = 20, m = 1), got 19"),
            std::string::npos);
  NormOptimalWeights bad = w;
  bad.Q = Weight::Diagonal(Eigen::VectorXd::Ones(2));
  EXPECT_NE(message([&] { ilc.Setup(sys, bad); }).find("NormOptimalWeights.Q: block at sample 0 must be 1x1, got 2x2"),
            std::string::npos);
  bad.Q = Weight::Diagonal(-Eigen::VectorXd::Ones(1));
  EXPECT_NE(message([&] { ilc.Setup(sys, bad); }).find("not positive semidefinite"),
            std::string::npos);
  EXPECT_NE(message([&] { ilc.Setup(sys, NormOptimalWeights{}); }).find("Q must not be zero"),
            std::string::npos);
  NormOptimalConstraints box;
  box.u_max = Eigen::VectorXd::Ones(1);
  EXPECT_NE(message([&] { ilc.Setup(sys, w, box); }).find("constraints need backend kIpopt or kInteriorPoint, got backend riccati"),
            std::string::npos);
  box.u_min = Eigen::VectorXd::Constant(1, 2.0);
  NormOptimalOptions ipopt;
  ipopt.backend = NormOptimalBackend::kIpopt;
  NormOptimalIlc constrained(ipopt);
  EXPECT_NE(message([&] { constrained.Setup(sys, w, box); }).find("u_min[0] = 2 exceeds u_max[0] = 1"),
            std::string::npos);
  NormOptimalOptions bad_options;
  bad_options.cholmod_max_refinements = 0;
  EXPECT_NE(message([&] { NormOptimalIlc x(bad_options); }).find("cholmod_max_refinements must be >= 1, got 0"),
            std::string::npos);
  NormOptimalOptions dense;
  dense.backend = NormOptimalBackend::kDenseReference;
  dense.max_dense_entries = 100;
  NormOptimalIlc d(dense);
  EXPECT_NE(message([&] { d.Setup(sys, w); }).find("more than max_dense_entries = 100"),
            std::string::npos);
}

// An input channel that changes no output makes the unweighted problem
// singular: Setup says so and suggests S or R instead of returning garbage.
TEST(NormOptimal, SingularProblemIsRefused) {
  StateSpace model = RandomModel(4, 2, 2, 61, false);
  model.B.col(1).setZero();
  model.D.col(1).setZero();
  const LiftedSystem sys(model, 30);
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::VectorXd::Ones(2));
  for (NormOptimalBackend b : {NormOptimalBackend::kRiccati, NormOptimalBackend::kDenseReference}) {
    NormOptimalOptions o;
    o.backend = b;
    NormOptimalIlc ilc(o);
    try {
      ilc.Setup(sys, w);
      ADD_FAILURE() << "no exception for " << ToString(b);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("add S or R"), std::string::npos) << e.what();
    }
  }
  w.R = Weight::Diagonal(Eigen::VectorXd::Constant(2, 1e-3));
  NormOptimalIlc ilc;
  EXPECT_NO_THROW(ilc.Setup(sys, w));
}

}  // namespace
}  // namespace ilc::design
