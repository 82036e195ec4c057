#pragma once
// The identification workflow behind `ilc identify CONFIG --out DIR`:
// reading the configuration (schema and worked example in
// docs/identify.md), turning logs into DriveData, running the estimators
// and writing the results.
//
// Outputs in DIR (each written atomically):
//   parameters.json   for each parameter its estimate, std and unit (and
//                     fixed / at_bound), the correlation matrix, the fit
//                     metrics per log and channel (estimation and
//                     validation logs), the solver summary and the model;
//   fit.png           measured against predicted outputs and deflection
//                     (when gnuplot is available; otherwise the summary
//                     says why);
//   fit_<log>.csv     time, measured and predicted outputs per log;
//   robot_drive.yaml  (optional, `robot_export`) the identified drive in the
//                     robot parameter file's format (RobotDriveParameters);
//                     not written when the fit failed;
//   solver.log        the solvers' full reports (Ceres, NLopt, continuation,
//                     segments, warnings).

#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "ilc/io/config.h"
#include "ilc/identification/drive_data.h"
#include "ilc/identification/drive_models.h"
#include "ilc/identification/equation_error.h"
#include "ilc/identification/output_error.h"
#include "ilc/identification/parameters.h"

namespace ilc::studies {

/// One term scale * column of a ColumnSpec's sum.
struct ColumnTerm {
  std::string name;
  double scale = 1.0;
};

/// One log column: its name in the file and the factor that turns its
/// values into the SI unit `unit` (e.g. 0.017453292519943295 for degrees to
/// rad), plus optional further terms: the signal is
///   scale * column(name) + sum_i plus[i].scale * column(plus[i].name),
/// e.g. the hand yaw (base_x - tip_x) / 2.2 m of the tracker's two points
/// (small angles).
struct ColumnSpec {
  std::string name;
  double scale = 1.0;
  std::string unit;
  std::vector<ColumnTerm> plus;
};

/// Which estimators run.
enum class IdentifyMethod {
  kOutputError,    ///< output error from the configured starting values
  kEquationError,  ///< equation error only
  kBoth,           ///< equation error, whose estimates start the output error
};
// The prediction-error method (method: prediction_error) is kOutputError
// with OutputErrorOptions::continuity = Continuity::kPenalty.

/// Parsed identification configuration.
struct IdentifyConfig {
  std::filesystem::path source;  ///< the configuration file

  std::vector<std::filesystem::path> estimation_logs;  ///< >= 1, CSV or .mat
  std::vector<std::filesystem::path> validation_logs;  ///< may be empty
  std::string time_column = "t";
  ColumnSpec input;                 ///< drive torque or controller output
  std::vector<ColumnSpec> outputs;  ///< in the model's output order

  /// Samples outside [start_s, end_s] (time column, s) are dropped.
  double start_s = -std::numeric_limits<double>::infinity();
  double end_s = std::numeric_limits<double>::infinity();
  /// Decimation factor (>= 1), with the zero-phase anti-alias filter of
  /// DecimateLog.
  int decimate = 1;

  identification::DriveModelOptions model;
  identification::ParameterSet parameters;

  IdentifyMethod method = IdentifyMethod::kBoth;
  identification::OutputErrorOptions output_error;
  identification::EquationErrorOptions equation_error;

  /// Write robot_drive.yaml for this joint name (e.g. "joint2"); empty: no.
  std::string robot_export;
};

/// Reads and checks a configuration (see docs/identify.md).
/// @throws ilc::InputError naming the file, line and field: unknown or
///   missing keys, wrong types, an unknown model kind, a parameter the
///   model does not have, a parameter with lower > upper bound or a start
///   outside its bounds, as many outputs as the model needs, invalid
///   estimator options.
IdentifyConfig ReadIdentifyConfig(const ConfigNode& root);

/// Reads one log into DriveData (cropped, decimated, scaled).
/// @throws ilc::InputError naming the log file and the column for unknown
///   columns (listing the available ones), and for logs that are too short
///   for the estimator, have a constant input or non-finite values.
identification::DriveData LoadDriveData(const IdentifyConfig& config, const std::filesystem::path& log);

/// What RunIdentify did.
struct IdentifyResult {
  bool ran_equation_error = false;
  bool ran_output_error = false;
  identification::EquationErrorSummary equation_error;
  identification::OutputErrorSummary output_error;
  /// Final estimates (output error if it ran, else equation error).
  identification::EstimatedParameters result;
  std::vector<identification::ExperimentFit> validation;
  std::string plot_message;  ///< PlotSummary::BriefReport of fit.png
  /// Empty when the fit is usable; else one line saying what failed and
  /// where (a solver failure, non-finite estimates or residuals, a
  /// covariance that could not be computed, a parameter at its bound).
  /// parameters.json then has "status": "failed", "failed": true and this
  /// line under "failure", and no robot export is written.
  std::string failure;
  /// Warnings of the output-error summary (spread against covariance, ...).
  std::vector<std::string> warnings;
  /// True if `failure` is set: `ilc identify` then exits 2 (the
  /// computation failed).
  bool Failed() const;
  /// The final estimator's BriefReport().
  std::string BriefReport() const;
};

/// Runs the configured estimators and writes the outputs listed in the file
/// comment into out_dir, and the solvers' full reports to out_dir/solver.log;
/// out_dir is replaced whole or not at all (ilc/io/output_folder.h), and
/// one that holds the configuration or a log is refused (std::invalid_argument)
/// before anything runs. `progress` receives one line per stage and solver
/// iteration (may be empty). A failed fit is reported in
/// IdentifyResult::failure, not thrown.
/// @throws ilc::InputError for bad logs (LoadDriveData), std::runtime_error
///   naming the path if an output cannot be written.
IdentifyResult RunIdentify(const IdentifyConfig& config, const std::filesystem::path& out_dir,
                           const std::function<void(const std::string&)>& progress = {});

/// The identified drive as the `drives.<joint>` section of the robot
/// parameter file (data/robots/lcd_robot.yaml; key names and units as
/// there), as YAML text:
///  - two-stage model: every key of the robot file's drive (n1, n2,
///    jm_kgm2, ji_kgm2, kr1_nm_per_rad, dr1_nms_per_rad, kr2, dr2,
///    dm_nms_per_rad, di_nms_per_rad, dl, fmc_nm, fic_nm, flc), so the
///    section can replace the file's and be read by ReadRobotParameters;
///  - two-mass model (and the drive part of two_mass_torsion): the
///    equivalent single-stage drive of eq. (4) under
///    `equivalent_drives.<joint>` (n_eq, j_eq_kgm2, d_eq_nms_per_rad, k_req,
///    d_req, jl, dl, fmc_nm, flc), the values a nominal model is built from.
/// Standard deviations follow under `<joint>_std` with the same keys.
/// @throws std::invalid_argument for the rigid and torsion (TorsionalLinkMode)
///         models or size mismatches.
std::string RobotDriveParameters(const identification::DriveModelOptions& model, const std::string& joint,
                                 const Eigen::Ref<const Eigen::VectorXd>& estimates,
                                 const Eigen::Ref<const Eigen::VectorXd>& std);

}  // namespace ilc::studies
