// The states-as-variables QP solved by CHOLMOD.
//
// The KKT system [H E^T; E 0] [z; lambda] = [g; 0] is indefinite and H is
// singular on the states. Regularising the dual block by -1/rho and
// eliminating lambda gives the SPD, block-banded matrix M = H + rho E^T E
// (positive definite whenever the QP has a unique solution), which CHOLMOD
// factors once as supernodal LL^T. Each trial then solves the exact KKT
// system by iterative refinement with M (the proximal method of
// multipliers), typically in 2-4 solves.
#include <cholmod.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "ilc/core/errors.h"
#include "norm_optimal_internal.h"

namespace ilc::design::internal {
namespace {

// Owns a cholmod_common and everything allocated with it.
class CholmodContext {
 public:
  CholmodContext() {
    cholmod_start(&common_);
    common_.print = 0;
    common_.error_handler = nullptr;
  }
  ~CholmodContext() {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    for (cholmod_dense** d : {&b_, &x_, &y_, &e_}) {
      if (*d != nullptr) cholmod_free_dense(d, &common_);
    }
    cholmod_finish(&common_);
  }
  CholmodContext(const CholmodContext&) = delete;
  CholmodContext& operator=(const CholmodContext&) = delete;

  cholmod_common& common() { return common_; }

  // Analyses and factors the upper triangle of the SPD matrix `upper`.
  // Returns false (with a reason) if it is not positive definite.
  bool Factor(UpperCsc& upper, std::string* why) {
    cholmod_sparse A{};
    A.nrow = static_cast<std::size_t>(upper.size);
    A.ncol = static_cast<std::size_t>(upper.size);
    A.nzmax = upper.value.size();
    A.p = upper.column_start.data();
    A.i = upper.row.data();
    A.x = upper.value.data();
    A.stype = 1;  // upper triangle stored
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    // The stage-ordered variables make M block tridiagonal: the natural
    // order is already a good elimination order (AMD found 6 % less fill at
    // several times the analysis cost).
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_NATURAL;
    common_.postorder = 1;
    common_.supernodal = CHOLMOD_SUPERNODAL;
    factor_ = cholmod_analyze(&A, &common_);
    if (factor_ == nullptr) {
      *why = "cholmod_analyze failed (status " + std::to_string(common_.status) + ")";
      return false;
    }
    cholmod_factorize(&A, factor_, &common_);
    if (common_.status != CHOLMOD_OK || factor_->minor < factor_->n) {
      *why = "the regularised KKT matrix is not positive definite (CHOLMOD status " +
             std::to_string(common_.status) + ", column " + std::to_string(factor_->minor) + ")";
      return false;
    }
    b_ = cholmod_allocate_dense(A.nrow, 1, A.nrow, CHOLMOD_REAL, &common_);
    return b_ != nullptr;
  }

  Eigen::Index FactorNonzeros() {
    if (factor_ == nullptr) return 0;
    if (factor_->is_super) {
      // Count the entries of the supernodal factor (lower part of each supernode).
      const auto* super = static_cast<const int*>(factor_->super);
      const auto* pi = static_cast<const int*>(factor_->pi);
      double nnz = 0.0;
      for (std::size_t s = 0; s < factor_->nsuper; ++s) {
        const double ncols = super[s + 1] - super[s], nrows = pi[s + 1] - pi[s];
        nnz += ncols * nrows - ncols * (ncols - 1) / 2;
      }
      return static_cast<Eigen::Index>(nnz);
    }
    const auto* colp = static_cast<const int*>(factor_->p);
    return colp[factor_->n];
  }

  // x = M^{-1} b without allocation after the first call.
  bool Solve(const Eigen::VectorXd& b, Eigen::VectorXd* x) {
    std::copy(b.data(), b.data() + b.size(), static_cast<double*>(b_->x));
    if (!cholmod_solve2(CHOLMOD_A, factor_, b_, nullptr, &x_, nullptr, &y_, &e_, &common_)) {
      return false;
    }
    const auto* xs = static_cast<const double*>(x_->x);
    std::copy(xs, xs + b.size(), x->data());
    return true;
  }

 private:
  cholmod_common common_{};
  cholmod_factor* factor_ = nullptr;
  cholmod_dense *b_ = nullptr, *x_ = nullptr, *y_ = nullptr, *e_ = nullptr;
};

class CholmodBackend final : public Backend {
 public:
  explicit CholmodBackend(const NormOptimalOptions& options) : options_(options) {}

  void Setup(const NormOptimalProblem& pr, NormOptimalSetupSummary* summary) override {
    pr_ = &pr;
    layout_ = MakeSparseQpLayout(pr);
    const Eigen::Index nv = layout_.variables, nr = layout_.rows;
    const double hmax = HessianScale(pr);
    rho_ = options_.cholmod_penalty * (hmax > 0.0 ? hmax : 1.0);
    UpperCsc upper;
    AssemblePenalisedUpper(pr, layout_, rho_, &upper);
    context_ = std::make_unique<CholmodContext>();
    std::string why;
    ILC_CHECK_ARGUMENT(context_->Factor(upper, &why), "NormOptimalIlc (cholmod): ", why,
                       "; the problem is singular (some input changes no weighted error and is "
                       "not weighted by S or R)");
    summary->factor_nonzeros = context_->FactorNonzeros();
    g_.resize(nv);
    z_.resize(nv);
    dz_.resize(nv);
    rd_.resize(nv);
    rhs_.resize(nv);
    lambda_.resize(nr);
    rp_.resize(nr);
    tmp_.resize(nr);
    work_.resize(nv);
  }

  void Solve(const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
             const Eigen::Ref<const Eigen::VectorXd>& /*y*/, Eigen::VectorXd* du,
             NormOptimalSummary* summary) override {
    using T = NormOptimalSummary::Termination;
    LinearTerm(*pr_, layout_, u, e, &g_);
    const double g_scale = std::max(g_.cwiseAbs().maxCoeff(), 1e-300);
    z_.setZero();
    lambda_.setZero();
    rd_ = g_;
    rp_.setZero();
    double residual = 0.0;
    int steps = 0;
    for (;;) {
      const double z_scale = std::max(z_.cwiseAbs().maxCoeff(), 1e-300);
      residual = std::max(rd_.cwiseAbs().maxCoeff() / g_scale, rp_.cwiseAbs().maxCoeff() / z_scale);
      if (steps > 0 && residual <= options_.cholmod_tolerance) break;
      if (g_.cwiseAbs().maxCoeff() == 0.0) break;  // du = 0 exactly
      if (steps >= options_.cholmod_max_refinements) break;
      // [H E^T; E -1/rho] [dz; dl] = [rd; rp]  =>  M dz = rd + rho E^T rp, dl = rho (E dz - rp).
      ApplyConstraintsTranspose(*pr_, layout_, rp_, &rhs_);
      rhs_ *= rho_;
      rhs_ += rd_;
      if (!context_->Solve(rhs_, &dz_)) {
        summary->termination = T::kFailed;
        summary->message = "cholmod_solve2 failed";
        du->setZero(pr_->free_inputs * pr_->m);
        return;
      }
      z_ += dz_;
      ApplyConstraints(*pr_, layout_, dz_, &tmp_);
      lambda_ += rho_ * (tmp_ - rp_);
      ++steps;
      ApplyHessian(*pr_, layout_, z_, &rd_);
      ApplyConstraintsTranspose(*pr_, layout_, lambda_, &work_);
      rd_ = g_ - rd_ - work_;
      ApplyConstraints(*pr_, layout_, z_, &rp_);
      rp_ = -rp_;
    }
    ExtractInputs(*pr_, layout_, z_, du);
    summary->iterations = steps;
    summary->residual = residual;
    summary->termination =
        residual <= options_.cholmod_tolerance || steps == 0 ? T::kSolved : T::kMaxIterations;
    if (summary->termination == T::kMaxIterations) {
      summary->message = "KKT residual " + std::to_string(residual) + " after " +
                         std::to_string(steps) + " refinement steps";
    }
  }

 private:
  NormOptimalOptions options_;
  const NormOptimalProblem* pr_ = nullptr;
  SparseQpLayout layout_;
  double rho_ = 1.0;
  std::unique_ptr<CholmodContext> context_;
  Eigen::VectorXd g_, z_, dz_, rd_, rhs_, lambda_, rp_, tmp_, work_;
};

}  // namespace

std::unique_ptr<Backend> MakeCholmodBackend(const NormOptimalOptions& options) {
  return std::make_unique<CholmodBackend>(options);
}

}  // namespace ilc::design::internal
