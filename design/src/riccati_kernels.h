#pragma once
// Private to ilc::design: the dense stage products of the LTV Riccati
// recursion (lq_riccati.h) on raw column-major arrays.
//
// A stage's model enters as F = [F1 F2] (r x k, k = c1 + c2), given as two
// column blocks with leading dimension r each, so that the model matrices
// of a LiftedSystem are used where they are (F = [A_k B_k], or
// [C_k D_k] for the output weight) without copying them per stage:
//   Gram:  G = F^T P F = [A B]^T P [A B]   (k x k, P r x r symmetric;
//          the output weight's rows [C D]^T Q [C D] join in the same pass),
//   MulFt: y = F^T x = [A^T x; B^T x]      (the backward sweeps),
//   MulF:  y = F z = A z_1 + B z_2         (the forward sweep).
// Gram dominates the factorisation (r^2 k + r k^2 / 2 multiply-adds per
// stage).
//
// SIMD without changing the ABI: the library is built for the baseline
// x86-64 ISA (SSE2), like the Debian libraries it links (Ceres, Ipopt);
// compiling whole targets with -mavx2 would change Eigen's alignment and
// packet types between translation units. Instead riccati_kernels_avx2.cpp
// alone is compiled with -mavx2 -mfma: it includes no Eigen (and no inline
// function with external linkage that another translation unit could
// share), takes and returns only pointers and sizes, and implements the
// products with AVX2/FMA intrinsics for fixed row counts r (its table:
// 1, 2, 4, 6, 8, 16, 18, 20, 22, 24, 26, 28, 32). They run only if the CPU
// reports AVX2 and FMA (checked once at start-up with
// __builtin_cpu_supports); otherwise, and for every other r, Eigen's
// baseline kernels run. The Gram product, which dominates the
// factorisation, has an AVX-512 kernel too (riccati_kernels_avx512.cpp,
// -mavx512f -mfma, the same rules) for every r and k up to 32, preferred
// where the CPU has AVX-512F, and so has the writing of the packed stage
// blocks (PackStage). The paths agree to rounding (FMA contracts the
// products; the sums run in another order).

namespace ilc::design::internal::kernels {

/// G (k x k, full, exactly symmetric) = F^T P F + T^T Pt T.
/// P: r x r symmetric; F = [F1 F2]: F1 r x c1, F2 r x c2 (unused if
/// c2 = 0); a few more rows T = [T1 T2] (rt x k, rt <= 4; none if rt = 0)
/// weighted by Pt (rt x rt symmetric), e.g. the output weight
/// [C D]^T Q [C D]; work: (r + rt) x k scratch. Column-major; no aliasing.
void Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G);

/// y (c1 + c2) = [F1 F2]^T x, x r entries.
void MulFt(int r, int c1, int c2, const double* F1, const double* F2, const double* x, double* y);

/// y (r) = F1 z[0, c1) + F2 z[c1, c1 + c2).
void MulF(int r, int c1, int c2, const double* F1, const double* F2, const double* z, double* y);

/// Writes a packed closed-loop stage block (LqRiccati::Pack) to `out`:
///   M = [A + B K   B]   rows [0, r)
///       [C + D K   D]   rows [r, r + p)
///       [K         I]   rows [r + p, r + p + m)
///       [0         0]   up to ldm rows,
/// (ldm x (c + m), column-major, leading dimension ldm), K = KT^T (m x c),
/// or K = 0 if KT is null; then the m x m matrix L (identity if null) and
/// zeros up to `count` doubles in all. A: r x c, B: r x m, C: p x c,
/// D: p x m, KT: c x m, L: m x m, all column-major and contiguous.
/// Whole aligned 64-byte stores, one per line (plain stores: non-temporal
/// ones made the LTV setup at N = 1e4, n = 20 slower, 16.2 against
/// 15.4 ms, on the test machine). Returns false, and writes nothing,
/// unless the CPU has AVX-512F, ldm is a multiple of 8 of at most 32 with
/// r + p + m <= ldm, m <= 8, ldm (c + m) + m m <= count and out is 64-byte
/// aligned with count a multiple of 8; the caller then writes the block
/// itself.
bool PackStage(int r, int c, int m, int p, const double* A, const double* B, const double* C,
               const double* D, const double* KT, const double* L, int ldm, int count,
               double* out);

/// True if the AVX2/FMA kernels run on this CPU for r rows.
bool Accelerated(int r);

/// True if this CPU runs the AVX2/FMA kernels (for the sizes of their
/// table), and the AVX-512 Gram product (r, k <= 32, rt <= 4), which the
/// dispatch prefers to the AVX2 one.
bool Avx2Available();
bool Avx512Available();

/// The ISA paths themselves, for the tests that compare them: each returns
/// false (and writes nothing) where it has no kernel for the sizes; call
/// only if the matching *Available() is true.
namespace avx2 {
bool Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G);
}  // namespace avx2
namespace avx512 {
bool Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G);
bool PackStage(int r, int c, int m, int p, const double* A, const double* B, const double* C,
               const double* D, const double* KT, const double* L, int ldm, int count,
               double* out);
}  // namespace avx512

/// The same products on Eigen's baseline kernels alone, whatever the CPU
/// and size (what the dispatch above falls back to; for the tests that
/// compare the two paths).
namespace generic {
void Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G);
void MulFt(int r, int c1, int c2, const double* F1, const double* F2, const double* x, double* y);
void MulF(int r, int c1, int c2, const double* F1, const double* F2, const double* z, double* y);
}  // namespace generic

}  // namespace ilc::design::internal::kernels
