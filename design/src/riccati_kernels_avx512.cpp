// AVX-512 kernels of the Riccati recursion (riccati_kernels.h): the Gram
// product and the packed stage blocks (PackStage); compiled with
// -mavx512f -mfma (see design/CMakeLists.txt). Like
// riccati_kernels_avx2.cpp: no Eigen, nothing with external linkage besides
// the entry points of namespace avx512, which riccati_kernels.cpp calls
// only after checking the CPU.
//
// Unlike the AVX2 file's fixed row counts, one kernel serves every size up
// to 32 rows and 32 columns: each column is ceil(rows / 8) registers of 8
// doubles, read from copies padded with zeros to whole, aligned registers
// and stored under a mask (nothing is read or written past an array;
// masked loads do not touch the lanes they leave out). The product is formed as
// two matrix products in the form c += x * b (a column of registers times
// a broadcast scalar), which has no horizontal sums:
//   V  = P F          (r x k, by columns of F, vectors along r),
//   G  = [F; T]^T [V; Pt T]   (k x k, vectors along k, lower triangle by
//        column groups, then mirrored: G is exactly symmetric),
// with P and [F; T]^T copied once into padded stack buffers. Multiply-adds per
// stage at r = 20, k = 22, rt = 2: 1320 + 1012 of 8 lanes, against 8800 +
// 5060 scalar ones; the AVX2 kernels need 2200 + 1265 of 4 lanes with the
// dot products' horizontal sums.
#if defined(__AVX512F__) && defined(__FMA__)
#include <immintrin.h>

#include <cstdint>
#define ILC_HAVE_AVX512_KERNELS 1
#endif

namespace ilc::design::internal::kernels::avx512 {
#ifdef ILC_HAVE_AVX512_KERNELS
namespace {

constexpr int kMaxRows = 32;  // r and k
constexpr int kMaxTail = 4;   // rt

// Lanes [lo, hi) of a register (0 <= lo <= hi <= 8).
inline __mmask8 Lanes(int lo, int hi) {
  return static_cast<__mmask8>(((1u << hi) - 1u) & ~((1u << lo) - 1u));
}

// Lanes of the last of the registers that hold `rows` entries.
inline __mmask8 TailMask(int rows) { return Lanes(0, rows - 8 * ((rows - 1) / 8)); }

// Y(NV registers of rows, columns 0 .. J) = X(same rows, 0 .. L) * B,
// with column c of B at b[c] (entry l at b[c][l * bs]); X column-major with a
// leading dimension ldx that is a multiple of 8 and 64-byte aligned
// columns (every load one aligned line: a 64-byte load off a line boundary
// costs two), Y with leading dimension ldy, the last register of each of
// its columns stored under the mask `tail`.
template <int NV, int J>
__attribute__((always_inline)) inline void MulBlock(const double* X, int ldx, int L,
                                                    const double* const* b, int bs,
                                                    __mmask8 tail, double* Y, int ldy) {
  __m512d acc[J][NV];
#pragma GCC unroll 8
  for (int c = 0; c < J; ++c) {
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) acc[c][v] = _mm512_setzero_pd();
  }
  for (int l = 0; l < L; ++l) {
    const double* x = X + l * ldx;
    __m512d xv[NV];
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) xv[v] = _mm512_load_pd(x + 8 * v);
#pragma GCC unroll 8
    for (int c = 0; c < J; ++c) {
      const __m512d s = _mm512_set1_pd(b[c][l * bs]);
#pragma GCC unroll 4
      for (int v = 0; v < NV; ++v) acc[c][v] = _mm512_fmadd_pd(xv[v], s, acc[c][v]);
    }
  }
#pragma GCC unroll 8
  for (int c = 0; c < J; ++c) {
    double* y = Y + c * ldy;
#pragma GCC unroll 4
    for (int v = 0; v + 1 < NV; ++v) _mm512_storeu_pd(y + 8 * v, acc[c][v]);
    _mm512_mask_storeu_pd(y + 8 * (NV - 1), tail, acc[c][NV - 1]);
  }
}

// MulBlock for a run-time register count nv in 1 .. 4 and J in 1 .. 4.
template <int J>
inline void MulBlockJ(int nv, const double* X, int ldx, int L, const double* const* b, int bs,
                      __mmask8 tail, double* Y, int ldy) {
  switch (nv) {
    case 1: MulBlock<1, J>(X, ldx, L, b, bs, tail, Y, ldy); break;
    case 2: MulBlock<2, J>(X, ldx, L, b, bs, tail, Y, ldy); break;
    case 3: MulBlock<3, J>(X, ldx, L, b, bs, tail, Y, ldy); break;
    default: MulBlock<4, J>(X, ldx, L, b, bs, tail, Y, ldy); break;
  }
}

inline void Mul(int nv, int J, const double* X, int ldx, int L, const double* const* b, int bs,
                __mmask8 tail, double* Y, int ldy) {
  switch (J) {
    case 1: MulBlockJ<1>(nv, X, ldx, L, b, bs, tail, Y, ldy); break;
    case 2: MulBlockJ<2>(nv, X, ldx, L, b, bs, tail, Y, ldy); break;
    case 3: MulBlockJ<3>(nv, X, ldx, L, b, bs, tail, Y, ldy); break;
    default: MulBlockJ<4>(nv, X, ldx, L, b, bs, tail, Y, ldy); break;
  }
}

// Transposes the 8 x 8 block held as eight registers (one column each):
// on return register l holds row l. Three rounds of two-way interleaves
// (within 128-bit lanes, then 256- and 512-bit halves), 24 shuffles.
inline void Transpose8x8(__m512d* v) {
  // The masked forms with all lanes set: the unmasked intrinsics pass
  // _mm512_undefined_pd(), which GCC 12 reports as maybe uninitialized.
  constexpr __mmask8 kAll = 0xFF;
  const auto lo = [](__m512d a, __m512d b) { return _mm512_mask_unpacklo_pd(a, kAll, a, b); };
  const auto hi = [](__m512d a, __m512d b) { return _mm512_mask_unpackhi_pd(a, kAll, a, b); };
  const auto even = [](__m512d a, __m512d b) { return _mm512_mask_shuffle_f64x2(a, kAll, a, b, 0x88); };
  const auto odd = [](__m512d a, __m512d b) { return _mm512_mask_shuffle_f64x2(a, kAll, a, b, 0xDD); };
  const __m512d t0 = lo(v[0], v[1]), t1 = hi(v[0], v[1]), t2 = lo(v[2], v[3]), t3 = hi(v[2], v[3]);
  const __m512d t4 = lo(v[4], v[5]), t5 = hi(v[4], v[5]), t6 = lo(v[6], v[7]), t7 = hi(v[6], v[7]);
  const __m512d u0 = even(t0, t2), u1 = even(t1, t3), u2 = odd(t0, t2), u3 = odd(t1, t3);
  const __m512d u4 = even(t4, t6), u5 = even(t5, t7), u6 = odd(t4, t6), u7 = odd(t5, t7);
  v[0] = even(u0, u4);
  v[4] = odd(u0, u4);
  v[1] = even(u1, u5);
  v[5] = odd(u1, u5);
  v[2] = even(u2, u6);
  v[6] = odd(u2, u6);
  v[3] = even(u3, u7);
  v[7] = odd(u3, u7);
}

// The column [x; y; 0] (x: r entries, y: p entries, zeros up to 8 nv rows)
// in nv registers, read with masked and expanding loads (nothing read
// past either array).
inline void StackColumn(int nv, int r, int p, const double* x, const double* y, __m512d* column) {
  for (int v = 0; v < nv; ++v) {
    const int lo = 8 * v;
    __m512d reg = _mm512_setzero_pd();
    if (lo < r) reg = _mm512_maskz_loadu_pd(Lanes(0, r - lo < 8 ? r - lo : 8), x + lo);
    const int first = r > lo ? r : lo, last = r + p < lo + 8 ? r + p : lo + 8;
    if (first < last) {
      reg = _mm512_mask_expandloadu_pd(reg, Lanes(first - lo, last - lo), y + (first - r));
    }
    column[v] = reg;
  }
}

constexpr int kMaxInputs = 8;  // m of PackStage

// PackStage's columns for NV registers per column (ldm = 8 NV), so that a
// column stays in registers (with a run-time count the compiler keeps it
// on the stack and copies it out with memcpy).
template <int NV>
void PackColumns(int r, int c, int m, int p, const double* A, const double* B, const double* C,
                 const double* D, const double* KT, double* out) {
  constexpr int ldm = 8 * NV;
  // The input columns [B; D; I] (the block's last m columns).
  __m512d bdi[kMaxInputs][NV];
  const __m512d one = _mm512_set1_pd(1.0);
  for (int i = 0; i < m; ++i) {
    StackColumn(NV, r, p, B + i * r, D + i * p, bdi[i]);
    const int row = r + p + i;
    bdi[i][row / 8] = _mm512_mask_mov_pd(bdi[i][row / 8], Lanes(row % 8, row % 8 + 1), one);
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) _mm512_store_pd(out + (c + i) * ldm + 8 * v, bdi[i][v]);
  }
  // Column j of the state columns: [A; C; 0](:, j) + sum_i K(i, j) [B; D; I](:, i).
  for (int j = 0; j < c; ++j) {
    __m512d column[NV];
    StackColumn(NV, r, p, A + j * r, C + j * p, column);
    if (KT != nullptr) {
      for (int i = 0; i < m; ++i) {
        const __m512d k = _mm512_set1_pd(KT[j + i * c]);
#pragma GCC unroll 4
        for (int v = 0; v < NV; ++v) column[v] = _mm512_fmadd_pd(bdi[i][v], k, column[v]);
      }
    }
#pragma GCC unroll 4
    for (int v = 0; v < NV; ++v) _mm512_store_pd(out + j * ldm + 8 * v, column[v]);
  }
}

}  // namespace

bool PackStage(int r, int c, int m, int p, const double* A, const double* B, const double* C,
               const double* D, const double* KT, const double* L, int ldm, int count,
               double* out) {
  if (ldm % 8 != 0 || ldm > kMaxRows || r < 1 || c < 1 || m < 1 || m > kMaxInputs || p < 0 ||
      r + p + m > ldm || count % 8 != 0 || ldm * (c + m) + m * m > count ||
      (reinterpret_cast<std::uintptr_t>(out) & 63u) != 0) {
    return false;
  }
  switch (ldm / 8) {
    case 1: PackColumns<1>(r, c, m, p, A, B, C, D, KT, out); break;
    case 2: PackColumns<2>(r, c, m, p, A, B, C, D, KT, out); break;
    case 3: PackColumns<3>(r, c, m, p, A, B, C, D, KT, out); break;
    default: PackColumns<4>(r, c, m, p, A, B, C, D, KT, out); break;
  }
  // L (or the identity) and the zeros after it.
  const __m512d one = _mm512_set1_pd(1.0);
  const int tail = ldm * (c + m), mm = m * m;
  for (int q = 0; 8 * q < count - tail; ++q) {
    const int lo = 8 * q;
    __m512d reg = _mm512_setzero_pd();
    if (lo < mm) {
      const __mmask8 lanes = Lanes(0, mm - lo < 8 ? mm - lo : 8);
      if (L != nullptr) {
        reg = _mm512_maskz_loadu_pd(lanes, L + lo);
      } else {
        // The identity's ones at the entries i (m + 1) of lanes lo .. lo + 7.
        __mmask8 diagonal = 0;
        for (int l = 0; l < 8 && lo + l < mm; ++l) {
          if ((lo + l) % (m + 1) == 0) diagonal = static_cast<__mmask8>(diagonal | (1u << l));
        }
        reg = _mm512_maskz_mov_pd(diagonal, one);
      }
    }
    _mm512_store_pd(out + tail + lo, reg);
  }
  return true;
}

bool Gram(int r, int c1, int c2, const double* P, const double* F1, const double* F2, int rt,
          const double* Pt, const double* T1, const double* T2, double* work, double* G) {
  const int k = c1 + c2;
  if (r < 1 || r > kMaxRows || k < 1 || k > kMaxRows || rt < 0 || rt > kMaxTail) return false;
  const int rr = r + rt;  // rows of [F; T] and of [V; Pt T]
  const double* columns[kMaxRows];
  for (int j = 0; j < k; ++j) columns[j] = j < c1 ? F1 + j * r : F2 + (j - c1) * r;
  // P with its columns padded to whole registers (zeros below row r).
  const int nv = (r + 7) / 8, ldp = 8 * nv;
  const __mmask8 tail = TailMask(r);
  alignas(64) double pp[kMaxRows * kMaxRows];
  for (int l = 0; l < r; ++l) {
    for (int v = 0; v + 1 < nv; ++v) _mm512_store_pd(pp + l * ldp + 8 * v, _mm512_loadu_pd(P + l * r + 8 * v));
    _mm512_store_pd(pp + l * ldp + 8 * (nv - 1), _mm512_maskz_loadu_pd(tail, P + l * r + 8 * (nv - 1)));
  }
  // [F; T]^T (k x rr), its columns padded to whole registers: the one pass
  // over the model's memory (an LTV model streams from memory).
  const int nvk = (k + 7) / 8, ldt = 8 * nvk;
  alignas(64) double ft[kMaxRows * (kMaxRows + kMaxTail)];
  // F^T by 8 x 8 blocks transposed in registers (masked loads of up to
  // eight columns' rows l0 .. l0 + 7, zeros past k), T^T entry by entry.
  for (int j0 = 0; j0 < k; j0 += 8) {
    const int cols = k - j0 < 8 ? k - j0 : 8;
    for (int l0 = 0; l0 < r; l0 += 8) {
      const int rows = r - l0 < 8 ? r - l0 : 8;
      const __mmask8 lanes = Lanes(0, rows);
      __m512d block[8];
      for (int c = 0; c < 8; ++c) {
        block[c] = c < cols ? _mm512_maskz_loadu_pd(lanes, columns[j0 + c] + l0) : _mm512_setzero_pd();
      }
      Transpose8x8(block);
      for (int l = 0; l < rows; ++l) _mm512_store_pd(ft + (l0 + l) * ldt + j0, block[l]);
    }
  }
  for (int a = 0; a < rt; ++a) {
    _mm512_store_pd(ft + (r + a) * ldt + 8 * (nvk - 1), _mm512_setzero_pd());
  }
  for (int j = 0; j < k; ++j) {
    const double* t = j < c1 ? T1 + j * rt : T2 + (j - c1) * rt;
    for (int a = 0; a < rt; ++a) ft[j + (r + a) * ldt] = t[a];
  }
  // V = P F into work ((r + rt) x k, leading dimension rr), four columns at
  // a time (F's entries read from the transposed copy, in the cache by then).
  for (int j = 0; j < k; j += 4) {
    const double* fcols[4] = {ft + j, ft + j + 1, ft + j + 2, ft + j + 3};
    Mul(nv, k - j < 4 ? k - j : 4, pp, ldp, r, fcols, ldt, tail, work + j * rr, rr);
  }
  // Its last rt rows: Pt T.
  for (int j = 0; j < k; ++j) {
    const double* t = j < c1 ? T1 + j * rt : T2 + (j - c1) * rt;
    for (int a = 0; a < rt; ++a) {
      double acc = 0.0;
      for (int c = 0; c < rt; ++c) acc += Pt[a + c * rt] * t[c];
      work[r + a + j * rr] = acc;
    }
  }
  // G's lower triangle: columns j .. j + 3 (within one group of 8 rows)
  // from row 8 floor(j / 8); what lands above the diagonal is overwritten
  // by the mirror below.
  const __mmask8 ktail = TailMask(k);
  const double* vcols[4];
  for (int j = 0; j < k; j += 4) {
    const int J = k - j < 4 ? k - j : 4;
    for (int c = 0; c < J; ++c) vcols[c] = work + (j + c) * rr;
    const int v0 = j / 8;
    Mul(nvk - v0, J, ft + 8 * v0, ldt, rr, vcols, 1, ktail, G + j * k + 8 * v0, k);
  }
  for (int j = 1; j < k; ++j) {
    for (int i = 0; i < j; ++i) G[i + j * k] = G[j + i * k];
  }
  return true;
}

#else  // built without the flags (another compiler or CPU family): none
bool Gram(int, int, int, const double*, const double*, const double*, int, const double*,
          const double*, const double*, double*, double*) {
  return false;
}
bool PackStage(int, int, int, int, const double*, const double*, const double*, const double*,
               const double*, const double*, int, int, double*) {
  return false;
}
#endif
}  // namespace ilc::design::internal::kernels::avx512
