// `ilc lti CONFIG --out DIR`: runs a learning law on an LTI plant for a
// number of trials (the LTI sandbox, docs/lti-sandbox.md) and writes
// DIR/summary.json, DIR/errors.csv, DIR/corrections.csv and DIR/errors.png.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "ilc/core/run_errors.h"
#include "ilc/plot/progress.h"
#include "ilc/studies/lti_sandbox.h"

namespace ilc::app {
namespace {

struct LtiOptions {
  std::string config;
  std::string out;
  bool quiet = false;
};

void RunLti(const LtiOptions& options) {
  namespace fs = std::filesystem;
  if (fs::exists(options.out) && !fs::is_directory(options.out)) {
    throw OutputError("--out " + options.out + " is a file, expected a directory");
  }
  const studies::LtiSandboxConfig config = studies::LoadLtiSandboxConfig(options.config);
  for (const std::string& warning : studies::SandboxWarnings(config)) {
    std::cerr << "ilc lti: warning: " << options.config << ": " << warning << "\n";
  }
  ProgressOptions progress_options;
  progress_options.unit = "trials";
  progress_options.quiet = options.quiet;
  ProgressReporter progress("lti", config.trials, progress_options);
  const studies::LtiSandboxResult result =
      studies::RunLtiSandbox(config, [&](int trial, const studies::LtiSandboxResult& so_far) {
        progress.Update(trial + 1, "|e| " + FormatScientific(so_far.summary.error_norms(trial), 2));
      });
  progress.Finish();
  if (!result.summary.IsCompleted()) {
    // The law failed or the error diverged: the outputs record it, the exit
    // code says it (2).
    std::string written;
    try {
      const studies::SandboxOutputs outputs =
          studies::WriteSandboxOutputs(config, result, options.out, options.quiet);
      written = outputs.summary.string() + " records it";
      if (outputs.errors.empty()) {
        written += "; no trial is finite: no errors.csv, corrections.csv or plot";
      } else {
        written += "; the logs end at trial " + std::to_string(result.summary.last_finite_trial) +
                   ", the last finite one";
      }
    } catch (const std::exception& e) {
      written = std::string("its outputs could not be written: ") + e.what();
    }
    throw ComputationError(result.summary.BriefReport() + "; " + written);
  }
  const studies::SandboxOutputs outputs =
      studies::WriteSandboxOutputs(config, result, options.out, options.quiet);
  std::cout << result.summary.BriefReport() << "\n"
            << "wrote " << outputs.summary.string() << ", " << outputs.errors.string() << ", "
            << outputs.corrections.string() << "; " << outputs.plot_report << "\n";
}

}  // namespace

void RegisterLtiCommand(CLI::App& app) {
  auto options = std::make_shared<LtiOptions>();
  CLI::App* cmd = app.add_subcommand(
      "lti",
      "Try a learning law on an LTI plant (the LTI sandbox): run the trials of CONFIG and "
      "write summary.json, errors.csv, corrections.csv and errors.png to DIR");
  cmd->add_option("config", options->config, "Sandbox configuration (YAML or JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", options->out, "Output directory (created if missing)")->required();
  cmd->add_flag("--quiet,-q", options->quiet, "No progress on stderr");
  cmd->callback([options] { RunLti(*options); });
}

}  // namespace ilc::app
