#pragma once
// Private to ilc::design: the norm-optimal problem as a stage-wise LQ
// problem with contiguous stage storage, and its Riccati factorisation.
// Shared by the Riccati backend (LTV models, time-varying weights) and the
// interior-point backend, which adds barrier terms to the stage weights
// every iteration and calls Factor once per iteration.
//
// Stage t = 0 .. T-1 is model time k = d + t, with input v_t = du_{k-d}
// (m entries) while HasInput(k). Dynamics x_{t+1} = A_t x_t + B_t v_t,
// x_0 = 0, output change dy_k = C_t x_t + D_k v_t.
//
// Augmented (rate bounds): the state x_t = [dx_k; w_t] carries the previous
// input change w_t = v_{t-1} and the stage's variable is the rate
// delta_t = v_t - w_t, so that a rate bound is a bound on delta_t alone (as
// a bound on v_t - w_t its barrier weight, up to 1e12 times the rest, would
// cancel in the Riccati recursion's w block). Then, at stages with an input,
//   A_t = [A_k B_k; 0 I], B_t = [B_k; I], C_t = [C_k D_k],
// the weights on v = w + delta are carried into the w block, and at the
// stages without one A_t = [A_k 0; 0 0], C_t = [C_k 0].
//
// The LQ problem solved by Factor + Solve is
//   min sum_t 1/2 [x;v]^T [Qxx S^T; S Ruu] [x;v] + q_t^T x + r_t^T v
// (v the stage's variable), with, at stage t, Qy~ = Qy_k + diag(wy) (p x p),
//   Qxx = C^T Qy~ C + (SR on the w block) + Xextra,
//   S = D^T Qy~ C + (SR on the w columns) + Sextra,
//   Ruu = D^T Qy~ D + SR + Rextra,
// where the extras are the barrier terms the caller adds through a
// callback. Storage per stage, in one array: K_t^T (nx x m), the Cholesky
// factor of Ruu + B^T P B (m x m) and a trial's feed-forward input (m).
// The model is read where the LiftedSystem keeps it ([A B] and [C D] per
// sample, one array each, nothing copied); only the augmented model is
// stored, as [A_t B_t] (nx x k, k = nx + m) and [C_t D_t] (p x k) per
// stage (per slot if LTI). Nothing is allocated in Factor or Solve.
// Each stage of Factor forms the Gram matrix
//   G = [A B]^T P [A B] + [C D]^T Qy~ [C D]   (k x k)
// with the dense kernels of riccati_kernels.h (AVX2/FMA where the CPU has
// it), adds the weights and extras to its blocks and takes the Schur
// complement of its m x m input block: P_t = Gxx - S^T Ruu^{-1} S. The
// backward sweeps multiply by [A B]^T (A^T p and B^T p in one product),
// the forward sweep by [A B]; an LTV sweep prefetches the next stages'
// models. The small products (m, p wide) are fixed-size Eigen for the
// sizes dispatched by the callers (NX, NU, NY) and dynamic otherwise.
//
// Packed (Build with pack; the unconstrained time-varying law, whose
// factorisation serves every trial, once the blocks take at least
// NormOptimalOptions::riccati_pack_min_bytes): Factor stores, instead of the gains,
// one contiguous block per stage with the closed-loop matrix
//   M_t = [A + B K, B; C + D K, D; K, I]   ((n + p + m) x (n + m))
// and L_t, in time order (see Pack). A trial (SolvePacked) then reads
// nothing but these blocks: one product with M_t^T per stage backward and
// one with M_t forward, both sweeps on the same bytes, and the end of one
// sweep is the start of the next (what the caches still hold). At
// N = 1e4, n = 20, m = p = 2: 4288 bytes per stage (the columns padded to
// whole 64-byte lines, see Pack), 86 MB per trial for the two sweeps,
// about the 81 MB that the unpacked sweeps read (A, B, K twice, C, D and
// L once: 8064 bytes per stage, from three arrays), but as one stream per
// sweep and with one kernel call per stage on the sweep's critical path;
// the bound is the machine's read bandwidth (benchmarks/README.md). The
// blocks cost the setup their first write (43 MB at N = 1e4, see
// StageBuffer).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "norm_optimal_internal.h"
#include "riccati_kernels.h"
#include "stage_buffer.h"

namespace ilc::design::internal {

template <int NX, int NU, int NY>
class LqRiccati {
 public:
  static constexpr int NK = (NX == Eigen::Dynamic || NU == Eigen::Dynamic) ? Eigen::Dynamic : NX + NU;
  using MatXX = Eigen::Matrix<double, NX, NX>;
  using MatXU = Eigen::Matrix<double, NX, NU>;
  using MatUX = Eigen::Matrix<double, NU, NX>;
  using MatUU = Eigen::Matrix<double, NU, NU>;
  using MatYX = Eigen::Matrix<double, NY, NX>;
  using MatYU = Eigen::Matrix<double, NY, NU>;
  using MatYY = Eigen::Matrix<double, NY, NY>;
  using MatKK = Eigen::Matrix<double, NK, NK>;
  using MatKX = Eigen::Matrix<double, NK, NX>;
  using MatKY = Eigen::Matrix<double, NK, NY>;
  using MatXK = Eigen::Matrix<double, NX, NK>;
  using VecX = Eigen::Matrix<double, NX, 1>;
  using VecU = Eigen::Matrix<double, NU, 1>;
  using VecY = Eigen::Matrix<double, NY, 1>;
  using VecK = Eigen::Matrix<double, NK, 1>;

  /// Copies the weights of `pr` (and the augmented model) into contiguous
  /// stage storage; the plain model is read from pr.system, which must
  /// outlive this object.
  /// augment: add the state w_t = v_{t-1} (m entries).
  /// pack (plain state only): Factor stores the closed-loop stage matrices
  /// for SolvePacked instead of the gains (see Pack).
  void Build(const NormOptimalProblem& pr, bool augment, bool pack = false) {
    pr_ = &pr;
    n = pr.n;
    m = pr.m;
    p = pr.p;
    nw = augment ? m : 0;
    nx = n + nw;
    nk = nx + m;
    T = pr.N - pr.d;
    const LiftedSystem& sys = pr.system;
    lti = sys.IsTimeInvariant();
    sys_ = &sys;
    // Augmented: one slot for the stages with an input and one for those
    // without (LTI), or one per stage (LTV).
    const Eigen::Index model_slots = nw == 0 ? 0 : lti ? 2 : T;
    F_.resize(static_cast<std::size_t>(model_slots * nx * nk));
    CD_.resize(static_cast<std::size_t>(model_slots * p * nk));
    for (Eigen::Index s = 0; s < model_slots; ++s) {
      const Eigen::Index k = lti ? pr.d : pr.d + s;
      const bool input = lti ? s == 0 : pr.HasInput(k);
      // F = [A_t B_t] with A_t = [A B; 0 I] (input) or [A 0; 0 0], B_t = [B; I];
      // CD = [C_t D_t] with C_t = [C D] (input) or [C 0].
      Eigen::Map<Eigen::MatrixXd> F(F_.data() + s * nx * nk, nx, nk);
      Eigen::Map<Eigen::MatrixXd> CD(CD_.data() + s * p * nk, p, nk);
      F.setZero();
      CD.setZero();
      F.topLeftCorner(n, n) = sys.A(k);
      F.block(0, nx, n, m) = sys.B(k);
      F.block(n, nx, m, m).setIdentity();
      CD.leftCols(n) = sys.C(k);
      CD.rightCols(m) = sys.D(k);
      if (input) {
        F.block(0, n, n, m) = sys.B(k);
        F.block(n, n, m, m).setIdentity();
        CD.block(0, n, p, m) = sys.D(k);
      }
    }
    q_const = pr.Q.IsConstant();
    sr_const = pr.SR.IsConstant();
    r_const = pr.R.IsConstant();
    Qy_.assign(static_cast<std::size_t>((q_const ? 1 : T) * p * p), 0.0);
    SR_.assign(static_cast<std::size_t>((sr_const ? 1 : T) * m * m), 0.0);
    R_.assign(static_cast<std::size_t>((r_const ? 1 : T) * m * m), 0.0);
    for (Eigen::Index t = 0; t < (q_const ? 1 : T); ++t) {
      const Eigen::Index k = pr.d + t;
      if (q_const || pr.HasOutput(k)) {
        Eigen::Map<Eigen::MatrixXd>(Qy_.data() + t * p * p, p, p) = pr.Q.At(k);
      }
    }
    for (Eigen::Index t = 0; t < (sr_const ? 1 : T); ++t) {
      if (!pr.SR.IsZero() && (sr_const || pr.HasInput(pr.d + t))) {
        Eigen::Map<Eigen::MatrixXd>(SR_.data() + t * m * m, m, m) = pr.SR.At(t);
      }
    }
    for (Eigen::Index t = 0; t < (r_const ? 1 : T); ++t) {
      if (!pr.R.IsZero() && (r_const || pr.HasInput(pr.d + t))) {
        Eigen::Map<Eigen::MatrixXd>(R_.data() + t * m * m, m, m) = pr.R.At(t);
      }
    }
    sr_zero = pr.SR.IsZero();
    r_zero = pr.R.IsZero();
    packed = pack && !augment;
    const Eigen::Index gain_slots = packed ? 1 : T;
    gain_stride = m * nx + m * m + m;
    gains_.resize(static_cast<std::size_t>(gain_slots * gain_stride));
    nr = nx + p + m;
    ldm = (nr + 7) / 8 * 8;
    stride = (ldm * nk + m * m + 7) / 8 * 8;
    if (packed) {
      M_.Allocate(static_cast<std::size_t>(T * stride));
      pack_.setZero(stride);
    } else {
      M_.Release();
    }
    kff_.resize(static_cast<std::size_t>(packed ? T * m : 0));
    P_.setZero(nx, nx);
    G_.setZero(nk, nk);
    work_.setZero((nx + p) * nk);
    qd_.setZero(nx);
    S_.setZero(m, nx);
    Qt_.setZero(p, p);
    wy_.setZero(p);
    r_.setZero(m);
    v_.setZero(m);
    Mt_.setZero(nx, m);
    Ruu_.setZero(m, m);
    llt_.compute(MatUU::Identity(m, m));  // sizes the factor once
    pv_.setZero(nx);
    pn_.setZero(nx);
    rb_.setZero(m);
    y_.setZero(nk);
    z_.setZero(nk);
    xn_.setZero(nx);
    xb_.setZero(ldm);
    yb_.setZero(ldm);
  }

  bool HasInput(Eigen::Index t) const { return pr_->HasInput(pr_->d + t); }
  bool HasOutput(Eigen::Index t) const { return pr_->HasOutput(pr_->d + t); }

  Eigen::Index Slot(Eigen::Index t) const { return lti ? (HasInput(t) ? 0 : 1) : t; }
  /// The stage's [A_t B_t] as two column blocks (nx x nx, nx x m).
  const double* F1(Eigen::Index t) const {
    return nw == 0 ? sys_->A(pr_->d + t).data() : F_.data() + Slot(t) * nx * nk;
  }
  const double* F2(Eigen::Index t) const {
    return nw == 0 ? sys_->B(pr_->d + t).data() : F_.data() + Slot(t) * nx * nk + nx * nx;
  }
  /// The stage's [C_t D_t] as two column blocks (p x nx, p x m).
  const double* CD1(Eigen::Index t) const {
    return nw == 0 ? sys_->C(pr_->d + t).data() : CD_.data() + Slot(t) * p * nk;
  }
  const double* CD2(Eigen::Index t) const {
    return nw == 0 ? sys_->D(pr_->d + t).data() : CD_.data() + Slot(t) * p * nk + p * nx;
  }
  Eigen::Map<const MatYX> C(Eigen::Index t) const { return Eigen::Map<const MatYX>(CD1(t), p, nx); }
  Eigen::Map<const MatYU> D(Eigen::Index t) const { return Eigen::Map<const MatYU>(CD2(t), p, m); }
  /// Asks the memory system for what a sweep reads at stage t: the model
  /// [A B] always, [C D] with `output`, the gains K_t^T and L_t with
  /// `gains`. The sweeps run backward as well as forward over several
  /// arrays, which the hardware prefetchers follow poorly: without this
  /// the sweeps wait on memory at every stage.
  void Prefetch(Eigen::Index t, bool output = false, bool gains = false) const {
    if (t < 0 || t >= T) return;
    if (!lti) {
      Touch(F1(t), nx * nx);
      Touch(F2(t), nx * m);
      if (output) {
        Touch(CD1(t), p * nx);
        Touch(CD2(t), p * m);
      }
    }
    if (gains && !packed) Touch(gains_.data() + t * gain_stride, gain_stride);
  }
  static void Touch(const double* x, Eigen::Index count) {
    const char* a = reinterpret_cast<const char*>(x);
    for (Eigen::Index i = 0; i < count * 8; i += 64) PrefetchLine(a + i);
    PrefetchLine(a + count * 8 - 1);
  }
  /// One software prefetch of the line holding `a` into all cache levels.
  /// On x86-64 as an instruction the compiler must keep: GCC 12 drops a
  /// loop of __builtin_prefetch calls inlined here (it counts them as
  /// without effect), which left the sweeps without any prefetch.
  static void PrefetchLine(const char* a) {
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
    asm volatile("prefetcht0 %0" : : "m"(*a));
#else
    __builtin_prefetch(a);
#endif
  }
  /// Qy at stage t (zero where the output is not weighted).
  Eigen::Map<const MatYY> Qy(Eigen::Index t) const {
    return Eigen::Map<const MatYY>(Qy_.data() + (q_const ? 0 : t) * p * p, p, p);
  }
  Eigen::Map<const MatUU> SR(Eigen::Index t) const {
    return Eigen::Map<const MatUU>(SR_.data() + (sr_const ? 0 : t) * m * m, m, m);
  }
  Eigen::Map<const MatUU> R(Eigen::Index t) const {
    return Eigen::Map<const MatUU>(R_.data() + (r_const ? 0 : t) * m * m, m, m);
  }
  /// K_t^T (nx x m): v_t = kff_t + K_t x_t.
  /// (Packed: one slot, the stage being factored.)
  Eigen::Map<MatXU> KT(Eigen::Index t) {
    return Eigen::Map<MatXU>(gains_.data() + (packed ? 0 : t) * gain_stride, nx, m);
  }
  Eigen::Map<MatUU> L(Eigen::Index t) {
    return Eigen::Map<MatUU>(gains_.data() + (packed ? 0 : t) * gain_stride + m * nx, m, m);
  }
  /// Unpacked: the feed-forward input kff_t (m) of the current trial.
  double* Kff(Eigen::Index t) { return gains_.data() + t * gain_stride + m * nx + m * m; }
  /// Packed: stage t's closed-loop matrix M_t (nr x nk, leading dimension
  /// ldm) followed by L_t.
  const double* Stage(Eigen::Index t) const { return M_.data() + t * stride; }

  /// Backward Riccati sweep. `extra(t, wy, qd, S, Ruu)` may add barrier
  /// terms (all zero on entry): wy (VecY) to Qy's diagonal, qd (VecX) to
  /// Qxx's diagonal, S (MatUX) and Ruu (MatUU, symmetric) to the stage's
  /// blocks. Returns -1, or the first
  /// stage (from the end) whose Ruu + B^T P B is not positive definite
  /// (pivots against the largest diagonal entry, or with per_pivot_test
  /// only positive and finite).
  template <class Extra>
  Eigen::Index Factor(Extra&& extra, bool per_pivot_test = false) {
    P_.setZero();
    VecY& wy = wy_;
    const int inx = static_cast<int>(nx), im = static_cast<int>(m), ip = static_cast<int>(p);
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      Prefetch(t - 3, /*output=*/true);  // three stages (about 4 us) ahead
      const bool input = HasInput(t);
      const bool output = HasOutput(t);
      // The extras first (they add to Qy~), then
      // G = [A B]^T P [A B] + [C D]^T Qy~ [C D] and the extras' blocks.
      wy.setZero();
      qd_.setZero();
      S_.setZero();
      Ruu_.setZero();
      extra(t, wy, qd_, S_, Ruu_);
      const bool weighted = output || wy.any();
      if (weighted) {
        if (output) {
          Qt_ = Qy(t);
        } else {
          Qt_.setZero();
        }
        Qt_.diagonal() += wy;
      }
      kernels::Gram(inx, inx, im, P_.data(), F1(t), F2(t), weighted ? ip : 0, Qt_.data(), CD1(t),
                    CD2(t), work_.data(), G_.data());
      auto Qxx = G_.template block<NX, NX>(0, 0, nx, nx);
      auto S = G_.template block<NU, NX>(nx, 0, m, nx);
      auto Ruu = G_.template block<NU, NU>(nx, nx, m, m);
      Qxx.diagonal() += qd_;
      S += S_;
      G_.template block<NX, NU>(0, nx, nx, m) += S_.transpose();
      Ruu += Ruu_;
      if (input && nw > 0 && !sr_zero) {  // SR on v = w + delta
        Qxx.template bottomRightCorner<NU, NU>(m, m) += SR(t);
        S.template rightCols<NU>(m) += SR(t);
        G_.template block<NU, NU>(n, nx, m, m) += SR(t).transpose();
      }
      if (!input) {
        P_ = Qxx;
        if (packed) Pack(t, false);
        continue;
      }
      Ruu_ = Ruu;
      if (!sr_zero) Ruu_ += SR(t);
      llt_.compute(Ruu_);
      if (per_pivot_test) {
        // Barrier terms 1e12 times the rest of the stage weight cancel in
        // the recursion, and rounding can make Ruu + B^T P B indefinite:
        // a primal regularisation of 1e-12 times its diagonal, growing
        // 100-fold, restores it (the Newton step changes slightly; the
        // interior-point method's residuals stay exact).
        double reg = 1e-12 * Ruu_.diagonal().cwiseAbs().maxCoeff();
        for (int attempt = 0; attempt < 6; ++attempt) {
          if (llt_.info() == Eigen::Success && llt_.matrixLLT().diagonal().allFinite() &&
              llt_.matrixLLT().diagonal().minCoeff() > 0.0) {
            break;
          }
          Ruu_.diagonal().array() += reg;
          reg *= 100.0;
          llt_.compute(Ruu_);
        }
      }
      if (llt_.info() != Eigen::Success) return t;
      // Pivot test: against the largest diagonal entry (singular inputs);
      // with barrier terms only positive and finite.
      const auto& Lf = llt_.matrixLLT();
      const auto pivots = Lf.diagonal();
      if (per_pivot_test) {
        if (!(pivots.minCoeff() > 0.0) || !pivots.allFinite()) return t;
      } else {
        const double scale = Ruu_.diagonal().cwiseAbs().maxCoeff();
        if (!(scale > 0.0) || !(pivots.minCoeff() * pivots.minCoeff() > 1e-14 * scale)) return t;
      }
      // With St = S^T (G's upper right block, contiguous columns):
      // Mt = St L^{-T}, P = Qxx - Mt Mt^T, K^T = -Mt L^{-1}, by columns
      // (m small); P is exactly symmetric (the same products per entry).
      const auto St = G_.template block<NX, NU>(0, nx, nx, m);
      for (Eigen::Index i = 0; i < m; ++i) {
        Mt_.col(i) = St.col(i);
        for (Eigen::Index j = 0; j < i; ++j) Mt_.col(i) -= Lf(i, j) * Mt_.col(j);
        Mt_.col(i) /= Lf(i, i);
      }
      P_ = Qxx;
      for (Eigen::Index r = 0; r < m; ++r) {
        for (Eigen::Index j = 0; j < nx; ++j) P_.col(j) -= Mt_(j, r) * Mt_.col(r);
      }
      auto KTt = KT(t);
      for (Eigen::Index i = m - 1; i >= 0; --i) {
        KTt.col(i) = -Mt_.col(i);
        for (Eigen::Index j = i + 1; j < m; ++j) KTt.col(i) -= Lf(j, i) * KTt.col(j);
        KTt.col(i) /= Lf(i, i);
      }
      L(t) = Lf;
      if (packed) Pack(t, true);
    }
    return -1;
  }

  /// kff = -(L L^T)^{-1} rb for the lower factor L (m x m, column-major):
  /// the stage's feed-forward input.
  static void FeedForward(const double* L, const double* rb, Eigen::Index m, double* kff) {
    for (Eigen::Index i = 0; i < m; ++i) {
      double acc = -rb[i];
      for (Eigen::Index j = 0; j < i; ++j) acc -= L[i + j * m] * kff[j];
      kff[i] = acc / L[i + i * m];
    }
    for (Eigen::Index i = m - 1; i >= 0; --i) {
      double acc = kff[i];
      for (Eigen::Index j = i + 1; j < m; ++j) acc -= L[j + i * m] * kff[j];
      kff[i] = acc / L[i + i * m];
    }
  }

  /// Solves the factored LQ problem for the linear terms, given stage by
  /// stage: `linear(t, q, r)` sets q (nx) and r (m, only if the stage has
  /// an input); then `out(t, x, v)` receives the solution in time order
  /// (v is zero at stages without an input).
  template <class Linear, class Out>
  void Solve(Linear&& linear, Out&& out) {
    const int inx = static_cast<int>(nx), im = static_cast<int>(m);
    pv_.setZero();
    VecU& r = r_;
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      Prefetch(t - 2, /*output=*/true, /*gains=*/true);
      r.setZero();
      linear(t, pn_, r);  // pn_ = q_t
      kernels::MulFt(inx, inx, im, F1(t), F2(t), pv_.data(), y_.data());  // [A^T pv; B^T pv]
      pn_ += Eigen::Map<const VecX>(y_.data(), nx);
      if (HasInput(t)) {
        rb_ = r + Eigen::Map<const VecU>(y_.data() + nx, m);
        pn_.noalias() += KT(t) * rb_;
        FeedForward(L(t).data(), rb_.data(), m, Kff(t));
      }
      pv_.swap(pn_);
    }
    Eigen::Map<VecX> xv(z_.data(), nx);
    Eigen::Map<VecU> zv(z_.data() + nx, m);
    xv.setZero();
    VecU& v = v_;
    for (Eigen::Index t = 0; t < T; ++t) {
      Prefetch(t + 2, /*output=*/false, /*gains=*/true);
      const bool input = HasInput(t);
      if (input) {
        v = Eigen::Map<const VecU>(Kff(t), m);
        v.noalias() += KT(t).transpose() * xv;
      } else {
        v.setZero();
      }
      xn_ = xv;
      out(t, xn_, v);
      if (t + 1 == T) break;
      zv = v;
      kernels::MulF(inx, inx, im, F1(t), F2(t), z_.data(), xn_.data());  // A x + B v
      xv = xn_;
    }
  }

  /// Packed: writes stage t's closed-loop matrix (nr x nk, nr = n + p + m,
  /// nk = n + m), with K_t = 0 at stages without an input,
  ///   M_t = [A_t + B_t K_t   B_t]
  ///         [C_t + D_t K_t   D_t]
  ///         [K_t             I  ]
  /// and after it L_t (identity without an input). A trial then costs one
  /// product with M_t^T per stage backward and one with M_t forward, on
  /// one contiguous block per stage that both sweeps read (see
  /// SolvePacked); the model and the gains are not read. The columns have
  /// ldm rows (nr rounded up to whole 64-byte lines, zeros below nr) and a
  /// stage is a whole number of lines, so that the AVX-512 kernel
  /// (kernels::PackStage) writes every line once with one aligned store,
  /// straight into the block; elsewhere the block is formed here and
  /// copied.
  void Pack(Eigen::Index t, bool input) {
    const double* A = F1(t);
    const double* B = F2(t);
    const double* Cm = CD1(t);
    const double* Dm = CD2(t);
    const auto KTt = KT(t);
    if (kernels::PackStage(static_cast<int>(nx), static_cast<int>(nx), static_cast<int>(m),
                           static_cast<int>(p), A, B, Cm, Dm, input ? KTt.data() : nullptr,
                           input ? L(t).data() : nullptr, static_cast<int>(ldm),
                           static_cast<int>(stride), M_.data() + t * stride)) {
      return;
    }
    double* M = pack_.data();  // its padding rows and tail stay zero
    for (Eigen::Index j = 0; j < nx; ++j) {
      double* col = M + j * ldm;
      Eigen::Map<VecX> x(col, nx);
      Eigen::Map<VecY> y(col + nx, p);
      x = Eigen::Map<const VecX>(A + j * nx, nx);
      y = Eigen::Map<const VecY>(Cm + j * p, p);
      for (Eigen::Index r = 0; r < m; ++r) {
        const double k = input ? KTt(j, r) : 0.0;
        x += k * Eigen::Map<const VecX>(B + r * nx, nx);
        y += k * Eigen::Map<const VecY>(Dm + r * p, p);
        col[nx + p + r] = k;
      }
    }
    for (Eigen::Index r = 0; r < m; ++r) {
      double* col = M + (nx + r) * ldm;
      Eigen::Map<VecX>(col, nx) = Eigen::Map<const VecX>(B + r * nx, nx);
      Eigen::Map<VecY>(col + nx, p) = Eigen::Map<const VecY>(Dm + r * p, p);
      for (Eigen::Index i = 0; i < m; ++i) col[nx + p + i] = i == r ? 1.0 : 0.0;
    }
    Eigen::Map<MatUU> Lt(M + ldm * nk, m, m);
    if (input) {
      Lt = L(t);
    } else {
      Lt.setIdentity();
    }
    std::copy_n(M, stride, M_.data() + t * stride);
  }

  /// Solve on the packed stage matrices (Build with pack, then Factor), for
  /// linear terms of the form q_t = C_t^T w_t, r_t = D_t^T w_t + z_t:
  /// `weights(t, w, z)` sets w (p, e.g. -Qy e) and z (m, e.g. R u; only
  /// read at stages with an input), both zero on entry; `out(t, x, v)` as
  /// in Solve. Backward, with b = [p_{t+1}; w_t; z_t] (nr),
  ///   M_t^T b = [A^T p + q + K^T (r + B^T p); r + B^T p] = [p_t; rb_t],
  /// kff_t = -(L L^T)^{-1} rb_t; forward, M_t [x_t; kff_t] = [x_{t+1};
  /// C x_t + D v_t; v_t] with v_t = kff_t + K_t x_t. The same solution as
  /// Solve, up to rounding.
  template <class Weights, class Out>
  void SolvePacked(Weights&& weights, Out&& out) {
    const int inr = static_cast<int>(ldm), ink = static_cast<int>(nk);
    double* b = xb_.data();
    double* y = yb_.data();
    Eigen::Map<VecX> pv(b, nx);
    Eigen::Map<VecY> w(b + nx, p);
    Eigen::Map<VecU> z(b + nx + p, m);
    pv.setZero();
    const Eigen::Index ahead = 2 * stride;  // doubles: two stages ahead
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      const double* M = Stage(t);
      if (t >= 2) Touch(M - ahead, stride);
      w.setZero();
      z.setZero();
      const bool input = HasInput(t);
      weights(t, w, z);
      if (!input) z.setZero();
      kernels::MulFt(inr, ink, 0, M, nullptr, b, y);  // [p_t; rb_t]
      pv = Eigen::Map<const VecX>(y, nx);
      double* kff = kff_.data() + t * m;
      if (input) {
        FeedForward(M + ldm * nk, y + nx, m, kff);
      } else {
        for (Eigen::Index i = 0; i < m; ++i) kff[i] = 0.0;
      }
    }
    // Forward: b = [x_t; kff_t] (nk), y = M_t b = [x_{t+1}; dy_t; v_t].
    Eigen::Map<VecX> xv(b, nx);
    Eigen::Map<VecU> kv(b + nx, m);
    xv.setZero();
    VecU& v = v_;
    for (Eigen::Index t = 0; t < T; ++t) {
      const double* M = Stage(t);
      if (t + 2 < T) Touch(M + ahead, stride);
      kv = Eigen::Map<const VecU>(kff_.data() + t * m, m);
      kernels::MulF(inr, ink, 0, M, nullptr, b, y);
      v = Eigen::Map<const VecU>(y + nx + p, m);
      xn_ = xv;
      out(t, xn_, v);
      xv = Eigen::Map<const VecX>(y, nx);
    }
  }

  /// Reduced gradient: given the gradient (gx_t, gv_t) of a function of the
  /// stage variables, returns through out(t, rho) the gradient with
  /// respect to v_t of the same function with the states eliminated by the
  /// dynamics, sweeping backward: psi_t = gx_t + A_t^T psi_{t+1},
  /// rho_t = gv_t + B_t^T psi_{t+1}.
  template <class Grad, class Out>
  void Reduce(Grad&& grad, Out&& out) {
    const int inx = static_cast<int>(nx), im = static_cast<int>(m);
    pv_.setZero();
    VecU& gv = r_;
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      Prefetch(t - 2);
      gv.setZero();
      grad(t, pn_, gv);  // pn_ = gx_t
      kernels::MulFt(inx, inx, im, F1(t), F2(t), pv_.data(), y_.data());
      if (HasInput(t)) {
        gv += Eigen::Map<const VecU>(y_.data() + nx, m);
        out(t, gv);
      }
      pn_ += Eigen::Map<const VecX>(y_.data(), nx);
      pv_.swap(pn_);
    }
  }

  Eigen::Index n = 0, m = 0, p = 0, nw = 0, nx = 0, nk = 0, T = 0;
  // Packed: M_t's rows, their leading dimension (nr rounded up to whole
  // 64-byte lines) and the doubles per stage (a whole number of lines).
  Eigen::Index nr = 0, ldm = 0, stride = 0;
  bool packed = false;
  bool lti = true, q_const = true, sr_const = true, r_const = true, sr_zero = true,
       r_zero = true;

 private:
  const NormOptimalProblem* pr_ = nullptr;
  const LiftedSystem* sys_ = nullptr;
  std::vector<double> F_, CD_, Qy_, SR_, R_;
  // Per stage (one slot when packed): K_t^T (nx x m), L_t (m x m) and,
  // unpacked, the trial's feed-forward input kff_t (m), so that a sweep
  // reads them as one stream.
  std::vector<double> gains_;
  Eigen::Index gain_stride = 0;
  std::vector<double> kff_;  // packed: kff_t of the trial, T m
  StageBuffer M_;  // packed: T stages of M_t and L_t
  MatXX P_;
  MatKK G_;
  Eigen::VectorXd work_;  // (nx + p) x nk
  VecX qd_;  // the extras: Qxx's diagonal, S
  MatUX S_;
  MatXU Mt_;
  MatUU Ruu_;
  MatYY Qt_;
  VecY wy_;
  Eigen::LLT<MatUU> llt_;
  VecX pv_, pn_, xn_;
  VecK y_, z_;
  Eigen::VectorXd xb_, yb_;  // packed sweeps (ldm; the padding stays zero)
  Eigen::VectorXd pack_;     // one stage of M_ (stride)
  VecU rb_, r_, v_;
};

}  // namespace ilc::design::internal
