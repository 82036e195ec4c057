#pragma once
// The plant-inverse learning filter of the serial ILC, paper eq. (24):
//
//   L(z) = P_eu_hat^-1(z) = P_lu_hat^-1(z) P_mu_hat(z),
//
// for one joint modelled as the nominal equivalent single-stage elastic
// drive (paper eqs. 4-6; docs/robot.md, Elastic drives) with its load,
//
//   J_eq th_m'' + d_eq th_m' = u - (1/N_eq) [k_req (th_m/N_eq - th_l) + d_req (th_m'/N_eq - th_l')]
//   J_l  th_l'' + d_l  th_l' =            k_req (th_m/N_eq - th_l) + d_req (th_m'/N_eq - th_l'),
//
// u the motor torque (N m), th_m the motor angle (rad), th_l the load
// position (rad or m). P_mu and P_lu are the maps to th_m and th_l. L maps
// a load-side error to the motor-side reference correction that removes
// it; in continuous time
//
//   L(s) = th_m / th_l = N_eq (J_l s^2 + (d_l + d_req) s + k_req) / (d_req s + k_req),
//
// the same for the open-loop plant (input u) and for any motor-side
// feedback loop around it (input the motor-side reference r):
// T_l / T_m = P_lu C S / (P_mu C S) = P_lu / P_mu. The same holds exactly in
// discrete time when the plant is discretized by zero-order hold (the
// controller's torque is held over each sample) and the loop is closed on
// the sampled motor angle by any discrete controller. So L is built from
// the ZOH-discretized plant at the controller's sample time and does not
// depend on the gains; the gains only enter the closed loop returned for
// convergence analysis (ClosedLoopConvergence in serial_ilc.h).
//
// P_lu has relative degree 3 in continuous time, so its ZOH discretization
// has two sampling zeros, tending to -2 -/+ sqrt(3) as Ts -> 0 (further out,
// e.g. -4.6, when the damper zero k_req / d_req is near 1/Ts); the outer one
// lies outside the unit circle: the inverse needs ZPETC or stable inversion
// (zpetc.h; ZPETC by default). P_mu (relative degree 2) has a sampling zero
// near z = -1, which becomes a zero of L (harmless).

#include <string>

#include "ilc/core/lti.h"
#include "ilc/core/mechanics.h"
#include "ilc/design/zpetc.h"

namespace ilc::design {

/// The nominal model of one joint: the robot's equivalent drive (n_eq,
/// j_eq, d_eq, k_req, d_req, dl; friction is ignored) plus the load
/// inertia J_l of the configuration (the diagonal entry of the load-side
/// mass matrix, kg m^2 or kg).
struct NominalJointModel {
  EquivalentDrive drive;
  double j_l = 0.0;

  /// False naming the field unless n_eq != 0, j_eq, j_l, k_req > 0,
  /// d_eq, d_req, dl >= 0, all finite.
  bool IsValid(std::string* why) const;
};

/// Motor-side PID on the motor angle error e = r - th_m (rad):
///   u[k] = kp e[k] + ki I[k] + kd (e[k] - e[k-1]) / Ts,  I[k] = I[k-1] + Ts e[k].
/// A cascade of a position P loop (kpp, 1/s) and a velocity PI loop (kv,
/// kvi) is the same controller with kp = kv kpp + kvi, ki = kvi kpp,
/// kd = kv.
struct FeedbackGains {
  double kp = 0.0;  ///< N m/rad
  double ki = 0.0;  ///< N m/(rad s)
  double kd = 0.0;  ///< N m s/rad
  /// False naming the field unless all are finite and >= 0, kp > 0.
  bool IsValid(std::string* why) const;
};

/// Continuous plant of the joint: state [th_m, th_m', th_l, th_l'], input
/// u (N m), outputs [th_m; th_l].
/// @throws std::invalid_argument if !model.IsValid().
StateSpace JointPlant(const NominalJointModel& model);

/// The discrete PID of FeedbackGains: input e, output u, state
/// [I[k-1], e[k-1]]. @throws std::invalid_argument for invalid gains or Ts.
StateSpace PidController(const FeedbackGains& gains, double sample_time);

/// The joint's discrete models at sample time Ts and its learning filter.
struct JointLearningModel {
  /// ZOH discretization of JointPlant: input u, outputs [th_m; th_l].
  StateSpace plant;
  /// The loop closed by PidController on th_m: input the motor-side
  /// reference r (rad), outputs [th_m; th_l] (T_m, T_l).
  StateSpace closed_loop;
  /// L = P_lu^-1 P_mu of eq. (24): the inverse of P_eu = P_lu / P_mu.
  PlantInverse learning_filter;
};

/// Builds JointLearningModel. @throws std::invalid_argument for an invalid
/// model, gains, sample time or inverse options, or an unstable closed
/// loop (naming the largest pole radius).
JointLearningModel BuildJointLearningModel(const NominalJointModel& model,
                                           const FeedbackGains& gains, double sample_time,
                                           const PlantInverseOptions& options = {});

/// Only the learning filter (no controller needed): LearningFilterFromRatio
/// on the ZOH discretization of JointPlant(model) at `sample_time`.
/// @throws std::invalid_argument for an invalid model, sample time or options.
PlantInverse JointLearningFilter(const NominalJointModel& model, double sample_time,
                                 const PlantInverseOptions& options = {});

/// L = P_lu^-1 P_mu for two discrete SISO models driven by the same input
/// (e.g. identified ones, or the two outputs of a closed loop): P_eu =
/// P_lu / P_mu has the zeros of P_lu as zeros, the zeros of P_mu as poles
/// and gain h_r(P_lu) / h_r'(P_mu) (their first non-zero Markov
/// parameters); common poles cancel exactly.
/// @throws std::invalid_argument unless both are discrete SISO with the
///         same sample time and relative degree(P_lu) >= relative degree(P_mu).
PlantInverse LearningFilterFromRatio(const StateSpace& p_lu, const StateSpace& p_mu,
                                     const PlantInverseOptions& options = {});

/// Output `output` of a multi-output system as a SISO system (same A, B).
StateSpace SelectOutput(const StateSpace& sys, Eigen::Index output);

}  // namespace ilc::design
