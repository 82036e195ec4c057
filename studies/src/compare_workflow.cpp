#include "ilc/studies/compare_workflow.h"

#include <sstream>
#include <stdexcept>
#include <vector>

#include "design_config.h"
#include "ilc/io/config.h"
#include "ilc/io/output_folder.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/hand_height.h"

namespace ilc::studies {
namespace fs = std::filesystem;

bool CompareWorkflowOptions::IsValid(std::string* why) const {
  if (parameter_file.empty()) {
    if (why) *why = "no robot parameter file given";
    return false;
  }
  return comparison.IsValid(why);
}

ComparisonResult RunCompareWorkflow(const CompareWorkflowOptions& options) {
  if (options.parameter_file.empty()) {
    throw std::invalid_argument("no robot parameter file given");
  }
  const robot::RobotParameters parameters = robot::LoadRobotParameters(options.parameter_file);
  std::vector<double> all = options.comparison.heights;
  all.push_back(options.comparison.shaper_height_m);
  for (double h : all) {
    CheckHandHeight(parameters, h, "--heights/--shaper-height", options.parameter_file.string());
  }
  CompareWorkflowOptions run = options;
  if (!options.solver_file.empty()) {
    const ConfigNode root = ConfigNode::LoadFile(options.solver_file);
    root.RequireOnlyKeys({"solver"});
    ParseSolverOptions(root["solver"], &run.comparison.norm_optimal.solver);
  }
  std::string why;
  if (!run.IsValid(&why)) throw std::invalid_argument(why);
  return RunComparison(parameters, run.comparison);
}

nlohmann::json CompareSummaryJson(const ComparisonResult& result,
                                  const CompareWorkflowOptions& options) {
  nlohmann::json summary = ComparisonSummaryJson(result, options.comparison);
  summary["options"]["params"] = options.parameter_file.lexically_normal().string();
  if (!options.solver_file.empty()) {
    summary["options"]["solver_file"] = options.solver_file.lexically_normal().string();
  }
  return summary;
}

std::string CompareReport(const ComparisonResult& result, const CompareWorkflowOptions& options) {
  std::ostringstream s;
  s << ComparisonReport(result);
  const nlohmann::json summary = ComparisonSummaryJson(result, options.comparison);
  for (const auto& t : summary["targets"]) {
    s << (t["met"].get<bool>() ? "met   " : "missed") << "  " << t["height_m"].get<double>()
      << " m: " << t["target"].get<std::string>() << "\n";
  }
  return s.str();
}

fs::path WriteCompareOutputs(const ComparisonResult& result, const CompareWorkflowOptions& options,
                             const fs::path& out_dir, const PlotOptions& plot_options) {
  // The folder is replaced whole; one that holds an input is refused.
  OutputFolder folder(out_dir, {options.parameter_file, options.solver_file}, "--out");
  nlohmann::json summary = CompareSummaryJson(result, options);
  nlohmann::json plots = nlohmann::json::object();
  auto render = [&](const Figure& f, const std::string& stem) {
    for (const char* ext : {".png", ".svg"}) {
      const PlotSummary p = RenderFigure(f, folder.Path(stem + ext), plot_options);
      plots[stem + ext] = ToString(p.status);
    }
  };
  render(ComparisonRmsFigure(result), "rms");
  for (const ComparisonHeight& h : result.heights) {
    std::ostringstream stem;
    stem << "error_" << h.height_m;
    render(ComparisonErrorFigure(h), stem.str());
  }
  summary["plots"] = plots;
  WriteJson(folder.Path("summary.json"), summary);
  folder.Commit();
  return folder.target() / "summary.json";
}

}  // namespace ilc::studies
