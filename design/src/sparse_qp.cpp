// The states-as-variables QP shared by the CHOLMOD and Ipopt backends.
#include <algorithm>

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
void AddBlock(const Eigen::Ref<const Eigen::MatrixXd>& M, Eigen::Index row, Eigen::Index col,
              double sign, std::vector<Eigen::Triplet<double>>* t) {
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      if (M(i, j) != 0.0)
        t->emplace_back(static_cast<int>(row + i), static_cast<int>(col + j), sign * M(i, j));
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
      for (Eigen::Index c = 0; c < pr.n; ++c)
        t->emplace_back(static_cast<int>(row + c), static_cast<int>(L.x[i + 1] + c), 1.0);
      if (L.x[i] >= 0) AddBlock(sys.A(k), row, L.x[i], -1.0, t);
      if (L.v[i] >= 0) AddBlock(sys.B(k), row, L.v[i], -1.0, t);
    }
    if (L.output_row[i] >= 0) {
      const Eigen::Index row = L.output_row[i];
      for (Eigen::Index c = 0; c < pr.p; ++c)
        t->emplace_back(static_cast<int>(row + c), static_cast<int>(L.y[i] + c), 1.0);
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
        if (M(i, j) != 0.0)
          t->emplace_back(static_cast<int>(offset + i), static_cast<int>(offset + j), M(i, j));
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
                const Eigen::Ref<const Eigen::VectorXd>& u,
                const Eigen::Ref<const Eigen::VectorXd>& e, Eigen::VectorXd* g) {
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

namespace {

// Stage k's block z_k = [v_k, y_k, x_{k+1}]: offset, size and local offsets.
struct StageBlock {
  Eigen::Index offset = -1, size = 0, v = -1, y = -1, x = -1;
};

StageBlock Block(const NormOptimalProblem& pr, const SparseQpLayout& L, Eigen::Index k) {
  const auto i = static_cast<std::size_t>(k);
  StageBlock b;
  Eigen::Index local = 0;
  if (L.v[i] >= 0) {
    b.offset = L.v[i];
    b.v = local;
    local += pr.m;
  }
  if (L.y[i] >= 0) {
    if (b.offset < 0) b.offset = L.y[i];
    b.y = local;
    local += pr.p;
  }
  if (L.x[i + 1] >= 0) {
    if (b.offset < 0) b.offset = L.x[i + 1];
    b.x = local;
    local += pr.n;
  }
  b.size = local;
  return b;
}

}  // namespace

void ApplyConstraints(const NormOptimalProblem& pr, const SparseQpLayout& L,
                      const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* out) {
  out->resize(L.rows);
  const LiftedSystem& sys = pr.system;
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (L.dynamics_row[i] >= 0) {
      auto r = out->segment(L.dynamics_row[i], pr.n);
      r = z.segment(L.x[i + 1], pr.n);
      if (L.x[i] >= 0) r.noalias() -= sys.A(k) * z.segment(L.x[i], pr.n);
      if (L.v[i] >= 0) r.noalias() -= sys.B(k) * z.segment(L.v[i], pr.m);
    }
    if (L.output_row[i] >= 0) {
      auto r = out->segment(L.output_row[i], pr.p);
      r = z.segment(L.y[i], pr.p);
      if (L.x[i] >= 0) r.noalias() -= sys.C(k) * z.segment(L.x[i], pr.n);
      if (L.v[i] >= 0) r.noalias() -= sys.D(k) * z.segment(L.v[i], pr.m);
    }
  }
}

void ApplyConstraintsTranspose(const NormOptimalProblem& pr, const SparseQpLayout& L,
                               const Eigen::Ref<const Eigen::VectorXd>& lambda,
                               Eigen::VectorXd* out) {
  out->setZero(L.variables);
  const LiftedSystem& sys = pr.system;
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (L.dynamics_row[i] >= 0) {
      const auto l = lambda.segment(L.dynamics_row[i], pr.n);
      out->segment(L.x[i + 1], pr.n) += l;
      if (L.x[i] >= 0) out->segment(L.x[i], pr.n).noalias() -= sys.A(k).transpose() * l;
      if (L.v[i] >= 0) out->segment(L.v[i], pr.m).noalias() -= sys.B(k).transpose() * l;
    }
    if (L.output_row[i] >= 0) {
      const auto l = lambda.segment(L.output_row[i], pr.p);
      out->segment(L.y[i], pr.p) += l;
      if (L.x[i] >= 0) out->segment(L.x[i], pr.n).noalias() -= sys.C(k).transpose() * l;
      if (L.v[i] >= 0) out->segment(L.v[i], pr.m).noalias() -= sys.D(k).transpose() * l;
    }
  }
}

void ApplyHessian(const NormOptimalProblem& pr, const SparseQpLayout& L,
                  const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* out) {
  out->setZero(L.variables);
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (L.v[i] >= 0 && !pr.SR.IsZero()) {
      out->segment(L.v[i], pr.m).noalias() = pr.SR.At(k - pr.d) * z.segment(L.v[i], pr.m);
    }
    if (L.y[i] >= 0) out->segment(L.y[i], pr.p).noalias() = pr.Q.At(k) * z.segment(L.y[i], pr.p);
  }
}

double HessianScale(const NormOptimalProblem& pr) {
  double h = 0.0;
  for (Eigen::Index k = 0; k < (pr.Q.IsConstant() ? 1 : pr.N); ++k) {
    h = std::max(h, pr.Q.At(k).diagonal().maxCoeff());
  }
  if (!pr.SR.IsZero()) {
    for (Eigen::Index k = 0; k < (pr.SR.IsConstant() ? 1 : pr.N); ++k) {
      h = std::max(h, pr.SR.At(k).diagonal().maxCoeff());
    }
  }
  return h;
}

void AssemblePenalisedUpper(const NormOptimalProblem& pr, const SparseQpLayout& L, double rho,
                            UpperCsc* out) {
  const LiftedSystem& sys = pr.system;
  const Eigen::Index n = pr.n;
  out->size = L.variables;
  out->column_start.assign(1, 0);
  out->row.clear();
  out->value.clear();
  // Rough reservation: each column holds its diagonal block's upper part
  // and up to n entries of the coupling to the previous stage.
  const Eigen::Index b = pr.m + pr.p + n;
  out->row.reserve(static_cast<std::size_t>(L.variables * (n + b / 2 + 1)));
  out->value.reserve(out->row.capacity());
  Eigen::MatrixXd D_prev, O_prev, D_cur, O_cur, Fd, Fo;
  StageBlock prev, prev_prev;
  // Emits the columns of a finished stage block: the coupling rows of the
  // previous block's states first, then the block's own upper triangle.
  auto emit = [&](const StageBlock& blk, const Eigen::MatrixXd& D, const Eigen::MatrixXd& O,
                  const StageBlock& before) {
    for (Eigen::Index c = 0; c < blk.size; ++c) {
      if (O.size() > 0) {
        for (Eigen::Index r = 0; r < n; ++r) {
          out->row.push_back(static_cast<int>(before.offset + before.x + r));
          out->value.push_back(O(r, c));
        }
      }
      for (Eigen::Index r = 0; r <= c; ++r) {
        out->row.push_back(static_cast<int>(blk.offset + r));
        out->value.push_back(D(r, c));
      }
      out->column_start.push_back(static_cast<int>(out->row.size()));
    }
  };
  for (Eigen::Index k = pr.d; k < pr.N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const StageBlock blk = Block(pr, L, k);
    const bool has_x = L.x[i] >= 0;  // x_k is a variable (in the previous block)
    D_cur.setZero(blk.size, blk.size);
    O_cur.resize(has_x ? n : 0, blk.size);
    O_cur.setZero();
    if (blk.v >= 0 && !pr.SR.IsZero()) D_cur.block(blk.v, blk.v, pr.m, pr.m) += pr.SR.At(k - pr.d);
    if (blk.y >= 0) D_cur.block(blk.y, blk.y, pr.p, pr.p) += pr.Q.At(k);
    if (L.dynamics_row[i] >= 0) {
      // Row block x_{k+1} - A x_k - B v_k: F on z_k, -A on x_k.
      Fd.setZero(n, blk.size);
      if (blk.v >= 0) Fd.middleCols(blk.v, pr.m) = -sys.B(k);
      Fd.middleCols(blk.x, n).setIdentity();
      D_cur.noalias() += rho * Fd.transpose() * Fd;
      if (has_x) {
        O_cur.noalias() -= rho * sys.A(k).transpose() * Fd;
        D_prev.block(prev.x, prev.x, n, n).noalias() += rho * sys.A(k).transpose() * sys.A(k);
      }
    }
    if (L.output_row[i] >= 0) {
      // Row block y_k - C x_k - D v_k.
      Fo.setZero(pr.p, blk.size);
      if (blk.v >= 0) Fo.middleCols(blk.v, pr.m) = -sys.D(k);
      Fo.middleCols(blk.y, pr.p).setIdentity();
      D_cur.noalias() += rho * Fo.transpose() * Fo;
      if (has_x) {
        O_cur.noalias() -= rho * sys.C(k).transpose() * Fo;
        D_prev.block(prev.x, prev.x, n, n).noalias() += rho * sys.C(k).transpose() * sys.C(k);
      }
    }
    if (k > pr.d) emit(prev, D_prev, O_prev, prev_prev);
    prev_prev = prev;
    prev = blk;
    D_prev = D_cur;
    O_prev = O_cur;
  }
  emit(prev, D_prev, O_prev, prev_prev);
}

void ExtractInputs(const NormOptimalProblem& pr, const SparseQpLayout& L,
                   const Eigen::Ref<const Eigen::VectorXd>& z, Eigen::VectorXd* du) {
  du->resize(pr.free_inputs * pr.m);
  for (Eigen::Index in = 0; in < pr.free_inputs; ++in) {
    du->segment(in * pr.m, pr.m) = z.segment(L.v[static_cast<std::size_t>(in + pr.d)], pr.m);
  }
}

}  // namespace ilc::design::internal
