// AVX2/FMA stage products for fixed sizes; compiled with -mavx2 -mfma (see
// design/CMakeLists.txt and riccati_kernels.h for why only this file). No
// Eigen and nothing with external linkage besides the three entry points of
// namespace avx2, which riccati_kernels.cpp calls only after checking the
// CPU. Everything else has internal linkage, so no AVX2 code can be shared
// with (or replace by ODR merging) code compiled for the baseline ISA.
#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define ILC_HAVE_AVX2_KERNELS 1
#endif

namespace ilc::design::internal::kernels::avx2 {
#ifdef ILC_HAVE_AVX2_KERNELS
namespace {

// R accumulated rows: R / 4 AVX registers, then a 2-row and a 1-row tail.
template <int R>
struct Column {
  static constexpr int kV = R / 4, kT2 = (R % 4) / 2, kT1 = R % 2;
  __m256d a[kV > 0 ? kV : 1];
  __m128d b;
  double c;

  __attribute__((always_inline)) void Zero() {
#pragma GCC unroll 16
    for (int i = 0; i < kV; ++i) a[i] = _mm256_setzero_pd();
    b = _mm_setzero_pd();
    c = 0.0;
  }
  // this += x[0 .. R) * s
  __attribute__((always_inline)) void Fma(const double* x, double s) {
    const __m256d s4 = _mm256_set1_pd(s);
#pragma GCC unroll 16
    for (int i = 0; i < kV; ++i) a[i] = _mm256_fmadd_pd(_mm256_loadu_pd(x + 4 * i), s4, a[i]);
    if constexpr (kT2 != 0) b = _mm_fmadd_pd(_mm_loadu_pd(x + 4 * kV), _mm_set1_pd(s), b);
    if constexpr (kT1 != 0) c += x[R - 1] * s;
  }
  __attribute__((always_inline)) void Store(double* y) const {
#pragma GCC unroll 16
    for (int i = 0; i < kV; ++i) _mm256_storeu_pd(y + 4 * i, a[i]);
    if constexpr (kT2 != 0) _mm_storeu_pd(y + 4 * kV, b);
    if constexpr (kT1 != 0) y[R - 1] = c;
  }
  __attribute__((always_inline)) void Add(double* y) const {
#pragma GCC unroll 16
    for (int i = 0; i < kV; ++i) {
      _mm256_storeu_pd(y + 4 * i, _mm256_add_pd(_mm256_loadu_pd(y + 4 * i), a[i]));
    }
    if constexpr (kT2 != 0) _mm_storeu_pd(y + 4 * kV, _mm_add_pd(_mm_loadu_pd(y + 4 * kV), b));
    if constexpr (kT1 != 0) y[R - 1] += c;
  }
};

// y0 = X b0, y1 = X b1 (or +=): X is R x L (leading dimension ldx), b0 and
// b1 have stride bs.
template <int R, int L>
__attribute__((always_inline)) inline void Mul2(const double* X, int ldx, const double* b0,
                                                const double* b1, int bs, double* y0, double* y1,
                                                bool add) {
  Column<R> c0, c1;
  c0.Zero();
  c1.Zero();
  for (int l = 0; l < L; ++l) {
    const double* x = X + l * ldx;
    c0.Fma(x, b0[l * bs]);
    c1.Fma(x, b1[l * bs]);
  }
  if (add) {
    c0.Add(y0);
    c1.Add(y1);
  } else {
    c0.Store(y0);
    c1.Store(y1);
  }
}

template <int R, int L>
__attribute__((always_inline)) inline void Mul1(const double* X, int ldx, const double* b, int bs,
                                                double* y, bool add) {
  Column<R> c0, c1;  // two chains: even and odd l
  c0.Zero();
  c1.Zero();
  int l = 0;
  for (; l + 1 < L; l += 2) {
    c0.Fma(X + l * ldx, b[l * bs]);
    c1.Fma(X + (l + 1) * ldx, b[(l + 1) * bs]);
  }
  if (l < L) c0.Fma(X + l * ldx, b[l * bs]);
  if (add) {
    c0.Add(y);
  } else {
    c0.Store(y);
  }
  c1.Add(y);
}

// G = Ft P Ft^T: work = P Ft^T (N x K), then G = Ft work; the lower
// triangle is mirrored so that G is exactly symmetric.
template <int N, int K>
void GramOf(const double* P, const double* Ft, double* work, double* G, bool accumulate) {
  int j = 0;
  for (; j + 1 < K; j += 2) {
    Mul2<N, N>(P, N, Ft + j, Ft + j + 1, K, work + j * N, work + (j + 1) * N, false);
  }
  if (j < K) Mul1<N, N>(P, N, Ft + j, K, work + j * N, false);
  for (j = 0; j + 1 < K; j += 2) {
    Mul2<K, N>(Ft, K, work + j * N, work + (j + 1) * N, 1, G + j * K, G + (j + 1) * K,
               accumulate);
  }
  if (j < K) Mul1<K, N>(Ft, K, work + j * N, 1, G + j * K, accumulate);
  for (j = 1; j < K; ++j) {
    for (int i = 0; i < j; ++i) G[i + j * K] = G[j + i * K];
  }
}

template <int N, int K>
void MulFtOf(const double* Ft, const double* x, double* y) {
  Mul1<K, N>(Ft, K, x, 1, y, false);
}

// y_i = Ft(:, i) . z, four at a time.
template <int K>
__attribute__((always_inline)) inline double Dot(const double* f, const double* z) {
  constexpr int kV = K / 4;
  __m256d acc = _mm256_setzero_pd();
#pragma GCC unroll 16
  for (int i = 0; i < kV; ++i) {
    acc = _mm256_fmadd_pd(_mm256_loadu_pd(f + 4 * i), _mm256_loadu_pd(z + 4 * i), acc);
  }
  const __m128d h = _mm_add_pd(_mm256_castpd256_pd128(acc), _mm256_extractf128_pd(acc, 1));
  double s = _mm_cvtsd_f64(_mm_add_sd(h, _mm_unpackhi_pd(h, h)));
#pragma GCC unroll 4
  for (int i = 4 * kV; i < K; ++i) s += f[i] * z[i];
  return s;
}

template <int N, int K>
void MulFtTOf(const double* Ft, const double* z, double* y) {
#pragma GCC unroll 4
  for (int i = 0; i < N; ++i) y[i] = Dot<K>(Ft + i * K, z);
}

}  // namespace

// The sizes with kernels: (n, n + 2) for the augmented and plain states
// of two-channel problems (n = 4, 6 of the tests' plant, 20, 22 of the
// benchmark's) and (2, k) for the output weight of two outputs.
#define ILC_KERNEL_SIZES(X) \
  X(4, 6)                   \
  X(6, 8)                   \
  X(20, 22)                 \
  X(22, 24)                 \
  X(2, 6)                   \
  X(2, 8)                   \
  X(2, 22)                  \
  X(2, 24)

bool Gram(int n, int k, const double* P, const double* Ft, double* work, double* G,
          bool accumulate) {
#define ILC_CASE(N, K)                                   \
  if (n == (N) && k == (K)) {                            \
    GramOf<N, K>(P, Ft, work, G, accumulate);            \
    return true;                                         \
  }
  ILC_KERNEL_SIZES(ILC_CASE)
#undef ILC_CASE
  return false;
}

bool MulFt(int n, int k, const double* Ft, const double* x, double* y) {
#define ILC_CASE(N, K)          \
  if (n == (N) && k == (K)) {   \
    MulFtOf<N, K>(Ft, x, y);    \
    return true;                \
  }
  ILC_KERNEL_SIZES(ILC_CASE)
#undef ILC_CASE
  return false;
}

bool MulFtT(int n, int k, const double* Ft, const double* z, double* y) {
#define ILC_CASE(N, K)          \
  if (n == (N) && k == (K)) {   \
    MulFtTOf<N, K>(Ft, z, y);   \
    return true;                \
  }
  ILC_KERNEL_SIZES(ILC_CASE)
#undef ILC_CASE
  return false;
}

bool Supports(int n, int k) {
#define ILC_CASE(N, K) \
  if (n == (N) && k == (K)) return true;
  ILC_KERNEL_SIZES(ILC_CASE)
#undef ILC_CASE
  return false;
}

#else  // built without the flags (another compiler or CPU family): none
bool Gram(int, int, const double*, const double*, double*, double*, bool) { return false; }
bool MulFt(int, int, const double*, const double*, double*) { return false; }
bool MulFtT(int, int, const double*, const double*, double*) { return false; }
bool Supports(int, int) { return false; }
#endif
}  // namespace ilc::design::internal::kernels::avx2
