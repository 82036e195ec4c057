#include "ilc/identification/estimate.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "ilc/core/errors.h"

namespace ilc::identification {

const char* ToString(Termination termination) {
  switch (termination) {
    case Termination::kNotRun:
      return "not run";
    case Termination::kConverged:
      return "converged";
    case Termination::kNoConvergence:
      return "no convergence";
    case Termination::kFailure:
      return "failure";
  }
  return "unknown";
}

ParameterSet EstimatedParameters::ToParameterSet(const ParameterSet& description) const {
  ILC_CHECK_ARGUMENT(estimates.size() == description.size(), "ToParameterSet: ",
                     estimates.size(), " estimates for ", description.size(), " parameters");
  ParameterSet out = description;
  out.SetInitialValues(estimates);
  return out;
}

std::string EstimatedParameters::Table() const {
  std::ostringstream os;
  os << std::setprecision(6);
  for (const ParameterEstimate& p : parameters) {
    os << "  " << std::left << std::setw(8) << p.name << " = " << std::setw(13) << p.estimate;
    if (p.fixed) {
      os << " (fixed)     ";
    } else {
      os << " +- " << std::setw(9) << p.std;
    }
    os << " " << p.unit;
    if (!p.fixed && std::isfinite(p.std) && p.estimate != 0.0) {
      os << "  (" << std::setprecision(3) << 100.0 * p.std / std::abs(p.estimate) << " %)"
         << std::setprecision(6);
    }
    if (p.at_bound) os << "  [at bound]";
    os << "\n";
  }
  return os.str();
}

}  // namespace ilc::identification
