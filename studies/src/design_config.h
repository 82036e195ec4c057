#pragma once
// Parsing of the design entries that the learning-design file
// (learning_workflow.h) and the LTI sandbox config (lti_sandbox.h) share:
// the inversion of a learning filter and the Q-filter. Errors are
// ilc::InputError at the offending key (file, line, field).

#include <nlohmann/json_fwd.hpp>

#include "ilc/io/config.h"
#include "ilc/design/serial_ilc.h"
#include "ilc/design/zpetc.h"

namespace ilc::studies {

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
/// constant pad): one rule for every file that holds a Q filter. The
/// filter is built once to check it at sample_time (s).
design::QFilterOptions ParseQFilterOptions(const ConfigNode& node, double sample_time);

/// The same keys written from options (the inverse of ParseQFilterOptions).
nlohmann::json QFilterOptionsJson(const design::QFilterOptions& options);

}  // namespace ilc::studies
