#include "ilc/robot/drives.h"

#include <cmath>

#include "ilc/core/errors.h"

namespace ilc::robot {

EquivalentDrive MakeEquivalentDrive(const DriveParameters& d) {
  ILC_CHECK_ARGUMENT(d.n1 > 0 && d.n2 > 0, "MakeEquivalentDrive: gear ratios must be > 0, got n1 = ",
                     d.n1, ", n2 = ", d.n2);
  ILC_CHECK_ARGUMENT(d.kr1 > 0 && d.kr2 > 0,
                     "MakeEquivalentDrive: stiffnesses must be > 0, got kr1 = ", d.kr1,
                     ", kr2 = ", d.kr2);
  ILC_CHECK_ARGUMENT(d.dr1 >= 0 && d.dr2 >= 0,
                     "MakeEquivalentDrive: transmission damping must be >= 0, got dr1 = ", d.dr1,
                     ", dr2 = ", d.dr2);
  EquivalentDrive e;
  e.n_eq = d.n1 * d.n2;
  e.j_eq = d.jm + d.ji / (d.n1 * d.n1);
  e.d_eq = d.dm + d.di / (d.n1 * d.n1);
  e.k_req = 1.0 / (1.0 / (d.kr1 * d.n2 * d.n2) + 1.0 / d.kr2);
  // Dampers in series: a missing one (0) leaves no damping.
  e.d_req = d.dr1 > 0 && d.dr2 > 0 ? 1.0 / (1.0 / (d.dr1 * d.n2 * d.n2) + 1.0 / d.dr2) : 0.0;
  e.dl = d.dl;
  e.fmc = d.fmc;
  e.flc = d.flc;
  return e;
}

}  // namespace ilc::robot
