#pragma once
// Per-model mappings between measured outputs and states (private).

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "ilc/identification/drive_data.h"
#include "ilc/identification/drive_models.h"

namespace ilc::identification::internal {

/// The model's input at sample k of the data: the measured input, and for
/// TwoMassMotorEquation the load position (the second output column) too.
template <typename Model>
typename Model::Input InputAt(const Model&, const DriveData& d, Eigen::Index k) {
  return d.input[k];
}
// The cubic through the load positions k-1 .. k+2 over [t_k, t_k+1), the
// positions beyond the ends extrapolated linearly.
template <typename Model>
  requires std::is_same_v<typename Model::Input, TorqueAndLoadPosition>
TorqueAndLoadPosition InputAt(const Model&, const DriveData& d, Eigen::Index k) {
  const Eigen::Index n = d.samples();
  auto y = [&](Eigen::Index i) {
    if (i < 0) return 2.0 * d.outputs(0, 1) - d.outputs(1, 1);
    if (i >= n) return 2.0 * d.outputs(n - 1, 1) - d.outputs(n - 2, 1);
    return d.outputs(i, 1);
  };
  const double ym = y(k - 1), y0 = y(k), y1 = y(k + 1), y2 = y(k + 2);
  TorqueAndLoadPosition u;
  u.torque = d.input[k];
  u.sample_time = d.sample_time;
  u.load = {y0, -ym / 3.0 - y0 / 2.0 + y1 - y2 / 6.0, (ym + y1) / 2.0 - y0,
            (y2 - ym) / 6.0 + (y0 - y1) / 2.0};
  return u;
}

/// State from outputs y (NumOutputs) and their time derivatives ydot, with
/// the transmissions assumed undeflected where a state is not measured.
inline void StateFromOutputs(const RigidDrive&, const double*, const double* y, const double* ydot,
                             double* x) {
  x[0] = y[0];
  x[1] = ydot[0];
}

inline void StateFromOutputs(const TwoMassDrive& m, const double* p, const double* y,
                             const double* ydot, double* x) {
  const double c = m.motor_output_on_load_side ? p[TwoMassDrive::kN] : 1.0;
  x[0] = c * y[0];
  x[1] = c * ydot[0];
  x[2] = y[1] - p[TwoMassDrive::kEl];
  x[3] = ydot[1];
}

inline void StateFromOutputs(const TwoStageDrive& m, const double* p, const double* y,
                             const double* ydot, double* x) {
  const double N1 = p[TwoStageDrive::kN1], N2 = p[TwoStageDrive::kN2];
  const double c = m.motor_output_on_load_side ? N1 * N2 : 1.0;
  x[0] = c * y[0];
  x[1] = c * ydot[0];
  // Intermediate stage halfway between the motor and the load side.
  const double thl = y[1] - p[TwoStageDrive::kEl];
  x[2] = 0.5 * (x[0] / N1 + N2 * thl);
  x[3] = 0.5 * (x[1] / N1 + N2 * ydot[1]);
  x[4] = thl;
  x[5] = ydot[1];
}

// The damping term d_t/I (psi - th2) of the second state is left out: the
// node state is estimated anyway and the twist is small against psi'.
inline void StateFromOutputs(const TorsionalLinkMode&, const double* p, const double* y,
                             const double* ydot, double* x) {
  x[0] = y[0] - p[TorsionalLinkMode::kPsi0];
  x[1] = ydot[0];
}

inline void StateFromOutputs(const TwoMassTorsionDrive& m, const double* p, const double* y,
                             const double* ydot, double* x) {
  using M = TwoMassTorsionDrive;
  const double c = m.motor_output_on_load_side ? p[M::kN] : 1.0;
  x[0] = c * y[0];
  x[1] = c * ydot[0];
  x[2] = y[1] - p[M::kEl];
  x[3] = ydot[1];
  x[4] = y[2] - p[M::kPsi0];
  x[5] = ydot[2];
}

inline void StateFromOutputs(const TwoMassMotorEquation& m, const double* p, const double* y,
                             const double* ydot, double* x) {
  const double c = m.motor_output_on_load_side ? p[TwoMassDrive::kN] : 1.0;
  x[0] = c * y[0];
  x[1] = c * ydot[0];
}

/// Noise-equivalent scale of every state: the output noise sigma (per
/// output) mapped to the state's unit, divided by Ts for velocities.
inline void StateNoise(const RigidDrive&, const double*, const double* sigma, double Ts,
                       double* xs) {
  xs[0] = sigma[0];
  xs[1] = sigma[0] / Ts;
}

inline void StateNoise(const TwoMassDrive& m, const double* p, const double* sigma, double Ts,
                       double* xs) {
  const double c = m.motor_output_on_load_side ? std::abs(p[TwoMassDrive::kN]) : 1.0;
  xs[0] = c * sigma[0];
  xs[1] = xs[0] / Ts;
  xs[2] = sigma[1];
  xs[3] = sigma[1] / Ts;
}

inline void StateNoise(const TwoStageDrive& m, const double* p, const double* sigma, double Ts,
                       double* xs) {
  const double N1 = std::abs(p[TwoStageDrive::kN1]), N2 = std::abs(p[TwoStageDrive::kN2]);
  const double c = m.motor_output_on_load_side ? N1 * N2 : 1.0;
  xs[0] = c * sigma[0];
  xs[1] = xs[0] / Ts;
  xs[2] = std::min(xs[0] / N1, N2 * sigma[1]);
  xs[3] = xs[2] / Ts;
  xs[4] = sigma[1];
  xs[5] = sigma[1] / Ts;
}

inline void StateNoise(const TwoMassMotorEquation& m, const double* p, const double* sigma,
                       double Ts, double* xs) {
  const double c = m.motor_output_on_load_side ? std::abs(p[TwoMassDrive::kN]) : 1.0;
  xs[0] = c * sigma[0];
  xs[1] = xs[0] / Ts;
}

inline void StateNoise(const TorsionalLinkMode&, const double*, const double* sigma, double Ts,
                       double* xs) {
  xs[0] = sigma[0];
  xs[1] = sigma[0] / Ts;
}

inline void StateNoise(const TwoMassTorsionDrive& m, const double* p, const double* sigma,
                       double Ts, double* xs) {
  const double c = m.motor_output_on_load_side ? std::abs(p[TwoMassTorsionDrive::kN]) : 1.0;
  xs[0] = c * sigma[0];
  xs[1] = xs[0] / Ts;
  xs[2] = sigma[1];
  xs[3] = sigma[1] / Ts;
  xs[4] = sigma[2];
  xs[5] = sigma[2] / Ts;
}

/// Factor f such that the apparent transmission deflection on the load
/// side is y[0] f - y[1]; 0 for a rigid model (no deflection).
inline double DeflectionFactor(const RigidDrive&, const double*) { return 0.0; }
inline double DeflectionFactor(const TorsionalLinkMode&, const double*) { return 0.0; }
inline double DeflectionFactor(const TwoMassMotorEquation& m, const double* p) {
  return m.motor_output_on_load_side ? 1.0 : 1.0 / p[TwoMassDrive::kN];
}
inline double DeflectionFactor(const TwoMassTorsionDrive& m, const double* p) {
  return m.motor_output_on_load_side ? 1.0 : 1.0 / p[TwoMassTorsionDrive::kN];
}
inline double DeflectionFactor(const TwoMassDrive& m, const double* p) {
  return m.motor_output_on_load_side ? 1.0 : 1.0 / p[TwoMassDrive::kN];
}
inline double DeflectionFactor(const TwoStageDrive& m, const double* p) {
  return m.motor_output_on_load_side ? 1.0 : 1.0 / (p[TwoStageDrive::kN1] * p[TwoStageDrive::kN2]);
}

// --- Nonlinear gears (GearShape) --------------------------------------------

inline void StateFromOutputs(const TwoMassGearDrive& m, const double* p, const double* y,
                             const double* ydot, double* x) {
  const double c = m.motor_output_on_load_side ? p[TwoMassDrive::kN] : 1.0;
  x[0] = c * y[0];
  x[1] = c * ydot[0];
  x[2] = y[1] - p[TwoMassDrive::kEl];
  x[3] = ydot[1];
  x[4] = 0.0;
}
inline void StateFromOutputs(const GearMotorEquation& m, const double* p, const double* y,
                             const double* ydot, double* x) {
  const double c = m.motor_output_on_load_side ? p[TwoMassDrive::kN] : 1.0;
  x[0] = c * y[0];
  x[1] = c * ydot[0];
  x[2] = 0.0;
}
// The hysteresis torque's scale: the stiffness times the deflection's noise.
inline double GearTorqueNoise(bool on_load_side, const double* p, double sigma_motor) {
  const double N = std::abs(p[TwoMassDrive::kN]);
  const double deflection = on_load_side ? sigma_motor : sigma_motor / std::max(N, 1e-300);
  return std::max(std::abs(p[TwoMassDrive::kKr]), 1e-300) * deflection;
}
inline void StateNoise(const TwoMassGearDrive& m, const double* p, const double* sigma, double Ts,
                       double* xs) {
  const double c = m.motor_output_on_load_side ? std::abs(p[TwoMassDrive::kN]) : 1.0;
  xs[0] = c * sigma[0];
  xs[1] = xs[0] / Ts;
  xs[2] = sigma[1];
  xs[3] = sigma[1] / Ts;
  xs[4] = GearTorqueNoise(m.motor_output_on_load_side, p, sigma[0]);
}
inline void StateNoise(const GearMotorEquation& m, const double* p, const double* sigma, double Ts,
                       double* xs) {
  const double c = m.motor_output_on_load_side ? std::abs(p[TwoMassDrive::kN]) : 1.0;
  xs[0] = c * sigma[0];
  xs[1] = xs[0] / Ts;
  xs[2] = GearTorqueNoise(m.motor_output_on_load_side, p, sigma[0]);
}
inline double DeflectionFactor(const TwoMassGearDrive& m, const double* p) {
  return m.motor_output_on_load_side ? 1.0 : 1.0 / p[TwoMassDrive::kN];
}
inline double DeflectionFactor(const GearMotorEquation& m, const double* p) {
  return m.motor_output_on_load_side ? 1.0 : 1.0 / p[TwoMassDrive::kN];
}

// --- Closed loop (ClosedLoop) -----------------------------------------------

/// The reference r_k (the data's input column) and its rate by central
/// differences (one-sided at the ends).
template <typename Plant>
ReferenceSample InputAt(const ClosedLoop<Plant>&, const DriveData& d, Eigen::Index k) {
  const Eigen::Index n = d.samples();
  const Eigen::Index a = std::max<Eigen::Index>(0, k - 1), b = std::min<Eigen::Index>(n - 1, k + 1);
  ReferenceSample r;
  r.r = d.input[k];
  r.rate = b > a ? (d.input[b] - d.input[a]) / (static_cast<double>(b - a) * d.sample_time) : 0.0;
  return r;
}
template <typename Plant>
void StateFromOutputs(const ClosedLoop<Plant>& m, const double* p, const double* y,
                      const double* ydot, double* x) {
  StateFromOutputs(static_cast<const Plant&>(m), p, y, ydot, x);
  x[Plant::kStates] = 0.0;  // the error integral: Problem fills it from the data
}
template <typename Plant>
void StateNoise(const ClosedLoop<Plant>& m, const double* p, const double* sigma, double Ts,
                double* xs) {
  StateNoise(static_cast<const Plant&>(m), p, sigma, Ts, xs);
  xs[Plant::kStates] = sigma[0] * Ts;
}
template <typename Plant>
double DeflectionFactor(const ClosedLoop<Plant>& m, const double* p) {
  return DeflectionFactor(static_cast<const Plant&>(m), p);
}

}  // namespace ilc::identification::internal
