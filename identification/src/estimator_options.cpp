// The checks of the estimators' options (OutputErrorOptions,
// EquationErrorOptions), apart from the estimators that use them: a
// configuration is validated without the solvers (output_error.cpp,
// equation_error.cpp).
#include <nlopt.h>

#include <cmath>
#include <string>

#include "ilc/core/errors.h"
#include "ilc/identification/equation_error.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {

using ::ilc::internal::Concat;

bool OutputErrorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (shooting_interval < 2) return fail(Concat("shooting_interval must be >= 2, got ", shooting_interval));
  if (!(continuity_weight > 0.0) || !std::isfinite(continuity_weight)) {
    return fail(Concat("continuity_weight must be finite and > 0, got ", continuity_weight));
  }
  if (substeps < 1) return fail(Concat("substeps must be >= 1, got ", substeps));
  if (!(continuity_tolerance > 0.0) || !std::isfinite(continuity_tolerance)) {
    return fail(Concat("continuity_tolerance must be finite and > 0, got ", continuity_tolerance));
  }
  if (!(continuation_factor > 1.0) || !std::isfinite(continuation_factor)) {
    return fail(Concat("continuation_factor must be finite and > 1, got ", continuation_factor));
  }
  if (max_continuation_solves < 1) {
    return fail(Concat("max_continuation_solves must be >= 1, got ", max_continuation_solves));
  }
  if (segments < 0) return fail(Concat("segments must be >= 0, got ", segments));
  if (starts < 0) return fail(Concat("starts must be >= 0, got ", starts));
  if (!(start_spread > 1.0) || !std::isfinite(start_spread)) {
    return fail(Concat("start_spread must be finite and > 1, got ", start_spread));
  }
  for (std::size_t c = 0; c < output_noise_std.size(); ++c) {
    if (!(output_noise_std[c] > 0.0) || !std::isfinite(output_noise_std[c])) {
      return fail(Concat("output_noise_std[", c, "] must be finite and > 0, got ",
                         output_noise_std[c]));
    }
  }
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    return fail(Concat("loss_scale must be finite and > 0, got ", loss_scale));
  }
  if (max_iterations < 0) return fail(Concat("max_iterations must be >= 0, got ", max_iterations));
  if (covariance_bandwidth < 0) {
    return fail(Concat("covariance_bandwidth must be >= 0 samples, got ", covariance_bandwidth));
  }
  if (num_threads < 1) return fail(Concat("num_threads must be >= 1, got ", num_threads));
  if (global.enabled) {
    if (global.max_evaluations < 1) {
      return fail(Concat("global.max_evaluations must be >= 1, got ", global.max_evaluations));
    }
    if (global.shooting_interval != 0 && global.shooting_interval < 2) {
      return fail(Concat("global.shooting_interval must be 0 or >= 2, got ",
                         global.shooting_interval));
    }
    if (static_cast<int>(nlopt_algorithm_from_string(global.algorithm.c_str())) < 0) {
      return fail(Concat("global.algorithm '", global.algorithm,
                         "' is not an NLopt algorithm name (e.g. GN_DIRECT_L)"));
    }
  }
  return true;
}

bool EquationErrorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(lowpass_cutoff_hz >= 0.0) || !std::isfinite(lowpass_cutoff_hz)) {
    return fail(Concat("lowpass_cutoff_hz must be finite and >= 0, got ", lowpass_cutoff_hz));
  }
  if (lowpass_order < 1) return fail(Concat("lowpass_order must be >= 1, got ", lowpass_order));
  if (trim_samples < 0) return fail(Concat("trim_samples must be >= 0, got ", trim_samples));
  return true;
}

}  // namespace ilc::identification
