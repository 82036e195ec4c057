#pragma once
// The workflow behind `ilc calibrate-robot` (docs/calibration.md): fit a
// few physical values of the simulated robot so that the paper's serial ILC
// (robot_study.h, unchanged: the design from the nominal model, the 2 Hz
// 5th-order zero-phase Q) reproduces the paper's learning result at 6.1 m
// (Tsai et al., figs. 8-9: tip X RMS ~2 -> ~0.3 mm after iteration 1 ->
// ~0.2 mm at iteration 20, peak-to-peak reduction 85.6 %) while the
// uncompensated error stays in its fig. 4 band.
//
// The fit is a bound-constrained derivative-free minimisation (NLopt
// BOBYQA, Powell 2009) of the study's distance to the paper's numbers over
// the values scaled to [0, 1] by their ranges; every evaluation is one
// whole study (trials 0..iterations). Afterwards each value is varied one
// at a time over its range around the calibrated plant (the sensitivity
// table), together with task and controller values that are not plant
// parameters (the move time, the nominal model's error).
//
// The calibrated plant is written as a parameter file: the input file's
// text with the changed values replaced in place (comments kept) and a
// header that says what was calibrated, from which file, within which
// ranges (CalibratedParameterFileText).

#include <array>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ilc/io/config.h"
#include "ilc/plot/plot.h"
#include "ilc/robot/parameters.h"
#include "ilc/studies/robot_study.h"

namespace ilc::studies {

/// A value the calibration varies. Plant values are written into the
/// calibrated parameter file; the others live in the study's options and
/// can only be varied in the sensitivity table.
enum class CalibrationValue {
  /// "torsion_damping_ratio": zeta of both twist springs with the hand
  /// extended at the top, d_i = 2 zeta sqrt(k_ti(z_max) I_twist),
  /// k_ti(z) = k_i l0 / (l0 + z) (docs/robot.md, Torsion), z_max = lift_max
  /// and I_twist = RobotCalibrationOptions::twist_inertia_kgm2. Plant.
  kTorsionDampingRatio,
  /// "coulomb_friction_percent": Coulomb friction of every drive, % of its
  /// rated motor torque tau_r: f_mc = p tau_r / 100 (N m) on the motor
  /// side, f_lc = p tau_r N1 N2 / 100 (load units) on the load side. Plant.
  kCoulombFrictionPercent,
  /// "torsion_stiffness_scale": factor on k3 and k4 of the input parameter
  /// file (1: as given). Plant.
  kTorsionStiffnessScale,
  /// "move_s": each move of the task, s (robot::TaskOptions::move_s).
  /// Sensitivity only.
  kMoveTime,
  /// "nominal_model_error_percent": e, the controller's nominal model with
  /// inertias (1 - e/100) and transmission stiffnesses (1 + e/100) of the
  /// plant's (robot::NominalModelOptions). Sensitivity only.
  kNominalModelErrorPercent,
};

/// The value's name in configs and outputs ("torsion_damping_ratio", ...).
std::string CalibrationValueName(CalibrationValue value);
/// True for the values that live in the parameter file.
bool IsPlantValue(CalibrationValue value);

/// A value and the interval it may take, in its own unit.
struct CalibrationRange {
  CalibrationValue value = CalibrationValue::kTorsionDampingRatio;
  double min = 0.0;
  double max = 0.0;
};

/// What the calibrated plant must reproduce (the paper's serial ILC at the
/// study's height). All RMS and ranges are of the tip X error, mm.
struct RobotCalibrationTargets {
  /// Fig. 9: RMS of trial 1 (after one update) at most this.
  double max_rms_after_iteration_1_mm = 0.35;
  /// Fig. 9: RMS of the last trial at most this.
  double max_rms_last_mm = 0.22;
  /// Fig. 8: 100 (1 - p2p_last / p2p_0) at least this, %.
  double min_peak_to_peak_reduction_percent = 83.0;
  /// Largest rise of the RMS from one trial to the next, at most this, %.
  double max_rms_rise_percent = 5.0;
  /// Fig. 4 (trial 0, uncompensated): RMS, minimum and maximum in these
  /// closed intervals (the band of tests/robot/task_test.cpp).
  std::array<double, 2> first_rms_mm{1.5, 2.5};
  std::array<double, 2> first_min_mm{-8.0, -6.0};
  std::array<double, 2> first_max_mm{1.0, 3.0};
  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// The paper's numbers the fit aims at (figs. 8-9).
struct PaperLearningResult {
  double rms_after_iteration_1_mm = 0.3;
  double rms_last_mm = 0.2;
  double peak_to_peak_reduction_percent = 85.6;
};

/// The numbers of one study that the calibration looks at.
struct CalibrationMetrics {
  double first_rms_mm = 0.0, first_min_mm = 0.0, first_max_mm = 0.0;
  double rms_after_iteration_1_mm = 0.0;
  double rms_last_mm = 0.0;
  double peak_to_peak_reduction_percent = 0.0;
  double max_rms_rise_percent = 0.0;
  /// RMS of (1 - Q) e_0 (RobotDesignAnalysis::tip_x_floor_rms_mm): what the
  /// serial law cannot learn.
  double floor_rms_mm = 0.0;
  double torsional_mode_hz = 0.0;
};

/// The metrics of a finished study.
CalibrationMetrics MeasureCalibrationMetrics(const RobotStudyResult& study);

/// One target against a study.
struct CalibrationTargetCheck {
  std::string name;  ///< e.g. "rms_last_mm"
  double value = 0.0;
  double lower = 0.0, upper = 0.0;  ///< -inf / +inf where unbounded
  bool met = false;
};

/// Every target of `targets` checked against `metrics`.
std::vector<CalibrationTargetCheck> CheckCalibrationTargets(
    const CalibrationMetrics& metrics, const RobotCalibrationTargets& targets);

/// The fit's cost: the squared relative distances to the paper's three
/// numbers, ((r1 - p1) / p1)^2 + ((rn - pn) / pn)^2 + ((R - P) / (100 -
/// P))^2 (R the peak-to-peak reduction, so that 100 % counts as far as 0
/// % of the remaining error), plus 100 times the squared violation of each
/// fig. 4 band and of the rise limit, relative to the band's width (to the
/// limit for the rise): 0 only on the paper's numbers inside the bands.
double CalibrationCost(const CalibrationMetrics& metrics, const PaperLearningResult& paper,
                       const RobotCalibrationTargets& targets);

/// Everything a calibration run takes.
struct RobotCalibrationOptions {
  /// The robot parameter file the calibration starts from; required.
  std::filesystem::path parameter_file;
  /// The plant values fitted: at least one, each at most once, plant
  /// values only (IsPlantValue), min < max.
  std::vector<CalibrationRange> fit;
  /// Further values varied one at a time in the sensitivity table besides
  /// the fitted ones (any value, each at most once, not one of `fit`).
  std::vector<CalibrationRange> sensitivity;
  /// Points per value in the sensitivity table, evenly spaced over its
  /// range, ends included; 0: no sensitivity table, else >= 2.
  int sensitivity_points = 5;
  RobotCalibrationTargets targets;
  PaperLearningResult paper;
  /// The study run at every evaluation (iterations, task, simulation,
  /// learning design: the paper's by default). Its on_trial / on_run are
  /// not used.
  RobotStudyOptions study;
  /// NLopt's budget: studies run by the fit, >= 2 (BOBYQA needs 2 n + 1
  /// for its first model of n values).
  int max_evaluations = 60;
  /// Relative tolerance on the scaled values in [0, 1] (NLopt xtol_rel),
  /// in (0, 0.5].
  double relative_tolerance = 1e-3;
  /// Rated motor torques of Joints 1..6, N m (coulomb_friction_percent).
  std::array<double, 6> rated_motor_torque_nm{12.0, 12.0, 15.0, 10.0, 15.0, 15.0};
  /// The twisting assembly's inertia with the hand extended at the top,
  /// kg m^2 (torsion_damping_ratio; docs/robot.md, Torsion).
  double twist_inertia_kgm2 = 850.0;
  /// Called after each study (fit and sensitivity) on the calling thread.
  std::function<void(const struct CalibrationEvaluation&)> on_evaluation;
  /// False with the option and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// One study run by the calibration.
struct CalibrationEvaluation {
  int index = 0;      ///< 0, 1, ... over the whole run
  std::string phase;  ///< "start", "fit", "calibrated" or "sensitivity"
  /// The fitted values (in the order of RobotCalibrationOptions::fit) and,
  /// in the sensitivity phase, the varied one.
  std::vector<double> values;
  std::string varied;           ///< sensitivity: the varied value's name
  double varied_value = 0.0;    ///< sensitivity: its value
  CalibrationMetrics metrics;
  double cost = 0.0;            ///< CalibrationCost
  double wall_time_s = 0.0;
};

/// One row of the sensitivity table.
struct CalibrationSensitivityRow {
  CalibrationValue value = CalibrationValue::kTorsionDampingRatio;
  double at = 0.0;  ///< the varied value, its unit
  CalibrationMetrics metrics;
};

/// What a calibration found.
struct RobotCalibrationResult {
  robot::RobotParameters original_plant, calibrated_plant;
  /// Per fitted range (the order of the options): the input file's value
  /// and the calibrated one.
  std::vector<double> start_values, calibrated_values;
  /// The studies of both plants (for the figures).
  RobotStudyResult original_study, calibrated_study;
  CalibrationMetrics original, calibrated;
  double original_cost = 0.0, calibrated_cost = 0.0;
  std::vector<CalibrationTargetCheck> original_targets, calibrated_targets;
  bool all_targets_met = false;
  /// Ranges that exclude the input file's value, values that ended at an
  /// edge of their range, targets the calibration did not reach: one
  /// sentence each, naming the value or target.
  std::vector<std::string> warnings;
  int fit_evaluations = 0;
  std::string stop_reason;  ///< NLopt's, e.g. "xtol reached"
  std::vector<CalibrationEvaluation> evaluations;
  std::vector<CalibrationSensitivityRow> sensitivity;
  double wall_time_s = 0.0;
};

/// The value in `plant` / `study`: the mean zeta of both springs, the mean
/// Coulomb friction of the drives' motor sides in % of their rated torques,
/// 1 for the stiffness scale, the move time, the nominal model's mean
/// error (100 (1 - inertia_scale) and 100 (stiffness_scale - 1) averaged).
double CurrentCalibrationValue(CalibrationValue value, const robot::RobotParameters& plant,
                               const RobotStudyOptions& study,
                               const RobotCalibrationOptions& options);

/// A value and what it is set to.
struct CalibrationSetting {
  CalibrationValue value = CalibrationValue::kTorsionDampingRatio;
  double x = 0.0;
};

/// `base` and `base_study` with the settings applied (see CalibrationValue):
/// the stiffness scale first, so that a damping ratio set with it is that
/// of the scaled springs. Values not set keep base's.
void ApplyCalibrationValues(const std::vector<CalibrationSetting>& settings,
                            const RobotCalibrationOptions& options,
                            const robot::RobotParameters& base,
                            const RobotStudyOptions& base_study, robot::RobotParameters* plant,
                            RobotStudyOptions* study);

/// Runs the calibration. @throws std::invalid_argument for invalid options;
/// ilc::InputError for a bad parameter file.
RobotCalibrationResult RunRobotCalibration(const RobotCalibrationOptions& options);

/// The calibration options of a config file (docs/calibration.md):
///   fit: {torsion_damping_ratio: [0.02, 0.10], ...}      required
///   sensitivity: {points: 5, values: {move_s: [1.2, 1.6], ...}}
///   targets: {rms_after_iteration_1_mm: 0.35, rms_last_mm: 0.22,
///             peak_to_peak_reduction_percent: 83, rms_rise_percent: 5,
///             first_rms_mm: [1.5, 2.5], first_min_mm: [-8, -6],
///             first_max_mm: [1, 3]}
///   paper: {rms_after_iteration_1_mm: 0.3, rms_last_mm: 0.2,
///           peak_to_peak_reduction_percent: 85.6}
///   study: {iterations: 20, height_m: 6.1, seed: 1, tracker_noise_m: 2e-5}
///   optimizer: {max_evaluations: 60, relative_tolerance: 1e-3}
///   robot: {rated_motor_torque_nm: [...6], twist_inertia_kgm2: 850}
/// Everything but `fit` is optional; parameter_file is left to the caller.
/// @throws ilc::InputError naming the file, line and key.
RobotCalibrationOptions ParseRobotCalibrationConfig(const ConfigNode& root);

/// The options as they were run (the config's schema plus the parameter
/// file), for summary.json.
nlohmann::json RobotCalibrationOptionsJson(const RobotCalibrationOptions& options);

/// The parameter file's text (`source_text`, parsed as `source_root`)
/// with the plant values of `calibrated` that differ from `original`
/// replaced in place (each at its line and column; comments kept) and a
/// header naming `source_name`, the calibrated values and their ranges.
std::string CalibratedParameterFileText(const std::string& source_text,
                                        const ConfigNode& source_root,
                                        const std::string& source_name,
                                        const robot::RobotParameters& original,
                                        const robot::RobotParameters& calibrated,
                                        const RobotCalibrationOptions& options,
                                        const RobotCalibrationResult& result);

/// summary.json: the options, the start and calibrated values with their
/// ranges, both plants' metrics and targets, warnings, the stop reason,
/// the sensitivity table.
nlohmann::json RobotCalibrationSummaryJson(const RobotCalibrationResult& result,
                                           const RobotCalibrationOptions& options);

/// The printed report: values, metrics of both plants beside the paper's
/// and the targets, warnings, the sensitivity table.
std::string RobotCalibrationReport(const RobotCalibrationResult& result,
                                   const RobotCalibrationOptions& options);

/// Writes into out_dir, replaced whole or not at all (ilc/io/output_folder.h):
///   robot.yaml        the calibrated parameter file
///   summary.json      RobotCalibrationSummaryJson
///   evaluations.csv   every study run: phase, values, metrics, cost
///   sensitivity.csv   the sensitivity table (when computed)
///   fit.png           RMS per iteration of both plants and the paper's
///                     points; trial 0 and the last trial of both plants
///   sensitivity.png   final RMS and peak-to-peak reduction per value
/// @throws std::invalid_argument if out_dir holds the parameter file or is
///   a file; ilc::OutputError if a file cannot be written.
void WriteRobotCalibrationOutputs(const RobotCalibrationResult& result,
                                  const RobotCalibrationOptions& options,
                                  const std::filesystem::path& out_dir,
                                  const PlotOptions& plot_options = {});

}  // namespace ilc::studies
