#pragma once
// One closed-loop run of the simulated robot (robot/simulator.h), the
// workflow behind `ilc simulate`: the loading/unloading task (optionally
// with the reference corrections that `ilc update` wrote) or an
// identification excitation at a fixed posture.
//
//   SimulateStudyOptions o;
//   o.parameter_file = "data/robots/lcd_robot.yaml";
//   o.corrections_file = "u1/corrections.csv";   // optional
//   CheckSimulateOutputDir(o, "trial1");
//   const SimulateStudyResult r = RunSimulateStudy(o);
//   const SimulateOutputs files = WriteSimulateOutputs(r, "trial1");
//
// Output directory (WriteSimulateOutputs; replaced whole or not at all,
// refused if it holds the parameter or corrections file):
//   log.csv        the run's log (robot/simulation_log.h columns), a trial
//                  log that `ilc update` reads;
//   summary.json   SimulateSummaryJson plus `files` and `plots`;
//   figure4.png, figure4.svg   the paper's fig. 4 (WriteFigure4).
//
// Corrections file (corrections_file): the CSV that `ilc update` writes
// (CorrectionsLog of learning_workflow.h): time column `t` (s), columns
// r_q1 and r_q2, the motor-side reference corrections of Joints 1 and 2 of
// paper eq. (13) in motor rad (extra columns are ignored). It must have the
// task reference's sample count and sample time (relative tolerance 1e-6);
// with it the run is the one RunRobotStudy makes for the trial that applies
// these corrections (InputsFromCorrections of robot_study.h).

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "ilc/core/mechanics.h"
#include "ilc/io/log.h"
#include "ilc/plot/plot.h"
#include "ilc/robot/parameters.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/simulator.h"

namespace ilc::studies {

/// What `ilc simulate` runs.
struct SimulateStudyOptions {
  /// Robot parameter file (YAML, robot/parameters_io.h); required.
  std::filesystem::path parameter_file;
  /// Hand height z_h, m, within HandHeights of the parameters.
  double height_m = 6.1;
  /// Glass substrate on the Joint 6 hand.
  bool payload = true;
  /// The loading task's hand (task runs only).
  robot::TaskKind task = robot::TaskKind::kJoint6;
  /// Sensors of the run: seed and level of the tracker noise, load-side
  /// encoders (robot/simulator.h SensorOptions).
  robot::SensorOptions sensors;
  /// 1..6: an excitation of this joint at a fixed posture instead of the
  /// task; 0: the task.
  int excite_joint = 0;
  /// The excitation (excite_joint > 0). Its `joint` and `height_m` are
  /// taken from excite_joint and height_m.
  robot::ExcitationOptions excitation;
  /// The reference corrections of the run (file comment); empty: none.
  /// Task runs only.
  std::filesystem::path corrections_file;
  /// Called as progress(0, total, 0) when the run starts and as
  /// progress(done, total, simulated_s) while it goes on
  /// (robot::SimulationOptions::progress, simulated_s = (done - 1) Ts);
  /// may be empty.
  std::function<void(Eigen::Index done, Eigen::Index total, double simulated_s)> progress;

  /// False with the option and the violated condition in *why: an empty
  /// parameter file, excite_joint outside 0..6, a corrections file with an
  /// excitation.
  bool IsValid(std::string* why) const;
};

/// "j6" or "j5", the task names of `ilc simulate --task` and summary.json.
std::string TaskName(robot::TaskKind task);
/// "chirp" or "multisine".
std::string SignalName(robot::ExcitationOptions::Signal signal);

/// A run and what summary.json reports of it.
struct SimulateStudyResult {
  SimulateStudyOptions options;  ///< as run (excitation.joint and height_m set)
  robot::RobotParameters parameters;
  robot::Reference reference;      ///< N samples at the controller's rate
  robot::SimulationInputs inputs;  ///< the corrections applied (empty: none)
  robot::SimulationResult run;
  robot::SimulationSummary summary;
  /// The lumped torsional mode at the first sample's posture
  /// (robot/torsion_mode.h) with its couplings u = sum_j beta_j q_lj.
  LumpedTorsion torsion_mode;
  /// "Joint 6 task", "chirp excitation of joint 2", ... for messages.
  std::string description;
};

/// The corrections of a file written by `ilc update` as simulator inputs
/// for `reference` (file comment).
/// @throws ilc::InputError naming the file and what was expected (sample
///   count and sample time of the reference, columns r_q1 and r_q2) when it
///   does not match, and for non-finite values.
robot::SimulationInputs ReadSimulationCorrections(const std::filesystem::path& file,
                                                  const robot::Reference& reference);

/// Loads the parameters, checks the options against them and simulates.
/// @throws std::invalid_argument in the user's terms ("--height 9 m is
///   outside [1.6, 6.1] m, the hand height range of <file>", "--f-min ...",
///   "--ramp ...", "--extension ..."); ilc::InputError for a bad parameter
///   or corrections file.
SimulateStudyResult RunSimulateStudy(const SimulateStudyOptions& options);

/// summary.json without `files` and `plots`: the SimulationSummary keys
/// (robot::SummaryToJson), `options` (mode, params, height_m, payload,
/// seed, tracker_noise_m, link_encoder_counts_per_rev,
/// link_scale_resolution_m, then `task` and, with corrections,
/// `corrections` (absolute path), or `excitation`) and `torsion_mode`
/// (stiffness_nm_per_rad, damping_nms_per_rad, inertia_kgm2, frequency_hz,
/// damping_ratio, base_coupling, joint_coupling q_l1..q_l6).
nlohmann::json SimulateSummaryJson(const SimulateStudyResult& result);

/// Refuses an out_dir that WriteSimulateOutputs would refuse (checked
/// before the run): @throws std::invalid_argument "--out <dir> holds the
///   input <file>, ..." if the parameter or corrections file lies in it, or
///   if it exists and is not a folder.
void CheckSimulateOutputDir(const SimulateStudyOptions& options,
                            const std::filesystem::path& out_dir);

/// What WriteSimulateOutputs wrote.
struct SimulateOutputs {
  std::filesystem::path log, summary, figure4_png, figure4_svg;
  PlotSummary png, svg;  ///< the figures' outcome (no gnuplot: not ok)
};

/// Writes the files of the file comment into out_dir, replaced whole or
/// not at all (ilc/io/output_folder.h); the paths returned are out_dir's.
/// @throws as CheckSimulateOutputDir; std::runtime_error naming the path if
///   a file cannot be written.
SimulateOutputs WriteSimulateOutputs(const SimulateStudyResult& result,
                                     const std::filesystem::path& out_dir,
                                     const PlotOptions& plot_options = {});

/// What `ilc simulate` prints: "<description> at <h> m, payload on|off:
/// <SimulationSummary::BriefReport>", the figures' BriefReport where they
/// failed, and "wrote <files>", one line each.
std::string SimulateReport(const SimulateStudyResult& result, const SimulateOutputs& outputs);

}  // namespace ilc::studies
