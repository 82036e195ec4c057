#include "ilc/core/mechanics.h"

#include "ilc/core/errors.h"

namespace ilc {

double SeriesTorsionStiffness(double k3, double k4, double l0, double z3, double z4) {
  ILC_CHECK_ARGUMENT(k3 > 0.0 && k4 > 0.0 && l0 > 0.0, "SeriesTorsionStiffness: k3 ", k3, ", k4 ",
                     k4, " and l0 ", l0, " must be > 0");
  ILC_CHECK_ARGUMENT(l0 + z3 > 0.0 && l0 + z4 > 0.0,
                     "SeriesTorsionStiffness: l0 + z must be > 0, "
                     "got z3 ",
                     z3, ", z4 ", z4);
  return l0 / ((l0 + z3) / k3 + (l0 + z4) / k4);
}

}  // namespace ilc
