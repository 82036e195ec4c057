#include "ilc/studies/hand_height.h"

#include <stdexcept>

#include "ilc/core/errors.h"

namespace ilc::studies {

HandHeightRange HandHeights(const robot::RobotParameters& parameters) {
  const double low = parameters.geometry.base_height;
  return {low, low + 2.0 * parameters.geometry.lift_max};
}

void CheckHandHeight(const robot::RobotParameters& parameters, double height_m,
                     const std::string& what, const std::string& parameter_file) {
  const HandHeightRange range = HandHeights(parameters);
  if (!(height_m >= range.low_m - 1e-12 && height_m <= range.high_m + 1e-12)) {
    throw std::invalid_argument(internal::Concat(what, " ", height_m, " m is outside [",
                                                 range.low_m, ", ", range.high_m,
                                                 "] m, the hand height range of ", parameter_file));
  }
}

}  // namespace ilc::studies
