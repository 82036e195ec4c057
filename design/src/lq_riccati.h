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
// callback. Storage per stage: K_t (m x nx), the Cholesky factor of
// Ruu + B^T P B (m x m) and, for the LTV case, A_t, B_t, C_t, D_t; nothing
// is allocated in Factor or Solve. The kernels are fixed-size Eigen for
// the sizes dispatched by the callers (NX, NU, NY) and dynamic otherwise.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "norm_optimal_internal.h"

namespace ilc::design::internal {

template <int NX, int NU, int NY>
class LqRiccati {
 public:
  using MatXX = Eigen::Matrix<double, NX, NX>;
  using MatXU = Eigen::Matrix<double, NX, NU>;
  using MatUX = Eigen::Matrix<double, NU, NX>;
  using MatUU = Eigen::Matrix<double, NU, NU>;
  using MatYX = Eigen::Matrix<double, NY, NX>;
  using MatYU = Eigen::Matrix<double, NY, NU>;
  using MatYY = Eigen::Matrix<double, NY, NY>;
  using VecX = Eigen::Matrix<double, NX, 1>;
  using VecU = Eigen::Matrix<double, NU, 1>;
  using VecY = Eigen::Matrix<double, NY, 1>;

  /// Copies the model and weights of `pr` into contiguous stage storage.
  /// augment: add the state w_t = v_{t-1} (m entries).
  void Build(const NormOptimalProblem& pr, bool augment) {
    pr_ = &pr;
    n = pr.n;
    m = pr.m;
    p = pr.p;
    nw = augment ? m : 0;
    nx = n + nw;
    T = pr.N - pr.d;
    const LiftedSystem& sys = pr.system;
    lti = sys.IsTimeInvariant();
    // LTI: one slot for the stages with an input and, augmented, one for
    // those without; LTV: one per stage.
    const Eigen::Index model_slots = lti ? 2 : T;
    A_.assign(static_cast<std::size_t>(model_slots * nx * nx), 0.0);
    B_.assign(static_cast<std::size_t>(model_slots * nx * m), 0.0);
    C_.assign(static_cast<std::size_t>(model_slots * p * nx), 0.0);
    D_.assign(static_cast<std::size_t>(model_slots * p * m), 0.0);
    for (Eigen::Index s = 0; s < model_slots; ++s) {
      const Eigen::Index k = lti ? pr.d : pr.d + s;
      const bool input = lti ? s == 0 : pr.HasInput(k);
      Eigen::Map<Eigen::MatrixXd> A(A_.data() + s * nx * nx, nx, nx);
      Eigen::Map<Eigen::MatrixXd> B(B_.data() + s * nx * m, nx, m);
      Eigen::Map<Eigen::MatrixXd> C(C_.data() + s * p * nx, p, nx);
      Eigen::Map<Eigen::MatrixXd>(D_.data() + s * p * m, p, m) = sys.D(k);
      A.topLeftCorner(n, n) = sys.A(k);
      B.topRows(n) = sys.B(k);
      C.leftCols(n) = sys.C(k);
      if (nw > 0) {
        B.bottomRows(m).setIdentity();
        if (input) {
          A.topRightCorner(n, m) = sys.B(k);
          A.bottomRightCorner(m, m).setIdentity();
          C.rightCols(m) = sys.D(k);
        }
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
    K_.assign(static_cast<std::size_t>(T * m * nx), 0.0);
    L_.assign(static_cast<std::size_t>(T * m * m), 0.0);
    kff_.assign(static_cast<std::size_t>(T * m), 0.0);
    P_.setZero(nx, nx);
    Pn_.setZero(nx, nx);
    PA_.setZero(nx, nx);
    PB_.setZero(nx, m);
    Qxx_.setZero(nx, nx);
    S_.setZero(m, nx);
    Ruu_.setZero(m, m);
    Qt_.setZero(p, p);
    QC_.setZero(p, nx);
    QD_.setZero(p, m);
    wy_.setZero(p);
    r_.setZero(m);
    v_.setZero(m);
    M_.setZero(m, nx);
    llt_.compute(MatUU::Identity(m, m));  // sizes the factor once
    pv_.setZero(nx);
    pn_.setZero(nx);
    rb_.setZero(m);
    xv_.setZero(nx);
    xn_.setZero(nx);
  }

  bool HasInput(Eigen::Index t) const { return pr_->HasInput(pr_->d + t); }
  bool HasOutput(Eigen::Index t) const { return pr_->HasOutput(pr_->d + t); }

  Eigen::Index Slot(Eigen::Index t) const { return lti ? (HasInput(t) ? 0 : 1) : t; }
  Eigen::Map<const MatXX> A(Eigen::Index t) const {
    return Eigen::Map<const MatXX>(A_.data() + Slot(t) * nx * nx, nx, nx);
  }
  Eigen::Map<const MatXU> B(Eigen::Index t) const {
    return Eigen::Map<const MatXU>(B_.data() + Slot(t) * nx * m, nx, m);
  }
  Eigen::Map<const MatYX> C(Eigen::Index t) const {
    return Eigen::Map<const MatYX>(C_.data() + Slot(t) * p * nx, p, nx);
  }
  Eigen::Map<const MatYU> D(Eigen::Index t) const {
    return Eigen::Map<const MatYU>(D_.data() + Slot(t) * p * m, p, m);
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
  Eigen::Map<MatUX> K(Eigen::Index t) { return Eigen::Map<MatUX>(K_.data() + t * m * nx, m, nx); }
  Eigen::Map<MatUU> L(Eigen::Index t) { return Eigen::Map<MatUU>(L_.data() + t * m * m, m, m); }

  /// Backward Riccati sweep. `extra(t, wy, Qxx, S, Ruu)` may add barrier
  /// terms: wy (VecY, zero on entry) to Qy's diagonal, and directly to the
  /// assembled blocks. Returns -1, or the first stage (from the end) whose
  /// Ruu + B^T P B is not positive definite (pivots against the largest
  /// diagonal entry, or with per_pivot_test only positive and finite).
  template <class Extra>
  Eigen::Index Factor(Extra&& extra, bool per_pivot_test = false) {
    P_.setZero();
    VecY& wy = wy_;
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      const bool input = HasInput(t);
      const bool output = HasOutput(t);
      wy.setZero();
      if (output) {
        Qt_ = Qy(t);
      } else {
        Qt_.setZero();
      }
      Qxx_.setZero();
      S_.setZero();
      Ruu_.setZero();
      extra(t, wy, Qxx_, S_, Ruu_);
      if (input && nw > 0) {  // SR on v = w + delta
        Qxx_.bottomRightCorner(m, m) += SR(t);
        S_.rightCols(m) += SR(t);
      }
      Qt_.diagonal() += wy;
      const auto At = A(t);
      PA_.noalias() = P_ * At;
      Pn_ = Qxx_;
      Pn_.noalias() += At.transpose() * PA_;
      if (output || wy.any()) {
        QC_.noalias() = Qt_ * C(t);
        Pn_.noalias() += C(t).transpose() * QC_;
      }
      if (input) {
        const auto Bt = B(t);
        PB_.noalias() = P_ * Bt;
        Ruu_ += SR(t);
        Ruu_.noalias() += Bt.transpose() * PB_;
        S_.noalias() += PB_.transpose() * At;
        if (output || wy.any()) {
          S_.noalias() += D(t).transpose() * QC_;
          QD_.noalias() = Qt_ * D(t);
          Ruu_.noalias() += D(t).transpose() * QD_;
        }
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
        const auto pivots = llt_.matrixLLT().diagonal();
        if (per_pivot_test) {
          if (!(pivots.minCoeff() > 0.0) || !pivots.allFinite()) return t;
        } else {
          const double scale = Ruu_.diagonal().cwiseAbs().maxCoeff();
          if (!(scale > 0.0) || !(pivots.minCoeff() * pivots.minCoeff() > 1e-14 * scale)) return t;
        }
        const auto Lf = llt_.matrixL();
        M_ = S_;
        Lf.solveInPlace(M_);
        Pn_.noalias() -= M_.transpose() * M_;
        auto Kt = K(t);
        Kt = -M_;
        llt_.matrixU().solveInPlace(Kt);
        L(t) = llt_.matrixLLT();
      }
      P_ = 0.5 * (Pn_ + Pn_.transpose());
    }
    return -1;
  }

  /// Solves the factored LQ problem for the linear terms, given stage by
  /// stage: `linear(t, q, r)` sets q (nx) and r (m, only if the stage has
  /// an input); then `out(t, x, v)` receives the solution in time order
  /// (v is zero at stages without an input).
  template <class Linear, class Out>
  void Solve(Linear&& linear, Out&& out) {
    pv_.setZero();
    VecU& r = r_;
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      const auto At = A(t);
      r.setZero();
      linear(t, pn_, r);  // pn_ = q_t
      pn_.noalias() += At.transpose() * pv_;
      if (HasInput(t)) {
        rb_ = r;
        rb_.noalias() += B(t).transpose() * pv_;
        pn_.noalias() += K(t).transpose() * rb_;
        Eigen::Map<VecU> kff(kff_.data() + t * m, m);
        const auto Lt = L(t);
        kff = -rb_;
        Lt.template triangularView<Eigen::Lower>().solveInPlace(kff);
        Lt.template triangularView<Eigen::Lower>().transpose().solveInPlace(kff);
      }
      pv_.swap(pn_);
    }
    xv_.setZero();
    VecU& v = v_;
    for (Eigen::Index t = 0; t < T; ++t) {
      const bool input = HasInput(t);
      if (input) {
        v = Eigen::Map<const VecU>(kff_.data() + t * m, m);
        v.noalias() += K(t) * xv_;
      } else {
        v.setZero();
      }
      out(t, xv_, v);
      if (t + 1 == T) break;
      xn_.noalias() = A(t) * xv_;
      if (input) xn_.noalias() += B(t) * v;
      xv_.swap(xn_);
    }
  }

  /// Reduced gradient: given the gradient (gx_t, gv_t) of a function of the
  /// stage variables, returns through out(t, rho) the gradient with
  /// respect to v_t of the same function with the states eliminated by the
  /// dynamics, sweeping backward: psi_t = gx_t + A_t^T psi_{t+1},
  /// rho_t = gv_t + B_t^T psi_{t+1}.
  template <class Grad, class Out>
  void Reduce(Grad&& grad, Out&& out) {
    pv_.setZero();
    VecU& gv = r_;
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      gv.setZero();
      grad(t, pn_, gv);  // pn_ = gx_t
      if (HasInput(t)) {
        gv.noalias() += B(t).transpose() * pv_;
        out(t, gv);
      }
      pn_.noalias() += A(t).transpose() * pv_;
      pv_.swap(pn_);
    }
  }

  Eigen::Index n = 0, m = 0, p = 0, nw = 0, nx = 0, T = 0;
  bool lti = true, q_const = true, sr_const = true, r_const = true;

 private:
  const NormOptimalProblem* pr_ = nullptr;
  std::vector<double> A_, B_, C_, D_, Qy_, SR_, R_, K_, L_, kff_;
  MatXX P_, Pn_, PA_, Qxx_;
  MatXU PB_;
  MatUX S_, M_;
  MatUU Ruu_;
  MatYY Qt_;
  MatYX QC_;
  MatYU QD_;
  VecY wy_;
  Eigen::LLT<MatUU> llt_;
  VecX pv_, pn_, xv_, xn_;
  VecU rb_, r_, v_;
};

}  // namespace ilc::design::internal
