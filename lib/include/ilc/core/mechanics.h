#pragma once
// Plain model types of flexible mechanisms, shared by the robot simulation
// (which builds them from its parameters), the learning laws (which design
// filters from an equivalent drive) and the estimators (which identify a
// torsional mode). Nothing here knows the robot.

#include <Eigen/Core>

namespace ilc {

/// Equivalent single-stage elastic drive (Tsai et al., eq. (4)) of a
/// two-stage drive with gear ratios N1, N2:
///   N_eq = N1 N2, J_eq = J_m + J_i / N1^2, d_eq = d_m + d_i / N1^2,
///   k_req = (1 / (k_r1 N2^2) + 1 / k_r2)^-1,
///   d_req = (1 / (d_r1 N2^2) + 1 / d_r2)^-1.
/// Units: n_eq motor rad per load unit; j_eq (kg m^2), d_eq (N m s/rad)
/// motor side; k_req (N m/rad or N/m), d_req (N m s/rad or N s/m) load
/// side.
struct EquivalentDrive {
  double n_eq = 0.0;
  double j_eq = 0.0;
  double d_eq = 0.0;
  double k_req = 0.0;
  double d_req = 0.0;
  double dl = 0.0;   ///< load-side viscous damping (unchanged)
  double fmc = 0.0;  ///< motor Coulomb friction (the intermediate's is dropped)
  double flc = 0.0;  ///< load Coulomb friction
};

/// A torsional link mode lumped to one degree of freedom at one posture:
/// the twist phi = ph3 + ph4 of two columns in series,
///   I phi'' + sum_j b_j q_lj'' + d_t phi' + k_t phi = 0,
/// with b_j = beta_j I the inertial coupling of joint j's load coordinate
/// (Tsai et al., eq. (7), linearised at rest).
struct LumpedTorsion {
  double stiffness = 0.0;                           ///< k_t, N m/rad
  double damping = 0.0;                             ///< d_t, N m s/rad
  double inertia = 0.0;                             ///< I, kg m^2
  double base_coupling = 0.0;                       ///< b / I of Joint 2, 1
  double frequency_hz = 0.0;                        ///< sqrt(k_t / I) / (2 pi), Hz
  double damping_ratio = 0.0;                       ///< d_t / (2 sqrt(k_t I)), 1
  Eigen::Vector2d split = Eigen::Vector2d::Zero();  ///< c3, c4 (c3 + c4 = 1)
  /// beta_j = b_j / I of the six joints' load coordinates (x1, th2, z3,
  /// z4, b5, b6; units rad/m for x1, z3, z4 and 1 otherwise);
  /// joint_coupling[1] = base_coupling.
  Eigen::Matrix<double, 6, 1> joint_coupling = Eigen::Matrix<double, 6, 1>::Zero();
};

/// Series stiffness of two columns whose stiffness falls with the lift z
/// as k l0 / (l0 + z):
///   k_t = (1 / k_t3(z3) + 1 / k_t4(z4))^-1 = l0 / ((l0 + z3) / k3 + (l0 + z4) / k4).
/// k3, k4 in N m/rad, l0, z3, z4 in m.
/// @throws std::invalid_argument unless k3, k4, l0 > 0 and l0 + z > 0.
double SeriesTorsionStiffness(double k3, double k4, double l0, double z3, double z4);

}  // namespace ilc
