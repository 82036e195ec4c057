#pragma once
// Reads tests/core/data/filter_reference.txt (made by
// data/make_filter_reference.py): blocks "<name> <rows> <cols>" followed by
// the values row by row.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

namespace ilc::testing {

class FilterReference {
 public:
  static const FilterReference& Get() {
    static const FilterReference reference(std::string(ILC_TEST_DATA_DIR) +
                                           "/filter_reference.txt");
    return reference;
  }

  const Eigen::MatrixXd& operator[](const std::string& name) const {
    const auto it = blocks_.find(name);
    if (it == blocks_.end()) throw std::out_of_range("no reference block '" + name + "'");
    return it->second;
  }
  bool Has(const std::string& name) const { return blocks_.count(name) != 0; }

 private:
  explicit FilterReference(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::string name;
    while (in >> name) {
      if (name[0] == '#') {
        std::getline(in, name);
        continue;
      }
      Eigen::Index rows = 0, cols = 0;
      in >> rows >> cols;
      Eigen::MatrixXd m(rows, cols);
      for (Eigen::Index i = 0; i < rows; ++i) {
        for (Eigen::Index j = 0; j < cols; ++j) in >> m(i, j);
      }
      if (!in) throw std::runtime_error("bad block '" + name + "' in " + path);
      blocks_[name] = m;
    }
  }
  std::map<std::string, Eigen::MatrixXd> blocks_;
};

/// |a - b| <= tol * |b| for every entry (exact where b == 0).
inline ::testing::AssertionResult ElementwiseRelative(const Eigen::MatrixXd& a,
                                                      const Eigen::MatrixXd& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << "size mismatch: " << a.rows() << "x" << a.cols()
                                         << " vs " << b.rows() << "x" << b.cols();
  }
  double worst = 0.0;
  Eigen::Index wi = 0, wj = 0;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const double diff = std::abs(a(i, j) - b(i, j));
      double err = b(i, j) == 0.0 ? (diff == 0.0 ? 0.0 : INFINITY) : diff / std::abs(b(i, j));
      if (std::isnan(err)) err = INFINITY;
      if (err > worst) {
        worst = err;
        wi = i;
        wj = j;
      }
    }
  }
  if (worst <= tol) return ::testing::AssertionSuccess() << "worst relative error " << worst;
  return ::testing::AssertionFailure()
         << "relative error " << worst << " > " << tol << " at (" << wi << "," << wj
         << "): " << a(wi, wj) << " vs " << b(wi, wj);
}

}  // namespace ilc::testing
