#pragma once
// The workflow behind `ilc reproduce-paper`: the robot study
// (robot_study.h) at one or several hand heights and its output folders.
//
// For one height WriteReproducePaperOutputs writes into DIR:
//   design.yaml      the learning design (usable with `ilc update`)
//   state.json       the learning state after the last update (r_{n+1})
//   summary.json     RobotStudySummaryJson plus `params` (the parameter
//                    file, absolute) and `plots` (the figures' outcome)
//   log_first.csv, log_last.csv   trials 0 and n (simulation_log.h columns)
//   figure8.png, figure9.png, figure10.png
// With several heights each gets DIR/height_<h>m/ with the same files, and
// DIR/summary.json lists the heights with their key numbers
// (ReproducePaperHeightsJson). Every file is written atomically.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ilc/plot/plot.h"
#include "ilc/studies/robot_study.h"

namespace ilc::studies {

/// What `ilc reproduce-paper` runs.
struct ReproducePaperOptions {
  /// Robot parameter file (YAML, robot/parameters_io.h); required.
  std::filesystem::path parameter_file;
  /// Hand heights z_h, m, at least one, each within HandHeights.
  std::vector<double> heights{6.1};
  /// The study run at each height; its task.height_m is replaced by the
  /// height. The iterations, the tracker noise and its seed (trial j:
  /// seed + j), the learning design, on_trial.
  RobotStudyOptions study;
  /// Called before the study at each height (e.g. to start a progress
  /// report); may be empty.
  std::function<void(double height_m)> on_height;
  /// False with the option and the violated condition in *why (the
  /// study's options are checked by RunRobotStudy).
  bool IsValid(std::string* why) const;
};

/// One height's study.
struct ReproducePaperHeight {
  double height_m = 0.0;
  /// Its folder under the output directory: "" for a single height, else
  /// "height_<h>m" (h as printed by std::ostream, e.g. height_6.1m).
  std::string folder;
  RobotStudyOptions study;  ///< as run (task.height_m set, on_trial empty)
  RobotStudyResult result;
};

struct ReproducePaperResult {
  std::vector<ReproducePaperHeight> heights;  ///< in the order of the options
};

/// Loads the parameters, checks the heights against them and runs the
/// study at each height.
/// @throws std::invalid_argument "--heights: give at least one height",
///   "--heights: 7.5 m is outside [1.6, 6.1] m, the hand height range of
///   <file>", "--taper-start 9 s and --taper-end 9 s together (18 s) do not
///   fit in the trial of 5.201 s at the hand height 6.1 m: expected
///   --taper-start + --taper-end <= 5.201 s", or for invalid study options;
///   ilc::InputError for a bad parameter file.
ReproducePaperResult RunReproducePaper(const ReproducePaperOptions& options);

/// Refuses an out_dir that WriteReproducePaperOutputs would refuse (checked
/// before the run): @throws std::invalid_argument "--out <dir> holds the
///   input <params>, ..." if the parameter file lies in it, or if it exists
///   and is not a folder.
void CheckReproducePaperOutputDir(const ReproducePaperOptions& options,
                                  const std::filesystem::path& out_dir);

/// A height's summary.json without `plots`: RobotStudySummaryJson plus
/// `params`.
nlohmann::json ReproducePaperHeightJson(const ReproducePaperHeight& height,
                                        const ReproducePaperOptions& options);

/// DIR/summary.json of several heights: `iterations` and `heights`, one
/// record each (height_m, dir, tip_x_rms_mm_first,
/// tip_x_rms_mm_after_iteration_1 (that of trial 0 without iterations),
/// tip_x_rms_mm_last, tip_x_floor_rms_mm, tip_x_peak_to_peak_mm_first,
/// tip_x_peak_to_peak_mm_last, peak_to_peak_reduction_percent).
nlohmann::json ReproducePaperHeightsJson(const ReproducePaperResult& result,
                                         const ReproducePaperOptions& options);

/// The same numbers as a printed table, one line per height under a header.
std::string ReproducePaperHeightsTable(const ReproducePaperResult& result);

/// Writes the files of the file comment into out_dir, replaced whole or not
/// at all (ilc/io/output_folder.h). @throws as CheckReproducePaperOutputDir; std::runtime_error naming the
///   path if a file cannot be written.
void WriteReproducePaperOutputs(const ReproducePaperResult& result,
                                const ReproducePaperOptions& options,
                                const std::filesystem::path& out_dir,
                                const PlotOptions& plot_options = {});

}  // namespace ilc::studies
