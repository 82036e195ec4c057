// Dispatch of the stage products (riccati_kernels.h): the Gram product on
// AVX-512 (riccati_kernels_avx512.cpp) where the CPU has it and the sizes
// fit, the AVX2/FMA kernels of riccati_kernels_avx2.cpp where the CPU has
// them and the size is in their table, Eigen's baseline kernels otherwise.
#include "riccati_kernels.h"

#include <Eigen/Core>

namespace ilc::design::internal::kernels {
namespace avx2 {
bool MulFt(int r, int c1, int c2, const double* F1, const double* F2, const double* x, double* y);
bool MulF(int r, int c1, int c2, const double* F1, const double* F2, const double* z, double* y);
bool Supports(int r);
}  // namespace avx2

namespace {

// What this CPU runs, checked once at start-up.
struct CpuFeatures {
  bool avx2_fma = false;
  bool avx512 = false;  // AVX-512F and FMA
};

CpuFeatures DetectCpu() {
  CpuFeatures cpu;
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  __builtin_cpu_init();
  const bool fma = __builtin_cpu_supports("fma");
  cpu.avx2_fma = fma && __builtin_cpu_supports("avx2");
  cpu.avx512 = fma && __builtin_cpu_supports("avx512f");
#endif
  return cpu;
}

const CpuFeatures kCpu = DetectCpu();
const bool kAvx2 = kCpu.avx2_fma;
const bool kAvx512 = kCpu.avx512;

using Map = Eigen::Map<Eigen::MatrixXd>;
using ConstMap = Eigen::Map<const Eigen::MatrixXd>;
using ConstVec = Eigen::Map<const Eigen::VectorXd>;
using Vec = Eigen::Map<Eigen::VectorXd>;

// G = F^T P F (or += with accumulate) with Eigen's kernels.
void EigenGram(int r, int c1, int c2, const double* P, const double* F1, const double* F2,
               double* work, double* G, bool accumulate) {
  const int k = c1 + c2;
  const ConstMap p(P, r, r), f1(F1, r, c1);
  Map w(work, r, k), g(G, k, k);
  w.leftCols(c1).noalias() = p * f1;
  if (c2 > 0) w.rightCols(c2).noalias() = p * ConstMap(F2, r, c2);
  // Lower triangle column by column, then mirrored.
  for (int j = 0; j < k; ++j) {
    for (int i = j; i < k; ++i) {
      const double* fi = i < c1 ? F1 + i * r : F2 + (i - c1) * r;
      const double v = ConstVec(fi, r).dot(w.col(j));
      g(i, j) = accumulate ? g(i, j) + v : v;
    }
  }
  for (int j = 1; j < k; ++j) {
    for (int i = 0; i < j; ++i) g(i, j) = g(j, i);
  }
}

}  // namespace

namespace generic {

void Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G) {
  EigenGram(r, c1, c2, P, F1, F2, work, G, false);
  if (rt > 0) EigenGram(rt, c1, c2, Pt, T1, T2, work, G, true);
}

void MulFt(int r, int c1, int c2, const double* F1, const double* F2, const double* x, double* y) {
  Vec(y, c1).noalias() = ConstMap(F1, r, c1).transpose() * ConstVec(x, r);
  if (c2 > 0) Vec(y + c1, c2).noalias() = ConstMap(F2, r, c2).transpose() * ConstVec(x, r);
}

void MulF(int r, int c1, int c2, const double* F1, const double* F2, const double* z, double* y) {
  Vec(y, r).noalias() = ConstMap(F1, r, c1) * ConstVec(z, c1);
  if (c2 > 0) Vec(y, r).noalias() += ConstMap(F2, r, c2) * ConstVec(z + c1, c2);
}

}  // namespace generic

void Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G) {
  if (kAvx512 && avx512::Gram(r, c1, c2, P, F1, F2, rt, Pt, T1, T2, work, G)) return;
  if (kAvx2 && avx2::Gram(r, c1, c2, P, F1, F2, rt, Pt, T1, T2, work, G)) return;
  generic::Gram(r, c1, c2, P, F1, F2, rt, Pt, T1, T2, work, G);
}

void MulFt(int r, int c1, int c2, const double* F1, const double* F2, const double* x, double* y) {
  if (kAvx2 && avx2::MulFt(r, c1, c2, F1, F2, x, y)) return;
  generic::MulFt(r, c1, c2, F1, F2, x, y);
}

void MulF(int r, int c1, int c2, const double* F1, const double* F2, const double* z, double* y) {
  if (kAvx2 && avx2::MulF(r, c1, c2, F1, F2, z, y)) return;
  generic::MulF(r, c1, c2, F1, F2, z, y);
}

bool PackStage(int r, int c, int m, int p, const double* A, const double* B, const double* C,
               const double* D, const double* KT, const double* L, int ldm, int count,
               double* out) {
  return kAvx512 && avx512::PackStage(r, c, m, p, A, B, C, D, KT, L, ldm, count, out);
}

bool Accelerated(int r) { return kAvx2 && avx2::Supports(r); }

bool Avx2Available() { return kAvx2; }

bool Avx512Available() { return kAvx512; }

}  // namespace ilc::design::internal::kernels
