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
//
// Coupled base motion. The columns' axes are offset from Joint 2's (the
// geometry's c3, c4), and the twist swings the carriage and the arms
// through the mass matrix: the twist's row of paper eq. (7), linearised
// at a posture at rest (the velocity terms are second order),
//   I phi'' + sum_j b_j q_lj'' + d_t phi' + k_t phi = 0,
//   b_j = c^T M_p,j (j over the six joints' load coordinates),
// with every q_lj measured (link-side encoders, or the tracker for the
// carriage), is TorsionalLinkMode exactly in w = phi + u, u = sum_j beta_j
// q_lj, beta_j = b_j / I:
//   I w'' = -k_t (w - u) - d_t (w' - u'),
// input u and output w = psi - q_l2 + u (psi = q_l2 + phi the hand yaw).
// With th2 alone as input (b_j = 0 for j != 2, b_2 = I) k_t comes out
// 1.5 % low and d_t 57 % high at the top with Joint 6 extended, and 8 %
// low with both hands retracted (b/I = 0.974); with all six couplings
// 0.06 % and 0.05 % (tests/identification/robot_logs_test.cpp).
// CoupledTorsionData forms u and w from a log.

#include <Eigen/Core>
#include <string>

#include "ilc/core/robot/model.h"
#include "ilc/identification/drive_data.h"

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
  /// beta_j = c^T M_p,j / I of the six joints' load coordinates (x1, th2,
  /// z3, z4, b5, b6; units rad/m for x1, z3, z4 and 1 otherwise);
  /// joint_coupling[1] = base_coupling.
  Eigen::Matrix<double, 6, 1> joint_coupling = Eigen::Matrix<double, 6, 1>::Zero();
};

/// The lumped mode of `model` at load posture q (8, ph3 = ph4 = 0).
LumpedTorsion LumpedTorsionMode(const robot::RobotModel& model, const robot::Vector8& q);

/// The identification data of TorsionalLinkMode with the coupled base
/// motion (file comment): input u = sum_j beta_j q_lj, output
/// w = hand_yaw - q_l2 + u, rad.
/// @param joint_positions n x 6 load-side positions q_l1 .. q_l6 (m or rad).
/// @param hand_yaw n samples of the hand yaw psi, rad.
/// @param sample_time s, > 0.
/// @throws std::invalid_argument on mismatched sizes, n < 2 or Ts <= 0.
DriveData CoupledTorsionData(const LumpedTorsion& mode,
                             const Eigen::Ref<const Eigen::MatrixXd>& joint_positions,
                             const Eigen::Ref<const Eigen::VectorXd>& hand_yaw, double sample_time,
                             const std::string& name = "torsion");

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
