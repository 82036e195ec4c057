// Norm-optimal ILC as an LQ tracking problem: the Riccati gains are computed
// once, each trial costs one backward sweep for the feed-forward term and
// one forward simulation.
#include <Eigen/Cholesky>
#include <cmath>
#include <vector>

#include "ilc/core/errors.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {
namespace {

class RiccatiBackend final : public Backend {
 public:
  explicit RiccatiBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& problem, NormOptimalSetupSummary* summary) override;
  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override;

 private:
  // Gain of one stage with an input: v = kff - K x, x+ = Acl x + B kff.
  struct Gain {
    Eigen::MatrixXd K;     // m x n
    Eigen::MatrixXd Hinv;  // m x m, (D^T Q D + S + R + B^T P+ B)^{-1}
    Eigen::MatrixXd Acl;   // n x n, A - B K
  };

  NormOptimalOptions options_;
  const NormOptimalProblem* pr_ = nullptr;
  std::vector<Gain> gains_;
  std::vector<int> slot_;  // by model time k: index into gains_, -1 without input
  // Per-trial work, allocated in Setup.
  Eigen::MatrixXd kff_;  // m x N
  Eigen::VectorXd p_, p_prev_, x_, x_next_, w_, g_, v_;
};

void RiccatiBackend::Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* summary) {
  pr_ = &pr;
  const Eigen::Index N = pr.N, n = pr.n, m = pr.m, p = pr.p;
  const LiftedSystem& sys = pr.system;
  const bool may_stop = options_.riccati_stationary_tolerance > 0.0 && sys.IsTimeInvariant() &&
                        pr.ConstantWeights();
  gains_.clear();
  slot_.assign(static_cast<std::size_t>(N), -1);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n), P_new(n, n), BtP(m, n), H(m, m), Gx(m, n),
                  QC(p, n);
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  int stationary_slot = -1;
  Eigen::Index computed = 0;
  for (Eigen::Index k = N - 1; k >= pr.d; --k) {
    const Eigen::MatrixXd& A = sys.A(k);
    const Eigen::MatrixXd& B = sys.B(k);
    const Eigen::MatrixXd& C = sys.C(k);
    const Eigen::MatrixXd& D = sys.D(k);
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
      const double lmin = llt.info() == Eigen::Success
                              ? llt.matrixLLT().diagonal().minCoeff()
                              : 0.0;
      ILC_CHECK_ARGUMENT(lmin * lmin > 1e-14 * hmax && hmax > 0.0,
                         "NormOptimalIlc: the problem is singular at input sample ", k - pr.d,
                         ": some input combination changes no weighted error (check Q and the "
                         "model's Markov parameters, e.g. unequal relative degrees per channel) "
                         "and is not weighted by S or R; add S or R");
      Gain gain;
      gain.Hinv = llt.solve(Eigen::MatrixXd::Identity(m, m));
      gain.K = llt.solve(Gx);
      gain.Acl = A;
      gain.Acl.noalias() -= B * gain.K;
      P_new.noalias() -= Gx.transpose() * gain.K;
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
  p_.resize(n);
  p_prev_.resize(n);
  x_.resize(n);
  x_next_.resize(n);
  w_.resize(p);
  g_.resize(m);
  v_.resize(m);
}

void RiccatiBackend::Solve(const Eigen::Ref<const Eigen::VectorXd>& u,
                           const Eigen::Ref<const Eigen::VectorXd>& e,
                           const Eigen::Ref<const Eigen::VectorXd>& /*y*/, Eigen::VectorXd* du,
                           NormOptimalSummary* summary) {
  const NormOptimalProblem& pr = *pr_;
  const LiftedSystem& sys = pr.system;
  const Eigen::Index N = pr.N, m = pr.m, p = pr.p;
  // Backward: value function V_k(x) = x^T P_k x - 2 p_k^T x + const,
  // p_k = C^T Q e_k - K^T (D^T Q e_k - R u_k) + Acl^T p_{k+1}.
  p_.setZero();
  for (Eigen::Index k = N - 1; k >= pr.d; --k) {
    const int slot = slot_[static_cast<std::size_t>(k)];
    const bool output = pr.HasOutput(k);
    if (output) w_.noalias() = pr.Q.At(k) * e.segment(k * p, p);
    if (slot >= 0) {
      const Gain& gain = gains_[static_cast<std::size_t>(slot)];
      const Eigen::Index in = k - pr.d;
      if (output) {
        g_.noalias() = sys.D(k).transpose() * w_;
      } else {
        g_.setZero();
      }
      if (!pr.R.IsZero()) g_.noalias() -= pr.R.At(in) * u.segment(in * m, m);
      p_prev_.noalias() = gain.Acl.transpose() * p_;
      p_prev_.noalias() -= gain.K.transpose() * g_;
      g_.noalias() += sys.B(k).transpose() * p_;
      kff_.col(k).noalias() = gain.Hinv * g_;
    } else {
      p_prev_.noalias() = sys.A(k).transpose() * p_;
    }
    if (output) p_prev_.noalias() += sys.C(k).transpose() * w_;
    p_ = p_prev_;
  }
  // Forward from x_d = 0.
  du->resize(pr.free_inputs * m);
  x_.setZero();
  for (Eigen::Index k = pr.d; k < N; ++k) {
    const int slot = slot_[static_cast<std::size_t>(k)];
    if (slot < 0) break;  // no input from here on: nothing left to compute
    const Gain& gain = gains_[static_cast<std::size_t>(slot)];
    v_ = kff_.col(k);
    v_.noalias() -= gain.K * x_;
    du->segment((k - pr.d) * m, m) = v_;
    x_next_.noalias() = gain.Acl * x_;
    x_next_.noalias() += sys.B(k) * kff_.col(k);
    x_ = x_next_;
  }
  summary->termination = NormOptimalSummary::Termination::kSolved;
}

}  // namespace

std::unique_ptr<Backend> MakeRiccatiBackend(const NormOptimalOptions& options) {
  return std::make_unique<RiccatiBackend>(options);
}

}  // namespace ilc::design::internal
