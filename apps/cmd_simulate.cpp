// `ilc simulate --out DIR [--height M] [--payload on|off] [--task j6|j5]
//   [--params FILE] [--seed N] [--tracker-noise M] [--link-counts N]
//   [--link-resolution M] [--quiet]`
// `ilc simulate --out DIR --excite JOINT [--signal chirp|multisine]
//   [--amplitude A] [--f-min HZ] [--f-max HZ] [--duration S] [--ramp S]
//   [--components K] [--extension M] [--height M] ...`
// Runs the closed-loop robot simulator (robot/simulator.h) on the
// loading/unloading task or on an identification excitation and writes
// DIR/log.csv (robot/simulation_log.h columns), DIR/summary.json (the
// SimulationSummary keys, the options used, the lumped torsional mode at
// the starting posture with its base couplings, and the files written) and the
// paper's fig. 4 as DIR/figure4.png and DIR/figure4.svg. All files are
// written atomically; none of them may be the parameter file.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>

#include "cli_checks.h"
#include "commands.h"
#include "ilc/io/config.h"
#include "ilc/core/errors.h"
#include "ilc/io/log.h"
#include "ilc/io/paths.h"
#include "ilc/plot/progress.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/simulator.h"
#include "ilc/robot/torsion_mode.h"
#include "ilc/studies/robot_figures.h"

namespace ilc::app {
namespace {
namespace fs = std::filesystem;

struct SimulateOptions {
  std::string out;
  std::string params = robot::ShippedRobotParametersFile(ExecutablePath()).string();
  double height_m = 6.1;
  std::string payload = "on";
  std::string task = "j6";
  std::uint64_t seed = 1;
  double tracker_noise_m = 20e-6;
  double link_counts_per_rev = 0.0;
  double link_resolution_m = 0.0;
  // Excitation (used when excite_joint > 0).
  int excite_joint = 0;
  std::string signal = "chirp";
  robot::ExcitationOptions excitation;
  bool quiet = false;
};

void CheckHeight(const SimulateOptions& o, const robot::RobotParameters& p) {
  const double low = p.geometry.base_height;
  const double high = p.geometry.base_height + 2.0 * p.geometry.lift_max;
  if (!(o.height_m >= low - 1e-12 && o.height_m <= high + 1e-12)) {
    throw std::invalid_argument(internal::Concat("--height ", o.height_m, " m is outside [", low,
                                                 ", ", high, "] m, the hand height range of ",
                                                 o.params));
  }
}

// The lumped torsional mode at the first sample's posture
// (ilc/robot/torsion_mode.h), with the couplings that
// CoupledTorsionData needs: the base motion u = sum_j beta_j q_lj.
nlohmann::json TorsionModeJson(const robot::RobotModel& model, const robot::Reference& reference) {
  const LumpedTorsion t =
      robot::LumpedTorsionMode(model, reference.q.row(0).transpose());
  nlohmann::json coupling;
  for (int j = 0; j < 6; ++j) coupling["q_l" + std::to_string(j + 1)] = t.joint_coupling[j];
  return {{"stiffness_nm_per_rad", t.stiffness},
          {"damping_nms_per_rad", t.damping},
          {"inertia_kgm2", t.inertia},
          {"frequency_hz", t.frequency_hz},
          {"damping_ratio", t.damping_ratio},
          {"base_coupling", t.base_coupling},
          {"joint_coupling", coupling}};
}

nlohmann::json OptionsJson(const SimulateOptions& o) {
  nlohmann::json j;
  j["mode"] = o.excite_joint > 0 ? "excitation" : "task";
  j["params"] = fs::absolute(o.params).lexically_normal().string();
  j["height_m"] = o.height_m;
  j["payload"] = o.payload;
  j["seed"] = o.seed;
  j["tracker_noise_m"] = o.tracker_noise_m;
  j["link_encoder_counts_per_rev"] = o.link_counts_per_rev;
  j["link_scale_resolution_m"] = o.link_resolution_m;
  if (o.excite_joint > 0) {
    const robot::ExcitationOptions& e = o.excitation;
    j["excitation"] = {{"joint", e.joint},
                       {"signal", o.signal},
                       {"amplitude", e.amplitude},
                       {"f_min_hz", e.f_min_hz},
                       {"f_max_hz", e.f_max_hz},
                       {"duration_s", e.duration_s},
                       {"ramp_s", e.ramp_s},
                       {"multisine_components", e.multisine_components},
                       {"extension_m", e.extension_m}};
  } else {
    j["task"] = o.task;
  }
  return j;
}

void RunSimulate(SimulateOptions& o) {
  const fs::path out(o.out);
  const fs::path log_path = out / "log.csv", summary_path = out / "summary.json",
                 png_path = out / "figure4.png", svg_path = out / "figure4.svg";
  for (const fs::path& p : {log_path, summary_path, png_path, svg_path}) {
    if (SameFile(o.params, p)) {
      throw std::invalid_argument("--out " + o.out + ": " + p.string() +
                                  " would overwrite the parameter file " + o.params +
                                  "; choose another output directory");
    }
  }
  const robot::RobotParameters parameters = robot::LoadRobotParameters(o.params);
  CheckHeight(o, parameters);

  robot::SimulationOptions sim;
  sim.payload = o.payload == "on";
  sim.sensors.seed = o.seed;
  sim.sensors.tracker_noise_m = o.tracker_noise_m;
  sim.sensors.link_encoder_counts_per_rev = o.link_counts_per_rev;
  sim.sensors.link_scale_resolution_m = o.link_resolution_m;
  const robot::RobotModel model(parameters, sim.payload);
  robot::Reference reference;
  std::string what;
  if (o.excite_joint > 0) {
    o.excitation.joint = o.excite_joint;
    o.excitation.height_m = o.height_m;
    o.excitation.signal = o.signal == "multisine" ? robot::ExcitationOptions::Signal::kMultisine
                                                  : robot::ExcitationOptions::Signal::kChirp;
    const robot::ExcitationOptions& e = o.excitation;
    if (!(e.f_min_hz < e.f_max_hz)) {
      throw std::invalid_argument(internal::Concat(
          "--f-min ", e.f_min_hz, " Hz must be below --f-max ", e.f_max_hz, " Hz"));
    }
    if (!(2.0 * e.ramp_s <= e.duration_s)) {
      throw std::invalid_argument(internal::Concat(
          "--ramp ", e.ramp_s, " s is longer than half of --duration ", e.duration_s, " s"));
    }
    const double reach = 2.0 * parameters.geometry.arm_link_length;
    if (!(std::abs(e.extension_m) <= reach)) {
      throw std::invalid_argument(internal::Concat(
          "--extension ", e.extension_m, " m is out of the arm's reach, |e| <= ", reach, " m"));
    }
    std::string why;
    if (!e.IsValid(&why)) throw std::invalid_argument(why);
    reference = robot::BuildExcitationReference(model, o.excitation, sim.controller.rate_hz);
    what = o.signal + " excitation of joint " + std::to_string(o.excite_joint);
  } else {
    robot::TaskOptions task;
    task.kind = o.task == "j5" ? robot::TaskKind::kJoint5 : robot::TaskKind::kJoint6;
    task.height_m = o.height_m;
    reference = robot::BuildTaskReference(model, task, sim.controller.rate_hz);
    what = (o.task == "j5" ? std::string("Joint 5") : std::string("Joint 6")) + " task";
  }

  ProgressOptions progress_options;
  progress_options.quiet = o.quiet;
  progress_options.unit = "samples";
  ProgressReporter progress("simulate", reference.samples(), progress_options);
  const double sample_time = reference.sample_time;
  sim.progress = [&progress, sample_time](Eigen::Index done, Eigen::Index) {
    progress.Update(done,
                    FormatDuration(sample_time * static_cast<double>(done - 1)) + " simulated");
  };
  const robot::SimulationResult result = robot::Simulate(parameters, reference, sim);
  progress.Finish();

  fs::create_directories(out);
  WriteLog(log_path, robot::SimulationLog(result));
  const robot::SimulationSummary summary = robot::SummarizeSimulation(parameters, result, sim);
  PlotOptions plot_options;
  plot_options.quiet = o.quiet;
  const PlotSummary png = studies::WriteFigure4(result, png_path, plot_options);
  const PlotSummary svg = studies::WriteFigure4(result, svg_path, plot_options);

  nlohmann::json json = robot::SummaryToJson(summary);
  json["options"] = OptionsJson(o);
  json["torsion_mode"] = TorsionModeJson(model, reference);
  json["files"] = {{"log", log_path.filename().string()},
                   {"figure4_png", png.ok() ? png_path.filename().string() : ""},
                   {"figure4_svg", svg.ok() ? svg_path.filename().string() : ""}};
  json["plots"] = {{"figure4_png", ToString(png.status)}, {"figure4_svg", ToString(svg.status)}};
  WriteJson(summary_path, json);

  std::cout << what << " at " << o.height_m << " m, payload " << o.payload << ": "
            << summary.BriefReport() << "\n";
  if (!png.ok()) std::cout << png.BriefReport() << "\n";
  if (!svg.ok()) std::cout << svg.BriefReport() << "\n";
  std::cout << "wrote " << log_path.string() << ", " << summary_path.string()
            << (png.ok() ? ", " + png_path.string() : "")
            << (svg.ok() ? ", " + svg_path.string() : "") << "\n";
}

// "--duration: expected a number > 0, got '-3'".
CLI::Validator Positive(const std::string& what) {
  return NumberCheck([](double v) { return v > 0.0; }, what + " > 0", "X>0");
}

CLI::Validator NonNegative(const std::string& what) {
  return NumberCheck([](double v) { return v >= 0.0; }, what + " >= 0", "X>=0");
}

CLI::Validator JointNumber() {
  return NumberCheck([](double v) { return v == std::floor(v) && v >= 1 && v <= 6; },
                     "a joint number in 1..6", "1..6");
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate the LCD substrate transfer robot in closed loop (the Joint 6/5 loading task or "
      "an identification excitation): log.csv, summary.json, figure4.png/.svg");
  cmd->add_option("--out,-o", o->out, "Output directory (created if missing)")->required();
  cmd->add_option("--params", o->params, "Robot parameter file (YAML)")->capture_default_str();
  cmd->add_option("--height", o->height_m, "Hand height z_h, m (1.6 .. 6.1 for the shipped robot)")
      ->capture_default_str();
  cmd->add_option("--payload", o->payload, "Glass substrate on the Joint 6 hand")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  CLI::Option* task = cmd->add_option("--task", o->task, "Loading task of the Joint 6 or 5 hand")
                          ->capture_default_str()
                          ->check(CLI::IsMember({"j6", "j5"}));
  cmd->add_option("--seed", o->seed, "Seed of the tracker noise")->capture_default_str();
  cmd->add_option("--tracker-noise", o->tracker_noise_m,
                  "Laser tracker noise, standard deviation per axis, m")
      ->capture_default_str()
      ->check(NonNegative("a noise level in m"));
  cmd->add_option("--link-counts", o->link_counts_per_rev,
                  "Load-side encoders of the rotary Joints 2, 5, 6 in the log's q_l columns, "
                  "counts per turn (0: the true load positions)")
      ->capture_default_str()
      ->check(NonNegative("counts per turn"));
  cmd->add_option("--link-resolution", o->link_resolution_m,
                  "Linear scales of the prismatic Joints 1, 3, 4 in the log's q_l columns, m "
                  "(0: the true load positions)")
      ->capture_default_str()
      ->check(NonNegative("a resolution in m"));
  CLI::Option* excite =
      cmd->add_option("--excite", o->excite_joint,
                      "Excite this joint (1..6) at a fixed posture instead of running the task")
          ->check(JointNumber());
  task->excludes(excite);
  auto& e = o->excitation;
  cmd->add_option("--signal", o->signal, "Excitation signal")
      ->capture_default_str()
      ->check(CLI::IsMember({"chirp", "multisine"}))
      ->needs(excite);
  cmd->add_option("--amplitude", e.amplitude, "Excitation amplitude, load units (m or rad)")
      ->capture_default_str()
      ->check(NonNegative("an amplitude"))
      ->needs(excite);
  cmd->add_option("--f-min", e.f_min_hz, "Lowest excitation frequency, Hz")
      ->capture_default_str()
      ->check(Positive("a frequency in Hz"))
      ->needs(excite);
  cmd->add_option("--f-max", e.f_max_hz, "Highest excitation frequency, Hz")
      ->capture_default_str()
      ->check(Positive("a frequency in Hz"))
      ->needs(excite);
  cmd->add_option("--duration", e.duration_s, "Excitation length, s")
      ->capture_default_str()
      ->check(Positive("a duration in s"))
      ->needs(excite);
  cmd->add_option("--ramp", e.ramp_s, "Raised-cosine fade in and out, s")
      ->capture_default_str()
      ->check(NonNegative("a duration in s"))
      ->needs(excite);
  cmd->add_option("--components", e.multisine_components,
                  "Multisine components (log-spaced, Schroeder phases)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000))
      ->needs(excite);
  cmd->add_option("--extension", e.extension_m, "Wrist extension of the Joint 6 hand, m")
      ->capture_default_str()
      ->needs(excite);
  cmd->add_flag("--quiet,-q", o->quiet, "No progress on stderr");
  cmd->callback([o] { RunSimulate(*o); });
}

}  // namespace ilc::app
