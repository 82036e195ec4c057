#pragma once
// Closed-loop simulation of the LCD substrate transfer robot: the plant of
// robot/plant.h under the controller of the paper's fig. 7 (docs/robot.md, Controller)
// with motor encoders and a laser tracker (docs/robot.md, Sensors).
//
// Controller, per actuated joint j, at 1 kHz with zero-order-hold torques:
//  - motor reference (paper eq. 19) for the nominal equivalent drive:
//      q_md = N_eq [q_ld + (J_l s^2 + d_l s) / (d_req s + k_req) q_ld + g_c / k_req]
//    with J_l the nominal diagonal load inertia M_cc(q_ld(t)) and g_c the
//    nominal static load (gravity), so the robot starts at rest;
//  - reference correction (paper eq. 13): q_mr = q_md + r_q, with r_q given
//    for Joints 1 and 2 in motor rad (SimulationInputs), zero for the others;
//  - correction feedforward (paper eq. 20, ControllerOptions::
//    correction_feedforward): tau_r = P_mu_hat^-1 r_q of the nominal
//    equivalent drive with load inertia J_l = M_cc(q_ld(t)):
//      J_l z'' + (d_l + d_req) z' + k_req z = (d_req r_q' + k_req r_q) / N_eq,
//      tau_r = J_eq r_q'' + d_eq r_q' + (k_req (r_q / N_eq - z)
//              + d_req (r_q' / N_eq - z')) / N_eq,
//    z the load's response (trapezoidal rule), r_q', r_q'' central
//    differences of the given samples;
//  - feedforward tau_ff = J_eq N_eq q_ld'' + d_eq N_eq q_ld' +
//      (tau_rigid,c + d_l q_ld') / N_eq, tau_rigid the rigid nominal model's
//    inverse dynamics (RigidInverseDynamics) along q_ld;
//  - feedback: position P loop (bandwidth f_p) around a velocity PI loop
//    (bandwidth f_v, integral corner f_v / 4) on the motor encoder,
//      v_c = 2 pi f_p (q_mr - q_m) + q_mr',
//      tau_fb = K_v [(v_c - v_m) + (2 pi f_v / 4) integral (v_c - v_m) dt],
//      K_v = 2 pi f_v (J_eq + J_l(q_ld(0)) / N_eq^2),
//    v_m the backward difference of the encoder.
// The nominal model differs from the plant (NominalModelOptions): scaled
// inertias and transmission stiffnesses, no friction, single-stage drives.
// The simulator knows no learning law: r_q are input arrays.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ilc/robot/model.h"

namespace ilc::robot {

/// How the controller's nominal model differs from the plant.
struct NominalModelOptions {
  /// Factor on every mass and inertia of the plant (0.93: 7 % light).
  double inertia_scale = 0.93;
  /// Factor on every transmission stiffness (1.07: 7 % stiff).
  double stiffness_scale = 1.07;
  bool IsValid(std::string* why) const;
};

/// Decentralized motor-side feedback (docs/robot.md, Controller), per joint 1..6.
struct ControllerOptions {
  /// Velocity-loop bandwidth, Hz (half the locked-motor mode by default).
  std::array<double, kNumJoints> velocity_bandwidth_hz{4.0, 5.0, 7.5, 7.5, 12.5, 12.5};
  /// Position-loop bandwidth, Hz.
  std::array<double, kNumJoints> position_bandwidth_hz{1.0, 1.25, 1.9, 1.9, 3.1, 3.1};
  /// Control and sampling rate, Hz.
  double rate_hz = 1000.0;
  /// Paper eq. (20): the linear model feedforward acts on the corrected
  /// motor reference q_md + r_q, so a correction r_q also adds the torque
  /// P_mu_hat^-1 r_q (the nominal equivalent drive's motor torque that moves
  /// the motor along r_q). False: r_q reaches the motor through the
  /// feedback C only.
  bool correction_feedforward = true;
  bool IsValid(std::string* why) const;
};

/// Motor encoders and the laser tracker (docs/robot.md, Sensors), and optional
/// load-side encoders.
struct SensorOptions {
  /// Encoder resolution, counts per motor revolution (0: ideal).
  double encoder_counts_per_rev = 1048576.0;
  /// Load-side encoders of the rotary Joints 2, 5, 6, counts per
  /// revolution, and linear scales of the prismatic Joints 1, 3, 4,
  /// resolution in m (0: SimulationResult::link_encoder holds the true load
  /// positions). Not used by the controller.
  double link_encoder_counts_per_rev = 0.0;
  double link_scale_resolution_m = 0.0;
  /// Tracker noise, standard deviation per axis, m (0: noise-free).
  double tracker_noise_m = 20e-6;
  /// Seed of the tracker noise (std::mt19937_64).
  std::uint64_t seed = 1;
  bool IsValid(std::string* why) const;
};

/// Integration of the plant.
struct IntegrationOptions {
  /// RK4 steps per control period. The default 10 (0.1 ms) resolves the
  /// fastest intermediate-stage mode (Joint 6, about 2.5 kHz, omega h = 1.6
  /// inside RK4's stability limit 2.8); halving the step changes the tip
  /// error by far less than 1 % (tested).
  int substeps = 10;
  bool IsValid(std::string* why) const;
};

/// A load-side reference q_ld(t) sampled at the control rate, with its
/// derivatives, and the hand whose tracker targets are measured.
struct Reference {
  Eigen::MatrixXd q, qd, qdd;  ///< N x 8 each (ph3 = ph4 = 0)
  int tracked_hand = 6;        ///< 5 or 6
  double sample_time = 1e-3;   ///< s
  Eigen::Index samples() const { return q.rows(); }
};

/// Reference corrections of paper eq. (13), motor rad, one entry per
/// sample (size N) or empty for none.
struct SimulationInputs {
  Eigen::VectorXd joint1_correction;
  Eigen::VectorXd joint2_correction;
};

/// Everything that defines a closed-loop run besides the reference.
struct SimulationOptions {
  NominalModelOptions nominal;
  ControllerOptions controller;
  SensorOptions sensors;
  IntegrationOptions integration;
  bool payload = true;
  /// Called as progress(done, total) with the number of control samples
  /// simulated every `progress_interval` samples and once at the end, on
  /// the simulating thread; empty: not called. It does not change the run.
  std::function<void(Eigen::Index done, Eigen::Index total)> progress;
  /// Samples between two progress calls, >= 1.
  Eigen::Index progress_interval = 500;
  bool IsValid(std::string* why) const;
};

/// Samples of one run at the control rate, N rows each.
struct SimulationResult {
  Eigen::VectorXd time;             ///< s
  Eigen::MatrixXd q;                ///< N x 8 load coordinates (true)
  Eigen::MatrixXd motor_position;   ///< N x 6 true motor angles, rad
  Eigen::MatrixXd encoder;          ///< N x 6 measured motor angles, rad
  /// N x 6 measured load-side positions of the joints (SensorOptions'
  /// link_encoder_counts_per_rev, link_scale_resolution_m), rad or m; the
  /// log's q_l columns (empty: the log takes them from q).
  Eigen::MatrixXd link_encoder;
  Eigen::MatrixXd motor_torque;     ///< N x 6 applied torque u (held over the period), N m
  Eigen::MatrixXd motor_reference;  ///< N x 6 q_mr = q_md + r_q, rad
  Eigen::MatrixXd load_reference;   ///< N x 8 q_ld
  Eigen::MatrixXd tip, base;        ///< N x 2 tracker measurements (X, Y), m
  Eigen::MatrixXd tip_reference, base_reference;  ///< N x 2 rigid kinematics of q_ld, m
  Eigen::VectorXd phi_e;                          ///< signed eq. (11), rad
  Eigen::VectorXd delta_prime;                    ///< eq. (14), m
  /// Tip X error, reference minus measurement (the sign of the paper's
  /// e = q_ld - q_l, eq. 23), m.
  Eigen::VectorXd tip_x_error;
  /// The same three errors from the noise-free target positions (the
  /// simulation's ground truth, what a perfect tracker would report): what
  /// a law changes, without the fresh sensor noise of each trial.
  Eigen::VectorXd phi_e_true, delta_prime_true, tip_x_error_true;
  int tracked_hand = 6;
  double wall_time_s = 0.0;
  /// Simulated time over wall-clock time.
  double real_time_factor = 0.0;
};

/// Runs the closed loop along `reference`.
/// @throws std::invalid_argument if options are invalid, the reference has
///         fewer than 2 samples or wrong column counts, or a correction has
///         a size other than 0 or N.
/// @throws ilc::ComputationError if the integration diverges (a state not
///         finite or above 1e12, e.g. a drive mode faster than the RK4 step
///         integrates: omega h > 2.8); the message names the time and, when
///         one is too fast for the step, the drive (drives.jointN).
SimulationResult Simulate(const RobotParameters& parameters, const Reference& reference,
                          const SimulationOptions& options, const SimulationInputs& inputs = {});

/// The nominal parameters the controller uses (NominalModelOptions).
RobotParameters NominalParameters(const RobotParameters& plant, const NominalModelOptions& options);

// ---------------------------------------------------------------------------
// Tasks and excitation scenarios (docs/robot.md, Task).

enum class TaskKind { kJoint6, kJoint5 };

/// Loading/unloading task: still, extend, dwell, retract, still.
struct TaskOptions {
  TaskKind kind = TaskKind::kJoint6;
  double height_m = 6.1;            ///< hand height z_h in [1.6, 6.1]
  double extension_start_m = -1.0;  ///< wrist extension e at rest
  double extension_end_m = 1.8;     ///< e at the far end
  double still_s = 0.5;             ///< at rest before and after
  double move_s = 1.6;              ///< each quintic move (calibrated, see lcd_robot.yaml)
  double dwell_s = 1.0;             ///< at the far end
  bool IsValid(std::string* why) const;
};

/// The task's load-side reference at `rate_hz` (quintic wrist profile
/// mapped through the arm's b = acos(e / 2a), the other arm retracted at
/// extension_start_m, Joints 1 and 2 at zero, lifts split equally).
/// @throws std::invalid_argument if !options.IsValid() or the height is
///         outside [base_height, base_height + 2 lift_max].
Reference BuildTaskReference(const RobotModel& model, const TaskOptions& options,
                             double rate_hz = 1000.0);

/// Identification excitation on one joint at a fixed posture.
struct ExcitationOptions {
  int joint = 1;  ///< 1..6
  enum class Signal { kChirp, kMultisine } signal = Signal::kChirp;
  double amplitude = 1e-3;  ///< load units (m or rad)
  double f_min_hz = 0.5;
  double f_max_hz = 20.0;
  double duration_s = 10.0;
  double ramp_s = 0.5;            ///< raised-cosine fade in/out
  int multisine_components = 20;  ///< log-spaced, Schroeder phases
  double height_m = 6.1;
  double extension_m = 1.8;  ///< extension of the tracked hand (Joint 6)
  bool IsValid(std::string* why) const;
};

/// Reference for an excitation run (posture as for the Joint 6 task at
/// that extension; the excitation is added to the chosen joint).
Reference BuildExcitationReference(const RobotModel& model, const ExcitationOptions& options,
                                   double rate_hz = 1000.0);

}  // namespace ilc::robot
