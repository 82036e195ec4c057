#pragma once
// The log and the summary of one closed-loop run of
// the LCD substrate transfer robot (robot/simulator.h; docs/robot.md, Sensors, Error signals and Calibration).
//
// Log columns, in this order (name [unit]), one row per control sample:
//   t [s]                      time from the start of the run
//   q_m1 .. q_m6 [rad]         motor encoders (motor side, quantised)
//   q_l1 .. q_l6 [m or rad]    load-side encoders of Joints 1-6 (true load
//                              positions unless SensorOptions quantises them):
//                              x1 [m], th2 [rad], z3 [m], z4 [m], b5 [rad], b6 [rad]
//   ph3, ph4 [rad]             twists of the cylindrical Joints 3 and 4
//   tau_1 .. tau_6 [N m]       applied motor torques (held over the period)
//   q_mr1 .. q_mr6 [rad]       motor references q_mr = q_md + r_q (eq. 13, 19)
//   tip_x, tip_y [m]           laser tracker, tip point of the tracked hand
//   base_x, base_y [m]         laser tracker, base point of the tracked hand
//   tip_ref_x, tip_ref_y [m]   rigid kinematics of the reference, tip point
//   base_ref_x, base_ref_y [m] rigid kinematics of the reference, base point
//   phi_e [rad]                signed angle error, eq. (11)
//   delta_prime [m]            offset error, eq. (14)
//   tip_x_error [m]            tip_ref_x - tip_x (the sign of e = q_ld - q_l)
// 38 columns in all; the time column is `t`. This is the layout that
// identification and learning read (ReadLog, log.h).

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "ilc/io/log.h"
#include "ilc/robot/simulator.h"

namespace ilc::robot {

/// The column names of SimulationLog, in order (see the file comment).
const std::vector<std::string>& SimulationLogColumns();

/// The run as a Log with the columns of the file comment.
/// @throws std::invalid_argument if the result's arrays do not all have
///         result.time.size() rows (sizes in the message) or it has fewer
///         than 2 samples.
Log SimulationLog(const SimulationResult& result);

/// The numbers that characterise a run (docs/robot.md, Calibration).
struct SimulationSummary {
  /// RMS, minimum and maximum of the tip X error (tip_x_error), mm.
  double tip_x_rms_mm = 0.0;
  double tip_x_min_mm = 0.0;
  double tip_x_max_mm = 0.0;
  /// Frequency of the largest amplitude of the tip X error's spectrum
  /// (AmplitudeSpectrum with kSummarySpectrumDfHz, kSummarySpectrumMaxHz), Hz.
  double dominant_frequency_hz = 0.0;
  /// Share of the tip X error's spectral energy at or below 2 Hz (0..1).
  double energy_fraction_below_2hz = 0.0;
  /// First torsional resonance (TorsionalModeHz) of the plant at the
  /// reference posture where the tracked hand is extended farthest (the
  /// first such sample), Hz.
  double torsional_mode_hz = 0.0;
  /// Pearson correlation of phi_e and the twist ph3 + ph4 (fig. 4).
  double phi_e_twist_correlation = 0.0;
  /// RMS of the base-point X error base_ref_x - base_x, mm.
  double base_x_rms_mm = 0.0;
  /// Simulated over wall-clock time of the run (SimulationResult).
  double real_time_factor = 0.0;
  /// Length of the run, s, and its number of samples.
  double duration_s = 0.0;
  Eigen::Index samples = 0;

  /// One line, e.g. "tip X error -7.1 .. 2.0 mm, RMS 1.9 mm, peak 0.7 Hz,
  /// torsional mode 3.4 Hz, corr(phi_e, ph3+ph4) 0.995, 6.2x real time".
  std::string BriefReport() const;
};

/// Frequency grid of the summary's spectrum, Hz.
inline constexpr double kSummarySpectrumDfHz = 0.02;
inline constexpr double kSummarySpectrumMaxHz = 50.0;

/// Summarises `result`, a run of Simulate(parameters, ..., options, ...)
/// (options.payload selects the model of the torsional mode).
/// @throws std::invalid_argument as SimulationLog, or if the parameters or
///         options are invalid.
SimulationSummary SummarizeSimulation(const RobotParameters& parameters,
                                      const SimulationResult& result,
                                      const SimulationOptions& options);

/// The summary as a JSON object with the member names of SimulationSummary
/// as keys (samples as an integer).
nlohmann::json SummaryToJson(const SimulationSummary& summary);

}  // namespace ilc::robot
