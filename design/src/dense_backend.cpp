// The dense lifted normal equations: a reference for tests and small N.
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "ilc/core/errors.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {
namespace {

class DenseBackend final : public Backend {
 public:
  explicit DenseBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* summary) override {
    pr_ = &pr;
    const Eigen::Index rows = (pr.N - pr.s) * pr.p, cols = pr.free_inputs * pr.m;
    ILC_CHECK_ARGUMENT(static_cast<double>(rows) * static_cast<double>(cols) <=
                           static_cast<double>(options_.max_dense_entries),
                       "NormOptimalIlc: the dense reference needs a ", rows, "x", cols,
                       " lifted matrix, more than max_dense_entries = ", options_.max_dense_entries,
                       "; use backend kRiccati or kCholmod");
    // G_w: outputs s..N-1 by free inputs 0..Nf-1.
    G_ =
        pr.system.Dense(std::numeric_limits<Eigen::Index>::max()).block(pr.s * pr.p, 0, rows, cols);
    QG_.resize(rows, cols);
    for (Eigen::Index k = pr.s; k < pr.N; ++k) {
      const Eigen::Index r0 = (k - pr.s) * pr.p;
      QG_.middleRows(r0, pr.p).noalias() = pr.Q.At(k) * G_.middleRows(r0, pr.p);
    }
    Eigen::MatrixXd H = G_.transpose() * QG_;
    if (!pr.SR.IsZero()) {
      for (Eigen::Index i = 0; i < pr.free_inputs; ++i) {
        H.block(i * pr.m, i * pr.m, pr.m, pr.m) += pr.SR.At(i);
      }
    }
    llt_.compute(H);
    const double hmax = H.diagonal().cwiseAbs().maxCoeff();
    ILC_CHECK_ARGUMENT(llt_.info() == Eigen::Success && hmax > 0.0 &&
                           llt_.matrixLLT().diagonal().minCoeff() > 1e-7 * std::sqrt(hmax),
                       "NormOptimalIlc: G^T Q G + S + R is singular (some input changes no "
                       "weighted error and is not weighted by S or R); add S or R");
    summary->factor_nonzeros = cols * (cols + 1) / 2;
    rhs_.resize(cols);
  }

  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& /*y*/, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override {
    const NormOptimalProblem& pr = *pr_;
    rhs_.noalias() = QG_.transpose() * e.segment(pr.s * pr.p, (pr.N - pr.s) * pr.p);
    if (!pr.R.IsZero()) {
      for (Eigen::Index i = 0; i < pr.free_inputs; ++i) {
        rhs_.segment(i * pr.m, pr.m).noalias() -= pr.R.At(i) * u.segment(i * pr.m, pr.m);
      }
    }
    *du = llt_.solve(rhs_);
    summary->termination = NormOptimalSummary::Termination::kSolved;
  }

 private:
  NormOptimalOptions options_;
  const NormOptimalProblem* pr_ = nullptr;
  Eigen::MatrixXd G_, QG_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd rhs_;
};

}  // namespace

std::unique_ptr<Backend> MakeDenseBackend(const NormOptimalOptions& options) {
  return std::make_unique<DenseBackend>(options);
}

}  // namespace ilc::design::internal
