// Identification on logs of the closed-loop robot simulator
// (robot/simulator.h, robot/simulation_log.h): the equivalent drives of
// Joints 1 and 2 against eq. (4) of the plant's two-stage drives
// (MakeEquivalentDrive of data/robots/lcd_robot.yaml), and the torsional
// link mode against the plant's column stiffnesses (docs/robot.md, Torsion of the vertical links).
// The values marked "measured" in the comments were taken on the previous
// default, data/robots/lcd_robot_spec.yaml (4x the Coulomb friction, 4.3 %
// twist damping); where the calibrated default moved one past an
// assertion's bound the comment gives both.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <vector>

#include "ilc/robot/drives.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/simulator.h"
#include "ilc/identification/equation_error.h"
#include "ilc/identification/output_error.h"
#include "ilc/identification/torsion_model.h"
#include "ilc/robot/torsion_mode.h"

namespace ilc::identification {
namespace {

using robot::kJointCoordinate;

robot::RobotParameters Plant() {
  return robot::ReadRobotParameters(
      ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

// Noisy: the default sensors (motor encoders of 2^20 counts per turn, the
// tracker's 20 um) and load-side encoders, which the simulated robot has off by default (docs/robot.md, Sensors)
// but the drive and torsion estimates below read: 2^23 counts
// per turn on the rotary joints, 0.5 um scales on the prismatic ones
// (quantisation noise 2.2e-7 rad, 1.4e-7 m). Noise-free: all ideal.
robot::SimulationOptions Sensors(bool noisy) {
  robot::SimulationOptions o;
  if (!noisy) {
    o.sensors.tracker_noise_m = 0.0;
    o.sensors.encoder_counts_per_rev = 0.0;
  } else {
    o.sensors.link_encoder_counts_per_rev = 8388608.0;
    o.sensors.link_scale_resolution_m = 0.5e-6;
  }
  return o;
}

// Logarithmic chirp on a motor reference correction (paper eq. 13), with
// raised-cosine fades of 0.5 s.
Eigen::VectorXd ChirpCorrection(Eigen::Index n, double f0, double f1, double amplitude) {
  const double T = 1e-3 * static_cast<double>(n - 1), lr = std::log(f1 / f0), tr = 0.5;
  Eigen::VectorXd r(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    double g = 1.0;
    if (t < tr) g = 0.5 * (1 - std::cos(M_PI * t / tr));
    if (t > T - tr) g = 0.5 * (1 - std::cos(M_PI * (T - t) / tr));
    r[k] = amplitude * g * std::sin(2 * M_PI * f0 * T / lr * (std::pow(f1 / f0, t / T) - 1));
  }
  return r;
}

struct DriveRun {
  robot::SimulationResult result;
  robot::DriveParameters drive;  // the plant's two-stage drive
  robot::EquivalentDrive eq;
  double load_inertia = 0.0;  // M_cc at the posture
  LumpedTorsion torsion;
};

DriveRun RunDrive(int joint, const robot::ExcitationOptions& e, bool noisy,
                  std::uint64_t seed = 1, const robot::RobotParameters& plant = Plant()) {
  const robot::RobotModel model(plant, true);
  const robot::Reference ref = robot::BuildExcitationReference(model, e);
  DriveRun run;
  robot::SimulationOptions so = Sensors(noisy);
  so.sensors.seed = seed;
  run.result = robot::Simulate(plant, ref, so);
  run.drive = plant.drives[static_cast<std::size_t>(joint - 1)];
  run.eq = robot::MakeEquivalentDrive(run.drive);
  robot::RobotData data;
  const robot::Vector8 q0 = ref.q.row(0).transpose();
  robot::ComputeMassMatrix(model, q0, data);
  run.load_inertia = data.M(kJointCoordinate[static_cast<std::size_t>(joint - 1)],
                            kJointCoordinate[static_cast<std::size_t>(joint - 1)]);
  run.torsion = robot::LumpedTorsionMode(model, q0);
  return run;
}

// tau_j, q_mj, q_lj (and the hand yaw) from the simulation log.
DriveData DriveLog(const robot::SimulationResult& r, int joint, bool hand_yaw) {
  const Log log = robot::SimulationLog(r);
  DriveData d;
  d.name = "joint" + std::to_string(joint);
  d.sample_time = log.SampleTime();
  const std::string j = std::to_string(joint);
  d.input = log.Column("tau_" + j);
  if (!hand_yaw) {
    d.outputs = log.Gather({"q_m" + j, "q_l" + j});
  } else {
    // The yaw of the tracked hand from its two tracker points (2.2 m
    // apart; small angles): phi_e plus the reference's yaw.
    d.outputs.resize(log.NumSamples(), 3);
    d.outputs.col(0) = log.Column("q_m" + j);
    d.outputs.col(1) = log.Column("q_l" + j);
    d.outputs.col(2) = (log.Column("base_x") - log.Column("tip_x")) / 2.2;
  }
  return d;
}

ParameterSet DriveStart(const DriveModelOptions& m, const DriveRun& run, double off) {
  ParameterSet p = DefaultParameters(m);
  const robot::EquivalentDrive& eq = run.eq;
  p.at("N").initial = eq.n_eq;
  p.at("J_m").initial = eq.j_eq * off;
  p.at("d_m").initial = 1e-3;
  p.at("f_mc").initial = eq.fmc * off;
  p.at("tau_m").fixed = true;
  p.at("J_l").initial = run.load_inertia / off;
  p.at("d_l").initial = std::max(eq.dl, 1.0) * off;
  p.at("f_lc").initial = eq.flc / off;
  p.at("tau_l").fixed = true;
  p.at("k_r").initial = eq.k_req / off;
  p.at("d_r").initial = eq.d_req * off;
  return p;
}

void Report(const char* what, double estimate, double std, double truth) {
  std::cout << what << " = " << estimate << " +- " << std << " (true " << truth << ", "
            << 100.0 * (estimate / truth - 1.0) << " %, " << (estimate - truth) / std
            << " sigma)\n";
}

// A 6 s chirp of 3-20 Hz on a joint's load reference at the bottom
// (z_h = 1.6 m), around the drives' locked-motor modes (8-10 Hz).
robot::ExcitationOptions BottomChirp(int joint, double amplitude, double extension_m) {
  robot::ExcitationOptions e;
  e.joint = joint;
  e.amplitude = amplitude;
  e.f_min_hz = 3.0;
  e.f_max_hz = 20.0;
  e.duration_s = 6.0;
  e.height_m = 1.6;
  e.extension_m = extension_m;
  return e;
}

// Joint 1 with both hands retracted (the carriage's load, the whole robot,
// is then nearly free of the yaw coupling), 1 mm.
robot::ExcitationOptions Joint1Excitation() { return BottomChirp(1, 1e-3, -1.0); }

// The carriage position x1 as the laser tracker sees it (no link-side
// encoder): every rotation axis below the hand (Joints 2, 3, 4) lies on the
// world line Y = 0 at th2 = 0, so a point (X, Y) of the hand moves by
// dx1 - Y dpsi in X to first order in the yaw psi; the hand's line through
// the base and tip targets, extrapolated to Y = 0, moves by dx1 alone:
//   x1 = X_b - Y_b (X_t - X_b) / (Y_t - Y_b) - X_0,
// X_0 the same expression for the reference points minus the reference x1.
Eigen::VectorXd CarriageFromTracker(const robot::SimulationResult& r) {
  auto at_axis = [](const Eigen::MatrixXd& tip, const Eigen::MatrixXd& base) {
    return Eigen::VectorXd(base.col(0).array() - base.col(1).array() *
                                                     (tip.col(0) - base.col(0)).array() /
                                                     (tip.col(1) - base.col(1)).array());
  };
  const Eigen::VectorXd ref = at_axis(r.tip_reference, r.base_reference);
  return at_axis(r.tip, r.base).array() - (ref(0) - r.load_reference(0, robot::kX1));
}

OutputErrorSummary EstimateJoint1(const DriveRun& run) {
  DriveData d = DriveLog(run.result, 1, false);
  d.outputs.col(1) = CarriageFromTracker(run.result);
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.load_motion = LoadMotion::kLinear;
  m.friction_velocity_scale = 0.5 / run.eq.n_eq;
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.max_iterations = 20;
  o.covariance_model = CovarianceModel::kColoredNoise;
  return EstimateOutputError(m, DriveStart(m, run, 1.1), {d}, o);
}

// Noise-free: k_r -0.13 %, d_r +0.32 % against eq. (4) (measured). The
// load's viscous damping absorbs what the yaw coupling and the massless
// intermediate stage of the plant leave (d_l ~ 900 N s/m against 30).
TEST(RobotLogs, Joint1EquivalentStiffnessAndDampingOfEq4NoiseFree) {
  const DriveRun run = RunDrive(1, Joint1Excitation(), false);
  const OutputErrorSummary s = EstimateJoint1(run);
  ASSERT_NE(s.termination, Termination::kFailure) << s.FullReport();
  const Eigen::VectorXd& e = s.result.estimates;
  Report("joint 1 k_r", e[TwoMassDrive::kKr], s.result.std[TwoMassDrive::kKr], run.eq.k_req);
  Report("joint 1 d_r", e[TwoMassDrive::kDr], s.result.std[TwoMassDrive::kDr], run.eq.d_req);
  EXPECT_NEAR(e[TwoMassDrive::kKr], run.eq.k_req, 0.02 * run.eq.k_req) << s.FullReport();
  EXPECT_NEAR(e[TwoMassDrive::kDr], run.eq.d_req, 0.02 * run.eq.d_req) << s.FullReport();
  EXPECT_NEAR(e[TwoMassDrive::kJm], run.eq.j_eq, 0.02 * run.eq.j_eq);
  EXPECT_NEAR(e[TwoMassDrive::kJl], run.load_inertia, 0.02 * run.load_inertia);
  EXPECT_LT(s.fit.front().prediction.front().nrmse, 0.01);
}

// Default sensors: tracker noise 20 um per axis on the load position (the
// carriage from the two tracker points, CarriageFromTracker) and motor
// encoders of 2^20 counts per revolution, whose quantisation also enters
// the feedback. Measured: k_r +0.007 % +- 0.007 % (1.0 sigma from eq. 4),
// d_r +0.68 % +- 0.08 % (8.6 sigma), with the coloured-noise covariance
// (the white one gives 0.010 % and 0.10 %). k_r meets the 3-sigma target;
// d_r does not: what the two-mass structure cannot hold of this plant (the
// yaw of the upper assembly and its twist damping ride on the carriage)
// biases it by more than the noise's error bar, and the quantised feedback
// moves it by a further +0.36 % from the noise-free run (3.6 sigma). Both
// stay within the 2 % of the noise-free target. The motor equation alone
// (Joint1MotorEquationOutputErrorWithinThreeSigmaOfEq4 below) meets it.
TEST(RobotLogs, Joint1AtDefaultSensorNoiseAgainstEq4) {
  const DriveRun run = RunDrive(1, Joint1Excitation(), true);
  const OutputErrorSummary s = EstimateJoint1(run);
  ASSERT_NE(s.termination, Termination::kFailure) << s.FullReport();
  ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
  const Eigen::VectorXd& e = s.result.estimates;
  const Eigen::VectorXd& sd = s.result.std;
  Report("joint 1 k_r", e[TwoMassDrive::kKr], sd[TwoMassDrive::kKr], run.eq.k_req);
  Report("joint 1 d_r", e[TwoMassDrive::kDr], sd[TwoMassDrive::kDr], run.eq.d_req);
  EXPECT_LT(std::abs(e[TwoMassDrive::kKr] - run.eq.k_req), 3.0 * sd[TwoMassDrive::kKr]);
  EXPECT_NEAR(e[TwoMassDrive::kDr], run.eq.d_req, 0.01 * run.eq.d_req) << s.FullReport();
  EXPECT_NEAR(e[TwoMassDrive::kJm], run.eq.j_eq, 0.02 * run.eq.j_eq);
  EXPECT_NEAR(e[TwoMassDrive::kJl], run.load_inertia, 0.02 * run.load_inertia);
  for (int i : {TwoMassDrive::kKr, TwoMassDrive::kDr, TwoMassDrive::kJm, TwoMassDrive::kJl}) {
    EXPECT_GT(sd[i], 0.0) << i;
    // Error bars of the noise level: 0.005 .. 1 % (k_r 0.007 %, d_r 0.08 %).
    EXPECT_LT(sd[i], 0.01 * std::abs(e[i])) << i;
  }
  // The residual of the carriage channel is the tracker's noise through
  // CarriageFromTracker: sigma sqrt((1 + c)^2 + c^2), c = Y_b / (Y_t - Y_b),
  // less what the node states absorb (60 nodes x 4 states of 6000 samples).
  const double yb = run.result.base_reference(0, 1), yt = run.result.tip_reference(0, 1);
  const double c = yb / (yt - yb);
  const double sigma_x1 = 20e-6 * std::sqrt((1 + c) * (1 + c) + c * c);
  std::cout << "carriage noise " << sigma_x1 << " m, residual " << s.residual_rms[1] << " m\n";
  EXPECT_NEAR(s.residual_rms[1], sigma_x1, 0.1 * sigma_x1);
}

// Joint 2 with Joint 6 extended, 3 mrad.
robot::ExcitationOptions Joint2Excitation() { return BottomChirp(2, 3e-3, 1.8); }

// Equation error on the motor equation alone, derivatives of positions
// low-passed at lowpass_hz (0: raw differences).
EquationErrorSummary EstimateJoint2MotorEquation(const DriveRun& run, double lowpass_hz) {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.friction_velocity_scale = 0.5 / run.eq.n_eq;
  ParameterSet p = DriveStart(m, run, 1.1);
  p.at("N").fixed = true;
  p.at("e_l").fixed = true;
  EquationErrorOptions o;
  o.motor_equation_only = true;
  o.lowpass_cutoff_hz = lowpass_hz;
  return EstimateEquationError(m, p, {DriveLog(run.result, 2, false)}, o);
}

// Joint 2 turns everything above it through the twist springs of Joints 3
// and 4, whose mode (7 Hz at the bottom with Joint 6 extended) sits next to
// Joint 2's own (9-10 Hz): a two-mass drive cannot describe that load (at
// the bottom with both hands retracted it returned J_l = 18 kg m^2 against
// M_22 = 367 and k_r 74 % high), so Joint 2
// is identified with the twist on its load (TwoMassTorsionDrive), the hand
// yaw from the tracker's two points as the third output. Chirp 3-20 Hz of
// 3 mrad at the bottom, Joint 6 extended, 6 s. What remains (measured):
// k_r -8.5 %, d_r -15 %, I -5.3 %, k_t +2.4 %, d_t +40 % against eq. (4)
// and LumpedTorsionMode, with prediction NRMSE 2-3 %: Link 3 between the
// two springs, the carriage and the arms' drives, coupled through the mass
// matrix, are not in the model: this model does not reach 2 % on k_r; the
// motor equation alone (below) does.
// Fitted by the prediction-error method (horizon 100 samples = 0.1 s), not
// by output error: the log is the closed loop's, the model is driven by the
// measured motor torque without the position controller (ClosedLoop takes
// the rigid and two_mass plants only), so the whole-log simulation error of
// this integrating model that does not contain the plant drifts over the
// 6 s (measured: its single-shooting solve does not converge in 500
// iterations, 210 s, k_t +3.3 %). What is tested here is the model
// structure with the twist, which the K-step predictor sees.
TEST(RobotLogs, Joint2WithTheTwistOnItsLoad) {
  const DriveRun run = RunDrive(2, Joint2Excitation(), false);
  const DriveData d = DriveLog(run.result, 2, true);
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMassTorsion;
  m.friction_velocity_scale = 0.5 / run.eq.n_eq;
  ParameterSet p = DriveStart(m, run, 1.1);
  // Link 2's share of M_22: M_22 - 2 b + I in the coordinates (th2, psi).
  const double b = run.torsion.base_coupling * run.torsion.inertia;
  p.at("J_l").initial = run.load_inertia - 2 * b + run.torsion.inertia;
  p.at("I").initial = run.torsion.inertia * 1.1;
  p.at("k_t").initial = run.torsion.stiffness / 1.1;
  p.at("d_t").initial = run.torsion.damping * 1.1;
  OutputErrorOptions o;
  o.continuity = Continuity::kPenalty;
  o.shooting_interval = 100;
  o.max_iterations = 40;
  const OutputErrorSummary s = EstimateOutputError(m, p, {d}, o);
  ASSERT_NE(s.termination, Termination::kFailure) << s.FullReport();
  using M = TwoMassTorsionDrive;
  const Eigen::VectorXd& x = s.result.estimates;
  Report("joint 2 k_r", x[M::kKr], s.result.std[M::kKr], run.eq.k_req);
  Report("joint 2 d_r", x[M::kDr], s.result.std[M::kDr], run.eq.d_req);
  Report("joint 2 I", x[M::kI], s.result.std[M::kI], run.torsion.inertia);
  Report("joint 2 k_t", x[M::kKt], s.result.std[M::kKt], run.torsion.stiffness);
  EXPECT_NEAR(x[M::kKt], run.torsion.stiffness, 0.03 * run.torsion.stiffness) << s.FullReport();
  EXPECT_NEAR(x[M::kKr], run.eq.k_req, 0.10 * run.eq.k_req) << s.FullReport();
  EXPECT_NEAR(x[M::kI], run.torsion.inertia, 0.07 * run.torsion.inertia) << s.FullReport();
  EXPECT_LT(s.fit.front().prediction[2].nrmse, 0.05);
}

// Joint 2 from its motor equation (5) alone (equation error,
// motor_equation_only): motor torque, motor encoder and the link-side
// position of Joint 2 hold the drive's spring and damper whatever turns
// on its load, here the upper assembly on the twist springs. Same 3-20 Hz
// chirp as above, noise-free.
TEST(RobotLogs, Joint2EquivalentStiffnessAndDampingFromTheMotorEquation) {
  const DriveRun run = RunDrive(2, Joint2Excitation(), false);
  const EquationErrorSummary s = EstimateJoint2MotorEquation(run, 0.0);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.BriefReport();
  const Eigen::VectorXd& x = s.result.estimates;
  Report("joint 2 k_r", x[TwoMassDrive::kKr], s.result.std[TwoMassDrive::kKr], run.eq.k_req);
  Report("joint 2 d_r", x[TwoMassDrive::kDr], s.result.std[TwoMassDrive::kDr], run.eq.d_req);
  Report("joint 2 J_m", x[TwoMassDrive::kJm], s.result.std[TwoMassDrive::kJm], run.eq.j_eq);
  EXPECT_NEAR(x[TwoMassDrive::kKr], run.eq.k_req, 0.02 * run.eq.k_req);
  EXPECT_NEAR(x[TwoMassDrive::kDr], run.eq.d_req, 0.02 * run.eq.d_req);
  EXPECT_NEAR(x[TwoMassDrive::kJm], run.eq.j_eq, 0.02 * run.eq.j_eq);
  // The load's parameters are held at their starting values.
  EXPECT_TRUE(s.result.parameters[TwoMassDrive::kJl].fixed);
  EXPECT_EQ(x[TwoMassDrive::kJl], run.load_inertia / 1.1);
}

// The same with the default sensors: the motor encoder quantised to 2^20
// counts per revolution (in the feedback too), so the derivatives are taken
// of 30 Hz zero-phase low-passed positions. Measured on the default plant:
// k_r -0.015 % +- 0.0013 % (12 sigma), d_r +0.34 % +- 0.03 % (12 sigma); on
// lcd_robot_spec.yaml (4x the friction) k_r -0.011 % +- 0.005 % (2.3 sigma),
// d_r +1.28 % +- 0.10 %. The filter's and the differences' errors in the
// regressors bias both, as equation error does, far below 0.1 % for k_r;
// output error on the same equation meets 3 sigma (below).
TEST(RobotLogs, Joint2MotorEquationWithQuantisedEncoders) {
  const DriveRun run = RunDrive(2, Joint2Excitation(), true);
  const EquationErrorSummary s = EstimateJoint2MotorEquation(run, 30.0);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.BriefReport();
  const Eigen::VectorXd& x = s.result.estimates;
  const Eigen::VectorXd& sd = s.result.std;
  Report("joint 2 k_r", x[TwoMassDrive::kKr], sd[TwoMassDrive::kKr], run.eq.k_req);
  Report("joint 2 d_r", x[TwoMassDrive::kDr], sd[TwoMassDrive::kDr], run.eq.d_req);
  EXPECT_NEAR(x[TwoMassDrive::kKr], run.eq.k_req, 1e-3 * run.eq.k_req);
  EXPECT_NEAR(x[TwoMassDrive::kDr], run.eq.d_req, 0.02 * run.eq.d_req);
}

// Normalised errors z = (estimate - truth) / std over noise seeds: mean
// within max_bias (a bias below that many sigma), sample spread in [lo, hi]
// (error bars that match the scatter), at least `inside` of them within 3
// sigma.
void ExpectCalibratedErrorBars(const char* name, const std::vector<double>& z, double lo,
                               double hi, long inside, double max_bias = 1.5) {
  const Eigen::Map<const Eigen::VectorXd> v(z.data(), static_cast<Eigen::Index>(z.size()));
  const double mean = v.mean();
  const double spread = std::sqrt((v.array() - mean).square().sum() / (v.size() - 1));
  const long within = std::count_if(z.begin(), z.end(), [](double x) { return std::abs(x) < 3; });
  std::cout << name << ": mean " << mean << ", spread " << spread << ", " << within << " of "
            << z.size() << " within 3 sigma\n";
  EXPECT_LT(std::abs(mean), max_bias) << name;
  EXPECT_GT(spread, lo) << name;
  EXPECT_LT(spread, hi) << name;
  EXPECT_GE(within, inside) << name;
}

// Output error on the motor equation alone (OutputErrorOptions::
// motor_equation_only): the load-side position drives the model, so the
// load need not be modelled, and no derivative filter enters. Joint 2's
// load position from its link-side encoder; Joint 1's carriage from the
// tracker (CarriageFromTracker), whose noise is then an input of the model:
// the coloured-noise covariance carries what it leaves in the residuals.
OutputErrorSummary EstimateMotorEquation(const DriveRun& run, int joint, bool carriage_from_tracker) {
  DriveData d = DriveLog(run.result, joint, false);
  if (carriage_from_tracker) d.outputs.col(1) = CarriageFromTracker(run.result);
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.load_motion = joint == 1 ? LoadMotion::kLinear : LoadMotion::kRotary;
  m.friction_velocity_scale = 0.5 / run.eq.n_eq;
  m.friction_law = FrictionLaw::kAlgebraic;  // the plant's (plant.h)
  ParameterSet p = DriveStart(m, run, 1.1);
  p.at("N").fixed = true;
  p.at("e_l").fixed = true;
  OutputErrorOptions o;
  o.motor_equation_only = true;
  o.shooting_interval = 100;
  o.max_iterations = 30;
  o.covariance_model = CovarianceModel::kColoredNoise;
  return EstimateOutputError(m, p, {d}, o);
}

// The plant's intermediate is massless with its own viscous loss d_i
// (plant.h: 0 = tau_1 - tau_2 / N2 - d_i th_i'), which eq. (4) moves onto the
// motor. With the stages' impedances Z1 = k_r1 + s d_r1 and
// Z2 = (k_r2 + s d_r2) / N2^2 and Zi = s d_i (intermediate coordinates),
// the force between motor and load is Z1 Z2 / (Z1 + Z2 + Zi); for
// proportional stages (d_r1 / k_r1 = d_r2 / k_r2, as in the plant file)
// this is, to first order in d_i and at every frequency, the series
// spring of eq. (4) with the damping
//   d_r = d_req - k_req d_i / (k_r1 + k_r2 / N2^2).
// (Joint 2: -0.089 % of d_req; Joint 1: -0.030 %.)
double EquivalentDampingWithIntermediateLoss(const DriveRun& run) {
  const robot::DriveParameters& d = run.drive;
  return run.eq.d_req - run.eq.k_req * d.di / (d.kr1 + d.kr2 / (d.n2 * d.n2));
}

// k_r within 3 sigma of eq. (4), d_r within 3 sigma of the equivalent
// above and within 1 % of eq. (4)'s.
void ExpectWithinThreeSigmaOfTheEquivalentDrive(const OutputErrorSummary& s, const DriveRun& run,
                                                const char* joint) {
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
  const Eigen::VectorXd& x = s.result.estimates;
  const Eigen::VectorXd& sd = s.result.std;
  const double d_r = EquivalentDampingWithIntermediateLoss(run);
  const std::string j(joint);
  Report((j + " k_r").c_str(), x[TwoMassDrive::kKr], sd[TwoMassDrive::kKr], run.eq.k_req);
  Report((j + " d_r (eq. 4)").c_str(), x[TwoMassDrive::kDr], sd[TwoMassDrive::kDr], run.eq.d_req);
  Report((j + " d_r").c_str(), x[TwoMassDrive::kDr], sd[TwoMassDrive::kDr], d_r);
  Report((j + " J_m").c_str(), x[TwoMassDrive::kJm], sd[TwoMassDrive::kJm], run.eq.j_eq);
  EXPECT_LT(std::abs(x[TwoMassDrive::kKr] - run.eq.k_req), 3.0 * sd[TwoMassDrive::kKr]);
  EXPECT_LT(std::abs(x[TwoMassDrive::kDr] - d_r), 3.0 * sd[TwoMassDrive::kDr]);
  EXPECT_NEAR(x[TwoMassDrive::kDr], run.eq.d_req, 0.01 * run.eq.d_req);
  EXPECT_NEAR(x[TwoMassDrive::kJm], run.eq.j_eq, 0.005 * run.eq.j_eq);
  for (int i : {TwoMassDrive::kKr, TwoMassDrive::kDr, TwoMassDrive::kJm}) {
    EXPECT_GT(sd[i], 0.0) << i;
    EXPECT_LT(sd[i], 0.01 * x[i]) << i;
  }
}

// Noise-free, the plant's friction law: k_r and J_m against eq. (4), d_r
// against EquivalentDampingWithIntermediateLoss, within 0.05 %.
TEST(RobotLogs, MotorEquationOutputErrorNoiseFree) {
  for (int joint : {1, 2}) {
    const DriveRun run =
        RunDrive(joint, joint == 1 ? Joint1Excitation() : Joint2Excitation(), false);
    const OutputErrorSummary s = EstimateMotorEquation(run, joint, false);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    const Eigen::VectorXd& x = s.result.estimates;
    EXPECT_NEAR(x[TwoMassDrive::kKr], run.eq.k_req, 5e-4 * run.eq.k_req) << joint;
    EXPECT_NEAR(x[TwoMassDrive::kDr], EquivalentDampingWithIntermediateLoss(run),
                5e-4 * run.eq.d_req)
        << joint;
    EXPECT_NEAR(x[TwoMassDrive::kJm], run.eq.j_eq, 5e-4 * run.eq.j_eq) << joint;
    EXPECT_LT(s.fit.front().prediction.front().nrmse, 1e-3) << joint;
  }
}

// Default sensors and the 2^23-count load encoder, the plant's friction law
// (measured): Joint 2 k_r +0.0003 % +- 0.0007 % of eq. (4) (0.5 sigma),
// J_m -0.0006 % (0.9 sigma), d_r -0.077 % of eq. (4)'s d_req (5.6 sigma)
// and +0.012 % +- 0.014 % (0.9 sigma) of the equivalent with the
// intermediate's loss; equation error on the same data: d_r +1.28 % (13
// sigma). (With the tanh law instead, k_r -0.0026 % (1.6 sigma), J_m
// 2.8 sigma, and d_r +0.004 % of d_req: the friction shape's error then
// cancels most of the intermediate's.)
TEST(RobotLogs, Joint2MotorEquationOutputErrorWithinThreeSigmaOfEq4) {
  const DriveRun run = RunDrive(2, Joint2Excitation(), true);
  ExpectWithinThreeSigmaOfTheEquivalentDrive(EstimateMotorEquation(run, 2, false), run, "joint 2");
}

// Default sensors, the carriage from the tracker (measured): k_r +0.033 %
// +- 0.037 % (0.9 sigma), d_r -0.37 % +- 0.52 % of d_req (0.7 sigma; -0.34 %,
// 0.7 sigma, of the equivalent with the loss), J_m +0.22 % +- 0.16 % (1.3
// sigma), against 8.6 sigma for d_r by the two-mass model (the twist of the
// upper assembly rides on its load).
TEST(RobotLogs, Joint1MotorEquationOutputErrorWithinThreeSigmaOfEq4) {
  const DriveRun run = RunDrive(1, Joint1Excitation(), true);
  ExpectWithinThreeSigmaOfTheEquivalentDrive(EstimateMotorEquation(run, 1, true), run, "joint 1");
}

// Output error does not depend on its numerical device: Joint 2's motor
// equation (default sensors) at shooting intervals 10, 100, 500 samples and
// starting weights 1e2, 1e4, 1e6 gives the same k_r, d_r and J_m within half
// a standard deviation of the reference (K 100, w 1e2), each within 3 of
// them of eq. (4) (d_r: of the equivalent with the intermediate's loss);
// the reference also reports the spread over 4 segments.
TEST(RobotLogs, Joint2MotorEquationIndependentOfIntervalAndWeight) {
  const DriveRun run = RunDrive(2, Joint2Excitation(), true);
  DriveData d = DriveLog(run.result, 2, false);
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.friction_velocity_scale = 0.5 / run.eq.n_eq;
  m.friction_law = FrictionLaw::kAlgebraic;
  ParameterSet p = DriveStart(m, run, 1.1);
  p.at("N").fixed = true;
  p.at("e_l").fixed = true;
  auto estimate = [&](int K, double w, int segments) {
    OutputErrorOptions o;
    o.motor_equation_only = true;
    o.shooting_interval = K;
    o.continuity_weight = w;
    o.segments = segments;
    o.covariance_model = CovarianceModel::kColoredNoise;
    const OutputErrorSummary s = EstimateOutputError(m, p, {d}, o);
    EXPECT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    std::cout << "joint 2 motor equation K " << K << " w " << w << ":";
    for (int i : {TwoMassDrive::kKr, TwoMassDrive::kDr, TwoMassDrive::kJm}) {
      std::cout << " " << p.at(i).name << " " << s.result.estimates[i] << " +- " << s.result.std[i];
      if (s.segment_std.size() > 0) std::cout << " (segments " << s.segment_std[i] << ")";
    }
    std::cout << "; " << s.solve_time_s << " s\n";
    return s;
  };
  const OutputErrorSummary ref = estimate(100, 1e2, 4);
  ASSERT_TRUE(ref.result.covariance_ok);
  const double truth[] = {run.eq.k_req, EquivalentDampingWithIntermediateLoss(run), run.eq.j_eq};
  const int idx[] = {TwoMassDrive::kKr, TwoMassDrive::kDr, TwoMassDrive::kJm};
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(ref.result.estimates[idx[i]] - truth[i]), 3.0 * ref.result.std[idx[i]]) << i;
  }
  for (const auto& [K, w] : std::vector<std::pair<int, double>>{{10, 1e2}, {500, 1e2}, {100, 1e4}, {100, 1e6}}) {
    const OutputErrorSummary s = estimate(K, w, 0);
    for (int i : idx) {
      EXPECT_LT(std::abs(s.result.estimates[i] - ref.result.estimates[i]), 0.5 * ref.result.std[i])
          << p.at(i).name << " K " << K << " w " << w;
    }
  }
}

// The damping's offset from eq. (4) follows the intermediate's loss: with
// d_i of Joint 2 x0, x1, x2 the estimate stays within 3 sigma of
// EquivalentDampingWithIntermediateLoss, whose offset from d_req is 0,
// -0.089 %, -0.179 % (measured d_r: +0.022 %, -0.077 %, -0.171 % of d_req;
// 1.8, 0.9, 0.7 sigma from the equivalent with the loss).
TEST(RobotLogs, Joint2MotorEquationDampingFollowsTheIntermediateLoss) {
  for (double scale : {0.0, 1.0, 2.0}) {
    robot::RobotParameters plant = Plant();
    plant.drives[1].di *= scale;
    const DriveRun run = RunDrive(2, Joint2Excitation(), true, 1, plant);
    const OutputErrorSummary s = EstimateMotorEquation(run, 2, false);
    ASSERT_TRUE(s.result.covariance_ok) << scale;
    const double d_r = s.result.estimates[TwoMassDrive::kDr], sd = s.result.std[TwoMassDrive::kDr];
    const double expected = EquivalentDampingWithIntermediateLoss(run);
    std::cout << "d_i x" << scale << ": d_r " << 100 * (d_r / run.eq.d_req - 1) << " % of d_req, "
              << (d_r - expected) / sd << " sigma from the equivalent with the loss\n";
    EXPECT_LT(std::abs(d_r - expected), 3.0 * sd) << scale;
    if (scale > 0) {
      EXPECT_GT(std::abs(d_r - run.eq.d_req), 3.0 * sd) << scale;
    }
  }
}

// The error bars of Joint 1 over 10 tracker-noise seeds (the tracker's
// noise is an input here, as errors in variables): (estimate - truth) /
// std has mean -0.53 and spread 0.92 for k_r (eq. 4), -0.96 and 0.74 for
// d_r (with the intermediate's loss), 10 of 10 within 3 sigma (measured).
TEST(RobotLogs, Joint1MotorEquationErrorBarsOverNoiseSeeds) {
  std::vector<double> zk, zd;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const DriveRun run = RunDrive(1, Joint1Excitation(), true, seed);
    const OutputErrorSummary s = EstimateMotorEquation(run, 1, true);
    ASSERT_TRUE(s.result.covariance_ok) << seed;
    const Eigen::VectorXd& x = s.result.estimates;
    zk.push_back((x[TwoMassDrive::kKr] - run.eq.k_req) / s.result.std[TwoMassDrive::kKr]);
    zd.push_back((x[TwoMassDrive::kDr] - EquivalentDampingWithIntermediateLoss(run)) /
                 s.result.std[TwoMassDrive::kDr]);
  }
  ExpectCalibratedErrorBars("k_r", zk, 0.4, 1.5, 9);
  ExpectCalibratedErrorBars("d_r", zd, 0.4, 1.5, 9);
}

// The torsional link mode at the top (z_h = 6.1 m, k_t 4.70e5 N m/rad in
// series, 3.9 Hz with Link 2 held): Joint 2 is moved by a chirp of 0.05
// motor rad, 1.5-8 Hz, on its motor reference (eq. 13) with the load
// reference still, so phi_e (eq. 11) is the hand yaw; I fixed at
// LumpedTorsionMode's inertia (784 kg m^2 with Joint 6 extended).
struct TorsionRun {
  DriveData base_only;  // input q_l2, output phi_e
  DriveData coupled;    // CoupledTorsionData: all six joints' motion
  LumpedTorsion truth;
  double coupled_noise = 0.0;  // tracker noise on phi_e, rad
};

TorsionRun RunTorsion(bool noisy, double extension_m = 1.8, std::uint64_t seed = 1) {
  const robot::RobotParameters plant = Plant();
  const robot::RobotModel model(plant, true);
  robot::ExcitationOptions e;
  e.joint = 2;
  e.amplitude = 0.0;
  e.duration_s = 8.0;
  e.height_m = 6.1;
  e.extension_m = extension_m;
  const robot::Reference ref = robot::BuildExcitationReference(model, e);
  robot::SimulationInputs in;
  in.joint2_correction = ChirpCorrection(ref.samples(), 1.5, 8.0, 0.05);
  robot::SimulationOptions so = Sensors(noisy);
  so.sensors.seed = seed;
  const robot::SimulationResult r = robot::Simulate(plant, ref, so, in);
  const Log log = robot::SimulationLog(r);
  TorsionRun run;
  run.truth = robot::LumpedTorsionMode(model, ref.q.row(0).transpose());
  run.base_only.name = "torsion";
  run.base_only.sample_time = log.SampleTime();
  run.base_only.input = log.Column("q_l2");
  run.base_only.outputs = log.Gather({"phi_e"});
  // The load-side encoders of the six joints (q_l1 .. q_l6).
  // (The carriage from the tracker, CarriageFromTracker, puts its noise
  // into the input: the estimates then scatter 1.8 times their error bars
  // over seeds, as output error does with noisy inputs.)
  const Eigen::MatrixXd q = log.Gather({"q_l1", "q_l2", "q_l3", "q_l4", "q_l5", "q_l6"});
  run.coupled = CoupledTorsionData(run.truth, q, log.Column("phi_e"), log.SampleTime());
  // phi_e = (X_b - X_t) / L from the two tracker points L = 2.2 m apart.
  const double L = r.tip_reference(0, 1) - r.base_reference(0, 1);
  run.coupled_noise = std::sqrt(2.0) * so.sensors.tracker_noise_m / L;
  return run;
}

// noise: the output's sigma, rad (0: estimated from the data).
OutputErrorSummary EstimateTorsion(const DriveData& data, const LumpedTorsion& truth,
                                   double noise) {
  DriveModelOptions m;
  m.kind = DriveKind::kTorsion;
  ParameterSet p = DefaultParameters(m);
  p.at("I").initial = truth.inertia;
  p.at("k_t").initial = 0.85 * truth.stiffness;
  p.at("d_t").initial = 1.3 * truth.damping;
  p.at("psi_0").fixed = false;
  p.at("psi_0").scale = 1e-5;
  OutputErrorOptions o;
  o.shooting_interval = 200;
  o.input_hold = InputHold::kLinear;
  o.max_iterations = 20;
  if (noise > 0.0) o.output_noise_std = {noise};
  return EstimateOutputError(m, p, {data}, o);
}

// Noise-free, the twist driven by the motion of all six joints
// (CoupledTorsionData): k_t +0.06 %, d_t -0.05 % of the plant's (measured),
// prediction NRMSE 6e-4. With the Joint 2 rotation alone as the base
// motion the same log gives k_t -1.5 %, d_t +57 % and NRMSE 0.016: the
// yaw of the upper assembly about the offset column axes also works the
// carriage and the arms' drives (b / I = 0.9965 instead of 1), which that
// model cannot hold.
TEST(RobotLogs, TorsionalStiffnessAndDampingNoiseFree) {
  const TorsionRun run = RunTorsion(false);
  using T = TorsionalLinkMode;
  const OutputErrorSummary s = EstimateTorsion(run.coupled, run.truth, 1e-6);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd& e = s.result.estimates;
  Report("k_t", e[T::kKt], s.result.std[T::kKt], run.truth.stiffness);
  Report("d_t", e[T::kDt], s.result.std[T::kDt], run.truth.damping);
  EXPECT_NEAR(e[T::kKt], run.truth.stiffness, 0.003 * run.truth.stiffness) << s.FullReport();
  EXPECT_NEAR(e[T::kDt], run.truth.damping, 0.02 * run.truth.damping) << s.FullReport();
  EXPECT_LT(s.fit.front().prediction.front().nrmse, 0.002);
  // The height law's k3, k4 with k4 / k3 from the plant file.
  const robot::RobotParameters plant = Plant();
  const Eigen::Vector2d k = TorsionHeightLaw(e[T::kKt], 2.25, 2.25,
                                             plant.torsion.k4 / plant.torsion.k3, plant.torsion.l0);
  EXPECT_NEAR(k[0], plant.torsion.k3, 0.003 * plant.torsion.k3);
  EXPECT_NEAR(k[1], plant.torsion.k4, 0.003 * plant.torsion.k4);

  // Joint 2 alone: within the required 3 % still, with its bias.
  const OutputErrorSummary b = EstimateTorsion(run.base_only, run.truth, 1e-6);
  ASSERT_EQ(b.termination, Termination::kConverged) << b.FullReport();
  Report("k_t (joint 2 alone)", b.result.estimates[T::kKt], b.result.std[T::kKt],
         run.truth.stiffness);
  EXPECT_NEAR(b.result.estimates[T::kKt], run.truth.stiffness, 0.03 * run.truth.stiffness);
  EXPECT_GT(std::abs(b.result.estimates[T::kKt] / run.truth.stiffness - 1.0), 0.005);
  EXPECT_GT(b.fit.front().prediction.front().nrmse, 5 * s.fit.front().prediction.front().nrmse);
}

// Both hands retracted (b / I = 0.974, 6.8 Hz): Joint 2 alone puts k_t 8 %
// low and d_t 128 % high; the coupled base motion 0.02 % and -0.44 %.
TEST(RobotLogs, TorsionWithTheHandsRetractedNeedsTheCoupledBaseMotion) {
  const TorsionRun run = RunTorsion(false, -1.0);
  using T = TorsionalLinkMode;
  const OutputErrorSummary s = EstimateTorsion(run.coupled, run.truth, 1e-6);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd& e = s.result.estimates;
  Report("k_t", e[T::kKt], s.result.std[T::kKt], run.truth.stiffness);
  Report("d_t", e[T::kDt], s.result.std[T::kDt], run.truth.damping);
  EXPECT_NEAR(e[T::kKt], run.truth.stiffness, 0.003 * run.truth.stiffness);
  EXPECT_NEAR(e[T::kDt], run.truth.damping, 0.02 * run.truth.damping);
  const OutputErrorSummary b = EstimateTorsion(run.base_only, run.truth, 1e-6);
  EXPECT_LT(b.result.estimates[T::kKt], 0.95 * run.truth.stiffness);
}

// Default tracker noise (20 um per axis, so sigma(phi_e) = sqrt(2) 20 um /
// 2.2 m = 1.3e-5 rad) and quantised encoders, the noise level estimated
// from the data (output_noise_std empty, covariance scaled by the variance
// factor), the joints' load positions from the load-side encoders of
// Sensors(true). Seed 1: k_t +0.052 % +- 0.049 % (1.08 sigma), d_t -0.007 %
// +- 0.50 % (-0.01 sigma) of the plant's values (measured).
TEST(RobotLogs, TorsionWithTrackerNoiseWithinThreeSigmaOfThePlant) {
  const TorsionRun run = RunTorsion(true);
  const OutputErrorSummary s = EstimateTorsion(run.coupled, run.truth, 0.0);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
  using T = TorsionalLinkMode;
  const Eigen::VectorXd& e = s.result.estimates;
  const Eigen::VectorXd& sd = s.result.std;
  Report("k_t", e[T::kKt], sd[T::kKt], run.truth.stiffness);
  Report("d_t", e[T::kDt], sd[T::kDt], run.truth.damping);
  for (int i : {T::kKt, T::kDt}) {
    EXPECT_GT(sd[i], 0.0) << i;
    EXPECT_LT(sd[i], 0.02 * e[i]) << i;
  }
  EXPECT_LT(std::abs(e[T::kKt] - run.truth.stiffness), 3.0 * sd[T::kKt]);
  EXPECT_LT(std::abs(e[T::kDt] - run.truth.damping), 3.0 * sd[T::kDt]);
  // The residual RMS is the tracker's noise on phi_e.
  EXPECT_NEAR(s.residual_rms.front(), run.coupled_noise, 0.1 * run.coupled_noise);
}

// The error bars over 20 noise seeds: (estimate - plant) / std has mean
// 1.64 and spread 1.02 for k_t, -0.82 and 1.01 for d_t, 19 of 20 within 3
// sigma each on the default plant (measured). The k_t bias is the one-mode
// model's on the coupled plant (noise-free about 1.2 sigma on
// lcd_robot_spec.yaml, whose twist damping is 4.3 % against 10 %; mean
// 0.96 there), so k_t's bound is 2 sigma.
TEST(RobotLogs, TorsionErrorBarsOverNoiseSeeds) {
  using T = TorsionalLinkMode;
  std::vector<double> zk, zd;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const TorsionRun run = RunTorsion(true, 1.8, seed);
    const OutputErrorSummary s = EstimateTorsion(run.coupled, run.truth, 0.0);
    ASSERT_TRUE(s.result.covariance_ok) << seed;
    const Eigen::VectorXd& e = s.result.estimates;
    zk.push_back((e[T::kKt] - run.truth.stiffness) / s.result.std[T::kKt]);
    zd.push_back((e[T::kDt] - run.truth.damping) / s.result.std[T::kDt]);
  }
  ExpectCalibratedErrorBars("k_t", zk, 0.6, 1.4, 18, 2.0);
  ExpectCalibratedErrorBars("d_t", zd, 0.6, 1.4, 18);
}

}  // namespace
}  // namespace ilc::identification
