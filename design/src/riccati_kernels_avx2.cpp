// AVX2/FMA stage products for fixed sizes; compiled with -mavx2 -mfma (see
// design/CMakeLists.txt and riccati_kernels.h for why only this file). No
// Eigen and nothing with external linkage besides the entry points of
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

// y0 = X b0, y1 = X b1 (R x L times two L-vectors, X with leading
// dimension R; columns of X from two blocks: l < L1 from X1, else X2).
template <int R>
__attribute__((always_inline)) inline void Mul2(const double* X1, int L1, const double* X2, int L2,
                                                const double* b0, const double* b1, double* y0,
                                                double* y1) {
  Column<R> c0, c1;
  c0.Zero();
  c1.Zero();
  for (int l = 0; l < L1; ++l) {
    c0.Fma(X1 + l * R, b0[l]);
    c1.Fma(X1 + l * R, b1[l]);
  }
  for (int l = 0; l < L2; ++l) {
    c0.Fma(X2 + l * R, b0[L1 + l]);
    c1.Fma(X2 + l * R, b1[L1 + l]);
  }
  c0.Store(y0);
  c1.Store(y1);
}

// y = [X1 X2] b with two accumulator chains.
template <int R>
__attribute__((always_inline)) inline void Mul1(const double* X1, int L1, const double* X2, int L2,
                                                const double* b, double* y) {
  Column<R> c0, c1;
  c0.Zero();
  c1.Zero();
  int l = 0;
  for (; l + 1 < L1; l += 2) {
    c0.Fma(X1 + l * R, b[l]);
    c1.Fma(X1 + (l + 1) * R, b[l + 1]);
  }
  if (l < L1) c0.Fma(X1 + l * R, b[l]);
  for (l = 0; l < L2; ++l) c1.Fma(X2 + l * R, b[L1 + l]);
  c0.Store(y);
  c1.Add(y);
}

// Four dot products x_i . w of length R, i = 0..3, in one vector.
template <int R>
__attribute__((always_inline)) inline __m256d Dot4(const double* x0, const double* x1,
                                                   const double* x2, const double* x3,
                                                   const double* w) {
  constexpr int kV = R / 4;
  __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
#pragma GCC unroll 16
  for (int i = 0; i < kV; ++i) {
    const __m256d v = _mm256_loadu_pd(w + 4 * i);
    a0 = _mm256_fmadd_pd(_mm256_loadu_pd(x0 + 4 * i), v, a0);
    a1 = _mm256_fmadd_pd(_mm256_loadu_pd(x1 + 4 * i), v, a1);
    a2 = _mm256_fmadd_pd(_mm256_loadu_pd(x2 + 4 * i), v, a2);
    a3 = _mm256_fmadd_pd(_mm256_loadu_pd(x3 + 4 * i), v, a3);
  }
  // [a0 a1 a2 a3] -> [sum a0, sum a1, sum a2, sum a3]
  const __m256d h01 = _mm256_hadd_pd(a0, a1);  // a0_01 a1_01 a0_23 a1_23
  const __m256d h23 = _mm256_hadd_pd(a2, a3);
  const __m256d lo = _mm256_permute2f128_pd(h01, h23, 0x20);
  const __m256d hi = _mm256_permute2f128_pd(h01, h23, 0x31);
  __m256d sum = _mm256_add_pd(lo, hi);
  if constexpr (R % 4 != 0) {
    alignas(32) double tail[4] = {0.0, 0.0, 0.0, 0.0};
#pragma GCC unroll 4
    for (int i = 4 * kV; i < R; ++i) {
      tail[0] += x0[i] * w[i];
      tail[1] += x1[i] * w[i];
      tail[2] += x2[i] * w[i];
      tail[3] += x3[i] * w[i];
    }
    sum = _mm256_add_pd(sum, _mm256_load_pd(tail));
  }
  return sum;
}

// Horizontal sums of four accumulators: [sum a0, sum a1, sum a2, sum a3].
__attribute__((always_inline)) inline __m256d Sum4(__m256d a0, __m256d a1, __m256d a2,
                                                   __m256d a3) {
  const __m256d h01 = _mm256_hadd_pd(a0, a1);
  const __m256d h23 = _mm256_hadd_pd(a2, a3);
  return _mm256_add_pd(_mm256_permute2f128_pd(h01, h23, 0x20),
                       _mm256_permute2f128_pd(h01, h23, 0x31));
}

// Dot4 against two vectors w0, w1 at once (the x loads shared, eight
// independent chains).
template <int R>
__attribute__((always_inline)) inline void Dot4x2(const double* x0, const double* x1,
                                                  const double* x2, const double* x3,
                                                  const double* w0, const double* w1,
                                                  __m256d* y0, __m256d* y1) {
  constexpr int kV = R / 4;
  __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0, b0 = a0, b1 = a0, b2 = a0, b3 = a0;
#pragma GCC unroll 16
  for (int i = 0; i < kV; ++i) {
    const __m256d v = _mm256_loadu_pd(w0 + 4 * i), u = _mm256_loadu_pd(w1 + 4 * i);
    const __m256d f0 = _mm256_loadu_pd(x0 + 4 * i), f1 = _mm256_loadu_pd(x1 + 4 * i);
    const __m256d f2 = _mm256_loadu_pd(x2 + 4 * i), f3 = _mm256_loadu_pd(x3 + 4 * i);
    a0 = _mm256_fmadd_pd(f0, v, a0);
    a1 = _mm256_fmadd_pd(f1, v, a1);
    a2 = _mm256_fmadd_pd(f2, v, a2);
    a3 = _mm256_fmadd_pd(f3, v, a3);
    b0 = _mm256_fmadd_pd(f0, u, b0);
    b1 = _mm256_fmadd_pd(f1, u, b1);
    b2 = _mm256_fmadd_pd(f2, u, b2);
    b3 = _mm256_fmadd_pd(f3, u, b3);
  }
  __m256d s0 = Sum4(a0, a1, a2, a3), s1 = Sum4(b0, b1, b2, b3);
  if constexpr (R % 4 != 0) {
    alignas(32) double t0[4] = {0.0, 0.0, 0.0, 0.0}, t1[4] = {0.0, 0.0, 0.0, 0.0};
#pragma GCC unroll 4
    for (int i = 4 * kV; i < R; ++i) {
      t0[0] += x0[i] * w0[i];
      t0[1] += x1[i] * w0[i];
      t0[2] += x2[i] * w0[i];
      t0[3] += x3[i] * w0[i];
      t1[0] += x0[i] * w1[i];
      t1[1] += x1[i] * w1[i];
      t1[2] += x2[i] * w1[i];
      t1[3] += x3[i] * w1[i];
    }
    s0 = _mm256_add_pd(s0, _mm256_load_pd(t0));
    s1 = _mm256_add_pd(s1, _mm256_load_pd(t1));
  }
  *y0 = s0;
  *y1 = s1;
}

template <int R>
__attribute__((always_inline)) inline double Dot1(const double* x, const double* w) {
  constexpr int kV = R / 4;
  __m256d a = _mm256_setzero_pd();
#pragma GCC unroll 16
  for (int i = 0; i < kV; ++i) {
    a = _mm256_fmadd_pd(_mm256_loadu_pd(x + 4 * i), _mm256_loadu_pd(w + 4 * i), a);
  }
  const __m128d h = _mm_add_pd(_mm256_castpd256_pd128(a), _mm256_extractf128_pd(a, 1));
  double s = _mm_cvtsd_f64(_mm_add_sd(h, _mm_unpackhi_pd(h, h)));
#pragma GCC unroll 4
  for (int i = 4 * kV; i < R; ++i) s += x[i] * w[i];
  return s;
}

// Column j of F = [F1 F2] (R rows).
inline const double* ColumnOf(const double* F1, int c1, const double* F2, int j, int R) {
  return j < c1 ? F1 + j * R : F2 + (j - c1) * R;
}

// y_i = F(:, i) . w for i in [0, k), four at a time.
template <int R>
__attribute__((always_inline)) inline void DotColumns(const double* F1, int c1, const double* F2,
                                                      int i0, int k, const double* w, double* y) {
  int i = i0;
  for (; i + 3 < k; i += 4) {
    _mm256_storeu_pd(y + i, Dot4<R>(ColumnOf(F1, c1, F2, i, R), ColumnOf(F1, c1, F2, i + 1, R),
                                    ColumnOf(F1, c1, F2, i + 2, R),
                                    ColumnOf(F1, c1, F2, i + 3, R), w));
  }
  for (; i < k; ++i) y[i] = Dot1<R>(ColumnOf(F1, c1, F2, i, R), w);
}

// G = F^T P F + T^T Pt T with a few tail rows T (rt x k, rt <= 4, the
// output weight): the tail's products join the dot products of the main
// rows, so that G is formed in one pass.
template <int R>
void GramOf(int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
                const double* Pt, const double* T1, const double* T2, double* work, double* G) {
  const int k = c1 + c2;
  int j = 0;
  for (; j + 1 < k; j += 2) {
    Mul2<R>(P, R, nullptr, 0, ColumnOf(F1, c1, F2, j, R), ColumnOf(F1, c1, F2, j + 1, R),
            work + j * R, work + (j + 1) * R);
  }
  if (j < k) Mul1<R>(P, R, nullptr, 0, ColumnOf(F1, c1, F2, j, R), work + j * R);
  // wt = Pt T (rt x k) and T transposed (k x rt).
  double* wt = work + R * k;
  double Tt[64 * 4];
  for (j = 0; j < k; ++j) {
    const double* t = j < c1 ? T1 + j * rt : T2 + (j - c1) * rt;
    for (int a = 0; a < rt; ++a) {
      double acc = 0.0;
      for (int b = 0; b < rt; ++b) acc += Pt[a + b * rt] * t[b];
      wt[a + j * rt] = acc;
      Tt[j + a * k] = t[a];
    }
  }
  // Columns j, j + 1 together; groups of four rows that end at row k (the
  // first may start above the diagonal: overwritten by the mirror below).
  for (j = 0; j < k; j += 2) {
    const int j1 = j + 1 < k ? j + 1 : j;
    double* g0 = G + j * k;
    double* g1 = G + j1 * k;
    const double* w0 = work + j * R;
    const double* w1 = work + j1 * R;
    int i = k - 4 * ((k - j + 3) / 4);
    if (i < 0) i = 0;
    for (; i + 3 < k; i += 4) {
      __m256d v0, v1;
      Dot4x2<R>(ColumnOf(F1, c1, F2, i, R), ColumnOf(F1, c1, F2, i + 1, R),
                ColumnOf(F1, c1, F2, i + 2, R), ColumnOf(F1, c1, F2, i + 3, R), w0, w1, &v0,
                &v1);
      for (int a = 0; a < rt; ++a) {
        const __m256d t = _mm256_loadu_pd(Tt + i + a * k);
        v0 = _mm256_fmadd_pd(t, _mm256_set1_pd(wt[a + j * rt]), v0);
        v1 = _mm256_fmadd_pd(t, _mm256_set1_pd(wt[a + j1 * rt]), v1);
      }
      _mm256_storeu_pd(g0 + i, v0);
      _mm256_storeu_pd(g1 + i, v1);
    }
    for (; i < k; ++i) {
      const double* f = ColumnOf(F1, c1, F2, i, R);
      double v0 = Dot1<R>(f, w0), v1 = Dot1<R>(f, w1);
      for (int a = 0; a < rt; ++a) {
        v0 += Tt[i + a * k] * wt[a + j * rt];
        v1 += Tt[i + a * k] * wt[a + j1 * rt];
      }
      g0[i] = v0;
      g1[i] = v1;
    }
  }
  for (j = 1; j < k; ++j) {
    for (int i = 0; i < j; ++i) G[i + j * k] = G[j + i * k];
  }
}

template <int R>
struct Rows {
  static constexpr int value = R;
};

// Calls f(Rows<R>{}) for the row counts R with kernels: the plain and
// augmented states of two-channel problems (4, 6 of the tests' plant;
// 16, 18 of the robot comparison's model, 20 with its low-pass bank; 24, 26
// of the robot's constrained model; 20, 22 of the benchmark's), p = 1, 2
// output rows, and the packed closed-loop stage matrices, whose n + p + m
// rows are padded to whole 64-byte lines (8, 24, 32 for n = 4, 20, 24 at
// m = p = 2); false for others.
template <class F>
bool WithRows(int r, F&& f) {
  switch (r) {
    case 1: f(Rows<1>{}); return true;
    case 2: f(Rows<2>{}); return true;
    case 4: f(Rows<4>{}); return true;
    case 6: f(Rows<6>{}); return true;
    case 8: f(Rows<8>{}); return true;
    case 16: f(Rows<16>{}); return true;
    case 18: f(Rows<18>{}); return true;
    case 20: f(Rows<20>{}); return true;
    case 22: f(Rows<22>{}); return true;
    case 24: f(Rows<24>{}); return true;
    case 26: f(Rows<26>{}); return true;
    case 28: f(Rows<28>{}); return true;
    case 32: f(Rows<32>{}); return true;
    default: return false;
  }
}

}  // namespace

bool Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G) {
  if (c1 + c2 > 64 || rt > 4) return false;
  return WithRows(r, [&](auto rows) {
    GramOf<decltype(rows)::value>(c1, c2, P, F1, F2, rt, Pt, T1, T2, work, G);
  });
}

bool MulFt(int r, int c1, int c2, const double* F1, const double* F2, const double* x,
           double* y) {
  return WithRows(r, [&](auto rows) {
    DotColumns<decltype(rows)::value>(F1, c1, F2, 0, c1 + c2, x, y);
  });
}

bool MulF(int r, int c1, int c2, const double* F1, const double* F2, const double* z,
          double* y) {
  return WithRows(r, [&](auto rows) { Mul1<decltype(rows)::value>(F1, c1, F2, c2, z, y); });
}

bool Supports(int r) {
  return WithRows(r, [](auto) {});
}

#else  // built without the flags (another compiler or CPU family): none
bool Gram(int, int, int, const double*, const double*, const double*, int, const double*,
          const double*, const double*, double*, double*) {
  return false;
}
bool MulFt(int, int, int, const double*, const double*, const double*, double*) { return false; }
bool MulF(int, int, int, const double*, const double*, const double*, double*) { return false; }
bool Supports(int) { return false; }
#endif
}  // namespace ilc::design::internal::kernels::avx2
