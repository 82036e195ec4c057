// `ilc update --design FILE --log TRIAL_LOG [--state STATE] --out NEXT`:
// one offline serial-ILC update (studies/learning_workflow.h). Reads trial
// j's log (CSV or .mat) and learning state j (none, or a missing file, for
// the first trial: r_0 = 0), writes NEXT/corrections.csv (the reference
// corrections of trial j+1, for the robot controller) and NEXT/state.json.
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "ilc/studies/learning_workflow.h"

namespace ilc::app {
namespace {

struct UpdateOptions {
  std::string design, log, state, out;
  bool quiet = false;
};

void RunUpdateCommand(const UpdateOptions& options) {
  const studies::UpdateSummary summary =
      studies::RunUpdate({options.design, options.log, options.state, options.out});
  for (const std::string& warning : summary.warnings) {
    std::cerr << "ilc update: warning: " << warning << "\n";
  }
  if (!options.quiet) {
    std::cout << summary.BriefReport() << "wrote " << options.out << "/corrections.csv and "
              << options.out << "/state.json (iteration " << summary.trial + 1 << ")\n";
  }
}

}  // namespace

void RegisterUpdateCommand(CLI::App& app) {
  auto options = std::make_shared<UpdateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "update",
      "One serial-ILC update: trial j's log and learning state -> trial j+1's reference "
      "corrections and state");
  cmd->add_option("--design", options->design, "Learning design file (YAML or JSON)")
      ->required();
  cmd->add_option("--log", options->log, "Log of trial j (CSV or .mat)")->required();
  cmd->add_option("--state", options->state,
                  "Learning state of trial j (state.json); omit, or name a missing file, for "
                  "the first trial (zero corrections)");
  cmd->add_option("--out", options->out,
                  "Output directory for corrections.csv and state.json (never one of the inputs)")
      ->required();
  cmd->add_flag("--quiet", options->quiet, "Print nothing on success");
  cmd->callback([options] { RunUpdateCommand(*options); });
}

}  // namespace ilc::app
