#pragma once
// The comparison on the full nonlinear robot: an identified
// linear model from the Joint 1 and Joint 2 reference corrections to the
// learned errors, norm-optimal and constrained norm-optimal ILC on it,
// against the paper's serial scheme (robot_study.h) and an input-shaping
// baseline, all run on robot::Simulate with tracker noise.
//
// Identified model (IdentifyRobotModel). Inputs u = (r_q1, r_q2), the
// motor-side reference corrections of eq. (13) in motor rad; outputs
// y = (delta', phi_e) of eqs. (14) and (11) in m and rad. It is built from
// simulated experiments only, never from the plant's parameters:
//  - one run of the task with both corrections excited at once by two
//    band-limited multisines on interleaved frequency lines (so the two
//    inputs are uncorrelated), faded in and out, and the task's
//    uncorrected run; their difference is the response to the excitation
//    without the task's own error (the noise of both runs remains);
//  - structure: the nominal closed loops of Joints 1 and 2
//    (RobotJointDesign, from the controller's nominal model) from motor
//    reference to load position, x_i = T_i r_qi, in series with a 2 x 2
//    second-order filter that carries the torsional mode of the upper
//    assembly:
//      y_p = sum_i [g_pi + b1_pi F1 + b2_pi F2] x_i,
//      F1 = omega s / D(s), F2 = s^2 / D(s), D = s^2 + 2 zeta omega s + omega^2,
//    i.e. every entry is T_i times a biproper second-order transfer
//    function with the common poles D (the twist reacts to the load
//    accelerations of both joints, and phi_e sees the twist; the error
//    Jacobian of robot_study.h makes the static part the identity), plus
//    a fixed bank of first-order low-passes sum_k c_pik a_k / (s + a_k) x_i
//    for what the rigid nominal loops miss below the mode (Joint 2's drive
//    sees the upper assembly through the torsion spring, so the real loop
//    is not the rigid one: the nominal T_2 alone predicts the measured
//    th2 with NRMSE ~0.9 on the identification excitation). This is
//    the model of ilc/identification/modal_model.h on the inputs x_i
//    (m = p = 2); identification::EstimateModalModel finds the mode
//    (omega, zeta) by a grid search (coarse, then fine) and the gains by
//    linear least squares for each candidate (separable least squares);
//  - quality: NRMSE |y - y_hat| / |y| per output on the identification run
//    and on a validation run with a fresh excitation and tracker noise.
//
// Norm-optimal ILC (RunNormOptimalRobotIlc): e_j = -(delta', phi_e) (eqs.
// 17-18), lifted from the identified model, Q = diag(1, rho^2) per sample
// (rho the distance from O_J2 to the tip at the farthest extension, so both
// errors count as tip displacement in m), S = s I on the correction change
// (larger over the first start_hold_s so the correction starts at zero with
// the robot at rest), R = r I. Trial j uses tracker-noise seed seed + j,
// as RunRobotStudy does, so trial 0 is the same run for every law. The
// trials run in the trial loop of trial_loop.h (NormOptimalLaw of
// learning_law.h, RobotTrialPlant), the trust region as its accept hook.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ilc/core/lti.h"
#include "ilc/plot/plot.h"
#include "ilc/robot/simulator.h"
#include "ilc/design/input_shaping.h"
#include "ilc/design/norm_optimal.h"
#include "ilc/studies/robot_study.h"

namespace ilc::studies {

/// How the identification experiments are run and the model fitted.
struct RobotModelFitOptions {
  /// Peak of the excitation on r_q1 and r_q2, motor rad (> 0).
  double amplitude1 = 0.3;
  double amplitude2 = 0.3;
  /// Band of the multisines, Hz (0 < f_min < f_max).
  double f_min_hz = 0.2;
  double f_max_hz = 5.0;
  /// Raised-cosine fade at both ends of the excitation, s (>= 0).
  double fade_s = 0.3;
  /// Seeds of the phases and of the tracker noise of the identification
  /// and validation runs.
  std::uint64_t seed = 1000;
  /// Grid of the mode search: frequency range, Hz, and damping range.
  double mode_min_hz = 1.5;
  double mode_max_hz = 6.0;
  double damping_min = 0.005;
  double damping_max = 0.3;
  /// Corners of the low-pass bank a_k / (s + a_k) beside the mode filter,
  /// Hz (each > 0; may be empty).
  std::vector<double> lowpass_hz{0.3, 0.7, 1.5, 3.0};
  bool IsValid(std::string* why) const;
};

/// The identified model and its quality.
struct IdentifiedRobotModel {
  /// Discrete, 2 inputs (r_q1, r_q2; motor rad), 2 outputs (delta' m,
  /// phi_e rad), sample time of the controller.
  StateSpace model;
  double mode_hz = 0.0;       ///< fitted torsional mode (undamped), Hz
  double mode_damping = 0.0;  ///< fitted damping ratio
  /// Coefficients per output p (rows) and input i: g, b1, b2 (file comment).
  Eigen::Matrix2d g = Eigen::Matrix2d::Zero(), b1 = Eigen::Matrix2d::Zero(),
                  b2 = Eigen::Matrix2d::Zero();
  /// The low-pass bank's corners (Hz) and coefficients, 2 x 2K, column
  /// K i + k for input i and corner k.
  std::vector<double> lowpass_hz;
  Eigen::MatrixXd lowpass;
  /// NRMSE per output (delta', phi_e) on the identification run and on the
  /// validation run.
  Eigen::Vector2d fit_nrmse = Eigen::Vector2d::Zero();
  Eigen::Vector2d validation_nrmse = Eigen::Vector2d::Zero();
  /// The measured and predicted validation responses (N x 2 each).
  Eigen::MatrixXd validation_measured, validation_predicted;
  int simulations = 0;  ///< full-robot runs used (identification, validation)
  double wall_time_s = 0.0;
};

/// The band-limited multisine excitation of the two corrections (N x 2,
/// motor rad) used by IdentifyRobotModel for `seed`.
Eigen::MatrixXd RobotExcitation(Eigen::Index samples, double sample_time,
                                const RobotModelFitOptions& options, std::uint64_t seed);

/// The model of the file comment for the mode (omega, zeta) and
/// coefficients, with the nominal closed loops of `joints`: T in series with
/// identification::ModalModelStateSpace.
StateSpace RobotModelStructure(
    const RobotJointDesign& joints, double mode_hz, double damping, const Eigen::Matrix2d& g,
    const Eigen::Matrix2d& b1, const Eigen::Matrix2d& b2,
    const std::vector<double>& lowpass_hz = {},
    const Eigen::Ref<const Eigen::MatrixXd>& lowpass = Eigen::MatrixXd::Zero(2, 0));

/// Identifies the model at the task of `reference`. `uncorrected` is the
/// task's run without corrections (trial 0; its noise seed is not reused).
/// @throws std::invalid_argument for invalid options or sizes.
IdentifiedRobotModel IdentifyRobotModel(const robot::RobotParameters& plant,
                                        const robot::Reference& reference,
                                        const robot::SimulationOptions& simulation,
                                        const RobotJointDesign& joints,
                                        const robot::SimulationResult& uncorrected,
                                        const RobotModelFitOptions& options = {});

/// The error channels e = -(delta', phi_e) of a run as a supervector
/// (sample-major, 2 N).
Eigen::VectorXd RobotErrorSupervector(const robot::SimulationResult& run);

/// Norm-optimal learning on the robot.
struct NormOptimalRobotOptions {
  /// kRiccati or kCholmod (unconstrained) or kIpopt / kInteriorPoint (with
  /// `constraints`). The robot's constrained QP is badly conditioned
  /// (Q = diag(1, rho^2) on errors of a few mm, S = 2e-5): at its default
  /// tolerance (1e-9) Ipopt reports an optimum whose objective J is about
  /// 2e-4 (relative) above the interior-point method's (1e-5 at 1e-12, at
  /// several times the cost), with corrections up to 20 % of a bound apart
  /// (test ConstrainedLawKeepsItsActiveBounds; `ilc compare` reports both).
  design::NormOptimalOptions solver;
  /// S = s_weight I and R = r_weight I (1/rad^2); Q = diag(1, rho^2) (1/m^2).
  double s_weight = 2e-5;
  double r_weight = 0.0;
  /// S is multiplied by start_hold_factor over the first start_hold_s.
  double start_hold_s = 0.1;
  double start_hold_factor = 1e4;
  /// The learned error is low-passed (zero-phase 4th-order Butterworth) at
  /// this frequency before the update, Hz; 0 learns from the raw error. The
  /// model is fitted below 5 Hz (RobotModelFitOptions::f_max_hz) and is not
  /// to be trusted above; without the filter the law amplifies the error
  /// there within 3 to 4 trials (S = 2e-4 at 3.1 m: tip RMS 1.34, 0.36,
  /// 0.22, 1.32, 9.2 mm).
  double error_filter_hz = 4.0;
  /// Trust region over trials (the Levenberg-Marquardt rule applied to
  /// experiments): after each trial the ratio of the measured decrease of
  /// |F_t e|_Q^2 to the decrease the model predicted for the update
  /// decides (F_t a zero-phase 4th-order Butterworth low-pass at
  /// trust_filter_hz, above the learning filter so that the error the
  /// corrections excite beyond it counts, below the tracker noise's band so
  /// that the ratio is not noise; 0 Hz: unfiltered): ratio < trust_reject_below: the
  /// trial is rejected (the next update starts again from the previous
  /// corrections and their error) and S is multiplied by trust_factor;
  /// ratio < trust_shrink_below: accepted, S multiplied by trust_factor;
  /// ratio > trust_expand_above: accepted, S divided by trust_factor, not
  /// below s_weight. Guards the iteration against the model's errors,
  /// which bounds make it exploit: without it the constrained law's tip
  /// RMS creeps from 0.147 to 0.227 mm over 20 noise-free trials at 3.1 m
  /// (its corrections excite error above the learning filter, where the
  /// model does not hold); with it (trust_factor 10) it stays at 0.150 mm.
  /// Off when trust_factor is 1 (the default; RunComparison turns it on for
  /// the constrained law, ComparisonOptions::constrained_trust_factor).
  double trust_reject_below = 0.0;
  double trust_shrink_below = 0.75;
  double trust_expand_above = 0.9;
  double trust_factor = 1.0;
  double trust_filter_hz = 10.0;
  /// Bounds on the corrections and their per-sample change (backends
  /// kIpopt and kInteriorPoint).
  design::NormOptimalConstraints constraints;
  /// A second solver (another backend) that solves every update too, from
  /// the same trial data and weights, warm started from its own previous
  /// solution; its corrections are never applied. Its time, status and the
  /// largest difference between its corrections and the applied ones are
  /// recorded per trial (ComparisonIteration::cross_check_*).
  std::optional<design::NormOptimalOptions> cross_check;
  /// Learning updates (trials 0..iterations), >= 0.
  int iterations = 10;
  bool IsValid(std::string* why) const;
};

/// One trial of a law on the robot (any method).
struct ComparisonIteration {
  int iteration = 0;
  double tip_x_rms_mm = 0.0, tip_x_min_mm = 0.0, tip_x_max_mm = 0.0, tip_x_peak_to_peak_mm = 0.0;
  /// |e_j|_Q of the learned errors, mm (tip-equivalent RMS: sqrt(mean of
  /// delta'^2 + rho^2 phi_e^2)); 0 where not applicable.
  double error_norm_mm = 0.0;
  /// The same RMS and norm of the noise-free errors (SimulationResult::
  /// tip_x_error_true, phi_e_true, delta_prime_true): what the law changed,
  /// without the tracker noise of this trial.
  double true_tip_x_rms_mm = 0.0, true_error_norm_mm = 0.0;
  /// For the norm-optimal laws: the model's prediction of this trial's
  /// error norm made at the previous update, mm (NaN for trial 0).
  double predicted_error_norm_mm = std::numeric_limits<double>::quiet_NaN();
  /// Largest violation of the bounds by the applied corrections (0 if
  /// none), in the units of the bound (motor rad, motor rad per sample).
  double constraint_violation = 0.0;
  /// Active bounds of the applied corrections (within 1e-4 of the bound,
  /// relative: the interior-point iterates stay strictly inside).
  Eigen::Index active_bounds = 0;
  /// Time of the update that produced this trial's corrections, s.
  double solve_time_s = 0.0;
  /// The weight s of the update that produced this trial, its ratio of
  /// measured to predicted decrease, and whether the trial was rejected by
  /// the trust region (NaN / false where not applicable).
  double s_weight = std::numeric_limits<double>::quiet_NaN();
  double trust_ratio = std::numeric_limits<double>::quiet_NaN();
  bool rejected = false;
  std::string solver_status;
  /// The norm-optimal backend of the update ("ipopt", "ipm", ...; empty
  /// for the other methods).
  std::string solver_backend;
  double correction1_max_abs = 0.0, correction2_max_abs = 0.0;  ///< motor rad
  /// The cross-check solver's update of the same trial data
  /// (NormOptimalRobotOptions::cross_check): its backend, status, time (s)
  /// and max over samples and both joints of |its correction - the applied
  /// correction| (motor rad; NaN when either update failed). Empty / NaN
  /// without a cross-check.
  std::string cross_check_backend, cross_check_status;
  double cross_check_time_s = std::numeric_limits<double>::quiet_NaN();
  double cross_check_max_difference = std::numeric_limits<double>::quiet_NaN();
  /// Iterations of both solvers, and the difference of the two corrections'
  /// objectives J (norm_optimal.h; evaluated the same way for both from the
  /// lifted model), cross-check minus applied, relative to |J applied|: the
  /// QP's optimum is unique in J, not always in the corrections (directions
  /// the weights barely penalise).
  int solver_iterations = 0, cross_check_iterations = 0;
  double cross_check_objective_difference = std::numeric_limits<double>::quiet_NaN();
};

/// A method's trials at one height.
struct ComparisonRun {
  std::string method;  ///< "paper", "norm_optimal", "constrained", "zv", "zvd"
  double height_m = 0.0;
  std::vector<ComparisonIteration> iterations;
  robot::SimulationResult first, last;
  double wall_time_s = 0.0;
};

/// Runs norm-optimal ILC at the task of `reference`. `first` is trial 0
/// (uncorrected, seed options.sensors.seed).
ComparisonRun RunNormOptimalRobotIlc(
    const robot::RobotParameters& plant, const robot::Reference& reference,
    const robot::SimulationOptions& simulation, const IdentifiedRobotModel& model,
    const robot::SimulationResult& first, const NormOptimalRobotOptions& options,
    const std::function<void(const ComparisonIteration&)>& on_trial = {});

/// rho of the file comment: the largest distance from O_J2 to the tip
/// reference over the task, m.
double TipLeverArm(const robot::SimulationResult& run);

/// The free vibration in the tip X error of `run` over [t0_s, t1_s] (e.g.
/// the dwell after the extension): the least-squares fit of
/// a e^{-zeta w t} cos(w_d t) + b e^{-zeta w t} sin(w_d t) + c + d t on a
/// grid (identification::FitDampedSinusoid) of frequency (2.5 .. 6 Hz, 0.01 Hz:
/// the torsional band of docs/robot.md,
/// Calibration; below 2.5 Hz a ZVD shaper would outlast the task's final
/// 0.5 s of rest) and damping (0.005 .. 0.2, geometric). Returns (frequency Hz, damping). This is
/// what the shapers are tuned to: a measurement of trial 0, not the plant's parameters.
/// @throws std::invalid_argument for a window with fewer than 100 samples.
Eigen::Vector2d EstimateResidualMode(const robot::SimulationResult& run, double t0_s, double t1_s);

/// The task's reference with the Joint 6 drive angle b6 (q, qd, qdd)
/// shaped by `shaper` (ApplyShaper).
robot::Reference ShapeJoint6Reference(const robot::Reference& reference, const design::InputShaper& shaper);

/// The trial's numbers (tip X error of `run`).
ComparisonIteration MeasureTrial(int iteration, const robot::SimulationResult& run, double rho);

/// What `ilc compare` runs.
struct ComparisonOptions {
  std::vector<double> heights{6.1};
  /// Learning updates per ILC method.
  int iterations = 20;
  /// The shapers are tuned at this height to the free vibration of trial 0
  /// in the dwell (EstimateResidualMode).
  double shaper_height_m = 6.1;
  robot::TaskOptions task;  ///< height is overridden per height
  robot::SimulationOptions simulation;
  RobotModelFitOptions fit;
  NormOptimalRobotOptions norm_optimal;
  /// The constrained law's bounds, as fractions of the unconstrained law's
  /// largest |correction| and |correction rate| per channel at the same
  /// height, so that some of them are active.
  double bound_fraction = 0.7;
  double rate_bound_fraction = 0.7;
  /// NormOptimalRobotOptions::trust_factor of the constrained law.
  double constrained_trust_factor = 10.0;
  /// The constrained law's solver: its corrections are applied (kIpopt, the
  /// toolkit's general NLP path and the one the comparison is specified
  /// with, or kInteriorPoint).
  design::NormOptimalBackend constrained_backend = design::NormOptimalBackend::kIpopt;
  /// Also solve every constrained update with the other of the two
  /// backends and record both times and the largest difference of their
  /// corrections (NormOptimalRobotOptions::cross_check).
  bool constrained_cross_check = true;
  bool run_paper = true, run_norm_optimal = true, run_constrained = true, run_shaping = true;
  std::function<void(const std::string& message)> progress;
  bool IsValid(std::string* why) const;
};

struct ComparisonHeight {
  double height_m = 0.0;
  IdentifiedRobotModel model;
  double rho_m = 0.0;
  design::NormOptimalConstraints constraints;  ///< the constrained law's bounds
  std::vector<ComparisonRun> runs;
};

struct ComparisonResult {
  std::vector<ComparisonHeight> heights;
  /// The dwell vibration at shaper_height_m the shapers are tuned to.
  double shaper_mode_hz = 0.0, shaper_damping = 0.0;
  design::InputShaper zv, zvd;
  /// The norm-optimal solver options the run used (options.norm_optimal.solver).
  design::NormOptimalOptions solver;
  double wall_time_s = 0.0;
};

/// @throws std::invalid_argument for invalid options.
ComparisonResult RunComparison(const robot::RobotParameters& plant,
                               const ComparisonOptions& options);

/// summary.json: options, per height the identified model and its fit,
/// per method the iterations (tip_x_rms_mm, tip_x_min_mm, tip_x_max_mm,
/// tip_x_peak_to_peak_mm, error_norm_mm, predicted_error_norm_mm,
/// constraint_violation, active_bounds, solve_time_s, solver_status), and
/// the comparison's targets with measured values and met flags.
nlohmann::json ComparisonSummaryJson(const ComparisonResult& result,
                                     const ComparisonOptions& options);

/// A printed table of the tip X RMS per method and iteration.
std::string ComparisonReport(const ComparisonResult& result);

/// Tip X RMS against iteration, one panel per height, one line per method.
Figure ComparisonRmsFigure(const ComparisonResult& result);
/// Tip X error against time, first and last trial of every method at one height.
Figure ComparisonErrorFigure(const ComparisonHeight& height);

}  // namespace ilc::studies
