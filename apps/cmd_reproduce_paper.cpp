// `ilc reproduce-paper --out DIR [--iterations 20] [--heights 6.1,...]
//   [--params FILE] [--seed N] [--tracker-noise M] [--q-cutoff HZ]
//   [--q-order N] [--gain G] [--taper-start S] [--taper-end S] [--quiet]`
// The paper's serial ILC on the simulated robot (studies/robot_study.h):
// the design built from the nominal model, iterations through the `ilc
// update` code path, and the paper's figs. 8-10. For one height it writes
// into DIR:
//   design.yaml      the learning design (usable with `ilc update`)
//   state.json       the learning state after the last update (r_{n+1})
//   summary.json     per-iteration numbers, the paper's, the targets
//   log_first.csv, log_last.csv   trials 0 and n (simulation_log.h columns)
//   figure8.png, figure9.png, figure10.png
// and prints the per-iteration table beside the paper's numbers. With
// several heights each gets DIR/height_<h>m/ with the same files, and
// DIR/summary.json lists the heights with their key numbers (also printed
// as a table).
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.h"
#include "ilc/io/config.h"
#include "ilc/core/errors.h"
#include "ilc/io/learning_state.h"
#include "ilc/io/log.h"
#include "ilc/io/paths.h"
#include "ilc/plot/plot.h"
#include "ilc/plot/progress.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/studies/robot_study.h"

namespace ilc::app {
namespace {
namespace fs = std::filesystem;

struct ReproduceOptions {
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  int iterations = 20;
  std::vector<double> heights{6.1};
  std::uint64_t seed = 1;
  double tracker_noise_m = 20e-6;
  double q_cutoff_hz = 2.0;
  int q_order = 5;
  double gain = 1.0;
  double taper_start_s = 0.25;
  double taper_end_s = 0.0;
  bool quiet = false;
};

std::string HeightName(double h) {
  std::ostringstream s;
  s << "height_" << h << "m";
  return s.str();
}

struct HeightRun {
  double height_m;
  studies::RobotStudyResult result;
  fs::path dir;
};

HeightRun RunHeight(const robot::RobotParameters& parameters, const ReproduceOptions& o,
                    double height, const fs::path& dir) {
  studies::RobotStudyOptions study;
  study.iterations = o.iterations;
  study.task.height_m = height;
  study.simulation.sensors.seed = o.seed;
  study.simulation.sensors.tracker_noise_m = o.tracker_noise_m;
  study.learning.q_filter.cutoff_hz = o.q_cutoff_hz;
  study.learning.q_filter.order = o.q_order;
  study.learning.learning_gain = o.gain;
  study.learning.taper_start_s = o.taper_start_s;
  study.learning.taper_end_s = o.taper_end_s;

  std::ostringstream label;
  label << "reproduce-paper " << height << " m";
  ProgressOptions progress_options;
  progress_options.quiet = o.quiet;
  progress_options.unit = "trials";
  progress_options.min_interval_seconds = 0.0;
  ProgressReporter progress(label.str(), o.iterations + 1, progress_options);
  study.on_trial = [&progress](const studies::RobotStudyIteration& it) {
    progress.Update(it.iteration + 1, "trial " + std::to_string(it.iteration) + " tip X RMS " +
                                          FormatScientific(it.summary.tip_x_rms_mm, 2) + " mm");
  };
  HeightRun run{height, studies::RunRobotStudy(parameters, study), dir};
  progress.Finish();

  fs::create_directories(dir);
  WriteYaml(dir / "design.yaml", run.result.design_json);
  WriteLearningState(dir / "state.json", run.result.state);
  WriteLog(dir / "log_first.csv", robot::SimulationLog(run.result.first));
  WriteLog(dir / "log_last.csv", robot::SimulationLog(run.result.last));
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  nlohmann::json plots = nlohmann::json::object();
  const struct {
    const char* name;
    Figure figure;
  } figures[] = {{"figure8.png", studies::Figure8(run.result)},
                 {"figure9.png", studies::Figure9(run.result)},
                 {"figure10.png", studies::Figure10(run.result)}};
  for (const auto& f : figures) {
    plots[f.name] = ToString(RenderFigure(f.figure, dir / f.name, plot_options).status);
  }
  nlohmann::json summary = studies::RobotStudySummaryJson(run.result, study);
  summary["params"] = fs::absolute(o.params).lexically_normal().string();
  summary["plots"] = plots;
  WriteJson(dir / "summary.json", summary);
  if (!o.quiet) {
    std::cout << "== height " << height << " m: " << o.iterations << " iterations, design "
              << run.result.design.fingerprint << "\n"
              << studies::RobotStudyReport(run.result) << "wrote " << dir.string() << "\n";
  }
  return run;
}

void RunReproducePaper(const ReproduceOptions& o) {
  if (o.heights.empty()) throw std::invalid_argument("--heights: give at least one height");
  const robot::RobotParameters parameters = robot::LoadRobotParameters(o.params);
  const double low = parameters.geometry.base_height;
  const double high = low + 2.0 * parameters.geometry.lift_max;
  for (double h : o.heights) {
    if (!(h >= low - 1e-12 && h <= high + 1e-12)) {
      throw std::invalid_argument(internal::Concat("--heights: ", h, " m is outside [", low, ", ",
                                                   high, "] m, the hand height range of ",
                                                   o.params));
    }
  }
  const fs::path out(o.out);
  const bool several = o.heights.size() > 1;
  for (double h : o.heights) {
    const fs::path dir = several ? out / HeightName(h) : out;
    for (const char* name :
         {"design.yaml", "state.json", "summary.json", "log_first.csv", "log_last.csv"}) {
      if (SameFile(o.params, dir / name)) {
        throw std::invalid_argument("--out " + o.out + ": " + (dir / name).string() +
                                    " would overwrite the parameter file " + o.params);
      }
    }
  }
  std::vector<HeightRun> runs;
  for (double h : o.heights)
    runs.push_back(RunHeight(parameters, o, h, several ? out / HeightName(h) : out));
  if (!several) return;

  nlohmann::json heights = nlohmann::json::array();
  std::ostringstream table;
  table << "height m  RMS it.0 mm  RMS it.1 mm  RMS last mm  floor mm  p-p it.0 mm  p-p last mm  "
           "p-p reduction %\n";
  for (const HeightRun& r : runs) {
    const auto& it = r.result.iterations;
    const double rms1 = it.size() > 1 ? it[1].summary.tip_x_rms_mm : it[0].summary.tip_x_rms_mm;
    heights.push_back(
        {{"height_m", r.height_m},
         {"dir", r.dir.filename().string()},
         {"tip_x_rms_mm_first", it.front().summary.tip_x_rms_mm},
         {"tip_x_rms_mm_after_iteration_1", rms1},
         {"tip_x_rms_mm_last", it.back().summary.tip_x_rms_mm},
         {"tip_x_floor_rms_mm", r.result.analysis.tip_x_floor_rms_mm},
         {"tip_x_peak_to_peak_mm_first", it.front().tip_x_peak_to_peak_mm},
         {"tip_x_peak_to_peak_mm_last", it.back().tip_x_peak_to_peak_mm},
         {"peak_to_peak_reduction_percent", r.result.peak_to_peak_reduction_percent}});
    char line[200];
    std::snprintf(line, sizeof(line),
                  "%8.2f  %11.3f  %11.3f  %11.3f  %8.3f  %11.3f  %11.3f  %15.1f\n", r.height_m,
                  it.front().summary.tip_x_rms_mm, rms1, it.back().summary.tip_x_rms_mm,
                  r.result.analysis.tip_x_floor_rms_mm, it.front().tip_x_peak_to_peak_mm,
                  it.back().tip_x_peak_to_peak_mm, r.result.peak_to_peak_reduction_percent);
    table << line;
  }
  nlohmann::json summary = {{"iterations", o.iterations}, {"heights", heights}};
  WriteJson(out / "summary.json", summary);
  if (!o.quiet)
    std::cout << "== across heights\n" << table.str() << "wrote " << out.string() << "\n";
}

}  // namespace

void RegisterReproducePaperCommand(CLI::App& app) {
  auto o = std::make_shared<ReproduceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "reproduce-paper",
      "The paper's serial ILC on the simulated robot: design from the nominal model, iterations "
      "through the `ilc update` path, figs. 8-10 and the numbers beside the paper's");
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_option("--iterations", o->iterations, "Learning iterations (trials 0..N)")
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--heights", o->heights, "Hand heights in m, comma-separated")->delimiter(',');
  cmd->add_option("--params", o->params, "Robot parameter file")->check(CLI::ExistingFile);
  cmd->add_option("--seed", o->seed, "Seed of the tracker noise of trial 0 (trial j: seed + j)");
  cmd->add_option("--tracker-noise", o->tracker_noise_m, "Tracker noise per axis, m")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--q-cutoff", o->q_cutoff_hz, "Cutoff of the Butterworth Q filter, Hz")
      ->check(CLI::Range(1e-3, 499.0));
  cmd->add_option("--q-order", o->q_order, "Order of the Butterworth Q filter")
      ->check(CLI::Range(1, 20));
  cmd->add_option("--gain", o->gain, "Learning gain g")->check(CLI::Range(1e-6, 10.0));
  cmd->add_option("--taper-start", o->taper_start_s, "Fade-in of the corrections, s")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--taper-end", o->taper_end_s, "Fade-out of the corrections, s")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_flag("--quiet", o->quiet, "Print nothing on success");
  cmd->callback([o] { RunReproducePaper(*o); });
}

}  // namespace ilc::app
