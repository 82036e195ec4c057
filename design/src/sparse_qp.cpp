// The states-as-variables QP shared by the CHOLMOD and Ipopt backends.
#include "norm_optimal_internal.h"

namespace ilc::design::internal {

SparseQpLayout MakeSparseQpLayout(const NormOptimalProblem& pr) {
  SparseQpLayout L;
  const auto size = static_cast<std::size_t>(pr.N + 1);
  L.v.assign(size, -1);
  L.y.assign(size, -1);
  L.x.assign(size, -1);
  L.dynamics_row.assign(size, -1);
  L.output_row.assign(size, -1);
  Eigen::Index col = 0, row = 0;
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (pr.HasInput(k)) {
      L.v[i] = col;
      col += pr.m;
    }
    if (pr.HasOutput(k)) {
      L.y[i] = col;
      col += pr.p;
      L.output_row[i] = row;
      row += pr.p;
    }
    if (k + 1 < pr.N) {
      L.x[i + 1] = col;
      col += pr.n;
      L.dynamics_row[i] = row;
      row += pr.n;
    }
  }
  L.variables = col;
  L.rows = row;
  return L;
}

namespace {
void AddBlock(const Eigen::MatrixXd& M, Eigen::Index row, Eigen::Index col, double sign,
              std::vector<Eigen::Triplet<double>>* t) {
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      if (M(i, j) != 0.0) t->emplace_back(static_cast<int>(row + i), static_cast<int>(col + j), sign * M(i, j));
    }
  }
}
}  // namespace

void ConstraintTriplets(const NormOptimalProblem& pr, const SparseQpLayout& L,
                        std::vector<Eigen::Triplet<double>>* t) {
  t->clear();
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const LiftedSystem& sys = pr.system;
    if (L.dynamics_row[i] >= 0) {
      const Eigen::Index row = L.dynamics_row[i];
      for (Eigen::Index c = 0; c < pr.n; ++c) t->emplace_back(static_cast<int>(row + c), static_cast<int>(L.x[i + 1] + c), 1.0);
      if (L.x[i] >= 0) AddBlock(sys.A(k), row, L.x[i], -1.0, t);
      if (L.v[i] >= 0) AddBlock(sys.B(k), row, L.v[i], -1.0, t);
    }
    if (L.output_row[i] >= 0) {
      const Eigen::Index row = L.output_row[i];
      for (Eigen::Index c = 0; c < pr.p; ++c) t->emplace_back(static_cast<int>(row + c), static_cast<int>(L.y[i] + c), 1.0);
      if (L.x[i] >= 0) AddBlock(sys.C(k), row, L.x[i], -1.0, t);
      if (L.v[i] >= 0) AddBlock(sys.D(k), row, L.v[i], -1.0, t);
    }
  }
}

void HessianLowerTriplets(const NormOptimalProblem& pr, const SparseQpLayout& L,
                          std::vector<Eigen::Triplet<double>>* t) {
  t->clear();
  auto add_lower = [t](const Eigen::MatrixXd& M, Eigen::Index offset) {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      for (Eigen::Index i = j; i < M.rows(); ++i) {
        if (M(i, j) != 0.0) t->emplace_back(static_cast<int>(offset + i), static_cast<int>(offset + j), M(i, j));
      }
    }
  };
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (L.v[i] >= 0 && !pr.SR.IsZero()) add_lower(pr.SR.At(k - pr.d), L.v[i]);
    if (L.y[i] >= 0) add_lower(pr.Q.At(k), L.y[i]);
  }
}

void LinearTerm(const NormOptimalProblem& pr, const SparseQpLayout& L,
                const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& e,
                Eigen::VectorXd* g) {
  g->setZero(L.variables);
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (L.y[i] >= 0) g->segment(L.y[i], pr.p).noalias() = pr.Q.At(k) * e.segment(k * pr.p, pr.p);
    if (L.v[i] >= 0 && !pr.R.IsZero()) {
      const Eigen::Index in = k - pr.d;
      g->segment(L.v[i], pr.m).noalias() = -pr.R.At(in) * u.segment(in * pr.m, pr.m);
    }
  }
}

void ExtractInputs(const NormOptimalProblem& pr, const SparseQpLayout& L,
                   const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* du) {
  du->resize(pr.free_inputs * pr.m);
  for (Eigen::Index in = 0; in < pr.free_inputs; ++in) {
    du->segment(in * pr.m, pr.m) = z.segment(L.v[static_cast<std::size_t>(in + pr.d)], pr.m);
  }
}

}  // namespace ilc::design::internal
