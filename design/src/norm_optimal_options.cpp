#include "ilc/design/norm_optimal.h"

// The norm-optimal problem's data and their checks (Weight,
// NormOptimalConstraints, NormOptimalOptions::IsValid), apart from the
// solver that uses them (norm_optimal.cpp, the backends): a configuration
// is validated without the solvers.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "ilc/core/errors.h"

namespace ilc::design {
namespace {

using ::ilc::internal::Fail;

}  // namespace

// ---------------------------------------------------------------- Weight

Weight Weight::Diagonal(const Eigen::Ref<const Eigen::VectorXd>& d) {
  Weight w;
  w.blocks_.push_back(d.asDiagonal());
  return w;
}

Weight Weight::Block(const Eigen::Ref<const Eigen::MatrixXd>& block) {
  Weight w;
  w.blocks_.emplace_back(block);
  return w;
}

Weight Weight::DiagonalPerSample(const Eigen::Ref<const Eigen::MatrixXd>& d) {
  Weight w;
  w.blocks_.reserve(static_cast<std::size_t>(d.cols()));
  for (Eigen::Index k = 0; k < d.cols(); ++k) w.blocks_.push_back(d.col(k).asDiagonal());
  return w;
}

Weight Weight::BlockPerSample(std::vector<Eigen::MatrixXd> blocks) {
  Weight w;
  w.blocks_ = std::move(blocks);
  return w;
}

bool Weight::IsValid(Eigen::Index channels, Eigen::Index samples, std::string* why) const {
  if (blocks_.empty()) return true;
  if (blocks_.size() != 1 && static_cast<Eigen::Index>(blocks_.size()) != samples) {
    return Fail(
        why, ::ilc::internal::Concat("needs 1 or N = ", samples, " blocks, got ", blocks_.size()));
  }
  for (std::size_t k = 0; k < blocks_.size(); ++k) {
    const Eigen::MatrixXd& b = blocks_[k];
    if (b.rows() != channels || b.cols() != channels) {
      return Fail(why, ::ilc::internal::Concat("block at sample ", k, " must be ", channels, "x",
                                               channels, ", got ", b.rows(), "x", b.cols()));
    }
    if (!b.allFinite()) {
      return Fail(why,
                  ::ilc::internal::Concat("block at sample ", k, " holds NaN or infinite entries"));
    }
    const double scale = b.cwiseAbs().maxCoeff();
    if ((b - b.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
      return Fail(why, ::ilc::internal::Concat("block at sample ", k, " is not symmetric"));
    }
    if (scale > 0.0) {
      const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(b, Eigen::EigenvaluesOnly)
                              .eigenvalues()
                              .minCoeff();
      if (lmin < -1e-12 * scale) {
        return Fail(
            why, ::ilc::internal::Concat("block at sample ", k,
                                         " is not positive semidefinite (eigenvalue ", lmin, ")"));
      }
    }
  }
  return true;
}

// ------------------------------------------------------------ Constraints

bool NormOptimalConstraints::IsValid(Eigen::Index inputs, Eigen::Index outputs,
                                     std::string* why) const {
  auto check = [&](const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, Eigen::Index size,
                   const char* lo_name, const char* hi_name) {
    for (const auto* v : {&lo, &hi}) {
      const char* name = v == &lo ? lo_name : hi_name;
      if (v->size() != 0 && v->size() != size) {
        return Fail(why, ::ilc::internal::Concat(name, " must be empty or have ", size,
                                                 " entries, got ", v->size()));
      }
      if (v->hasNaN()) return Fail(why, ::ilc::internal::Concat(name, " holds NaN"));
    }
    if (lo.size() != 0 && hi.size() != 0) {
      for (Eigen::Index c = 0; c < size; ++c) {
        if (lo[c] > hi[c]) {
          return Fail(why, ::ilc::internal::Concat(lo_name, "[", c, "] = ", lo[c], " exceeds ",
                                                   hi_name, "[", c, "] = ", hi[c]));
        }
      }
    }
    return true;
  };
  return check(u_min, u_max, inputs, "u_min", "u_max") &&
         check(rate_min, rate_max, inputs, "rate_min", "rate_max") &&
         check(y_min, y_max, outputs, "y_min", "y_max");
}

// ----------------------------------------------------------------- Options

const char* ToString(NormOptimalBackend backend) {
  return NameOf(kNormOptimalBackendNames, backend).data();
}

bool NormOptimalOptions::IsValid(std::string* why) const {
  if (!(riccati_stationary_tolerance >= 0.0 && riccati_stationary_tolerance <= 1e-6)) {
    return Fail(why,
                ::ilc::internal::Concat("riccati_stationary_tolerance must lie in [0, 1e-6], got ",
                                        riccati_stationary_tolerance));
  }
  if (riccati_pack_min_bytes < -1) {
    return Fail(why, ::ilc::internal::Concat("riccati_pack_min_bytes must be >= -1, got ",
                                             riccati_pack_min_bytes));
  }
  if (!(cholmod_penalty > 0.0) || !std::isfinite(cholmod_penalty)) {
    return Fail(why, ::ilc::internal::Concat("cholmod_penalty must be > 0, got ", cholmod_penalty));
  }
  if (!(cholmod_tolerance > 0.0 && cholmod_tolerance < 1.0)) {
    return Fail(why, ::ilc::internal::Concat("cholmod_tolerance must lie in (0, 1), got ",
                                             cholmod_tolerance));
  }
  if (cholmod_max_refinements < 1) {
    return Fail(why, ::ilc::internal::Concat("cholmod_max_refinements must be >= 1, got ",
                                             cholmod_max_refinements));
  }
  if (max_dense_entries < 1) {
    return Fail(why,
                ::ilc::internal::Concat("max_dense_entries must be >= 1, got ", max_dense_entries));
  }
  if (!(ipm_tolerance > 0.0 && ipm_tolerance <= 1e-2)) {
    return Fail(why,
                ::ilc::internal::Concat("ipm_tolerance must lie in (0, 1e-2], got ", ipm_tolerance));
  }
  if (ipm_max_iterations < 1) {
    return Fail(why, ::ilc::internal::Concat("ipm_max_iterations must be >= 1, got ",
                                             ipm_max_iterations));
  }
  if (!(ipopt_tolerance > 0.0)) {
    return Fail(why, ::ilc::internal::Concat("ipopt_tolerance must be > 0, got ", ipopt_tolerance));
  }
  if (ipopt_max_iterations < 1) {
    return Fail(why, ::ilc::internal::Concat("ipopt_max_iterations must be >= 1, got ",
                                             ipopt_max_iterations));
  }
  if (ipopt_print_level < 0 || ipopt_print_level > 12) {
    return Fail(why, ::ilc::internal::Concat("ipopt_print_level must lie in [0, 12], got ",
                                             ipopt_print_level));
  }
  if (ipopt_block_samples < 0) {
    return Fail(why, ::ilc::internal::Concat("ipopt_block_samples must be >= 0, got ",
                                             ipopt_block_samples));
  }
  if (ipopt_linear_solver.empty()) return Fail(why, "ipopt_linear_solver must not be empty");
  for (const auto& [name, value] : ipopt_options) {
    std::string reason;
    if (!CheckIpoptOption(name, value, &reason)) {
      return Fail(why, ::ilc::internal::Concat("ipopt_options: ", reason));
    }
  }
  return true;
}

}  // namespace ilc::design
