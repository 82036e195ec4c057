#pragma once
// CompareMatrices(a, b, tol, mode): a gtest AssertionResult that reports the
// worst entry, its index and both values. Absolute mode: |a-b| <= tol.
// Relative mode: |a-b| <= tol * max(|a|, |b|, 1e-300)... scaled by the
// largest magnitude of b so entries near zero do not blow up. NaN in either
// matrix fails unless both are NaN at the same place.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <sstream>

namespace ilc::testing {

enum class Tolerance { kAbsolute, kRelative };

template <typename DerivedA, typename DerivedB>
::testing::AssertionResult CompareMatrices(const Eigen::MatrixBase<DerivedA>& a,
                                           const Eigen::MatrixBase<DerivedB>& b, double tol,
                                           Tolerance mode = Tolerance::kAbsolute) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "size mismatch: " << a.rows() << "x" << a.cols()
                                         << " vs " << b.rows() << "x" << b.cols();
  }
  const double scale = mode == Tolerance::kRelative
                           ? std::max(b.template cast<double>().cwiseAbs().maxCoeff(), 1e-300)
                           : 1.0;
  double worst = 0.0;
  Eigen::Index wi = 0, wj = 0;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const double x = static_cast<double>(a(i, j)), y = static_cast<double>(b(i, j));
      if (std::isnan(x) || std::isnan(y)) {
        if (std::isnan(x) && std::isnan(y)) continue;
        return ::testing::AssertionFailure() << "NaN mismatch at (" << i << "," << j << "): " << x
                                             << " vs " << y;
      }
      const double err = std::abs(x - y) / scale;
      if (err > worst) {
        worst = err;
        wi = i;
        wj = j;
      }
    }
  }
  if (worst <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << (mode == Tolerance::kRelative ? "relative" : "absolute") << " error " << worst
         << " > " << tol << " at (" << wi << "," << wj << "): " << a(wi, wj) << " vs "
         << b(wi, wj);
}

}  // namespace ilc::testing
