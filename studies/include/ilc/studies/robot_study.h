#pragma once
// The paper's serial ILC on the full LCD substrate transfer robot (paper
// sec. III-B to IV, figs. 8-10; docs/robot.md, Controller to The paper's learning scheme).
//
// The learning design is built from the controller's NOMINAL model
// (robot::NominalParameters), never from the plant's true parameters:
//  - two channels, eqs. (17)-(18): Joint 1's motor reference learns from
//    e = -delta' (eq. 14, the tip's X offset left after undoing the yaw
//    error about O_J2), Joint 2's from e = -phi_e (signed eq. 11);
//  - L per joint, eq. (24): L = P_lu^-1 P_mu of the nominal equivalent
//    drive of eq. (4) (MakeEquivalentDrive of the nominal parameters) with
//    the nominal load inertia J_l = M_cc of the rigid nominal model along
//    the task (learning_filter.h, type `joint`); L maps a load-side error
//    (m for Joint 1, rad for Joint 2) to a motor-side reference correction
//    (motor rad), so N_eq is inside L;
//  - units of the errors. L's input is the joint's load-side error, the
//    errors are task-space quantities; the conversion is the Jacobian of
//    (delta', phi_e) with respect to (x1, th2) of the nominal kinematics
//    (ErrorJacobian): with p(q) = (x1, 0) + sum_k R(alpha_k . q) v_k
//    (robot/model.h) a carriage move dx1 moves the tip by (dx1, 0) and O_J2
//    with it, so delta' (eq. 14 with eq. 15, O_J2 = (x1, 0)) changes by dx1
//    and phi_e not at all; a Joint 2 rotation dth2 turns the base-to-tip
//    vector by dth2 (psi4 = th2 + ph3 + ph4), so phi_e (eq. 11) changes by
//    dth2, while P_tc = O_J2 + R(-phi_e) (P_ta - O_J2) (eqs. 15-16) undoes
//    that rotation about O_J2 and delta' does not change. The Jacobian is
//    the identity, so the conversion factor is 1 on both channels (the
//    errors enter L as they are, in m and rad); BuildRobotJointDesign
//    checks it to 1e-6 at the task's farthest posture and refuses
//    otherwise (the decoupled per-joint design would not hold);
//  - Q: zero-phase 5th-order Butterworth at 2 Hz by default (the paper's);
//  - the ends of the trial and the tracker noise are part of the design
//    (docs/robot.md, The paper's learning scheme): Q is applied to the error
//    before the differentiating L (order filter_before_learning, L Q e),
//    L extends the trial by odd reflection and Q by constant padding, and
//    the new correction is faded in over `taper_start_s` so that the first
//    motor reference of a trial equals the uncorrected one (the robot
//    starts at rest there; a step would be a transient the next trial
//    learns from).
//
// The design is produced as a design file (learning_workflow.h format)
// and parsed by ParseLearningDesign, so the design that `ilc reproduce-paper`
// writes to DIR/design.yaml is exactly the one it used and can drive
// `ilc update` on a real robot (same fingerprint).
//
// RunRobotStudy runs the iterations in the trial loop of trial_loop.h
// (RobotTrialPlant) with the same code path as `ilc update`
// (LearningStateLaw): Simulate -> robot::SimulationLog ->
// UpdateLearningState -> CorrectionsLog -> the corrections' columns as the
// next trial's input. Each trial gets fresh tracker noise (seed + iteration).

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ilc/io/learning_state.h"
#include "ilc/plot/plot.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/simulator.h"
#include "ilc/design/learning_filter.h"
#include "ilc/studies/learning_workflow.h"
#include "ilc/design/serial_ilc.h"

namespace ilc::studies {

/// Which single load inertia the LTI learning filter of a joint uses.
enum class LoadInertiaChoice {
  kTaskMean,      ///< mean of M_cc(q_ld(t)) over the task (default)
  kStartPosture,  ///< M_cc(q_ld(0)), the posture the controller's gains use
};

/// How the robot's learning design is made.
struct RobotLearningOptions {
  /// The design's `name` (free text; part of its fingerprint).
  std::string name = "lcd_serial";

  /// Q of both channels. The paper: 5th-order Butterworth, 2 Hz, zero phase.
  design::QFilterOptions q_filter;

  /// Where Q acts (serial_ilc.h). Filtering the noisy error before the
  /// differentiating L is the default (docs/robot.md, The paper's learning scheme).
  design::LearningOrder order = design::LearningOrder::kFilterBeforeLearning;

  /// g on both channels, finite and > 0.
  double learning_gain = 1.0;

  /// Raised-cosine fade-in of each new correction, s, >= 0 (0.25 s: the
  /// task's 0.5 s of rest before the first move keeps the correction the
  /// zero-phase Q spreads ahead of the move).
  double taper_start_s = 0.25;

  /// Fade-out at the end, s, >= 0 (0: the residual vibration after the last
  /// move is learned to the last sample).
  double taper_end_s = 0.0;

  /// Inversion of the non-minimum-phase P_lu / P_mu (zpetc.h).
  design::InversionMethod inversion = design::InversionMethod::kZpetc;

  /// How L extends the trial at its ends (zpetc.h).
  design::EndExtension extension = design::EndExtension::kOddReflection;

  /// The load inertia of the joint models.
  LoadInertiaChoice load_inertia = LoadInertiaChoice::kTaskMean;

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// The nominal per-joint models the design is built from.
struct RobotJointDesign {
  /// Joints 1 and 2: the nominal equivalent drive (eq. 4) and J_l.
  design::NominalJointModel joint1, joint2;
  /// The controller of simulator.h (P position loop around a PI velocity
  /// loop with gains from the nominal model at the start posture) in the
  /// PID form of FeedbackGains (kp = K_v (k_p + w_i), ki = K_v w_i k_p,
  /// kd = K_v): for the nominal closed loop of each joint.
  design::FeedbackGains gains1, gains2;
  /// Range of the Joint 2 load inertia M_th2th2 along the task, kg m^2
  /// (Joint 1's, the total mass, is constant).
  double joint2_inertia_min = 0.0, joint2_inertia_max = 0.0;
  /// d(delta', phi_e) / d(x1, th2) of the nominal kinematics at the
  /// posture where the tracked hand is extended farthest (ErrorJacobian).
  Eigen::Matrix2d error_jacobian = Eigen::Matrix2d::Zero();
  double sample_time = 1e-3;  ///< the controller's, s
  Eigen::Index samples = 0;   ///< of the task
};

/// d(delta', phi_e) / d(x1, th2) at load posture q (8), by central
/// differences (step 1e-6 m or rad) of the rigid kinematics of `model`
/// through robot::AngleError and robot::OffsetError, for the tracked hand
/// (5 or 6). Rows: delta' (m), phi_e (rad); columns: x1 (m), th2 (rad).
/// @throws std::invalid_argument for a hand other than 5 or 6.
Eigen::Matrix2d ErrorJacobian(const robot::RobotModel& model, const robot::Vector8& q,
                              int tracked_hand);

/// The nominal joint models of Joints 1 and 2 for `reference` under the
/// controller of `simulation` (its nominal model options, rate, payload).
/// @throws std::invalid_argument for invalid options, an empty reference,
///         or an error Jacobian farther than 1e-6 from the identity.
RobotJointDesign BuildRobotJointDesign(const robot::RobotParameters& plant,
                                       const robot::Reference& reference,
                                       const robot::SimulationOptions& simulation,
                                       const RobotLearningOptions& options = {});

/// The design file (learning_workflow.h format) of the two channels:
/// joint1 (error_column delta_prime, error_sign -1, corrects r_q1, unit
/// rad) and joint2 (phi_e, -1, r_q2, rad), L of type `joint` with the
/// nominal models, Q and the options in `defaults`.
/// @throws std::invalid_argument if !options.IsValid().
nlohmann::json RobotLearningDesignJson(const RobotJointDesign& joints,
                                       const RobotLearningOptions& options = {});

/// The design of RobotLearningDesignJson built directly from the typed
/// options (no text in between): the same channels, law and fingerprint as
/// LoadLearningDesign of the file written from that JSON, which is what a
/// run uses and `ilc update` reads.
/// @throws std::invalid_argument if !options.IsValid().
LearningDesign BuildRobotLearningDesign(const RobotJointDesign& joints,
                                        const RobotLearningOptions& options = {});

/// ParseLearningDesign of the YAML text of `design_json` (ToYamlString),
/// with `file_name` in messages: the design as `ilc update` reads the file
/// (the independent path that BuildRobotLearningDesign is tested against).
LearningDesign ParseRobotLearningDesign(const nlohmann::json& design_json,
                                        const std::string& file_name = "design.yaml");

/// The corrections of a CorrectionsLog as simulator inputs (columns r_q1,
/// r_q2 of the design's channels joint1, joint2).
/// @throws std::invalid_argument if a column is missing.
robot::SimulationInputs InputsFromCorrections(const LearningDesign& design, const Log& corrections);

/// The numbers of one trial of a study.
struct RobotStudyIteration {
  int iteration = 0;                 ///< j: the trial run with r_j
  robot::SimulationSummary summary;  ///< tip_x_rms_mm, tip_x_min_mm, ...
  double tip_x_peak_to_peak_mm = 0.0;
  double base_x_min_mm = 0.0, base_x_max_mm = 0.0;
  double delta_prime_rms_mm = 0.0;  ///< of the learned errors
  double phi_e_rms_mrad = 0.0;
  /// The same of the noise-free errors (SimulationResult::*_true).
  double true_tip_x_rms_mm = 0.0, true_delta_prime_rms_mm = 0.0, true_phi_e_rms_mrad = 0.0;
  /// max |r_j| per channel (motor rad) of the corrections applied.
  double correction1_max_abs = 0.0, correction2_max_abs = 0.0;
  double wall_time_s = 0.0;  ///< simulation and update
};

/// What a study runs.
struct RobotStudyOptions {
  robot::TaskOptions task;              ///< the paper's: Joint 6 at 6.1 m
  robot::SimulationOptions simulation;  ///< tracker noise 20 um by default
  RobotLearningOptions learning;
  /// Learning updates (trials 0..iterations), >= 0.
  int iterations = 20;
  /// Called after each trial (for progress reports).
  std::function<void(const RobotStudyIteration&)> on_trial;
  /// Called after each trial with the trial's simulation too (for
  /// measurements beyond RobotStudyIteration), after on_trial.
  std::function<void(const RobotStudyIteration&, const robot::SimulationResult&)> on_run;
  bool IsValid(std::string* why) const;
};

/// Frequency-domain view of the design on its own nominal model.
struct RobotDesignAnalysis {
  /// max_f |Q| |1 - g L T_l| per channel, T_l the nominal map of the joint
  /// from the correction r_q to the load (torsion and coupling ignored, as
  /// in the design): P_lu / P_mu = P_eu with the correction feedforward of
  /// eq. (20) (ControllerOptions::correction_feedforward), else the loop
  /// closed by the feedback alone; ConvergenceFactor on 0.05..50 Hz.
  design::ConvergenceReport joint1, joint2;
  /// RMS of (1 - Q) e_0 for the first trial's tip X error, mm: the error
  /// the law cannot learn (e_inf = (1 - Q) / (1 - Q + g Q L P) e_0 with
  /// L P = 1), a floor for the tip X RMS after learning.
  double tip_x_floor_rms_mm = 0.0;
};

/// Result of RunRobotStudy.
struct RobotStudyResult {
  nlohmann::json design_json;  ///< the design file's content
  LearningDesign design;
  RobotJointDesign joints;
  RobotDesignAnalysis analysis;
  std::vector<RobotStudyIteration> iterations;  ///< trials 0..n
  robot::SimulationResult first, last;          ///< trials 0 and n
  LearningState state;                          ///< r_{n+1}, for a next trial
  /// 100 (1 - p2p_n / p2p_0) of the tip X error.
  double peak_to_peak_reduction_percent = 0.0;
  /// max_j 100 (rms_j / rms_{j-1} - 1) of the tip X RMS, >= 0 (0 when it
  /// never rises).
  double max_rms_rise_percent = 0.0;
  double wall_time_s = 0.0;
};

/// Runs the study. @throws std::invalid_argument for invalid options.
RobotStudyResult RunRobotStudy(const robot::RobotParameters& plant,
                               const RobotStudyOptions& options = {});

/// summary.json of a study: task and design (name, fingerprint), analysis,
/// `iterations` (one record each: iteration, tip_x_rms_mm, tip_x_min_mm,
/// tip_x_max_mm, tip_x_peak_to_peak_mm, base_x_rms_mm, base_x_min_mm,
/// base_x_max_mm, delta_prime_rms_mm, phi_e_rms_mrad, correction maxima,
/// wall_time_s), peak_to_peak_reduction_percent, `paper` (the published
/// numbers, docs/robot.md, The paper's learning scheme) and `targets` (the paper's results as targets, each with the
/// measured value and whether it is met).
nlohmann::json RobotStudySummaryJson(const RobotStudyResult& result,
                                     const RobotStudyOptions& options);

/// The study's numbers beside the paper's, as a printed table.
std::string RobotStudyReport(const RobotStudyResult& result);

/// Fig. 8: tip and base X error (mm) against time, first and last trial.
Figure Figure8(const RobotStudyResult& result);
/// Fig. 9: tip X RMS (mm) against iteration (base X RMS beside it).
Figure Figure9(const RobotStudyResult& result);
/// Fig. 10: the tip point in the X-Y plane, first and last trial (X as
/// the deviation from the reference's X, mm, against Y, m).
Figure Figure10(const RobotStudyResult& result);

}  // namespace ilc::studies
