#pragma once
// Grey-box drive models (and the robot's torsional link mode,
// TorsionalLinkMode) as continuous-time ODEs templated on the scalar, and
// a fixed-step RK4 integrator, so that Ceres differentiates the simulation
// exactly (ceres::Jet) and the double path allocates nothing per step.
//
// Equations follow docs/robot.md, Elastic drives, which writes out
// eqs. (1)-(6) of Tsai, Chen, Yun, Tomizuka, "Iterative
// Learning Control for Vibration Reduction in Industrial Robots with Link
// Flexibility". u is the drive (motor) torque, = gain * measured input; a
// scaled controller output is handled by a free or known `gain`.
//
// Coulomb friction uses a smooth sign, S(v) = tanh(v / v_s) or
// v / sqrt(v^2 + v_s^2) (FrictionLaw), so that derivatives exist;
// v_s = DriveModelOptions::friction_velocity_scale is given in load-side
// velocity units (rad/s or m/s) and is multiplied by the gear ratio on the
// motor side (the same physical speed). For tanh |S(v) - sgn(v)| <
// 2 exp(-2 |v| / v_s), below ~1 % at |v| > 2.6 v_s; the algebraic form
// approaches sgn as v_s^2 / (2 v^2), 1 % at |v| > 7 v_s.
//
// Units: the motor side is rotary (rad, N m, kg m^2). The load side is rotary
// (rad, N m, kg m^2, stiffness N m/rad) or linear (m, N, kg, N/m, gear ratio
// rad/m) by DriveModelOptions::load_motion; DefaultParameters() names the
// units of every parameter.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "ilc/identification/parameters.h"

namespace ilc::identification {

/// The smooth sign S(v) of Coulomb friction (DriveModelOptions::friction_law).
enum class FrictionLaw {
  kTanh,       ///< S(v) = tanh(v / v_s)
  kAlgebraic,  ///< S(v) = v / sqrt(v^2 + v_s^2) (the robot plant's, plant.h)
};

/// S(v) with scale v_s = `scale` (> 0).
template <typename T>
T SmoothSign(const T& v, double scale, FrictionLaw law = FrictionLaw::kTanh) {
  using std::sqrt;
  using std::tanh;
  if (law == FrictionLaw::kAlgebraic) return v / sqrt(v * v + scale * scale);
  return tanh(v / scale);
}

/// The smooth Coulomb friction of a model: v_s (load-side rad/s or m/s,
/// times the gear ratio where a model applies it on the motor side) and
/// the shape of S(v).
struct SmoothFriction {
  double velocity_scale = 1e-3;
  FrictionLaw friction_law = FrictionLaw::kTanh;
  template <typename T>
  T Sgn(const T& v) const {
    return SmoothSign(v, velocity_scale, friction_law);
  }
};

/// Rigid drive: J q'' = gain u - d q' - f_c S(q') - tau_0.
/// States x = [q, q'] (load side), output y = [q].
/// Parameters (kParameters, in this order): J, d, f_c, tau_0, gain.
struct RigidDrive : SmoothFriction {
  using Input = double;  ///< the measured input u (drive torque)
  static constexpr int kStates = 2;
  static constexpr int kOutputs = 1;
  static constexpr int kParameters = 5;
  enum Index : int { kJ = 0, kD, kFc, kTau0, kGain };


  template <typename T, typename U = double>
  void Derivative(const T* p, const T* x, const U& u, T* dx) const {
    dx[0] = x[1];
    dx[1] = (p[kGain] * u - p[kD] * x[1] - p[kFc] * Sgn(x[1]) -
             p[kTau0]) /
            p[kJ];
  }
  template <typename T>
  void Output(const T* /*p*/, const T* x, T* y) const {
    y[0] = x[0];
  }
};

/// Elastic two-mass drive, the equivalent single-stage drive of eqs. (5)-(6):
///   J_m th_m'' + d_m th_m' = gain u - f_mc S(th_m') - tau_m - (1/N) tau_s
///   J_l th_l'' + d_l th_l' = tau_s - f_lc S(th_l') - tau_l
///   tau_s = k_r (th_m/N - th_l) + d_r (th_m'/N - th_l')
/// tau_m, tau_l are constant disturbance torques (offsets, gravity of a
/// joint at rest). States x = [th_m, th_m', th_l, th_l'], outputs
/// y = [c th_m, th_l + e_l] with c = 1/N when the motor position is
/// reported on the load side (motor_output_on_load_side), else c = 1, and
/// e_l the offset of the load-side encoder against the motor encoder (a
/// constant apparent deflection; not separable from tau_l / k_r when both
/// are free).
/// Parameters: J_m, d_m, f_mc, tau_m, J_l, d_l, f_lc, tau_l, k_r, d_r, N, gain, e_l.
struct TwoMassDrive : SmoothFriction {
  using Input = double;  ///< the measured input u (drive torque)
  static constexpr int kStates = 4;
  static constexpr int kOutputs = 2;
  static constexpr int kParameters = 13;
  enum Index : int { kJm = 0, kDm, kFmc, kTaum, kJl, kDl, kFlc, kTaul, kKr, kDr, kN, kGain, kEl };

  bool motor_output_on_load_side = false;  ///< y[0] = th_m / N instead of th_m

  template <typename T, typename U = double>
  void Derivative(const T* p, const T* x, const U& u, T* dx) const {
    const T& N = p[kN];
    const T tau_s = p[kKr] * (x[0] / N - x[2]) + p[kDr] * (x[1] / N - x[3]);
    dx[0] = x[1];
    dx[1] = (p[kGain] * u - p[kDm] * x[1] - p[kFmc] * Sgn(T(x[1] / N)) -
             p[kTaum] - tau_s / N) /
            p[kJm];
    dx[2] = x[3];
    dx[3] = (tau_s - p[kDl] * x[3] - p[kFlc] * Sgn(x[3]) - p[kTaul]) /
            p[kJl];
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = motor_output_on_load_side ? T(x[0] / p[kN]) : x[0];
    y[1] = x[2] + p[kEl];
  }
};

/// Two-stage drive, eqs. (1)-(3):
///   J_m th_m'' + d_m th_m' = gain u - f_mc S(th_m') - tau_m - (1/N1) tau_1
///   J_i th_i'' + d_i th_i' = tau_1 - (1/N2) tau_2 - f_ic S(th_i')
///   J_l th_l'' + d_l th_l' = tau_2 - f_lc S(th_l') - tau_l
///   tau_1 = k_r1 (th_m/N1 - th_i) + d_r1 (th_m'/N1 - th_i')
///   tau_2 = k_r2 (th_i/N2 - th_l) + d_r2 (th_i'/N2 - th_l')
/// States x = [th_m, th_m', th_i, th_i', th_l, th_l'], outputs
/// y = [c th_m, th_l + e_l] with c = 1/(N1 N2) when
/// motor_output_on_load_side and e_l the load encoder offset.
/// Parameters: J_m, d_m, f_mc, tau_m, N1, k_r1, d_r1, J_i, d_i, f_ic, N2,
/// k_r2, d_r2, J_l, d_l, f_lc, tau_l, gain, e_l.
struct TwoStageDrive : SmoothFriction {
  using Input = double;  ///< the measured input u (drive torque)
  static constexpr int kStates = 6;
  static constexpr int kOutputs = 2;
  static constexpr int kParameters = 19;
  enum Index : int {
    kJm = 0, kDm, kFmc, kTaum, kN1, kKr1, kDr1, kJi, kDi, kFic, kN2, kKr2, kDr2,
    kJl, kDl, kFlc, kTaul, kGain, kEl
  };

  bool motor_output_on_load_side = false;

  template <typename T>
  void Derivative(const T* p, const T* x, double u, T* dx) const {
    const T& N1 = p[kN1];
    const T& N2 = p[kN2];
    const T tau1 = p[kKr1] * (x[0] / N1 - x[2]) + p[kDr1] * (x[1] / N1 - x[3]);
    const T tau2 = p[kKr2] * (x[2] / N2 - x[4]) + p[kDr2] * (x[3] / N2 - x[5]);
    dx[0] = x[1];
    dx[1] = (p[kGain] * u - p[kDm] * x[1] -
             p[kFmc] * Sgn(T(x[1] / (N1 * N2))) - p[kTaum] - tau1 / N1) /
            p[kJm];
    dx[2] = x[3];
    dx[3] = (tau1 - tau2 / N2 - p[kDi] * x[3] - p[kFic] * Sgn(T(x[3] / N2))) /
            p[kJi];
    dx[4] = x[5];
    dx[5] = (tau2 - p[kDl] * x[5] - p[kFlc] * Sgn(x[5]) - p[kTaul]) /
            p[kJl];
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = motor_output_on_load_side ? T(x[0] / (p[kN1] * p[kN2])) : x[0];
    y[1] = x[4] + p[kEl];
  }
};

/// Torsional link mode of the LCD robot (docs/robot.md, Torsion of the vertical links) as seen by the
/// laser tracker: the upper assembly (Link 4 with both arms, hands and
/// payload, lumped with Link 3) of yaw inertia I on the twist spring of the
/// cylindrical Joints 3 and 4, whose base, Link 2, is turned by Joint 2:
///   I psi'' = -k_t (psi - th2) - d_t (psi' - th2')
/// with psi the yaw of Link 4 (= of the tracked hand) and th2 the Joint 2
/// rotation (the measured input u, rad, load side). The twist is
/// phi = psi - th2 = ph3 + ph4; k_t and d_t are the series stiffness and
/// damping of the two columns at the test height,
///   k_t = (1/k_t3(z3) + 1/k_t4(z4))^-1, k_t3(z3) = k3 l0 / (l0 + z3),
///   k_t4(z4) = k4 l0 / (l0 + z4)
/// (TorsionHeightLaw in torsion_model.h turns k_t into k3, k4). Joint 2 is
/// moved through its motor reference (r_q of paper eq. 13) with the load
/// reference still, so that V_ref of paper eq. (11) is constant and the
/// signed phi_e (eq. 11) measures psi itself: y = psi + psi_0, psi_0 an
/// offset of the tracker's reference direction.
///
/// States x = [psi, psi' + (d_t / I)(psi - th2)] (observable form, so that
/// the input's derivative is not needed: x0' = x1 - (d_t/I)(x0 - u),
/// x1' = -(k_t/I)(x0 - u)); output y = [psi + psi_0], rad.
/// Parameters: I [kg m^2], k_t [N m/rad], d_t [N m s/rad], psi_0 [rad].
/// Base excitation determines k_t / I and d_t / I only (the transfer
/// function psi/th2 = (d_t s + k_t) / (I s^2 + d_t s + k_t)): hold I fixed
/// at the inertia of the mass model (LumpedTorsionMode) or give it a prior.
/// Feed th2 with InputHold::kLinear (it is a sampled continuous motion).
struct TorsionalLinkMode {
  using Input = double;  ///< th2, the base rotation, rad
  static constexpr int kStates = 2;
  static constexpr int kOutputs = 1;
  static constexpr int kParameters = 4;
  enum Index : int { kI = 0, kKt, kDt, kPsi0 };

  template <typename T>
  void Derivative(const T* p, const T* x, double u, T* dx) const {
    const T phi = x[0] - u;
    dx[0] = x[1] - p[kDt] / p[kI] * phi;
    dx[1] = -p[kKt] / p[kI] * phi;
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = x[0] + p[kPsi0];
  }
};

/// Joint 2 with the torsional link mode on its load: the two-mass drive of
/// eqs. (5)-(6) whose load (Link 2, J_l) carries the upper assembly (I) on
/// the twist spring of Joints 3 and 4 (TorsionalLinkMode):
///   J_m th_m'' + d_m th_m' = gain u - f_mc S(th_m') - tau_m - (1/N) tau_s
///   J_l th_l'' + d_l th_l' = tau_s - f_lc S(th_l') - tau_l + tau_t
///   I psi'' = -tau_t,   tau_t = k_t (psi - th_l) + d_t (psi' - th_l')
/// with tau_s as in TwoMassDrive. States x = [th_m, th_m', th_l, th_l', psi,
/// psi'], outputs y = [c th_m, th_l + e_l, psi + psi_0] (c as in
/// TwoMassDrive; psi the hand yaw from the tracker, e.g. (base_x - tip_x) /
/// 2.2 m for small angles, or phi_e plus the reference yaw). With the
/// motor torque measured, I is identifiable.
/// Parameters: the 13 of TwoMassDrive, then I, k_t, d_t, psi_0.
struct TwoMassTorsionDrive : SmoothFriction {
  using Input = double;  ///< the measured input u (drive torque)
  static constexpr int kStates = 6;
  static constexpr int kOutputs = 3;
  static constexpr int kParameters = 17;
  enum Index : int {
    kJm = 0, kDm, kFmc, kTaum, kJl, kDl, kFlc, kTaul, kKr, kDr, kN, kGain, kEl,
    kI, kKt, kDt, kPsi0
  };

  bool motor_output_on_load_side = false;

  template <typename T>
  void Derivative(const T* p, const T* x, double u, T* dx) const {
    const T& N = p[kN];
    const T tau_s = p[kKr] * (x[0] / N - x[2]) + p[kDr] * (x[1] / N - x[3]);
    const T tau_t = p[kKt] * (x[4] - x[2]) + p[kDt] * (x[5] - x[3]);
    dx[0] = x[1];
    dx[1] = (p[kGain] * u - p[kDm] * x[1] - p[kFmc] * Sgn(T(x[1] / N)) -
             p[kTaum] - tau_s / N) /
            p[kJm];
    dx[2] = x[3];
    dx[3] = (tau_s + tau_t - p[kDl] * x[3] - p[kFlc] * Sgn(x[3]) -
             p[kTaul]) /
            p[kJl];
    dx[4] = x[5];
    dx[5] = -tau_t / p[kI];
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = motor_output_on_load_side ? T(x[0] / p[kN]) : x[0];
    y[1] = x[2] + p[kEl];
    y[2] = x[4] + p[kPsi0];
  }
};

/// Input of TwoMassMotorEquation at fraction s of the sample period
/// [t_k, t_k+1): the drive torque, and the measured load position as the
/// cubic through th_l[k-1 .. k+2] (Lagrange, error O(Ts^4); its velocity is
/// the cubic's slope, whose integral over the period is exactly
/// th_l[k+1] - th_l[k]).
struct TorqueAndLoadPosition {
  double torque = 0.0;                    ///< N m (or the scaled controller output)
  std::array<double, 4> load{};           ///< c0 + c1 s + c2 s^2 + c3 s^3, rad or m
  double sample_time = 1.0;               ///< Ts, s
  double s = 0.0;                         ///< where in the period, [0, 1]

  double LoadPosition() const { return load[0] + s * (load[1] + s * (load[2] + s * load[3])); }
  double LoadVelocity() const {
    return (load[1] + s * (2.0 * load[2] + 3.0 * s * load[3])) / sample_time;
  }
};

/// The motor equation (5) of TwoMassDrive alone, the measured load position
/// th_l (the data's second output column, minus e_l) an input instead of a
/// state: whatever turns on the load (here the twist of the upper
/// assembly), the drive's spring and damper act between the two measured
/// positions.
///   J_m th_m'' + d_m th_m' = gain u - f_mc S(th_m' / N) - tau_m
///                            - (1/N) [k_r (th_m/N - th_l) + d_r (th_m'/N - th_l')]
/// States x = [th_m, th_m'], output y = [c th_m] (c as in TwoMassDrive).
/// Parameters: those of TwoMassDrive in its order; J_l, d_l, f_lc, tau_l
/// do not enter and are held by the estimator. The torque follows
/// InputHold; the load position is interpolated by a cubic
/// (TorqueAndLoadPosition), its slope th_l'.
struct TwoMassMotorEquation : SmoothFriction {
  using Input = TorqueAndLoadPosition;
  static constexpr int kStates = 2;
  static constexpr int kOutputs = 1;
  static constexpr int kParameters = TwoMassDrive::kParameters;

  bool motor_output_on_load_side = false;

  template <typename T>
  void Derivative(const T* p, const T* x, const Input& u, T* dx) const {
    using M = TwoMassDrive;
    const T& N = p[M::kN];
    const T tau_s = p[M::kKr] * (x[0] / N - (u.LoadPosition() - p[M::kEl])) +
                    p[M::kDr] * (x[1] / N - u.LoadVelocity());
    dx[0] = x[1];
    dx[1] = (p[M::kGain] * u.torque - p[M::kDm] * x[1] -
             p[M::kFmc] * Sgn(T(x[1] / N)) - p[M::kTaum] - tau_s / N) /
            p[M::kJm];
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = motor_output_on_load_side ? T(x[0] / p[TwoMassDrive::kN]) : x[0];
  }
};

// ---------------------------------------------------------------------------
// Nonlinear gears.

/// The gear's torque between the motor and the load side as a function of
/// the deflection delta = th_m/N - th_l (load-side rad) and its rate:
///   tau_s = tau_k(delta) + d_r delta' + h
/// with the stiffness curve
///   tau_k(delta) = k_b delta + (k_r - k_b) D_b(delta) + k_3 delta^3,
///   D_b(delta) = delta + (sqrt((delta - b)^2 + eps^2) - sqrt((delta + b)^2 + eps^2)) / 2,
/// a smoothed dead zone of half-width b (D_b = delta - b sgn(delta) outside
/// the band, 0 inside, delta itself for b = 0): stiffness k_b inside the
/// backlash band, k_r outside it, plus a cubic hardening k_3 (Ruderman,
/// Hoffmann, Bertram, "Modeling and identification of elastic robot
/// joints with hysteresis and backlash", IEEE TIE 56(10), 2009, use the
/// same piecewise-linear-with-band curve), and the hysteresis torque h of
/// a Dahl element (Dahl, "A solid friction model", Aerospace Corp.
/// TOR-0158, 1968; exponent 1):
///   h' = k_h (delta' - |delta'| h / f_h),
/// |v| smoothed as v tanh(v / v_h), v_h = GearShape::rate_smoothing. h rises with
/// slope k_h after a reversal and saturates at +-f_h: the loop that a
/// linear spring cannot follow. eps = GearShape::band_smoothing (rad).
/// k_3 = b = k_h = 0 is the linear spring of TwoMassDrive.
struct GearShape {
  double band_smoothing = 1e-6;  ///< eps, load-side rad
  double rate_smoothing = 1e-5;  ///< v_h, load-side rad/s
  template <typename T>
  T Abs(const T& v) const {
    using std::tanh;
    return v * tanh(v / rate_smoothing);
  }
  template <typename T>
  T Stiffness(const T* p, int kr, const T& delta) const {
    using std::sqrt;
    const T& k_r = p[kr];
    const T& k_3 = p[kr + 5];
    const T& b = p[kr + 6];
    const T& k_b = p[kr + 7];
    const double e2 = band_smoothing * band_smoothing;
    const T D = delta + 0.5 * (sqrt((delta - b) * (delta - b) + e2) -
                               sqrt((delta + b) * (delta + b) + e2));
    return k_b * delta + (k_r - k_b) * D + k_3 * delta * delta * delta;
  }
};

/// TwoMassDrive with the nonlinear gear of GearShape:
///   J_m th_m'' + d_m th_m' = gain u - f_mc S(th_m'/N) - tau_m - (1/N) tau_s
///   J_l th_l'' + d_l th_l' = tau_s - f_lc S(th_l') - tau_l
/// States x = [th_m, th_m', th_l, th_l', h], outputs as TwoMassDrive.
/// Parameters: the 13 of TwoMassDrive, then k_3 [N m/rad^3], b [rad],
/// k_b [N m/rad], k_h [N m/rad], f_h [N m].
struct TwoMassGearDrive : SmoothFriction, GearShape {
  using Input = double;  ///< the measured input u (drive torque)
  static constexpr int kStates = 5;
  /// The Dahl state h: constant when k_h = 0, and then held at 0 by the
  /// estimators (free, its initial value would be a torque offset that
  /// trades with e_l).
  static constexpr int kHysteresisState = 4;
  static constexpr int kOutputs = 2;
  static constexpr int kParameters = 18;
  enum Index : int {
    kJm = 0, kDm, kFmc, kTaum, kJl, kDl, kFlc, kTaul, kKr, kDr, kN, kGain, kEl,
    kK3, kB, kKb, kKh, kFh
  };

  bool motor_output_on_load_side = false;

  template <typename T>
  void Derivative(const T* p, const T* x, double u, T* dx) const {
    const T& N = p[kN];
    const T delta = x[0] / N - x[2];
    const T rate = x[1] / N - x[3];
    const T tau_s = Stiffness(p, kKr, delta) + p[kDr] * rate + x[4];
    dx[0] = x[1];
    dx[1] = (p[kGain] * u - p[kDm] * x[1] - p[kFmc] * Sgn(T(x[1] / N)) - p[kTaum] - tau_s / N) /
            p[kJm];
    dx[2] = x[3];
    dx[3] = (tau_s - p[kDl] * x[3] - p[kFlc] * Sgn(x[3]) - p[kTaul]) / p[kJl];
    dx[4] = p[kKh] * (rate - Abs(rate) * x[4] / p[kFh]);
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = motor_output_on_load_side ? T(x[0] / p[kN]) : x[0];
    y[1] = x[2] + p[kEl];
  }
};

/// The motor equation of TwoMassGearDrive alone, the measured load
/// position an input (as TwoMassMotorEquation):
///   J_m th_m'' + d_m th_m' = gain u - f_mc S(th_m'/N) - tau_m - (1/N) (tau_s + tau_o)
/// with tau_s of GearShape, and with gear_output_friction the friction of
/// the gear's output side, a torque of the measured link speed between the
/// spring and the motor (N m, load side):
///   tau_o = d_l th_l' + f_lc S(th_l')
/// (0 without). States x = [th_m, th_m', h], output y = [c th_m].
/// Parameters: those of TwoMassGearDrive; J_l and tau_l are held, d_l and
/// f_lc too unless gear_output_friction.
struct GearMotorEquation : SmoothFriction, GearShape {
  using Input = TorqueAndLoadPosition;
  static constexpr int kStates = 3;
  static constexpr int kHysteresisState = 2;  ///< as TwoMassGearDrive's
  static constexpr int kOutputs = 1;
  static constexpr int kParameters = TwoMassGearDrive::kParameters;

  bool motor_output_on_load_side = false;
  bool gear_output_friction = false;

  template <typename T>
  void Derivative(const T* p, const T* x, const Input& u, T* dx) const {
    using M = TwoMassGearDrive;
    const T& N = p[M::kN];
    const T delta = x[0] / N - (u.LoadPosition() - p[M::kEl]);
    const T rate = x[1] / N - u.LoadVelocity();
    T tau_s = Stiffness(p, M::kKr, delta) + p[M::kDr] * rate + x[2];
    if (gear_output_friction) {
      const double v = u.LoadVelocity();
      tau_s += p[M::kDl] * v + p[M::kFlc] * Sgn(v);
    }
    dx[0] = x[1];
    dx[1] = (p[M::kGain] * u.torque - p[M::kDm] * x[1] - p[M::kFmc] * Sgn(T(x[1] / N)) -
             p[M::kTaum] - tau_s / N) /
            p[M::kJm];
    dx[2] = p[M::kKh] * (rate - Abs(rate) * x[2] / p[M::kFh]);
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    y[0] = motor_output_on_load_side ? T(x[0] / p[TwoMassGearDrive::kN]) : x[0];
  }
};

// ---------------------------------------------------------------------------
// Closed loop with a known controller (DIDIM).

/// A sampled PID position controller, known (not estimated): at every
/// sample t_k, from the simulated position q and velocity q' of the
/// controlled output (the model's first output: the motor encoder),
///   u_k = k_p e_k + k_i I(t_k) + k_d (r'_k - q'(t_k)),  e_k = r_k - q(t_k),
/// held over [t_k, t_k+1) (a digital drive), with the error integral
/// I' = r_k - q(t) integrated with the plant. P: k_i = k_d = 0; PI:
/// k_d = 0; the k_d term is the velocity loop. u is the plant's input (its
/// `gain` times it is the torque).
struct PidGains {
  double kp = 0.0;  ///< input units per output unit
  double ki = 0.0;  ///< per output unit and second
  double kd = 0.0;  ///< per output unit per second
  bool enabled = false;
};

/// One sample of the controller's reference: r_k and its rate r'_k.
struct ReferenceSample {
  double r = 0.0;
  double rate = 0.0;
};

/// Plant (RigidDrive or TwoMassDrive) in the closed loop of PidGains,
/// driven by the reference (the data's input column). The simulation of
/// the whole log stays bounded for an integrating plant, which is what
/// makes the output error of closed-loop data well posed (Gautier, Janot,
/// Vandanjon, "A new closed-loop output error method for parameter
/// identification of robot dynamics", IEEE TCST 21(2), 2013: DIDIM).
/// States: the plant's, then I. Outputs and parameters: the plant's.
template <typename Plant>
struct ClosedLoop : Plant {
  using PlantInput = double;
  using Input = ReferenceSample;
  static constexpr int kPlantStates = Plant::kStates;
  static constexpr int kStates = Plant::kStates + 1;
  static constexpr int kOutputs = Plant::kOutputs;
  static constexpr int kParameters = Plant::kParameters;

  PidGains gains;

  /// The controlled position and velocity (the first output).
  template <typename T>
  void Controlled(const T* p, const T* x, T* q, T* qd) const {
    T y[Plant::kOutputs];
    Plant::Output(p, x, y);
    *q = y[0];
    if constexpr (Plant::kStates == 4) {  // TwoMassDrive: y[0] = c th_m
      const T c = this->motor_output_on_load_side ? T(1.0 / p[TwoMassDrive::kN]) : T(1.0);
      *qd = c * x[1];
    } else {
      *qd = x[1];
    }
  }
  template <typename T>
  T ControllerOutput(const T* p, const T* x, const Input& u) const {
    T q, qd;
    Controlled(p, x, &q, &qd);
    return gains.kp * (u.r - q) + gains.ki * x[kPlantStates] + gains.kd * (u.rate - qd);
  }
  template <typename T>
  void DerivativeHeld(const T* p, const T* x, const Input& u, const T& held, T* dx) const {
    Plant::Derivative(p, x, held, dx);
    T q, qd;
    Controlled(p, x, &q, &qd);
    dx[kPlantStates] = u.r - q;
  }
  template <typename T>
  void Output(const T* p, const T* x, T* y) const {
    Plant::Output(p, x, y);
  }
};

/// How the input behaves between samples k and k+1.
enum class InputHold {
  kZeroOrder,  ///< u(t) = u[k] (a drive fed by a digital controller)
  kLinear,     ///< linear from u[k] to u[k+1] (a sampled continuous signal)
};

/// The input at fraction s in [0, 1] of the sample period from u0 to u1.
inline double HeldInput(double u0, double u1, double s, InputHold hold) {
  return hold == InputHold::kLinear ? u0 + (u1 - u0) * s : u0;
}
/// The torque as `hold` says, the load position on u0's cubic.
inline TorqueAndLoadPosition HeldInput(const TorqueAndLoadPosition& u0,
                                       const TorqueAndLoadPosition& u1, double s,
                                       InputHold hold) {
  TorqueAndLoadPosition u = u0;
  u.torque = HeldInput(u0.torque, u1.torque, s, hold);
  u.s = s;
  return u;
}

/// One classical RK4 step of length h from x with the inputs u0, um, u1 at
/// its start, middle and end. No allocation for any T.
template <typename Model, typename T>
void Rk4Step(const Model& model, const T* p, const typename Model::Input& u0,
             const typename Model::Input& um, const typename Model::Input& u1, double h,
             Eigen::Matrix<T, Model::kStates, 1>* x) {
  using Vec = Eigen::Matrix<T, Model::kStates, 1>;
  Vec k1, k2, k3, k4, tmp;
  model.Derivative(p, x->data(), u0, k1.data());
  tmp = *x + (0.5 * h) * k1;
  model.Derivative(p, tmp.data(), um, k2.data());
  tmp = *x + (0.5 * h) * k2;
  model.Derivative(p, tmp.data(), um, k3.data());
  tmp = *x + h * k3;
  model.Derivative(p, tmp.data(), u1, k4.data());
  *x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

/// Advances x over one sample period Ts with `substeps` RK4 steps, from
/// input sample u_k to u_k1 (held as HeldInput says).
template <typename Model, typename T>
void IntegrateSample(const Model& model, const T* p, const typename Model::Input& u_k,
                     const typename Model::Input& u_k1, double Ts, int substeps, InputHold hold,
                     Eigen::Matrix<T, Model::kStates, 1>* x) {
  const double h = Ts / substeps;
  if constexpr (requires { model.ControllerOutput(p, x->data(), u_k); }) {
    // A sampled controller: its output from the state at t_k, held.
    using Vec = Eigen::Matrix<T, Model::kStates, 1>;
    const T held = model.ControllerOutput(p, x->data(), u_k);
    Vec k1, k2, k3, k4, tmp;
    for (int s = 0; s < substeps; ++s) {
      model.DerivativeHeld(p, x->data(), u_k, held, k1.data());
      tmp = *x + (0.5 * h) * k1;
      model.DerivativeHeld(p, tmp.data(), u_k, held, k2.data());
      tmp = *x + (0.5 * h) * k2;
      model.DerivativeHeld(p, tmp.data(), u_k, held, k3.data());
      tmp = *x + h * k3;
      model.DerivativeHeld(p, tmp.data(), u_k, held, k4.data());
      *x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    (void)u_k1;
    (void)hold;
  } else {
    for (int s = 0; s < substeps; ++s) {
      const double a = static_cast<double>(s) / substeps, b = static_cast<double>(s + 1) / substeps;
      Rk4Step(model, p, HeldInput(u_k, u_k1, a, hold), HeldInput(u_k, u_k1, 0.5 * (a + b), hold),
              HeldInput(u_k, u_k1, b, hold), h, x);
    }
  }
}

// ---------------------------------------------------------------------------
// Runtime description of a drive model.

/// kTorsion is the torsional link mode (TorsionalLinkMode), not a drive,
/// identified with the same estimators.
/// kTwoMassTorsion is TwoMassTorsionDrive.
/// kTwoMassGear is TwoMassGearDrive (GearMotorEquation with the motor
/// equation alone).
enum class DriveKind { kRigid, kTwoMass, kTwoStage, kTorsion, kTwoMassTorsion, kTwoMassGear };

/// kTwoMassGear: which parameters of the stiffness curve are free by
/// default (GearShape): linear (k_r), cubic (k_r, k_3), backlash (k_r, b,
/// k_b); and the hysteresis: none or Dahl (k_h, f_h).
enum class GearStiffness { kLinear, kCubic, kBacklash };
enum class GearHysteresis { kNone, kDahl };
enum class LoadMotion { kRotary, kLinear };

/// Which model and its fixed structural choices.
struct DriveModelOptions {
  /// Model structure.
  DriveKind kind = DriveKind::kRigid;

  /// Load side rotary (rad) or linear (m); decides the parameters' units.
  /// kTorsion is rotary only.
  LoadMotion load_motion = LoadMotion::kRotary;

  /// Shape of the smooth Coulomb friction S(v) (FrictionLaw).
  FrictionLaw friction_law = FrictionLaw::kTanh;

  /// v_s of the smooth Coulomb friction S(v), load-side rad/s or
  /// m/s; > 0.
  double friction_velocity_scale = 1e-3;

  /// Elastic models: the motor position output is divided by the total gear
  /// ratio (an encoder reported on the load side), instead of the motor
  /// angle itself.
  bool motor_output_on_load_side = false;

  /// kTwoMassGear: the gear curve and hysteresis (DefaultParameters frees
  /// the parameters they use and fixes the others at their neutral
  /// values), and GearShape's smoothing, load-side rad and rad/s.
  GearStiffness gear_stiffness = GearStiffness::kLinear;
  GearHysteresis gear_hysteresis = GearHysteresis::kNone;
  double band_smoothing = 1e-6;
  double rate_smoothing = 1e-5;

  /// kTwoMassGear with OutputErrorOptions::motor_equation_only: the load
  /// side's viscous and Coulomb friction d_l th_l' + f_lc S(th_l') act on
  /// the gear's output between the spring and the motor, so the motor
  /// equation sees them through the gear (GearMotorEquation), and d_l and
  /// f_lc are estimated instead of held. Off: the motor equation has no
  /// load-side friction (it acts on the measured link, beyond the spring).
  bool gear_output_friction = false;

  /// rigid and two_mass: the log was taken in the closed loop of this
  /// controller (enabled), the data's input column is its position
  /// reference, and the output-error estimators simulate the loop
  /// (ClosedLoop).
  PidGains controller;

  bool IsValid(std::string* why) const;
};

/// Number of states, outputs and parameters of the model.
int NumStates(DriveKind kind);
int NumOutputs(DriveKind kind);
int NumParameters(DriveKind kind);

/// Names of the outputs, e.g. {"position"}, {"motor_position",
/// "load_position"} or {"hand_yaw"} (kTorsion).
std::vector<std::string> OutputNames(DriveKind kind);

/// The model's parameters with names, units, descriptions and neutral
/// starting values (unit inertias, zero friction and offsets, gains 1 and
/// fixed, inertias and stiffnesses bounded below by 0). Users overwrite
/// `initial`, `fixed`, bounds and priors.
ParameterSet DefaultParameters(const DriveModelOptions& options);

/// Eq. (4): the equivalent single-stage (two-mass) parameters of a
/// two-stage drive, in DefaultParameters(kTwoMass) order:
/// N = N1 N2, J_m, d_m unchanged except J_m + J_i/N1^2, d_m + d_i/N1^2,
/// f_mc + f_ic/N1 (intermediate friction reflected to the motor),
/// k_r = (1/(k_r1 N2^2) + 1/k_r2)^-1, d_r = (1/(d_r1 N2^2) + 1/d_r2)^-1,
/// J_l, d_l, f_lc, tau_l, tau_m, gain, e_l unchanged.
/// @param two_stage parameters in DefaultParameters(kTwoStage) order.
/// @throws std::invalid_argument on a size mismatch.
Eigen::VectorXd EquivalentTwoMass(const Eigen::Ref<const Eigen::VectorXd>& two_stage);

/// Simulates the model from state x0 (NumStates) over the input samples
/// (length n) with sample time Ts (s) and `substeps` RK4 steps per sample.
/// Returns n x NumOutputs outputs; row k is the output at sample k (row 0
/// from x0). If `states` is given it receives the n x NumStates states.
/// @throws std::invalid_argument on size mismatches or Ts <= 0.
Eigen::MatrixXd SimulateDrive(const DriveModelOptions& model,
                              const Eigen::Ref<const Eigen::VectorXd>& parameters,
                              const Eigen::Ref<const Eigen::VectorXd>& x0,
                              const Eigen::Ref<const Eigen::VectorXd>& input, double Ts,
                              int substeps = 1, InputHold hold = InputHold::kZeroOrder,
                              Eigen::MatrixXd* states = nullptr);

}  // namespace ilc::identification
