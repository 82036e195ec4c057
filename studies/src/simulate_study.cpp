#include "ilc/studies/simulate_study.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "ilc/core/errors.h"
#include "ilc/io/config.h"
#include "ilc/io/output_folder.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/torsion_mode.h"
#include "ilc/studies/hand_height.h"
#include "ilc/studies/robot_figures.h"

namespace ilc::studies {
namespace {
namespace fs = std::filesystem;

// The columns `ilc update` writes for the robot's design (robot_study.h:
// joint1 corrects r_q1, joint2 corrects r_q2).
constexpr const char* kCorrectionColumns[2] = {"r_q1", "r_q2"};

nlohmann::json TorsionModeJson(const LumpedTorsion& t) {
  nlohmann::json coupling;
  for (int j = 0; j < 6; ++j) coupling["q_l" + std::to_string(j + 1)] = t.joint_coupling[j];
  return {{"stiffness_nm_per_rad", t.stiffness}, {"damping_nms_per_rad", t.damping},
          {"inertia_kgm2", t.inertia},           {"frequency_hz", t.frequency_hz},
          {"damping_ratio", t.damping_ratio},    {"base_coupling", t.base_coupling},
          {"joint_coupling", coupling}};
}

nlohmann::json OptionsJson(const SimulateStudyOptions& o) {
  nlohmann::json j;
  j["mode"] = o.excite_joint > 0 ? "excitation" : "task";
  j["params"] = fs::absolute(o.parameter_file).lexically_normal().string();
  j["height_m"] = o.height_m;
  j["payload"] = o.payload ? "on" : "off";
  j["seed"] = o.sensors.seed;
  j["tracker_noise_m"] = o.sensors.tracker_noise_m;
  j["link_encoder_counts_per_rev"] = o.sensors.link_encoder_counts_per_rev;
  j["link_scale_resolution_m"] = o.sensors.link_scale_resolution_m;
  if (o.excite_joint > 0) {
    const robot::ExcitationOptions& e = o.excitation;
    j["excitation"] = {{"joint", e.joint},
                       {"signal", SignalName(e.signal)},
                       {"amplitude", e.amplitude},
                       {"f_min_hz", e.f_min_hz},
                       {"f_max_hz", e.f_max_hz},
                       {"duration_s", e.duration_s},
                       {"ramp_s", e.ramp_s},
                       {"multisine_components", e.multisine_components},
                       {"extension_m", e.extension_m}};
  } else {
    j["task"] = TaskName(o.task);
    if (!o.corrections_file.empty()) {
      j["corrections"] = fs::absolute(o.corrections_file).lexically_normal().string();
    }
  }
  return j;
}

// The checks of the excitation in the user's terms, then IsValid's.
void CheckExcitation(const robot::ExcitationOptions& e, const robot::RobotParameters& parameters) {
  if (!(e.f_min_hz < e.f_max_hz)) {
    throw std::invalid_argument(
        internal::Concat("--f-min ", e.f_min_hz, " Hz must be below --f-max ", e.f_max_hz, " Hz"));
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
}

}  // namespace

bool SimulateStudyOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (parameter_file.empty()) return fail("no robot parameter file given");
  if (excite_joint < 0 || excite_joint > 6) {
    return fail(internal::Concat("--excite ", excite_joint, ": expected a joint number in 1..6"));
  }
  if (excite_joint > 0 && !corrections_file.empty()) {
    return fail("--corrections " + corrections_file.string() +
                ": reference corrections apply to the task, not to an excitation (--excite " +
                std::to_string(excite_joint) + ")");
  }
  return true;
}

std::string TaskName(robot::TaskKind task) {
  return task == robot::TaskKind::kJoint5 ? "j5" : "j6";
}

std::string SignalName(robot::ExcitationOptions::Signal signal) {
  return signal == robot::ExcitationOptions::Signal::kMultisine ? "multisine" : "chirp";
}

robot::SimulationInputs ReadSimulationCorrections(const fs::path& file,
                                                  const robot::Reference& reference) {
  const std::string name = file.string();
  const std::string expected = internal::Concat(
      "expected the reference corrections that `ilc update` writes for this task: ",
      reference.samples(), " samples at ", reference.sample_time,
      " s (time column t) with columns r_q1 and r_q2 in motor rad");
  LogReadOptions read;
  read.time_column = "t";
  const Log log = ReadLog(file, read);
  if (log.NumSamples() != reference.samples()) {
    throw InputError({name, 0, ""}, internal::Concat(log.NumSamples(), " samples; ", expected));
  }
  const double h = log.SampleTime();
  if (!(std::abs(h - reference.sample_time) <= 1e-6 * reference.sample_time)) {
    throw InputError({name, 0, "t"}, internal::Concat("sample time ", h, " s; ", expected));
  }
  robot::SimulationInputs inputs;
  Eigen::VectorXd* targets[2] = {&inputs.joint1_correction, &inputs.joint2_correction};
  for (int j = 0; j < 2; ++j) {
    const char* column = kCorrectionColumns[j];
    if (!log.Has(column)) {
      throw InputError({name, 0, column}, std::string("no such column; ") + expected);
    }
    *targets[j] = log.Column(column);
    if (!targets[j]->allFinite()) throw InputError({name, 0, column}, "holds NaN or Inf");
  }
  return inputs;
}

SimulateStudyResult RunSimulateStudy(const SimulateStudyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  SimulateStudyResult r;
  r.options = options;
  SimulateStudyOptions& o = r.options;
  r.parameters = robot::LoadRobotParameters(o.parameter_file);
  CheckHandHeight(r.parameters, o.height_m, "--height", o.parameter_file.string());

  robot::SimulationOptions sim;
  sim.payload = o.payload;
  sim.sensors = o.sensors;
  const robot::RobotModel model(r.parameters, sim.payload);
  if (o.excite_joint > 0) {
    o.excitation.joint = o.excite_joint;
    o.excitation.height_m = o.height_m;
    CheckExcitation(o.excitation, r.parameters);
    r.reference = robot::BuildExcitationReference(model, o.excitation, sim.controller.rate_hz);
    r.description =
        SignalName(o.excitation.signal) + " excitation of joint " + std::to_string(o.excite_joint);
  } else {
    robot::TaskOptions task;
    task.kind = o.task;
    task.height_m = o.height_m;
    r.reference = robot::BuildTaskReference(model, task, sim.controller.rate_hz);
    r.description =
        (o.task == robot::TaskKind::kJoint5 ? std::string("Joint 5") : std::string("Joint 6")) +
        " task";
    if (!o.corrections_file.empty()) {
      r.inputs = ReadSimulationCorrections(o.corrections_file, r.reference);
    }
  }

  if (o.progress) {
    const double sample_time = r.reference.sample_time;
    sim.progress = [&o, sample_time](Eigen::Index done, Eigen::Index total) {
      o.progress(done, total, sample_time * static_cast<double>(done - 1));
    };
    o.progress(0, r.reference.samples(), 0.0);
  }
  r.run = robot::Simulate(r.parameters, r.reference, sim, r.inputs);
  r.summary = robot::SummarizeSimulation(r.parameters, r.run, sim);
  r.torsion_mode = robot::LumpedTorsionMode(model, r.reference.q.row(0).transpose());
  return r;
}

nlohmann::json SimulateSummaryJson(const SimulateStudyResult& result) {
  nlohmann::json json = robot::SummaryToJson(result.summary);
  json["options"] = OptionsJson(result.options);
  json["torsion_mode"] = TorsionModeJson(result.torsion_mode);
  return json;
}

void CheckSimulateOutputDir(const SimulateStudyOptions& options, const fs::path& out_dir) {
  OutputFolder::CheckTarget(out_dir, {options.parameter_file, options.corrections_file}, "--out");
}

SimulateOutputs WriteSimulateOutputs(const SimulateStudyResult& result, const fs::path& out_dir,
                                     const PlotOptions& plot_options) {
  // The folder is replaced whole; one that holds an input is refused.
  OutputFolder folder(out_dir, {result.options.parameter_file, result.options.corrections_file},
                      "--out");
  SimulateOutputs w;
  w.log = folder.target() / "log.csv";
  w.summary = folder.target() / "summary.json";
  w.figure4_png = folder.target() / "figure4.png";
  w.figure4_svg = folder.target() / "figure4.svg";
  WriteLog(folder.Path("log.csv"), robot::SimulationLog(result.run));
  w.png = WriteFigure4(result.run, folder.Path("figure4.png"), plot_options);
  w.svg = WriteFigure4(result.run, folder.Path("figure4.svg"), plot_options);
  nlohmann::json json = SimulateSummaryJson(result);
  json["files"] = {{"log", w.log.filename().string()},
                   {"figure4_png", w.png.ok() ? w.figure4_png.filename().string() : ""},
                   {"figure4_svg", w.svg.ok() ? w.figure4_svg.filename().string() : ""}};
  json["plots"] = {{"figure4_png", ToString(w.png.status)},
                   {"figure4_svg", ToString(w.svg.status)}};
  WriteJson(folder.Path("summary.json"), json);
  folder.Commit();
  return w;
}

std::string SimulateReport(const SimulateStudyResult& result, const SimulateOutputs& w) {
  std::ostringstream s;
  s << result.description << " at " << result.options.height_m << " m, payload "
    << (result.options.payload ? "on" : "off") << ": " << result.summary.BriefReport() << "\n";
  if (!w.png.ok()) s << w.png.BriefReport() << "\n";
  if (!w.svg.ok()) s << w.svg.BriefReport() << "\n";
  s << "wrote " << w.log.string() << ", " << w.summary.string()
    << (w.png.ok() ? ", " + w.figure4_png.string() : "")
    << (w.svg.ok() ? ", " + w.figure4_svg.string() : "") << "\n";
  return s.str();
}

}  // namespace ilc::studies
