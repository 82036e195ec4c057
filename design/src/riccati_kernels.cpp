// Dispatch of the stage products (riccati_kernels.h): the AVX2/FMA kernels
// of riccati_kernels_avx2.cpp where the CPU has them and the size is in
// their table, Eigen's baseline kernels otherwise.
#include "riccati_kernels.h"

#include <Eigen/Core>

namespace ilc::design::internal::kernels {
namespace avx2 {
bool Gram(int n, int k, const double* P, const double* Ft, double* work, double* G,
          bool accumulate);
bool MulFt(int n, int k, const double* Ft, const double* x, double* y);
bool MulFtT(int n, int k, const double* Ft, const double* z, double* y);
bool Supports(int n, int k);
}  // namespace avx2

namespace {

bool CpuHasAvx2Fma() {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

const bool kAvx2 = CpuHasAvx2Fma();

using Map = Eigen::Map<Eigen::MatrixXd>;
using ConstMap = Eigen::Map<const Eigen::MatrixXd>;

}  // namespace

void Gram(int n, int k, const double* P, const double* Ft, double* work, double* G,
          bool accumulate) {
  if (kAvx2 && avx2::Gram(n, k, P, Ft, work, G, accumulate)) return;
  const ConstMap p(P, n, n), ft(Ft, k, n);
  Map w(work, n, k), g(G, k, k);
  w.noalias() = p * ft.transpose();
  if (accumulate) {
    g.noalias() += ft * w;
  } else {
    g.noalias() = ft * w;
  }
  for (int j = 1; j < k; ++j) {
    for (int i = 0; i < j; ++i) g(i, j) = g(j, i);
  }
}

void MulFt(int n, int k, const double* Ft, const double* x, double* y) {
  if (kAvx2 && avx2::MulFt(n, k, Ft, x, y)) return;
  Eigen::Map<Eigen::VectorXd>(y, k).noalias() =
      ConstMap(Ft, k, n) * Eigen::Map<const Eigen::VectorXd>(x, n);
}

void MulFtT(int n, int k, const double* Ft, const double* z, double* y) {
  if (kAvx2 && avx2::MulFtT(n, k, Ft, z, y)) return;
  Eigen::Map<Eigen::VectorXd>(y, n).noalias() =
      ConstMap(Ft, k, n).transpose() * Eigen::Map<const Eigen::VectorXd>(z, k);
}

bool Accelerated(int n, int k) { return kAvx2 && avx2::Supports(n, k); }

}  // namespace ilc::design::internal::kernels
