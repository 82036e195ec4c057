#pragma once
// Shared pieces of the filter module: the direct form II transposed
// kernels and forward-backward filtering with end extension.

#include <Eigen/Core>

#include "ilc/core/filter.h"

namespace ilc::filter_internal {

/// Cascade of sections (rows [b0 b1 b2 1 a1 a2]) over `in` into `out`
/// (which may equal `in`), n samples, state z of 2 * rows entries.
void RunSos(const Eigen::MatrixXd& sos, const double* in, double* out, Eigen::Index n, double* z);

/// Transfer function b / a (same length m + 1, a[0] == 1) over `in` into
/// `out` (may equal `in`), state z of m entries.
void RunTransferFunction(const Eigen::VectorXd& b, const Eigen::VectorXd& a, const double* in,
                         double* out, Eigen::Index n, double* z);

/// The pad length FiltFilt uses for these options and checks that a
/// signal of `samples` rows is long enough. `who` starts the messages.
/// @throws std::invalid_argument.
Eigen::Index CheckedPadLength(const FiltFiltOptions& options, int default_pad_length,
                              Eigen::Index samples, const char* who);

/// Forward-backward filtering of each column of x: extend by `edge` samples
/// at both ends, run `run(data, n, state)` in place from zi * data[0],
/// reverse, run again from zi * data[0], reverse, and cut the extension.
template <typename Run>
Eigen::MatrixXd ForwardBackward(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Index edge,
                                PadType pad_type, const Eigen::VectorXd& zi, Run&& run) {
  const Eigen::Index n = x.rows();
  if (pad_type == PadType::kNone) edge = 0;
  const Eigen::Index len = n + 2 * edge;
  Eigen::MatrixXd y(n, x.cols());
  Eigen::VectorXd ext(len);
  Eigen::VectorXd state(zi.size());
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    const auto xc = x.col(j);
    const double first = xc(0), last = xc(n - 1);
    ext.segment(edge, n) = xc;
    for (Eigen::Index i = 0; i < edge; ++i) {
      const double left = xc(edge - i), right = xc(n - 2 - i);
      switch (pad_type) {
        case PadType::kOdd:
          ext(i) = 2.0 * first - left;
          ext(edge + n + i) = 2.0 * last - right;
          break;
        case PadType::kEven:
          ext(i) = left;
          ext(edge + n + i) = right;
          break;
        case PadType::kConstant:
          ext(i) = first;
          ext(edge + n + i) = last;
          break;
        case PadType::kNone:
          break;
      }
    }
    state = zi * ext(0);
    run(ext.data(), len, state.data());
    ext.reverseInPlace();
    state = zi * ext(0);
    run(ext.data(), len, state.data());
    ext.reverseInPlace();
    y.col(j) = ext.segment(edge, n);
  }
  return y;
}

}  // namespace ilc::filter_internal
