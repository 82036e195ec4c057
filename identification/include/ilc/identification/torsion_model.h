#pragma once
// A torsional link mode lumped to one degree of freedom (ilc::LumpedTorsion
// of ilc/core/mechanics.h: two columns in series, the twist phi = ph3 + ph4,
// its projected inertia, damping and couplings) as the identification data
// of the one-degree-of-freedom TorsionalLinkMode of drive_models.h, and the
// height law of the column stiffnesses.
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
// 0.06 % and 0.05 % (tests/studies/robot_logs_test.cpp).
// CoupledTorsionData forms u and w from a log.

#include <Eigen/Core>
#include <string>

#include "ilc/core/mechanics.h"
#include "ilc/identification/drive_data.h"

namespace ilc::identification {

/// The lumped mode (ilc/core/mechanics.h); the robot builds it from its
/// mass model (ilc::robot::LumpedTorsionMode).
using LumpedTorsion = ::ilc::LumpedTorsion;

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

using ::ilc::SeriesTorsionStiffness;

/// The height law's constants from a k_t identified at lifts z3, z4 with
/// the ratio k4 / k3 known (a single height cannot separate them):
///   k3 = k_t ((l0 + z3) + (l0 + z4) / ratio) / l0,  k4 = ratio k3.
/// Returns (k3, k4), N m/rad; the relative uncertainty is that of k_t.
/// @throws std::invalid_argument unless k_t, ratio, l0 > 0.
Eigen::Vector2d TorsionHeightLaw(double k_t, double z3, double z4, double k4_over_k3,
                                 double l0 = 1.0);

}  // namespace ilc::identification
