// The dense stage products of the LTV Riccati recursion (riccati_kernels.h)
// at every row count of the SIMD table, against Eigen's baseline path on
// the same seeded random data: G = F^T P F + T^T Pt T, F^T x and F z agree
// to 1e-12 of their scale. Includes the robot's constrained model (24
// states, 26 with the rate bounds' augmented state) and the packed
// closed-loop stage matrices of n + p + m rows padded to whole lines (8,
// 24, 32 for n = 4, 20, 24),
// and the AVX-512 kernel that writes those matrices.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "riccati_kernels.h"

namespace ilc::design::internal::kernels {
namespace {

Eigen::MatrixXd Random(Eigen::Index r, Eigen::Index c, std::mt19937* rng) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index j = 0; j < c; ++j) {
    for (Eigen::Index i = 0; i < r; ++i) M(i, j) = normal(*rng);
  }
  return M;
}

class StageKernels : public ::testing::TestWithParam<int> {};

TEST_P(StageKernels, EqualEigensPath) {
  const int r = GetParam();
  std::mt19937 rng(1234u + static_cast<unsigned>(r));
  for (const int c2 : {0, 1, 2}) {
    const int c1 = r, k = c1 + c2, rt = 2;
    const Eigen::MatrixXd X = Random(r, r, &rng), Xt = Random(rt, rt, &rng);
    const Eigen::MatrixXd P = X * X.transpose(), Pt = Xt * Xt.transpose();
    const Eigen::MatrixXd F1 = Random(r, c1, &rng), F2 = Random(r, c2 > 0 ? c2 : 1, &rng);
    const Eigen::MatrixXd T1 = Random(rt, c1, &rng), T2 = Random(rt, c2 > 0 ? c2 : 1, &rng);
    std::vector<double> work(static_cast<std::size_t>((r + rt) * k));
    Eigen::MatrixXd G(k, k), G0(k, k);
    Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(), T1.data(), T2.data(),
         work.data(), G.data());
    generic::Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(), T1.data(), T2.data(),
                  work.data(), G0.data());
    // And a third method: the dense product written out.
    Eigen::MatrixXd F(r, k), T(rt, k);
    F << F1, F2.leftCols(c2);
    T << T1, T2.leftCols(c2);
    const Eigen::MatrixXd dense = F.transpose() * P * F + T.transpose() * Pt * T;
    const double scale = dense.cwiseAbs().maxCoeff();
    EXPECT_LE((G - G0).cwiseAbs().maxCoeff(), 1e-12 * scale) << "r = " << r << ", c2 = " << c2;
    EXPECT_LE((G - dense).cwiseAbs().maxCoeff(), 1e-12 * scale) << "r = " << r << ", c2 = " << c2;
    EXPECT_EQ((G - G.transpose()).cwiseAbs().maxCoeff(), 0.0) << "G not exactly symmetric";

    const Eigen::VectorXd x = Random(r, 1, &rng), z = Random(k, 1, &rng);
    Eigen::VectorXd y(k), y0(k), w(r), w0(r);
    MulFt(r, c1, c2, F1.data(), F2.data(), x.data(), y.data());
    generic::MulFt(r, c1, c2, F1.data(), F2.data(), x.data(), y0.data());
    EXPECT_LE((y - y0).cwiseAbs().maxCoeff(), 1e-12 * y0.cwiseAbs().maxCoeff()) << "r = " << r;
    MulF(r, c1, c2, F1.data(), F2.data(), z.data(), w.data());
    generic::MulF(r, c1, c2, F1.data(), F2.data(), z.data(), w0.data());
    EXPECT_LE((w - w0).cwiseAbs().maxCoeff(), 1e-12 * w0.cwiseAbs().maxCoeff()) << "r = " << r;
  }
#if defined(__GNUC__) && defined(__x86_64__)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    EXPECT_TRUE(Accelerated(r)) << "no SIMD kernel for " << r << " rows";
  }
#endif
}

INSTANTIATE_TEST_SUITE_P(Rows, StageKernels,
                         ::testing::Values(1, 2, 4, 6, 8, 16, 18, 20, 22, 24, 26, 28, 32));

// The AVX-512 Gram kernel (one kernel for every size, masked registers)
// at every r and k = r + c2 up to 32 and every tail of 0 .. 4 rows,
// against Eigen's path and the dense product; and it is the one the
// dispatch runs on such a CPU (the dispatched G equals it bit for bit).
TEST(StageKernels, Avx512GramEqualsEigensPathAtEverySize) {
  if (!Avx512Available()) GTEST_SKIP() << "this CPU has no AVX-512F";
  std::mt19937 rng(99u);
  int cases = 0;
  for (int r = 1; r <= 32; ++r) {
    for (const int c2 : {0, 1, 2, 5}) {
      for (const int rt : {0, 1, 2, 4}) {
        const int c1 = std::min(r, 32 - c2), k = c1 + c2;
        const Eigen::MatrixXd X = Random(r, r, &rng), Xt = Random(rt, rt, &rng);
        const Eigen::MatrixXd P = X * X.transpose(), Pt = Xt * Xt.transpose();
        const Eigen::MatrixXd F1 = Random(r, c1, &rng), F2 = Random(r, c2 > 0 ? c2 : 1, &rng);
        const Eigen::MatrixXd T1 = Random(rt, c1, &rng), T2 = Random(rt, c2 > 0 ? c2 : 1, &rng);
        std::vector<double> work(static_cast<std::size_t>((r + rt) * k));
        // G starts as NaN: every entry must be written.
        Eigen::MatrixXd G = Eigen::MatrixXd::Constant(k, k, std::nan("")), G0(k, k), Gd(k, k);
        ASSERT_TRUE(avx512::Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(),
                                 T1.data(), T2.data(), work.data(), G.data()));
        generic::Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(), T1.data(),
                      T2.data(), work.data(), G0.data());
        Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(), T1.data(), T2.data(),
             work.data(), Gd.data());
        Eigen::MatrixXd F(r, k), T(rt, k);
        F << F1, F2.leftCols(c2);
        T << T1, T2.leftCols(c2);
        const Eigen::MatrixXd dense = F.transpose() * P * F + T.transpose() * Pt * T;
        const double scale = dense.cwiseAbs().maxCoeff();
        ASSERT_TRUE(G.allFinite()) << "r = " << r << ", k = " << k << ", rt = " << rt;
        EXPECT_LE((G - G0).cwiseAbs().maxCoeff(), 1e-12 * scale)
            << "r = " << r << ", k = " << k << ", rt = " << rt;
        EXPECT_LE((G - dense).cwiseAbs().maxCoeff(), 1e-12 * scale)
            << "r = " << r << ", k = " << k << ", rt = " << rt;
        EXPECT_EQ((G - G.transpose()).cwiseAbs().maxCoeff(), 0.0) << "G not exactly symmetric";
        EXPECT_EQ((Gd - G).cwiseAbs().maxCoeff(), 0.0) << "the dispatch ran another kernel";
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 32 * 4 * 4);
  // Sizes past its registers are declined, not computed.
  std::vector<double> big(40 * 40, 1.0), work(40 * 40), G(40 * 40);
  EXPECT_FALSE(avx512::Gram(33, 33, 0, big.data(), big.data(), nullptr, 0, nullptr, nullptr,
                            nullptr, work.data(), G.data()));
  EXPECT_FALSE(avx512::Gram(20, 20, 13, big.data(), big.data(), big.data(), 0, nullptr, nullptr,
                            nullptr, work.data(), G.data()));
  EXPECT_FALSE(avx512::Gram(20, 20, 2, big.data(), big.data(), big.data(), 5, big.data(),
                            big.data(), big.data(), work.data(), G.data()));
}

// The AVX2 kernel against the AVX-512 one where both run (the table's
// sizes): the same G to rounding.
TEST(StageKernels, Avx2AndAvx512GramAgree) {
  if (!Avx512Available() || !Avx2Available()) GTEST_SKIP() << "this CPU lacks one of the ISAs";
  std::mt19937 rng(7u);
  for (const int r : {4, 16, 20, 22, 24, 28}) {
    const int c1 = r, c2 = 2, k = c1 + c2, rt = 2;
    const Eigen::MatrixXd X = Random(r, r, &rng), Xt = Random(rt, rt, &rng);
    const Eigen::MatrixXd P = X * X.transpose(), Pt = Xt * Xt.transpose();
    const Eigen::MatrixXd F1 = Random(r, c1, &rng), F2 = Random(r, c2, &rng);
    const Eigen::MatrixXd T1 = Random(rt, c1, &rng), T2 = Random(rt, c2, &rng);
    std::vector<double> work(static_cast<std::size_t>((r + rt) * k));
    Eigen::MatrixXd G2(k, k), G5(k, k);
    ASSERT_TRUE(avx2::Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(), T1.data(),
                           T2.data(), work.data(), G2.data()));
    ASSERT_TRUE(avx512::Gram(r, c1, c2, P.data(), F1.data(), F2.data(), rt, Pt.data(),
                             T1.data(), T2.data(), work.data(), G5.data()));
    EXPECT_LE((G2 - G5).cwiseAbs().maxCoeff(), 1e-12 * G5.cwiseAbs().maxCoeff()) << "r = " << r;
  }
}

// The AVX-512 packed stage block against the block written out with
// Eigen: [A + B K, B; C + D K, D; K, I; 0] with ldm rows, then L (or the
// identity) and zeros, at every state count up to the kernel's 32 rows,
// with and without a feed-through row block and an input (K = 0); every
// double of the stage is written (the buffer starts as NaN).
TEST(StageKernels, Avx512PackedStageEqualsTheBlockWrittenOut) {
  if (!Avx512Available()) GTEST_SKIP() << "this CPU has no AVX-512F";
  std::mt19937 rng(314u);
  int cases = 0;
  for (int r = 1; r <= 30; ++r) {
    for (const int m : {1, 2, 3}) {
      for (const int p : {0, 1, 2}) {
        for (const bool input : {true, false}) {
          const int ldm = (r + p + m + 7) / 8 * 8;
          if (ldm > 32) continue;
          const int k = r + m, count = (ldm * k + m * m + 7) / 8 * 8;
          const Eigen::MatrixXd A = Random(r, r, &rng), B = Random(r, m, &rng);
          const Eigen::MatrixXd C = Random(p, r, &rng), D = Random(p, m, &rng);
          const Eigen::MatrixXd KT = Random(r, m, &rng), L = Random(m, m, &rng);
          Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(ldm, k);
          const Eigen::MatrixXd K = input ? Eigen::MatrixXd(KT.transpose())
                                          : Eigen::MatrixXd::Zero(m, r);
          expected.block(0, 0, r, r) = A + B * K;
          expected.block(0, r, r, m) = B;
          expected.block(r, 0, p, r) = C + D * K;
          expected.block(r, r, p, m) = D;
          expected.block(r + p, 0, m, r) = K;
          expected.block(r + p, r, m, m).setIdentity();
          const Eigen::MatrixXd Lexpected = input ? L : Eigen::MatrixXd::Identity(m, m);
          alignas(64) double out[32 * 40];
          std::fill(out, out + 32 * 40, std::nan(""));
          ASSERT_TRUE(PackStage(r, r, m, p, A.data(), B.data(), p > 0 ? C.data() : nullptr,
                                p > 0 ? D.data() : nullptr, input ? KT.data() : nullptr,
                                input ? L.data() : nullptr, ldm, count, out));
          const Eigen::Map<const Eigen::MatrixXd> M(out, ldm, k), Lout(out + ldm * k, m, m);
          const double scale = expected.cwiseAbs().maxCoeff();
          EXPECT_LE((M - expected).cwiseAbs().maxCoeff(), 1e-14 * scale)
              << "r = " << r << ", m = " << m << ", p = " << p << ", input = " << input;
          EXPECT_EQ((Lout - Lexpected).cwiseAbs().maxCoeff(), 0.0) << "r = " << r;
          for (int i = ldm * k + m * m; i < count; ++i) ASSERT_EQ(out[i], 0.0) << "tail " << i;
          EXPECT_TRUE(std::isnan(out[count])) << "written past the stage";
          ++cases;
        }
      }
    }
  }
  EXPECT_GT(cases, 400);
  // Declined: a leading dimension that is not whole registers, too short a
  // stage, an unaligned block.
  alignas(64) double out[64 * 8];
  const std::vector<double> a(64, 1.0);
  EXPECT_FALSE(PackStage(4, 4, 2, 2, a.data(), a.data(), a.data(), a.data(), nullptr, nullptr,
                         12, 96, out));
  EXPECT_FALSE(PackStage(4, 4, 2, 2, a.data(), a.data(), a.data(), a.data(), nullptr, nullptr,
                         8, 48, out));
  EXPECT_FALSE(PackStage(4, 4, 2, 2, a.data(), a.data(), a.data(), a.data(), nullptr, nullptr,
                         8, 56, out + 1));
  EXPECT_TRUE(PackStage(4, 4, 2, 2, a.data(), a.data(), a.data(), a.data(), nullptr, nullptr, 8,
                        56, out));
}

// A size outside the table runs Eigen's path (and says so).
TEST(StageKernels, OtherSizesAreNotAccelerated) { EXPECT_FALSE(Accelerated(7)); }

}  // namespace
}  // namespace ilc::design::internal::kernels
