// The Riccati stage products at sizes with SIMD kernels (n = 20 states and
// 22 with the rate bounds' augmented state, m = p = 2, the benchmark's
// sizes; n = 16 and 18, the robot comparison's model; n = 24 and 26, the
// robot's constrained model; the LTV law's packed closed-loop stage
// matrices of n + 4 rows) and at a size without them (n = 7, Eigen's
// kernels): the LTV
// Riccati law against the dense lifted solution, and the interior-point
// method against Ipopt, on a random stable 20-state model.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>

#include "ilc/design/lifted.h"
#include "ilc/design/norm_optimal.h"

namespace ilc::design {
namespace {

// x+ = A_k x + B_k u with A_k = 0.9 U R(theta_k) U^T-like: a seeded random
// matrix scaled to spectral norm 0.9, modulated along the trial; B, C
// Gaussian / sqrt(n); D = 0.
LtvSystem RandomLtv(Eigen::Index n, Eigen::Index N, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  auto gaussian = [&](Eigen::Index r, Eigen::Index c) {
    Eigen::MatrixXd M(r, c);
    for (Eigen::Index j = 0; j < c; ++j) {
      for (Eigen::Index i = 0; i < r; ++i) M(i, j) = normal(rng);
    }
    return M;
  };
  Eigen::MatrixXd A = gaussian(n, n);
  A *= 0.9 / Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues()[0];
  const Eigen::MatrixXd B = gaussian(n, 2) / std::sqrt(static_cast<double>(n));
  const Eigen::MatrixXd C = gaussian(2, n) / std::sqrt(static_cast<double>(n));
  LtvSystem ltv;
  ltv.sample_time = 1e-3;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double phase = 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(N);
    ltv.A.push_back(A * (1.0 - 0.05 * std::sin(phase)));
    ltv.B.push_back(B * (1.0 + 0.2 * std::cos(phase)));
    ltv.C.push_back(C);
    ltv.D.push_back(Eigen::MatrixXd::Zero(2, 2));
  }
  return ltv;
}

Eigen::VectorXd Reference(Eigen::Index N) {
  Eigen::VectorXd r(2 * N);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(N);
    r[2 * k] = std::sin(2.0 * M_PI * t);
    r[2 * k + 1] = 0.5 * std::cos(2.0 * M_PI * t) - 0.2;
  }
  return r;
}

NormOptimalWeights Weights(double s) {
  NormOptimalWeights w;
  w.Q = Weight::Diagonal(Eigen::Vector2d(1.0, 2.0));
  w.S = Weight::Diagonal(Eigen::Vector2d(s, 2.0 * s));
  w.R = Weight::Diagonal(Eigen::Vector2d(1e-4, 1e-4));
  return w;
}

Eigen::VectorXd Solve(NormOptimalBackend backend, const LiftedSystem& sys,
                      const NormOptimalWeights& w, const NormOptimalConstraints& c,
                      const Eigen::VectorXd& u, const Eigen::VectorXd& e,
                      NormOptimalSummary* summary = nullptr, Eigen::Index pack_min_bytes = 0) {
  NormOptimalOptions options;
  options.backend = backend;
  options.riccati_pack_min_bytes = pack_min_bytes;  // 0: the packed blocks at any N
  options.ipopt_tolerance = 1e-12;
  options.ipm_tolerance = 1e-12;
  options.ipopt_options["bound_relax_factor"] = "0";
  NormOptimalIlc ilc(options);
  ilc.Setup(sys, w, c);
  Eigen::VectorXd u1;
  const NormOptimalSummary s = ilc.Update(u, e, &u1);
  EXPECT_TRUE(s.IsSolved()) << s.BriefReport();
  if (summary != nullptr) *summary = s;
  return u1;
}

// The LTV Riccati law equals the dense lifted normal equations to 1e-10 of
// the largest input change, with and without the SIMD sizes.
TEST(NormOptimalStageKernels, LtvRiccatiEqualsDenseLifted) {
  for (const Eigen::Index n : {20, 16, 24, 7}) {
    const Eigen::Index N = 150;
    const LiftedSystem sys(RandomLtv(n, N, 11u + static_cast<unsigned>(n)));
    const Eigen::VectorXd u = 0.1 * Eigen::VectorXd::Ones(2 * N);
    Eigen::VectorXd y;
    sys.Apply(u, &y);
    const Eigen::VectorXd e = Reference(N) - y;
    const NormOptimalWeights w = Weights(1e-3);
    const Eigen::VectorXd dense = Solve(NormOptimalBackend::kDenseReference, sys, w, {}, u, e);
    const Eigen::VectorXd riccati = Solve(NormOptimalBackend::kRiccati, sys, w, {}, u, e);
    const Eigen::VectorXd unpacked =
        Solve(NormOptimalBackend::kRiccati, sys, w, {}, u, e, nullptr, /*pack_min_bytes=*/-1);
    const double scale = (dense - u).cwiseAbs().maxCoeff();
    EXPECT_LE((riccati - dense).cwiseAbs().maxCoeff(), 1e-10 * scale) << "n = " << n;
    EXPECT_LE((unpacked - dense).cwiseAbs().maxCoeff(), 1e-10 * scale) << "n = " << n;
    // The packed and the unpacked trials differ by rounding only.
    EXPECT_LE((riccati - unpacked).cwiseAbs().maxCoeff(), 1e-12 * scale) << "n = " << n;
  }
}

// The packed closed-loop stage blocks [A + B K, B; C + D K, D; K, I] carry
// every term of the trial: a direct feed-through D_k != 0 (relative degree
// 0), R != 0 (the u_j term) and an output weight that varies per sample,
// at n = 20 (the blocks' 24 rows on the SIMD kernels) and n = 7 (Eigen's
// path): the LTV law equals the dense lifted solution to 1e-10.
TEST(NormOptimalStageKernels, PackedLtvLawWithFeedThroughAndPerSampleWeights) {
  for (const Eigen::Index n : {20, 7}) {
    const Eigen::Index N = 120;
    LtvSystem ltv = RandomLtv(n, N, 29u + static_cast<unsigned>(n));
    for (Eigen::Index k = 0; k < N; ++k) {
      const double phase = 2.0 * M_PI * static_cast<double>(k) / static_cast<double>(N);
      Eigen::Matrix2d D;
      D << 0.3 + 0.1 * std::sin(phase), 0.05, -0.02, 0.2;
      ltv.D[static_cast<std::size_t>(k)] = D;
    }
    const LiftedSystem sys(ltv);
    ASSERT_EQ(sys.shift(), 0) << "D != 0: every output sample sees the input";
    const Eigen::VectorXd u = 0.05 * Eigen::VectorXd::LinSpaced(2 * N, -1.0, 1.0);
    Eigen::VectorXd y;
    sys.Apply(u, &y);
    const Eigen::VectorXd e = Reference(N) - y;
    NormOptimalWeights w;
    Eigen::MatrixXd q(2, N);
    for (Eigen::Index k = 0; k < N; ++k) {
      q(0, k) = 1.0 + 0.5 * std::cos(0.1 * static_cast<double>(k));
      q(1, k) = 2.0 - 0.5 * std::sin(0.07 * static_cast<double>(k));
    }
    w.Q = Weight::DiagonalPerSample(q);
    w.S = Weight::Diagonal(Eigen::Vector2d(1e-3, 2e-3));
    w.R = Weight::Diagonal(Eigen::Vector2d(0.05, 0.02));
    const Eigen::VectorXd dense = Solve(NormOptimalBackend::kDenseReference, sys, w, {}, u, e);
    const Eigen::VectorXd riccati = Solve(NormOptimalBackend::kRiccati, sys, w, {}, u, e);
    const Eigen::VectorXd unpacked =
        Solve(NormOptimalBackend::kRiccati, sys, w, {}, u, e, nullptr, /*pack_min_bytes=*/-1);
    const double scale = (dense - u).cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0);
    EXPECT_LE((riccati - dense).cwiseAbs().maxCoeff(), 1e-10 * scale) << "n = " << n;
    EXPECT_LE((riccati - unpacked).cwiseAbs().maxCoeff(), 1e-12 * scale) << "n = " << n;
  }
}

// The packing threshold: -1 (never) and above are valid, below refused by
// the option's name.
TEST(NormOptimalStageKernels, PackThresholdIsValidated) {
  NormOptimalOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why)) << why;
  options.riccati_pack_min_bytes = -1;
  EXPECT_TRUE(options.IsValid(&why)) << why;
  options.riccati_pack_min_bytes = -2;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("riccati_pack_min_bytes"), std::string::npos) << why;
}

// Box bounds (plain state, n rows) and rate bounds (augmented, n + 2 rows)
// on the LTV model, n = 20, 16 and 24: the interior-point method and Ipopt
// agree on u to 1e-6 of its largest entry, and some bounds are active.
class InteriorPointAtKernelSizes : public ::testing::TestWithParam<int> {};

TEST_P(InteriorPointAtKernelSizes, AgreesWithIpopt) {
  const Eigen::Index N = 80;
  const LiftedSystem sys(RandomLtv(GetParam(), N, 5u));
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(2 * N);
  const Eigen::VectorXd e = Reference(N);
  const NormOptimalWeights w = Weights(1e-2);
  const Eigen::VectorXd free = Solve(NormOptimalBackend::kRiccati, sys, w, {}, u, e);
  const double umax = free.cwiseAbs().maxCoeff();
  NormOptimalConstraints box, rate;
  box.u_min = Eigen::Vector2d::Constant(-0.6 * umax);
  box.u_max = Eigen::Vector2d::Constant(0.6 * umax);
  double dmax = 0.0;
  for (Eigen::Index i = 0; i + 3 < 2 * N; ++i) dmax = std::max(dmax, std::abs(free[i + 2] - free[i]));
  rate.rate_min = Eigen::Vector2d::Constant(-0.5 * dmax);
  rate.rate_max = Eigen::Vector2d::Constant(0.5 * dmax);
  for (const NormOptimalConstraints* c : {&box, &rate}) {
    NormOptimalSummary s;
    const Eigen::VectorXd ipm = Solve(NormOptimalBackend::kInteriorPoint, sys, w, *c, u, e, &s);
    const Eigen::VectorXd ipopt = Solve(NormOptimalBackend::kIpopt, sys, w, *c, u, e);
    const char* what = c == &box ? "box" : "rate";
    EXPECT_LE((ipm - ipopt).cwiseAbs().maxCoeff(), 1e-6 * ipopt.cwiseAbs().maxCoeff()) << what;
    EXPECT_GT((ipm - free).cwiseAbs().maxCoeff(), 1e-3 * umax) << what << ": no bound active";
    EXPECT_GT(s.iterations, 0) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(States, InteriorPointAtKernelSizes, ::testing::Values(20, 16, 24));

}  // namespace
}  // namespace ilc::design
