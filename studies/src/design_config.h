#pragma once
// Parsing of the design entries that the learning-design file
// (learning_workflow.h) and the LTI sandbox config (lti_sandbox.h) share:
// the inversion of a learning filter and the Q-filter. Errors are
// ilc::InputError at the offending key (file, line, field).

#include <nlohmann/json_fwd.hpp>

#include "ilc/io/config.h"
#include "ilc/design/norm_optimal.h"
#include "ilc/design/serial_ilc.h"
#include "ilc/design/zpetc.h"

namespace ilc::studies {

/// A message of the design layer in the user's terms: without its leading
/// class or option-struct name ("PlantInverse: x" -> "x",
/// "PlantInverse (exact inverse): x" -> "exact inverse: x").
std::string WithoutApiPrefix(const std::string& message);

/// Keys `inversion` [zpetc] | stable_inversion | exact,
/// `cancellable_zero_radius` in (0, 1] and `extension` [odd_reflection] |
/// hold | zero of a learning-filter map.
design::PlantInverseOptions ParseInversionOptions(const ConfigNode& node);

/// The same keys written from options (the inverse of ParseInversionOptions).
nlohmann::json InversionOptionsJson(const design::PlantInverseOptions& options);

/// A Q-filter map: `type` butterworth | continuous | none, `order`,
/// `cutoff_hz` (below Nyquist), `numerator`/`denominator` (continuous, in
/// s), `zero_phase`, `pad` constant | odd | even | none. Absent keys take
/// the defaults of design::QFilterOptions (5th order, 2 Hz, zero phase,
/// constant pad): one rule for every file that holds a Q filter. Checked
/// by QFilterOptions::IsValid at sample_time (s), the error at the key of
/// the offending field.
design::QFilterOptions ParseQFilterOptions(const ConfigNode& node, double sample_time);

/// The same keys written from options (the inverse of ParseQFilterOptions).
nlohmann::json QFilterOptionsJson(const design::QFilterOptions& options);

/// A `solver:` map: the numerical options of the norm-optimal backends,
/// one section per backend, every key optional (absent keys keep the value
/// in *options):
///
///   solver:
///     riccati: {stationary_tolerance: 1e-12}
///     cholmod: {penalty: 1e6, tolerance: 1e-13, max_refinements: 30}
///     dense:   {max_entries: 16000000}
///     ipm:     {tolerance: 1e-10, max_iterations: 100, warm_start: true}
///     ipopt:   {tolerance: 1e-9, max_iterations: 500, warm_start: true,
///               mehrotra: true, print_level: 0, block_samples: 0,
///               linear_solver: mumps, options: {bound_relax_factor: 0}}
///
/// Each key maps onto one field of design::NormOptimalOptions (the table in
/// design_config.cpp); every condition is NormOptimalOptions::IsValid's,
/// reported at the key that breaks it. ipopt.options are Ipopt's own
/// options by name, typed and range-checked by Ipopt's registry.
void ParseSolverOptions(const ConfigNode& node, design::NormOptimalOptions* options);

/// The same map written from options, every key (the inverse of
/// ParseSolverOptions).
nlohmann::json SolverOptionsJson(const design::NormOptimalOptions& options);

}  // namespace ilc::studies
