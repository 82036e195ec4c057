// Norm-optimal ILC as an LQ tracking problem: the Riccati gains are computed
// once, each trial costs one backward sweep for the feed-forward term and
// one forward simulation. LTI models with constant weights use the
// stationary gain; LTV models and time-varying weights the contiguous,
// fixed-size stage kernels of lq_riccati.h (shared with the interior-point
// backend), with the closed-loop stage matrices packed for the trials
// when they outgrow the caches (NormOptimalOptions::riccati_pack_min_bytes).
#include <Eigen/Cholesky>
#include <cmath>
#include <memory>
#include <vector>

#include "ilc/core/errors.h"
#include "lq_riccati.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {
namespace {

// The time-varying law on LqRiccati: gains K_t and the factors of
// R + B^T P B per stage, in one array each.
class VaryingLaw {
 public:
  virtual ~VaryingLaw() = default;
  virtual void Solve(const Eigen::Ref<const Eigen::VectorXd>& u,
                     const Eigen::Ref<const Eigen::VectorXd>& e, Eigen::VectorXd* du) = 0;
};

template <int NX, int NU, int NY>
class VaryingLawOf final : public VaryingLaw {
  using Lq = LqRiccati<NX, NU, NY>;

 public:
  /// pack_min_bytes: NormOptimalOptions::riccati_pack_min_bytes.
  VaryingLawOf(const NormOptimalProblem& pr, Eigen::Index pack_min_bytes) : pr_(pr) {
    const Eigen::Index k = pr.n + pr.m;
    const Eigen::Index bytes = (pr.N - pr.d) * ((pr.n + pr.p + pr.m) * k + pr.m * pr.m) *
                               static_cast<Eigen::Index>(sizeof(double));
    lq_.Build(pr, /*augment=*/false, /*pack=*/pack_min_bytes >= 0 && bytes >= pack_min_bytes);
    const Eigen::Index bad = lq_.Factor([](Eigen::Index, typename Lq::VecY&, typename Lq::VecX&,
                                           typename Lq::MatUX&, typename Lq::MatUU&) {});
    ILC_CHECK_ARGUMENT(bad < 0, "NormOptimalIlc: the problem is singular at input sample ", bad,
                       ": some input combination changes no weighted error (check Q and the "
                       "model's Markov parameters, e.g. unequal relative degrees per channel) "
                       "and is not weighted by S or R; add S or R");
    qe_.setZero(pr.p);
  }

  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             Eigen::VectorXd* du) override {
    const Eigen::Index m = pr_.m, p = pr_.p, d = pr_.d;
    du->resize(pr_.free_inputs * m);
    if (!lq_.packed) {
      // q_t = -C^T Q e_k, r_t = -D^T Q e_k + R u_i.
      lq_.Solve(
          [&](Eigen::Index t, typename Lq::VecX& q, typename Lq::VecU& r) {
            if (lq_.HasOutput(t)) {
              qe_.noalias() = lq_.Qy(t) * e.segment((d + t) * p, p);
              q.noalias() = -lq_.C(t).transpose() * qe_;
              if (lq_.HasInput(t)) r.noalias() = -lq_.D(t).transpose() * qe_;
            } else {
              q.setZero();
            }
            if (lq_.HasInput(t)) r.noalias() += lq_.R(t) * u.segment(t * m, m);
          },
          [&](Eigen::Index t, const typename Lq::VecX&, const typename Lq::VecU& v) {
            if (t < pr_.free_inputs) du->segment(t * m, m) = v;
          });
      return;
    }
    // The same terms as w_t = -Q e_k, z_t = R u_i.
    lq_.SolvePacked(
        [&](Eigen::Index t, auto& w, auto& z) {
          if (lq_.HasOutput(t)) w.noalias() = -(lq_.Qy(t) * e.segment((d + t) * p, p));
          if (!lq_.r_zero && lq_.HasInput(t)) z.noalias() = lq_.R(t) * u.segment(t * m, m);
        },
        [&](Eigen::Index t, const typename Lq::VecX&, const typename Lq::VecU& v) {
          if (t < pr_.free_inputs) du->segment(t * m, m) = v;
        });
  }

 private:
  const NormOptimalProblem& pr_;
  Lq lq_;
  typename Lq::VecY qe_;
};

std::unique_ptr<VaryingLaw> MakeVaryingLaw(const NormOptimalProblem& pr,
                                           Eigen::Index pack_min_bytes) {
  if (pr.m == 2 && pr.p == 2) {
    if (pr.n == 20) return std::make_unique<VaryingLawOf<20, 2, 2>>(pr, pack_min_bytes);
    if (pr.n == 4) return std::make_unique<VaryingLawOf<4, 2, 2>>(pr, pack_min_bytes);
  }
  return std::make_unique<VaryingLawOf<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>>(
      pr, pack_min_bytes);
}

class RiccatiBackend final : public Backend {
 public:
  explicit RiccatiBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& problem, NormOptimalSetupSummary* summary) override;
  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override;

 private:
  // One stage with an input, as two stacked matrices so that a trial costs
  // two matrix-vector products per sample:
  //   [p_k; kff_k]   = backward * [p_{k+1}; e_j[k]; u_j[i]]
  //   [v_k; x_{k+1}] = forward  * [x_k; kff_k]
  // with v = kff - K x, x+ = (A - B K) x + B kff, and (H = D^T Q D + S + R + B^T P+ B)
  //   p_k = (A - B K)^T p+ + (C^T - K^T D^T) Q e + K^T R u,
  //   kff = H^{-1} (B^T p+ + D^T Q e - R u).
  struct Gain {
    Eigen::MatrixXd backward;  // (n + m) x (n + p + m)
    Eigen::MatrixXd forward;   // (m + n) x (n + m)
  };

  NormOptimalOptions options_;
  const NormOptimalProblem* pr_ = nullptr;
  std::unique_ptr<VaryingLaw> varying_;  // LTV or time-varying weights
  std::vector<Gain> gains_;
  std::vector<int> slot_;  // by model time k: index into gains_, -1 without input
  // Per-trial work, allocated in Setup.
  Eigen::MatrixXd kff_;  // m x N
  Eigen::VectorXd stack_in_, stack_out_, p_prev_, w_;
};

void RiccatiBackend::Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* summary) {
  pr_ = &pr;
  varying_.reset();
  if (!(pr.system.IsTimeInvariant() && pr.ConstantWeights())) {
    gains_.clear();
    varying_ = MakeVaryingLaw(pr, options_.riccati_pack_min_bytes);
    summary->riccati_stages = pr.N - pr.d;
    return;
  }
  const Eigen::Index N = pr.N, n = pr.n, m = pr.m, p = pr.p;
  const LiftedSystem& sys = pr.system;
  const bool may_stop =
      options_.riccati_stationary_tolerance > 0.0 && sys.IsTimeInvariant() && pr.ConstantWeights();
  gains_.clear();
  slot_.assign(static_cast<std::size_t>(N), -1);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n), P_new(n, n), BtP(m, n), H(m, m), Gx(m, n),
                  QC(p, n);
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  int stationary_slot = -1;
  Eigen::Index computed = 0;
  for (Eigen::Index k = N - 1; k >= pr.d; --k) {
    const LiftedSystem::MatrixMap A = sys.A(k);
    const LiftedSystem::MatrixMap B = sys.B(k);
    const LiftedSystem::MatrixMap C = sys.C(k);
    const LiftedSystem::MatrixMap D = sys.D(k);
    const bool input = pr.HasInput(k), output = pr.HasOutput(k);
    const auto ks = static_cast<std::size_t>(k);
    if (input && output && stationary_slot >= 0) {
      slot_[ks] = stationary_slot;  // P stays the stationary solution
      continue;
    }
    ++computed;
    // P_k = Qxx + A^T P A - Gx^T H^{-1} Gx with Qxx = C^T Q C.
    P_new.noalias() = A.transpose() * P * A;
    if (output) {
      QC.noalias() = pr.Q.At(k) * C;
      P_new.noalias() += C.transpose() * QC;
    }
    if (input) {
      BtP.noalias() = B.transpose() * P;
      H.noalias() = BtP * B;
      Gx.noalias() = BtP * A;
      if (!pr.SR.IsZero()) H += pr.SR.At(k - pr.d);
      if (output) {
        H.noalias() += D.transpose() * pr.Q.At(k) * D;
        Gx.noalias() += D.transpose() * QC;
      }
      llt.compute(H);
      const double hmax = H.diagonal().cwiseAbs().maxCoeff();
      const double lmin =
          llt.info() == Eigen::Success ? llt.matrixLLT().diagonal().minCoeff() : 0.0;
      ILC_CHECK_ARGUMENT(lmin * lmin > 1e-14 * hmax && hmax > 0.0,
                         "NormOptimalIlc: the problem is singular at input sample ", k - pr.d,
                         ": some input combination changes no weighted error (check Q and the "
                         "model's Markov parameters, e.g. unequal relative degrees per channel) "
                         "and is not weighted by S or R; add S or R");
      const Eigen::MatrixXd Hinv = llt.solve(Eigen::MatrixXd::Identity(m, m));
      const Eigen::MatrixXd K = llt.solve(Gx);
      Eigen::MatrixXd Acl = A;
      Acl.noalias() -= B * K;
      Gain gain;
      gain.backward.setZero(n + m, n + p + m);
      gain.backward.topLeftCorner(n, n) = Acl.transpose();
      gain.backward.bottomLeftCorner(m, n).noalias() = Hinv * B.transpose();
      if (output) {
        const Eigen::MatrixXd& Q = pr.Q.At(k);
        gain.backward.block(0, n, n, p).noalias() =
            (C.transpose() - K.transpose() * D.transpose()) * Q;
        gain.backward.block(n, n, m, p).noalias() = Hinv * D.transpose() * Q;
      }
      if (!pr.R.IsZero()) {
        const Eigen::MatrixXd& R = pr.R.At(k - pr.d);
        gain.backward.topRightCorner(n, m).noalias() = K.transpose() * R;
        gain.backward.bottomRightCorner(m, m).noalias() = -Hinv * R;
      }
      gain.forward.resize(m + n, n + m);
      gain.forward.topLeftCorner(m, n) = -K;
      gain.forward.topRightCorner(m, m).setIdentity();
      gain.forward.bottomLeftCorner(n, n) = Acl;
      gain.forward.bottomRightCorner(n, m) = B;
      P_new.noalias() -= Gx.transpose() * K;
      gains_.push_back(std::move(gain));
      slot_[ks] = static_cast<int>(gains_.size() - 1);
    }
    P_new = 0.5 * (P_new + P_new.transpose()).eval();
    if (may_stop && input && output && k + 1 < N && pr.HasInput(k + 1) && pr.HasOutput(k + 1)) {
      const double scale = P_new.cwiseAbs().maxCoeff();
      if ((P_new - P).cwiseAbs().maxCoeff() <= options_.riccati_stationary_tolerance * scale) {
        stationary_slot = slot_[ks];
      }
    }
    P = P_new;
  }
  summary->riccati_stages = computed;
  kff_.resize(m, N);
  stack_in_.resize(n + p + m);
  stack_out_.resize(n + m);
  p_prev_.resize(n);
  w_.resize(p);
}

void RiccatiBackend::Solve(const Eigen::Ref<const Eigen::VectorXd>& u,
                           const Eigen::Ref<const Eigen::VectorXd>& e,
                           const Eigen::Ref<const Eigen::VectorXd>& /*y*/, Eigen::VectorXd* du,
                           NormOptimalSummary* summary) {
  if (varying_) {
    varying_->Solve(u, e, du);
    summary->termination = NormOptimalSummary::Termination::kSolved;
    return;
  }
  const NormOptimalProblem& pr = *pr_;
  const LiftedSystem& sys = pr.system;
  const Eigen::Index N = pr.N, m = pr.m, p = pr.p;
  // Backward: value function V_k(x) = x^T P_k x - 2 p_k^T x + const.
  const Eigen::Index n = pr.n;
  auto pv = stack_in_.head(n);  // p_{k+1}, then p_k
  pv.setZero();
  stack_in_.tail(p + m).setZero();
  for (Eigen::Index k = N - 1; k >= pr.d; --k) {
    const int slot = slot_[static_cast<std::size_t>(k)];
    if (slot >= 0) {
      const Gain& gain = gains_[static_cast<std::size_t>(slot)];
      const Eigen::Index in = k - pr.d;
      if (pr.HasOutput(k)) stack_in_.segment(n, p) = e.segment(k * p, p);
      stack_in_.tail(m) = u.segment(in * m, m);
      stack_out_.noalias() = gain.backward * stack_in_;
      pv = stack_out_.head(n);
      kff_.col(k) = stack_out_.tail(m);
    } else {
      // No input at this sample (the end of the trial): p_k = A^T p+ + C^T Q e.
      p_prev_.noalias() = sys.A(k).transpose() * pv;
      if (pr.HasOutput(k)) {
        w_.noalias() = pr.Q.At(k) * e.segment(k * p, p);
        p_prev_.noalias() += sys.C(k).transpose() * w_;
      }
      pv = p_prev_;
    }
  }
  // Forward from x_d = 0: [v; x+] = forward * [x; kff].
  du->resize(pr.free_inputs * m);
  auto xv = stack_in_.head(n);
  xv.setZero();
  for (Eigen::Index k = pr.d; k < N; ++k) {
    const int slot = slot_[static_cast<std::size_t>(k)];
    if (slot < 0) break;  // no input from here on: nothing left to compute
    const Gain& gain = gains_[static_cast<std::size_t>(slot)];
    stack_in_.segment(n, m) = kff_.col(k);
    stack_out_.noalias() = gain.forward * stack_in_.head(n + m);
    du->segment((k - pr.d) * m, m) = stack_out_.head(m);
    xv = stack_out_.tail(n);
  }
  summary->termination = NormOptimalSummary::Termination::kSolved;
}

}  // namespace

std::unique_ptr<Backend> MakeRiccatiBackend(const NormOptimalOptions& options) {
  return std::make_unique<RiccatiBackend>(options);
}

}  // namespace ilc::design::internal
