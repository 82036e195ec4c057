// `ilc compare --out DIR [--heights 6.1,4.6,...] [--iterations N]
//   [--params FILE] [--methods paper,norm-optimal,constrained,shaping]
//   [--s-weight S] [--r-weight R] [--error-filter HZ] [--trust-factor F]
//   [--backend riccati|cholmod] [--seed N]
//   [--tracker-noise M] [--quiet]`
// The comparison on the full robot simulation
// (studies/robot_comparison.h): the paper's serial ILC, norm-optimal and
// constrained norm-optimal ILC on a model identified from simulated
// experiments, and ZV/ZVD input shaping tuned at one height. Writes
// DIR/summary.json (ComparisonSummaryJson), DIR/rms.png/.svg (tip X RMS per
// iteration) and DIR/error_<height>.png/.svg (tip X error of the first and
// last trials); progress on stderr, the table on stdout.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "ilc/io/config.h"
#include "ilc/core/errors.h"
#include "ilc/plot/plot.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/robot_comparison.h"

namespace ilc::app {
namespace {
namespace fs = std::filesystem;

struct CompareOptions {
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  std::vector<double> heights{6.1};
  int iterations = 20;
  std::vector<std::string> methods{"paper", "norm-optimal", "constrained", "shaping"};
  double s_weight = studies::NormOptimalRobotOptions{}.s_weight;
  double r_weight = studies::NormOptimalRobotOptions{}.r_weight;
  double error_filter_hz = studies::NormOptimalRobotOptions{}.error_filter_hz;
  double trust_factor = studies::ComparisonOptions{}.constrained_trust_factor;
  std::string backend = "riccati";
  std::uint64_t seed = 1;
  double tracker_noise_m = 20e-6;
  double shaper_height_m = 6.1;
  bool quiet = false;
};

void RunCompare(const CompareOptions& o) {
  const robot::RobotParameters parameters = robot::LoadRobotParameters(o.params);
  const double low = parameters.geometry.base_height;
  const double high = low + 2.0 * parameters.geometry.lift_max;
  std::vector<double> all = o.heights;
  all.push_back(o.shaper_height_m);
  for (double h : all) {
    if (!(h >= low - 1e-12 && h <= high + 1e-12)) {
      throw std::invalid_argument(internal::Concat("--heights/--shaper-height ", h,
                                                   " m is outside [", low, ", ", high,
                                                   "] m, the hand height range of ", o.params));
    }
  }
  studies::ComparisonOptions c;
  c.heights = o.heights;
  c.iterations = o.iterations;
  c.shaper_height_m = o.shaper_height_m;
  c.simulation.sensors.seed = o.seed;
  c.simulation.sensors.tracker_noise_m = o.tracker_noise_m;
  c.norm_optimal.s_weight = o.s_weight;
  c.norm_optimal.r_weight = o.r_weight;
  c.norm_optimal.error_filter_hz = o.error_filter_hz;
  c.constrained_trust_factor = o.trust_factor;
  c.norm_optimal.solver.backend = o.backend == "cholmod" ? design::NormOptimalBackend::kCholmod
                                                         : design::NormOptimalBackend::kRiccati;
  auto has = [&](const std::string& m) {
    for (const std::string& x : o.methods) {
      if (x == m) return true;
    }
    return false;
  };
  c.run_paper = has("paper");
  c.run_norm_optimal = has("norm-optimal");
  c.run_constrained = has("constrained");
  c.run_shaping = has("shaping");
  if (!o.quiet) {
    c.progress = [](const std::string& m) { std::cerr << "compare: " << m << std::endl; };
  }
  std::string why;
  if (!c.IsValid(&why)) throw std::invalid_argument(why);

  const studies::ComparisonResult result = studies::RunComparison(parameters, c);

  const fs::path out(o.out);
  fs::create_directories(out);
  nlohmann::json summary = studies::ComparisonSummaryJson(result, c);
  summary["options"]["params"] = fs::path(o.params).lexically_normal().string();
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  nlohmann::json plots = nlohmann::json::object();
  auto render = [&](const Figure& f, const std::string& stem) {
    for (const char* ext : {".png", ".svg"}) {
      const PlotSummary p = RenderFigure(f, out / (stem + ext), plot_options);
      plots[stem + ext] = ToString(p.status);
    }
  };
  render(studies::ComparisonRmsFigure(result), "rms");
  for (const studies::ComparisonHeight& h : result.heights) {
    std::ostringstream stem;
    stem << "error_" << h.height_m;
    render(studies::ComparisonErrorFigure(h), stem.str());
  }
  summary["plots"] = plots;
  WriteJson(out / "summary.json", summary);

  std::cout << studies::ComparisonReport(result);
  for (const auto& t : summary["targets"]) {
    std::cout << (t["met"].get<bool>() ? "met   " : "missed") << "  " << t["height_m"].get<double>()
              << " m: " << t["target"].get<std::string>() << "\n";
  }
  std::cout << "wrote " << (out / "summary.json").string() << "\n";
}

}  // namespace

void RegisterCompareCommand(CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Compare the paper's serial ILC, norm-optimal and constrained norm-optimal ILC on an "
      "identified model, and ZV/ZVD input shaping on the full robot simulation: summary.json, "
      "plots");
  cmd->add_option("--out,-o", o->out, "Output directory (created if missing)")->required();
  cmd->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  cmd->add_option("--heights", o->heights, "Hand heights z_h, m, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--iterations", o->iterations, "Learning updates per ILC method")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--methods", o->methods,
                  "Methods, comma separated: paper, norm-optimal, constrained, shaping")
      ->delimiter(',')
      ->check(CLI::IsMember({"paper", "norm-optimal", "constrained", "shaping"}))
      ->capture_default_str();
  cmd->add_option("--s-weight", o->s_weight,
                  "Norm-optimal weight S on the correction change, 1/rad^2")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--r-weight", o->r_weight,
                  "Norm-optimal weight R on the correction itself, 1/rad^2")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--error-filter", o->error_filter_hz,
                  "Zero-phase low-pass of the learned error, Hz (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--trust-factor", o->trust_factor,
                  "Constrained law: factor on S after a trial that fell short of the model's "
                  "prediction (1: no trust region)")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--backend", o->backend, "Unconstrained norm-optimal solver")
      ->check(CLI::IsMember({"riccati", "cholmod"}))
      ->capture_default_str();
  cmd->add_option("--shaper-height", o->shaper_height_m, "Height at which the shapers are tuned, m")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the tracker noise of trial 0")->capture_default_str();
  cmd->add_option("--tracker-noise", o->tracker_noise_m, "Tracker noise per axis, m")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", o->quiet, "No progress on stderr");
  cmd->callback([o] { RunCompare(*o); });
}

}  // namespace ilc::app
