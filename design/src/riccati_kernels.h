#pragma once
// Private to ilc::design: the dense stage products of the LTV Riccati
// recursion (lq_riccati.h) on raw column-major arrays.
//
// A stage's model is stored transposed, Ft = [A B]^T (k x n, k = n + m), so
// that the three products of the recursion and of its sweeps are
//   Gram:   G = Ft P Ft^T = [A B]^T P [A B]   (k x k, P n x n symmetric),
//   MulFt:  y = Ft x = [A^T x; B^T x]         (the backward sweeps),
//   MulFtT: y = Ft^T z = A z_x + B z_u        (the forward sweep).
// Gram dominates the factorisation (n^2 k + k^2 n multiply-adds per stage).
//
// SIMD without changing the ABI: the library is built for the baseline
// x86-64 ISA (SSE2), like the Debian libraries it links (Ceres, Ipopt);
// compiling whole targets with -mavx2 would change Eigen's alignment and
// packet types between translation units. Instead riccati_kernels_avx2.cpp
// alone is compiled with -mavx2 -mfma: it includes no Eigen (and no inline
// function with external linkage that another translation unit could
// share), takes and returns only pointers and sizes, and implements the
// products with AVX2/FMA intrinsics for fixed (n, k) (the sizes in
// riccati_kernels.cpp's table). It runs only if the CPU reports AVX2 and
// FMA (checked once at start-up, __builtin_cpu_supports); otherwise, and
// for every other size, the products run with Eigen's baseline kernels.
// The two paths agree to rounding (FMA contracts the products).

namespace ilc::design::internal::kernels {

/// G (k x k, full, exactly symmetric) = Ft P Ft^T, or += with accumulate.
/// P: n x n symmetric; Ft: k x n; work: n x k scratch. Column-major,
/// leading dimensions n, k, n; no aliasing.
void Gram(int n, int k, const double* P, const double* Ft, double* work, double* G,
          bool accumulate);

/// y (k) = Ft x, Ft k x n, x n entries.
void MulFt(int n, int k, const double* Ft, const double* x, double* y);

/// y (n) = Ft^T z, Ft k x n, z k entries.
void MulFtT(int n, int k, const double* Ft, const double* z, double* y);

/// True if the AVX2/FMA kernels run on this CPU for (n, k).
bool Accelerated(int n, int k);

}  // namespace ilc::design::internal::kernels
