#pragma once
// The plant: the multibody model of robot/model.h driven by six two-stage
// elastic drives (paper eqs. 1-3, multi-joint form eqs. 7-8), integrated
// with fixed-step classical Runge-Kutta 4.
//
// State x (40): [q (8), q' (8), th_m (6), th_m' (6), th_i (6), unused (6)]
// with q the load coordinates of parameters.h, th_m the motor angles (rad)
// and th_i the intermediate angles (rad). For drive j acting on coordinate
// c = kJointCoordinate[j]:
//   tau_1 = k_r1 (th_m / N1 - th_i) + d_r1 (th_m' / N1 - th_i')
//   tau_2 = k_r2 (th_i / N2 - q_c) + d_r2 (th_i' / N2 - q_c')
//   (J_m + J_i / N1^2) th_m'' = u - d_m th_m' - f_mc sgn(th_m') - tau_1 / N1   (1)
//   0 = tau_1 - tau_2 / N2 - d_i th_i'                                      (2)
//   generalized force on q_c: tau_2 - d_l q_c' - f_lc sgn(q_c')              (3)
// Eq. (2) is the paper's with the intermediate inertia J_i neglected
// (singular perturbation): J_i is tiny (J_i N2^2 <= 0.6 kg m^2 against load
// inertias of 80..3000), and with the stage dampers it forms a mode with a
// real eigenvalue near -(d_r1 N2^2 + d_r2) / (J_i N2^2), about -1.3e5 1/s
// for Joint 6, which an explicit integrator would have to resolve with
// 10 us steps. Without it th_i obeys the first-order balance (2) with time
// constant (d_r1 + d_r2 / N2^2 + d_i) / (k_r1 + k_r2 / N2^2) (~0.5 ms), and
// J_i rides on the motor (J_eq of eq. 4). With both stage dampers and d_i
// zero, (2) is algebraic and th_i is the series-spring position (the state
// entry is then ignored). Both springs, both dampers and the
// two-stage locked-motor mode are kept; only the intermediate's own
// kilohertz mode is dropped.
// sgn(v) is smoothed as v / sqrt(v^2 + v_s^2) (RobotParameters::
// coulomb_velocity_scale on the motor side, divided by N1 N2 on the load
// side).

#include "ilc/robot/model.h"

namespace ilc::robot {

inline constexpr int kStateSize = 40;
using PlantState = Eigen::Matrix<double, kStateSize, 1>;

/// Views into a plant state.
inline auto LoadPosition(PlantState& x) { return x.segment<8>(0); }
inline auto LoadVelocity(PlantState& x) { return x.segment<8>(8); }
inline auto MotorPosition(PlantState& x) { return x.segment<6>(16); }
inline auto MotorVelocity(PlantState& x) { return x.segment<6>(22); }
inline auto IntermediatePosition(PlantState& x) { return x.segment<6>(28); }
inline auto IntermediateVelocity(PlantState& x) { return x.segment<6>(34); }
inline auto LoadPosition(const PlantState& x) { return x.segment<8>(0); }
inline auto LoadVelocity(const PlantState& x) { return x.segment<8>(8); }
inline auto MotorPosition(const PlantState& x) { return x.segment<6>(16); }
inline auto MotorVelocity(const PlantState& x) { return x.segment<6>(22); }
inline auto IntermediatePosition(const PlantState& x) { return x.segment<6>(28); }
inline auto IntermediateVelocity(const PlantState& x) { return x.segment<6>(34); }

/// Preallocated workspace of the integrator.
struct PlantWorkspace {
  RobotData data;
  PlantState k1, k2, k3, k4, tmp;
};

/// x' = f(x, u) for motor torques u (N m, 6).
void PlantDerivative(const RobotModel& model, const PlantState& x, const Vector6& u,
                     RobotData& data, PlantState* xdot);

/// One RK4 step of length h (s) with u held constant.
void StepRk4(const RobotModel& model, const Vector6& u, double h, PlantState& x,
             PlantWorkspace& workspace);

/// Kinetic + potential energy of the whole plant (multibody, motors,
/// intermediates, drive springs, torsion springs, gravity), J.
double TotalEnergy(const RobotModel& model, const PlantState& x, RobotData& data);

/// The state at rest at load position q (ph3 = ph4 = 0 recommended) in
/// static equilibrium: each drive's springs are pre-deflected to carry the
/// load-side static force (gravity on the lifts, torsion-spring forces);
/// `holding_torque` (optional, 6) receives the motor torques that keep it
/// there.
PlantState EquilibriumState(const RobotModel& model, const Vector8& q,
                            Vector6* holding_torque = nullptr);

}  // namespace ilc::robot
