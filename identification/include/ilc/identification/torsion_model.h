#pragma once
// The LCD robot's torsional link mode (spec. section 3) reduced to the
// one-degree-of-freedom TorsionalLinkMode of drive_models.h: reference
// values from the robot's mass model, and the height law of the column
// stiffnesses.
//
// Reduction. The twists ph3, ph4 of Joints 3 and 4 carry the same torque
// when the inertia between the two columns (Link 3) is small, so the
// static split ph3 = c3 phi, ph4 = c4 phi with c3 = k_t / k_t3(z3),
// c4 = k_t / k_t4(z4) (c3 + c4 = 1) turns the pair into one twist
// phi = ph3 + ph4 on the series spring
//   k_t = (1/k_t3(z3) + 1/k_t4(z4))^-1,   k_t3(z) = k3 l0 / (l0 + z),
//   k_t4(z) = k4 l0 / (l0 + z)                              (spec. sec. 3)
// with the projected (Rayleigh) inertia and damping
//   I = c^T M_pp(q) c,   d_t = c3^2 d3 + c4^2 d4,
// M_pp the (ph3, ph4) block of the mass matrix M(q) (paper eq. 7). The
// base coupling b = c^T M_p,th2 is the inertia through which Joint 2's
// acceleration drives the twist; the model assumes b = I (the assembly
// turns about one axis), and LumpedTorsion::base_coupling reports b / I.

#include <Eigen/Core>

#include "ilc/core/robot/model.h"

namespace ilc::identification {

/// The lumped torsional mode at one posture (see the file comment).
struct LumpedTorsion {
  double stiffness = 0.0;                           ///< k_t, N m/rad
  double damping = 0.0;                             ///< d_t, N m s/rad
  double inertia = 0.0;                             ///< I, kg m^2
  double base_coupling = 0.0;                       ///< b / I, 1
  double frequency_hz = 0.0;                        ///< sqrt(k_t / I) / (2 pi), Hz
  double damping_ratio = 0.0;                       ///< d_t / (2 sqrt(k_t I)), 1
  Eigen::Vector2d split = Eigen::Vector2d::Zero();  ///< c3, c4
};

/// The lumped mode of `model` at load posture q (8, ph3 = ph4 = 0).
LumpedTorsion LumpedTorsionMode(const robot::RobotModel& model, const robot::Vector8& q);

/// Series stiffness k_t of the columns at lifts z3, z4 (m) for k3, k4
/// (N m/rad) and l0 (m), spec. section 3.
/// @throws std::invalid_argument unless k3, k4, l0 > 0 and l0 + z > 0.
double SeriesTorsionStiffness(double k3, double k4, double l0, double z3, double z4);

/// The height law's constants from a k_t identified at lifts z3, z4 with
/// the ratio k4 / k3 known (a single height cannot separate them):
///   k3 = k_t ((l0 + z3) + (l0 + z4) / ratio) / l0,  k4 = ratio k3.
/// Returns (k3, k4), N m/rad; the relative uncertainty is that of k_t.
/// @throws std::invalid_argument unless k_t, ratio, l0 > 0.
Eigen::Vector2d TorsionHeightLaw(double k_t, double z3, double z4, double k4_over_k3,
                                 double l0 = 1.0);

}  // namespace ilc::identification
