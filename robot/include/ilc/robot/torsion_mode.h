#pragma once
// The robot's torsional link mode lumped to one degree of freedom
// (ilc::LumpedTorsion of ilc/core/mechanics.h) at a posture, from its mass
// model and the height law of the column stiffnesses (docs/robot.md,
// "Torsion").
//
// The twists ph3, ph4 of Joints 3 and 4 carry the same torque when the
// inertia between the two columns (Link 3) is small, so the static split
// ph3 = c3 phi, ph4 = c4 phi with c3 = k_t / k_t3(z3), c4 = k_t / k_t4(z4)
// (c3 + c4 = 1) turns the pair into one twist phi = ph3 + ph4 on the series
// spring
//   k_t = (1/k_t3(z3) + 1/k_t4(z4))^-1,   k_t3(z) = k3 l0 / (l0 + z),
//   k_t4(z) = k4 l0 / (l0 + z),
// with the projected (Rayleigh) inertia and damping
//   I = c^T M_pp(q) c,   d_t = c3^2 d3 + c4^2 d4,
// M_pp the (ph3, ph4) block of the mass matrix M(q) (paper eq. 7), and the
// couplings beta_j = c^T M_p,j / I of every joint's load coordinate.

#include "ilc/core/mechanics.h"
#include "ilc/robot/model.h"

namespace ilc::robot {

/// The lumped mode of `model` at load posture q (8, ph3 = ph4 = 0).
LumpedTorsion LumpedTorsionMode(const RobotModel& model, const Vector8& q);

}  // namespace ilc::robot
