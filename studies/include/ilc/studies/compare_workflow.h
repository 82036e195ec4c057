#pragma once
// The workflow behind `ilc compare`: the comparison of robot_comparison.h
// on a robot parameter file and its output folder.
//
// WriteCompareOutputs replaces DIR whole with:
//   summary.json          CompareSummaryJson plus `plots` (each figure's
//                         outcome);
//   rms.png, rms.svg      tip X RMS per iteration (ComparisonRmsFigure);
//   error_<h>.png/.svg    tip X error of the first and last trials at
//                         height h (ComparisonErrorFigure; h as printed by
//                         std::ostream, e.g. error_3.1.png).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "ilc/plot/plot.h"
#include "ilc/studies/robot_comparison.h"

namespace ilc::studies {

/// What `ilc compare` runs.
struct CompareWorkflowOptions {
  /// Robot parameter file (YAML, robot/parameters_io.h); required.
  std::filesystem::path parameter_file;
  ComparisonOptions comparison;
  /// Optional YAML file whose root map holds a `solver:` map (design
  /// options of every norm-optimal backend, see docs/compare.md), read
  /// into comparison.norm_optimal.solver; "" for the defaults.
  std::filesystem::path solver_file;
  /// False with the option and the violated condition in *why (an empty
  /// parameter file, ComparisonOptions::IsValid).
  bool IsValid(std::string* why) const;
};

/// Loads the parameters (and the solver file), checks every height and the shapers' height
/// against them ("--heights/--shaper-height 9.5 m is outside [1.6, 6.1] m,
/// the hand height range of <file>") and runs RunComparison.
/// @throws std::invalid_argument for invalid options; ilc::InputError for a
///   bad parameter file.
ComparisonResult RunCompareWorkflow(const CompareWorkflowOptions& options);

/// summary.json without `plots`: ComparisonSummaryJson with the parameter
/// file (lexically normal) as options.params.
nlohmann::json CompareSummaryJson(const ComparisonResult& result,
                                  const CompareWorkflowOptions& options);

/// ComparisonReport followed by one line per target of the summary:
/// "met   " or "missed", the height and the target.
std::string CompareReport(const ComparisonResult& result, const CompareWorkflowOptions& options);

/// Writes the files of the file comment into out_dir, replaced whole or
/// not at all (ilc/io/output_folder.h; refused if it holds the parameter or
/// solver file), and returns the path of summary.json.
/// @throws std::runtime_error naming the path if a file cannot be written.
std::filesystem::path WriteCompareOutputs(const ComparisonResult& result,
                                          const CompareWorkflowOptions& options,
                                          const std::filesystem::path& out_dir,
                                          const PlotOptions& plot_options = {});

}  // namespace ilc::studies
