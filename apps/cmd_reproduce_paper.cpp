// `ilc reproduce-paper --out DIR [--iterations 20] [--heights 6.1,...]
//   [--params FILE] [--seed N] [--tracker-noise M] [--q-cutoff HZ]
//   [--q-order N] [--gain G] [--taper-start S] [--taper-end S] [--quiet]`
// The paper's serial ILC on the simulated robot (studies/reproduce_paper.h):
// the design built from the nominal model, iterations through the `ilc
// update` code path, and the paper's figs. 8-10. Writes DIR/design.yaml,
// state.json, summary.json, log_first.csv, log_last.csv and the figures
// (DIR/height_<h>m/ each for several heights, with DIR/summary.json across
// them) and prints the per-iteration table beside the paper's numbers.
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "commands.h"
#include "ilc/plot/progress.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/reproduce_paper.h"

namespace ilc::app {
namespace {
namespace fs = std::filesystem;

struct ReproduceCommandOptions {
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  studies::ReproducePaperOptions run;
  bool quiet = false;
};

void RunReproducePaper(ReproduceCommandOptions& o) {
  studies::ReproducePaperOptions& r = o.run;
  r.parameter_file = o.params;
  std::unique_ptr<ProgressReporter> progress;
  r.on_height = [&](double height) {
    if (progress) progress->Finish();
    std::ostringstream label;
    label << "reproduce-paper " << height << " m";
    ProgressOptions p;
    p.quiet = o.quiet;
    p.unit = "trials";
    p.min_interval_seconds = 0.0;
    progress = std::make_unique<ProgressReporter>(label.str(), r.study.iterations + 1, p);
  };
  r.study.on_trial = [&](const studies::RobotStudyIteration& it) {
    progress->Update(it.iteration + 1, "trial " + std::to_string(it.iteration) + " tip X RMS " +
                                           FormatScientific(it.summary.tip_x_rms_mm, 2) + " mm");
  };
  studies::CheckReproducePaperOutputDir(r, o.out);
  const studies::ReproducePaperResult result = studies::RunReproducePaper(r);
  if (progress) progress->Finish();
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  studies::WriteReproducePaperOutputs(result, r, o.out, plot_options);
  if (o.quiet) return;
  for (const studies::ReproducePaperHeight& h : result.heights) {
    std::cout << "== height " << h.height_m << " m: " << r.study.iterations
              << " iterations, design " << h.result.design.fingerprint << "\n"
              << studies::RobotStudyReport(h.result) << "wrote "
              << (h.folder.empty() ? fs::path(o.out) : fs::path(o.out) / h.folder).string() << "\n";
  }
  if (result.heights.size() > 1) {
    std::cout << "== across heights\n"
              << studies::ReproducePaperHeightsTable(result) << "wrote " << o.out << "\n";
  }
}

}  // namespace

void RegisterReproducePaperCommand(CLI::App& app) {
  auto o = std::make_shared<ReproduceCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce-paper",
      "The paper's serial ILC on the simulated robot: design from the nominal model, iterations "
      "through the `ilc update` path, figs. 8-10 and the numbers beside the paper's");
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_option("--iterations", o->run.study.iterations, "Learning iterations (trials 0..N)")
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--heights", o->run.heights, "Hand heights in m, comma-separated")
      ->delimiter(',');
  cmd->add_option("--params", o->params, "Robot parameter file")->check(CLI::ExistingFile);
  cmd->add_option("--seed", o->run.study.simulation.sensors.seed,
                  "Seed of the tracker noise of trial 0 (trial j: seed + j)");
  cmd->add_option("--tracker-noise", o->run.study.simulation.sensors.tracker_noise_m,
                  "Tracker noise per axis, m")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--q-cutoff", o->run.study.learning.q_filter.cutoff_hz,
                  "Cutoff of the Butterworth Q filter, Hz")
      ->check(CLI::Range(1e-3, 499.0));
  cmd->add_option("--q-order", o->run.study.learning.q_filter.order,
                  "Order of the Butterworth Q filter")
      ->check(CLI::Range(1, 20));
  cmd->add_option("--gain", o->run.study.learning.learning_gain, "Learning gain g")
      ->check(CLI::Range(1e-6, 10.0));
  cmd->add_option("--taper-start", o->run.study.learning.taper_start_s,
                  "Fade-in of the corrections, s")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--taper-end", o->run.study.learning.taper_end_s,
                  "Fade-out of the corrections, s")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([o] { RunReproducePaper(*o); });
}

}  // namespace ilc::app
