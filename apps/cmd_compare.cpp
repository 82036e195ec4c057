// `ilc compare --out DIR [--heights 6.1,4.6,...] [--iterations N]
//   [--params FILE] [--methods paper,norm-optimal,constrained,shaping]
//   [--s-weight S] [--r-weight R] [--error-filter HZ] [--trust-factor F]
//   [--backend riccati|cholmod] [--constrained-backend both|ipopt|ipm]
//   [--solver FILE] [--seed N]
//   [--tracker-noise M] [--quiet]`
// The comparison on the full robot simulation (studies/compare_workflow.h):
// the paper's serial ILC, norm-optimal and constrained norm-optimal ILC on
// a model identified from simulated experiments, and ZV/ZVD input shaping
// tuned at one height. Writes DIR/summary.json, DIR/rms.png/.svg and
// DIR/error_<height>.png/.svg; progress on stderr, the table on stdout.
#include <algorithm>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli_checks.h"
#include "commands.h"
#include "ilc/io/output_folder.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/compare_workflow.h"

namespace ilc::app {
namespace {

struct CompareCommandOptions {
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  studies::CompareWorkflowOptions run;
  std::vector<std::string> methods{"paper", "norm-optimal", "constrained", "shaping"};
  std::string backend = "riccati";
  std::string constrained_backend = "both";
  bool quiet = false;
};

void RunCompare(CompareCommandOptions& o) {
  studies::CompareWorkflowOptions& w = o.run;
  studies::ComparisonOptions& c = w.comparison;
  w.parameter_file = o.params;
  c.norm_optimal.solver.backend = o.backend == "cholmod" ? design::NormOptimalBackend::kCholmod
                                                         : design::NormOptimalBackend::kRiccati;
  c.constrained_backend = o.constrained_backend == "ipm" ? design::NormOptimalBackend::kInteriorPoint
                                                         : design::NormOptimalBackend::kIpopt;
  c.constrained_cross_check = o.constrained_backend == "both";
  auto has = [&](const std::string& m) {
    return std::find(o.methods.begin(), o.methods.end(), m) != o.methods.end();
  };
  c.run_paper = has("paper");
  c.run_norm_optimal = has("norm-optimal");
  c.run_constrained = has("constrained");
  c.run_shaping = has("shaping");
  // A bad --out is refused before the run, not after it.
  OutputFolder::CheckTarget(o.out, {w.parameter_file, w.solver_file}, "--out");
  if (!o.quiet) {
    c.progress = [](const std::string& m) { std::cerr << "compare: " << m << std::endl; };
  }
  const studies::ComparisonResult result = studies::RunCompareWorkflow(w);
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  const std::filesystem::path summary =
      studies::WriteCompareOutputs(result, w, o.out, plot_options);
  std::cout << studies::CompareReport(result, w) << "wrote " << summary.string() << "\n";
}

}  // namespace

void RegisterCompareCommand(CLI::App& app) {
  auto o = std::make_shared<CompareCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Compare the paper's serial ILC, norm-optimal and constrained norm-optimal ILC on an "
      "identified model, and ZV/ZVD input shaping on the full robot simulation: summary.json, "
      "plots");
  cmd->add_option("--out,-o", o->out, "Output directory (created if missing)")->required();
  cmd->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  cmd->add_option("--heights", o->run.comparison.heights, "Hand heights z_h, m, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--iterations", o->run.comparison.iterations, "Learning updates per ILC method")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--methods", o->methods,
                  "Methods, comma separated: paper, norm-optimal, constrained, shaping")
      ->delimiter(',')
      ->check(CLI::IsMember({"paper", "norm-optimal", "constrained", "shaping"}))
      ->capture_default_str();
  cmd->add_option("--s-weight", o->run.comparison.norm_optimal.s_weight,
                  "Norm-optimal weight S on the correction change, 1/rad^2")
      ->check(Positive("a weight"))
      ->capture_default_str();
  cmd->add_option("--r-weight", o->run.comparison.norm_optimal.r_weight,
                  "Norm-optimal weight R on the correction itself, 1/rad^2")
      ->check(NonNegative("a weight"))
      ->capture_default_str();
  cmd->add_option("--error-filter", o->run.comparison.norm_optimal.error_filter_hz,
                  "Zero-phase low-pass of the learned error, Hz (0: none)")
      ->check(NonNegative("a cutoff in Hz"))
      ->capture_default_str();
  cmd->add_option("--trust-factor", o->run.comparison.constrained_trust_factor,
                  "Constrained law: factor on S after a trial that fell short of the model's "
                  "prediction (1: no trust region)")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--backend", o->backend, "Unconstrained norm-optimal solver")
      ->check(CLI::IsMember({"riccati", "cholmod"}))
      ->capture_default_str();
  cmd->add_option("--constrained-backend", o->constrained_backend,
                  "Constrained law: both (Ipopt's corrections applied, every trial solved by the "
                  "interior-point method too, both times and the largest difference reported), "
                  "ipopt or ipm alone")
      ->check(CLI::IsMember({"both", "ipopt", "ipm"}))
      ->capture_default_str();
  cmd->add_option("--solver", o->run.solver_file,
                  "YAML file with a solver: map (tolerances, iteration limits, warm start of "
                  "the norm-optimal backends; docs/compare.md)");
  cmd->add_option("--shaper-height", o->run.comparison.shaper_height_m,
                  "Height at which the shapers are tuned, m")
      ->capture_default_str();
  cmd->add_option("--seed", o->run.comparison.simulation.sensors.seed,
                  "Seed of the tracker noise of trial 0")
      ->capture_default_str();
  cmd->add_option("--tracker-noise", o->run.comparison.simulation.sensors.tracker_noise_m,
                  "Tracker noise per axis, m")
      ->check(NonNegative("a noise level in m"))
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", o->quiet, "No progress on stderr");
  cmd->callback([o] { RunCompare(*o); });
}

}  // namespace ilc::app
