// `ilc calibrate-robot --config FILE --out DIR [--params FILE] [--quiet]`
// Fits plant values of the simulated robot so that the paper's serial ILC
// reproduces the paper's figs. 8-9 with fig. 4 in its band
// (studies/robot_calibration.h, docs/calibration.md). Writes DIR/robot.yaml
// (the calibrated parameter file), summary.json, evaluations.csv,
// sensitivity.csv, fit.png and sensitivity.png; progress on stderr, the
// report on stdout, warnings (ranges, edges, missed targets) on stderr.
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "ilc/io/output_folder.h"
#include "ilc/plot/progress.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/robot_calibration.h"

namespace ilc::app {
namespace {

struct CalibrateCommandOptions {
  std::string config;
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  bool quiet = false;
};

void RunCalibrateRobot(const CalibrateCommandOptions& o) {
  studies::RobotCalibrationOptions options =
      studies::ParseRobotCalibrationConfig(ConfigNode::LoadFile(o.config));
  options.parameter_file = o.params;
  OutputFolder::CheckTarget(o.out, {o.config, o.params}, "--out");
  const int sensitivity_values =
      static_cast<int>(options.fit.size() + options.sensitivity.size());
  const Eigen::Index total =
      2 + options.max_evaluations + options.sensitivity_points * sensitivity_values;
  ProgressOptions p;
  p.quiet = o.quiet;
  p.unit = "studies";
  p.min_interval_seconds = 0.0;
  ProgressReporter progress("calibrate-robot", total, p);
  Eigen::Index done = 0;
  options.on_evaluation = [&](const studies::CalibrationEvaluation& e) {
    progress.Update(++done, e.phase + " cost " + FormatScientific(e.cost, 3) + ", RMS last " +
                                FormatScientific(e.metrics.rms_last_mm, 3) + " mm");
  };
  const studies::RobotCalibrationResult result = studies::RunRobotCalibration(options);
  progress.Finish();
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  studies::WriteRobotCalibrationOutputs(result, options, o.out, plot_options);
  for (const std::string& w : result.warnings) std::cerr << "ilc calibrate-robot: warning: " << w << "\n";
  if (o.quiet) return;
  std::cout << studies::RobotCalibrationReport(result, options) << "wrote " << o.out << "\n";
}

}  // namespace

void RegisterCalibrateRobotCommand(CLI::App& app) {
  auto o = std::make_shared<CalibrateCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate-robot",
      "Fit plant values of the simulated robot (torsional damping, friction, twist stiffness) so "
      "that the paper's serial ILC reproduces its figs. 8-9; writes the calibrated parameter file");
  cmd->add_option("--config", o->config, "Calibration config (YAML, docs/calibration.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_option("--params", o->params, "Robot parameter file to start from")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success but warnings");
  cmd->callback([o] { RunCalibrateRobot(*o); });
}

}  // namespace ilc::app
