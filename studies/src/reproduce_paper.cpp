#include "ilc/studies/reproduce_paper.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "ilc/io/config.h"
#include "ilc/io/learning_state.h"
#include "ilc/io/log.h"
#include "ilc/io/output_folder.h"
#include "ilc/robot/model.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/studies/hand_height.h"

namespace ilc::studies {
namespace {
namespace fs = std::filesystem;

std::string HeightFolder(double h) {
  std::ostringstream s;
  s << "height_" << h << "m";
  return s.str();
}

std::string Folder(const ReproducePaperOptions& options, double h) {
  return options.heights.size() > 1 ? HeightFolder(h) : std::string();
}

fs::path Dir(const fs::path& out, const std::string& folder) {
  return folder.empty() ? out : out / folder;
}

double RmsAfterIteration1(const RobotStudyResult& r) {
  const auto& it = r.iterations;
  return it.size() > 1 ? it[1].summary.tip_x_rms_mm : it[0].summary.tip_x_rms_mm;
}

// --taper-start and --taper-end fade each new correction in and out within
// one trial (the law rounds them to samples): together they must fit in
// the trial of the task at `height_m`.
void CheckTapersFitTheTrial(const robot::RobotParameters& parameters,
                            const RobotStudyOptions& study, double height_m) {
  const RobotLearningOptions& l = study.learning;
  if (l.taper_start_s + l.taper_end_s <= 0.0) return;
  robot::TaskOptions task = study.task;
  task.height_m = height_m;
  const robot::RobotModel model(parameters, study.simulation.payload);
  const double rate_hz = study.simulation.controller.rate_hz;
  const robot::Reference reference = robot::BuildTaskReference(model, task, rate_hz);
  const Eigen::Index n = reference.samples();
  const long start = std::lround(l.taper_start_s * rate_hz);
  const long end = std::lround(l.taper_end_s * rate_hz);
  if (start + end > n) {
    std::ostringstream os;
    os << "--taper-start " << l.taper_start_s << " s and --taper-end " << l.taper_end_s
       << " s together (" << l.taper_start_s + l.taper_end_s << " s) do not fit in the trial of "
       << static_cast<double>(n) / rate_hz << " s at the hand height " << height_m
       << " m: expected --taper-start + --taper-end <= " << static_cast<double>(n) / rate_hz
       << " s";
    throw std::invalid_argument(os.str());
  }
}

}  // namespace

bool ReproducePaperOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (parameter_file.empty()) return fail("no robot parameter file given");
  if (heights.empty()) return fail("--heights: give at least one height");
  return true;
}

ReproducePaperResult RunReproducePaper(const ReproducePaperOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const robot::RobotParameters parameters = robot::LoadRobotParameters(options.parameter_file);
  for (double h : options.heights) {
    CheckHandHeight(parameters, h, "--heights:", options.parameter_file.string());
    CheckTapersFitTheTrial(parameters, options.study, h);
  }
  ReproducePaperResult result;
  for (double h : options.heights) {
    if (options.on_height) options.on_height(h);
    ReproducePaperHeight height;
    height.height_m = h;
    height.folder = Folder(options, h);
    height.study = options.study;
    height.study.task.height_m = h;
    height.result = RunRobotStudy(parameters, height.study);
    height.study.on_trial = nullptr;
    result.heights.push_back(std::move(height));
  }
  return result;
}

void CheckReproducePaperOutputDir(const ReproducePaperOptions& options, const fs::path& out_dir) {
  OutputFolder::CheckTarget(out_dir, {options.parameter_file}, "--out");
}

nlohmann::json ReproducePaperHeightJson(const ReproducePaperHeight& height,
                                        const ReproducePaperOptions& options) {
  nlohmann::json summary = RobotStudySummaryJson(height.result, height.study);
  summary["params"] = fs::absolute(options.parameter_file).lexically_normal().string();
  return summary;
}

nlohmann::json ReproducePaperHeightsJson(const ReproducePaperResult& result,
                                         const ReproducePaperOptions& options) {
  nlohmann::json heights = nlohmann::json::array();
  for (const ReproducePaperHeight& h : result.heights) {
    const RobotStudyResult& r = h.result;
    const auto& it = r.iterations;
    heights.push_back({{"height_m", h.height_m},
                       {"dir", h.folder},
                       {"tip_x_rms_mm_first", it.front().summary.tip_x_rms_mm},
                       {"tip_x_rms_mm_after_iteration_1", RmsAfterIteration1(r)},
                       {"tip_x_rms_mm_last", it.back().summary.tip_x_rms_mm},
                       {"tip_x_floor_rms_mm", r.analysis.tip_x_floor_rms_mm},
                       {"tip_x_peak_to_peak_mm_first", it.front().tip_x_peak_to_peak_mm},
                       {"tip_x_peak_to_peak_mm_last", it.back().tip_x_peak_to_peak_mm},
                       {"peak_to_peak_reduction_percent", r.peak_to_peak_reduction_percent}});
  }
  return {{"iterations", options.study.iterations}, {"heights", heights}};
}

std::string ReproducePaperHeightsTable(const ReproducePaperResult& result) {
  std::ostringstream table;
  table << "height m  RMS it.0 mm  RMS it.1 mm  RMS last mm  floor mm  p-p it.0 mm  p-p last mm  "
           "p-p reduction %\n";
  for (const ReproducePaperHeight& h : result.heights) {
    const RobotStudyResult& r = h.result;
    const auto& it = r.iterations;
    char line[200];
    std::snprintf(line, sizeof(line),
                  "%8.2f  %11.3f  %11.3f  %11.3f  %8.3f  %11.3f  %11.3f  %15.1f\n", h.height_m,
                  it.front().summary.tip_x_rms_mm, RmsAfterIteration1(r),
                  it.back().summary.tip_x_rms_mm, r.analysis.tip_x_floor_rms_mm,
                  it.front().tip_x_peak_to_peak_mm, it.back().tip_x_peak_to_peak_mm,
                  r.peak_to_peak_reduction_percent);
    table << line;
  }
  return table.str();
}

void WriteReproducePaperOutputs(const ReproducePaperResult& result,
                                const ReproducePaperOptions& options, const fs::path& out_dir,
                                const PlotOptions& plot_options) {
  // The folder is replaced whole; one that holds the parameter file is refused.
  OutputFolder folder(out_dir, {options.parameter_file}, "--out");
  for (const ReproducePaperHeight& h : result.heights) {
    const fs::path dir = Dir(folder.staging(), h.folder);
    const RobotStudyResult& r = h.result;
    fs::create_directories(dir);
    WriteYaml(dir / "design.yaml", r.design_json);
    WriteLearningState(dir / "state.json", r.state);
    WriteLog(dir / "log_first.csv", robot::SimulationLog(r.first));
    WriteLog(dir / "log_last.csv", robot::SimulationLog(r.last));
    nlohmann::json plots = nlohmann::json::object();
    const struct {
      const char* name;
      Figure figure;
    } figures[] = {
        {"figure8.png", Figure8(r)}, {"figure9.png", Figure9(r)}, {"figure10.png", Figure10(r)}};
    for (const auto& f : figures) {
      plots[f.name] = ToString(RenderFigure(f.figure, dir / f.name, plot_options).status);
    }
    nlohmann::json summary = ReproducePaperHeightJson(h, options);
    summary["plots"] = plots;
    WriteJson(dir / "summary.json", summary);
  }
  if (result.heights.size() > 1) {
    WriteJson(folder.Path("summary.json"), ReproducePaperHeightsJson(result, options));
  }
  folder.Commit();
}

}  // namespace ilc::studies
