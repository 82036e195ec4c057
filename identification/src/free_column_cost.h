#pragma once
// Forward-mode automatic differentiation of a shooting interval's residuals
// along the columns the solver uses only (private to ilc::identification).
//
// ceres::AutoDiffCostFunction<F, DYNAMIC, P, S, S> propagates a Jet of
// P + 2 S derivatives through every RK4 step, one per parameter whether it
// is free or held (a SubsetManifold drops the held columns only after they
// are computed). With 18 gear parameters of which 4 are free the Jacobian
// costs 4 times what it needs. FreeColumnCost seeds the free parameters and
// every node state only, in passes of N derivatives, and writes zeros in
// the held parameters' columns (which the manifold ignores). The residuals
// and every column computed are those of AutoDiffCostFunction to the bit:
// a Jet's derivative components are computed independently of each other
// and of the Jet's length.

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace ilc::identification::internal {

/// F: a functor with operator()(z, s, s_next, r) (has_next) or (z, s, r),
/// templated on the scalar. P parameters (a block of size P), S states per
/// node block; `free` (size P) marks the parameters whose columns are used.
template <typename F, int P, int S, int N>
class FreeColumnCost final : public ceres::CostFunction {
 public:
  FreeColumnCost(F* functor, int num_residuals, bool has_next, const std::vector<bool>& free)
      : functor_(functor), has_next_(has_next) {
    set_num_residuals(num_residuals);
    mutable_parameter_block_sizes()->push_back(P);
    mutable_parameter_block_sizes()->push_back(S);
    if (has_next) mutable_parameter_block_sizes()->push_back(S);
    for (int j = 0; j < P; ++j) {
      if (free[static_cast<std::size_t>(j)]) free_.push_back(j);
    }
  }
  ~FreeColumnCost() override { delete functor_; }
  FreeColumnCost(const FreeColumnCost&) = delete;
  FreeColumnCost& operator=(const FreeColumnCost&) = delete;

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int blocks = has_next_ ? 3 : 2;
    bool any = false;
    if (jacobians != nullptr) {
      for (int b = 0; b < blocks; ++b) any = any || jacobians[b] != nullptr;
    }
    if (!any) return Call(parameters[0], parameters[1], has_next_ ? parameters[2] : nullptr, residuals);

    // The columns: (block, index) of every free parameter and node state
    // whose Jacobian block is asked for.
    std::array<std::pair<int, int>, P + 2 * S> columns;
    std::size_t total = 0;
    if (jacobians[0] != nullptr) {
      for (int j : free_) columns[total++] = {0, j};
    }
    for (int b = 1; b < blocks; ++b) {
      if (jacobians[b] == nullptr) continue;
      for (int j = 0; j < S; ++j) columns[total++] = {b, j};
    }
    const int nr = num_residuals();
    for (int b = 0; b < blocks; ++b) {
      if (jacobians[b] != nullptr) std::fill_n(jacobians[b], nr * (b == 0 ? P : S), 0.0);
    }
    using J = ceres::Jet<double, N>;
    std::array<J, P> z;
    std::array<J, S> s, s_next;
    // One buffer per thread, grown to the longest interval: no allocation
    // per evaluation.
    thread_local std::vector<J> r;
    if (r.size() < static_cast<std::size_t>(nr)) r.resize(static_cast<std::size_t>(nr));
    if (total == 0) return Call(parameters[0], parameters[1], has_next_ ? parameters[2] : nullptr, residuals);
    for (std::size_t first = 0; first < total; first += N) {
      for (int j = 0; j < P; ++j) z[static_cast<std::size_t>(j)] = J(parameters[0][j]);
      for (int j = 0; j < S; ++j) {
        s[static_cast<std::size_t>(j)] = J(parameters[1][j]);
        if (has_next_) s_next[static_cast<std::size_t>(j)] = J(parameters[2][j]);
      }
      const std::size_t last = std::min(total, first + N);
      for (std::size_t c = first; c < last; ++c) {
        const auto [b, j] = columns[c];
        const int k = static_cast<int>(c - first);
        const std::size_t jj = static_cast<std::size_t>(j);
        (b == 0 ? z[jj] : b == 1 ? s[jj] : s_next[jj]).v[k] = 1.0;
      }
      if (!Call(z.data(), s.data(), has_next_ ? s_next.data() : nullptr, r.data())) return false;
      if (first == 0) {
        for (int i = 0; i < nr; ++i) residuals[i] = r[static_cast<std::size_t>(i)].a;
      }
      for (std::size_t c = first; c < last; ++c) {
        const auto [b, j] = columns[c];
        const int k = static_cast<int>(c - first);
        const int size = b == 0 ? P : S;
        double* jac = jacobians[b];
        for (int i = 0; i < nr; ++i) jac[i * size + j] = r[static_cast<std::size_t>(i)].v[k];
      }
    }
    return true;
  }

 private:
  template <typename T>
  bool Call(const T* z, const T* s, const T* s_next, T* r) const {
    return has_next_ ? (*functor_)(z, s, s_next, r) : (*functor_)(z, s, r);
  }

  F* functor_;
  bool has_next_;
  std::vector<int> free_;
};

}  // namespace ilc::identification::internal
