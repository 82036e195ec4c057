// `ilc identify CONFIG --out DIR [--quiet]`: identifies a drive model from
// logs as the configuration says (schema: docs/identify.md) and writes
// DIR/parameters.json (estimates, standard deviations, units, fit metrics,
// solver summary), DIR/fit.png and DIR/fit_<log>.csv.
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "ilc/core/run_errors.h"
#include "ilc/io/config.h"
#include "ilc/studies/identify.h"

namespace ilc::app {
namespace {

struct IdentifyOptions {
  std::string config;
  std::string out;
  bool quiet = false;
};

void RunIdentifyCommand(const IdentifyOptions& options) {
  const ConfigNode root = ConfigNode::LoadFile(options.config);
  const studies::IdentifyConfig config = studies::ReadIdentifyConfig(root);
  auto progress = [&](const std::string& line) {
    if (!options.quiet) std::cerr << "identify: " << line << "\n";
  };
  const studies::IdentifyResult r = studies::RunIdentify(config, options.out, progress);
  if (r.Failed()) {
    // One line; the solvers' reports are in the output folder.
    throw ComputationError(r.failure + "; parameters.json marked failed, solver output in " +
                           (std::filesystem::path(options.out) / "solver.log").string());
  }
  for (const std::string& w : r.warnings) std::cerr << "identify: warning: " << w << "\n";
  std::cout << r.BriefReport() << "\n" << r.result.Table();
  for (const auto& v : r.validation) {
    std::cout << "validation " << v.name << ":";
    for (const auto& c : v.prediction) std::cout << " " << c.channel << " NRMSE " << c.nrmse;
    std::cout << "\n";
  }
  if (!r.plot_message.empty()) std::cout << r.plot_message << "\n";
  std::cout << "wrote " << (std::filesystem::path(options.out) / "parameters.json").string()
            << "\n";
}

}  // namespace

void RegisterIdentifyCommand(CLI::App& app) {
  auto options = std::make_shared<IdentifyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "identify",
      "Identify a drive model (rigid, two-mass, two-stage) from logs: parameters with standard "
      "deviations, fit metrics and plots");
  cmd->add_option("config", options->config, "Identification configuration (.yaml or .json)")
      ->required();
  cmd->add_option("--out,-o", options->out, "Output directory")->required();
  cmd->add_flag("--quiet,-q", options->quiet, "No progress on stderr");
  cmd->callback([options] { RunIdentifyCommand(*options); });
}

}  // namespace ilc::app
