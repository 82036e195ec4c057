#pragma once
// Parsing of the design entries that the learning-design file
// (learning_workflow.h) and the LTI sandbox config (lti_sandbox.h) share:
// the inversion of a learning filter and the Q-filter. Errors are
// ilc::InputError at the offending key (file, line, field).

#include <optional>

#include "ilc/io/config.h"
#include "ilc/design/serial_ilc.h"
#include "ilc/design/zpetc.h"

namespace ilc::studies {

/// Keys `inversion` [zpetc] | stable_inversion | exact,
/// `cancellable_zero_radius` in (0, 1] and `extension` [odd_reflection] |
/// hold | zero of a learning-filter map.
design::PlantInverseOptions ParseInversionOptions(const ConfigNode& node);

/// A Q-filter map: `type` butterworth | continuous | none, `order` [5],
/// `cutoff_hz` (below Nyquist; `default_cutoff_hz` if absent, required if
/// that is empty), `numerator`/`denominator` (continuous, in s),
/// `zero_phase` [true], `pad` [constant] | odd | even | none. The filter is
/// built once to check it at sample_time (s).
design::QFilterOptions ParseQFilterOptions(const ConfigNode& node, double sample_time,
                                   std::optional<double> default_cutoff_hz);

}  // namespace ilc::studies
