// The workflows of ilc::studies as functions of ilc._core, one per `ilc`
// command, with the command's option names (dashes as underscores) and its
// checks. Each returns the command's summary (what its summary.json holds)
// as JSON text, which ilc/__init__.py turns into a dict, and writes the
// command's files only when `out` is not empty. The GIL is released while
// a workflow runs.
#include <algorithm>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "convert.h"
#include "ilc/core/run_errors.h"
#include "ilc/io/config.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/studies/compare_workflow.h"
#include "ilc/studies/identify.h"
#include "ilc/studies/learning_workflow.h"
#include "ilc/studies/lti_sandbox.h"
#include "ilc/studies/reproduce_paper.h"
#include "ilc/studies/simulate_study.h"

namespace ilc::python {
namespace {
namespace fs = std::filesystem;

// The robot parameter file used when `params` is not given: the installed
// one beside the package's prefix (set by ilc/__init__.py), else the
// source tree's.
fs::path& InstallPrefix() {
  static fs::path prefix;
  return prefix;
}
std::string DefaultParameterFile() {
  const fs::path prefix = InstallPrefix();
  return robot::ShippedRobotParametersFile(prefix.empty() ? fs::path() : prefix / "bin" / "ilc")
      .string();
}

void CheckOutDir(const std::string& out) {
  if (!out.empty() && fs::exists(out) && !fs::is_directory(out)) {
    throw OutputError("out " + out + " is a file, expected a directory");
  }
}

// ---------------------------------------------------------------------------
// lti

py::tuple Lti(const std::string& text, const std::string& file, const std::string& out) {
  studies::LtiSandboxConfig config =
      text.empty() ? studies::LoadLtiSandboxConfig(file)
                   : studies::ParseLtiSandboxConfig(ConfigNode::Parse(text, file));
  CheckOutDir(out);
  studies::LtiSandboxResult result;
  std::string json;
  {
    py::gil_scoped_release release;
    result = studies::RunLtiSandbox(config);
    if (!out.empty()) studies::WriteSandboxOutputs(config, result, out, true);
    json = studies::SandboxSummaryJson(config, result).dump();
  }
  // Moved into the arrays, not copied: a long run's history is most of its
  // memory.
  py::list errors, corrections;
  for (Eigen::MatrixXd& e : result.errors) errors.append(py::cast(std::move(e)));
  for (Eigen::MatrixXd& u : result.corrections) corrections.append(py::cast(std::move(u)));
  return py::make_tuple(json, result.summary.IsCompleted(), result.summary.BriefReport(), errors,
                        corrections);
}

// ---------------------------------------------------------------------------
// simulate

py::tuple Simulate(const py::dict& kwargs, const std::string& out) {
  OptionReader r("simulate", kwargs);
  studies::SimulateStudyOptions s;
  std::string params = DefaultParameterFile();
  r.Get("params", &params);
  s.parameter_file = params;
  r.Get("height", &s.height_m);
  if (r.Has("payload") && py::isinstance<py::bool_>(kwargs["payload"])) {
    r.Get("payload", &s.payload);
  } else {
    std::string payload = "on";
    r.GetChoice("payload", {"on", "off"}, &payload);
    s.payload = payload == "on";
  }
  std::string task = studies::TaskName(s.task);
  r.GetChoice("task", {"j6", "j5"}, &task);
  s.task = task == "j5" ? robot::TaskKind::kJoint5 : robot::TaskKind::kJoint6;
  r.Get("seed", &s.sensors.seed);
  r.GetInRange("tracker_noise", 0.0, 1.0, &s.sensors.tracker_noise_m);
  r.GetInRange("link_counts", 0.0, 1e12, &s.sensors.link_encoder_counts_per_rev);
  r.GetInRange("link_resolution", 0.0, 1.0, &s.sensors.link_scale_resolution_m);
  r.GetInRange("excite", 0, 6, &s.excite_joint);
  std::string corrections;
  r.Get("corrections", &corrections);
  s.corrections_file = corrections;
  auto& e = s.excitation;
  std::string signal = studies::SignalName(e.signal);
  r.GetChoice("signal", {"chirp", "multisine"}, &signal);
  e.signal = signal == "multisine" ? robot::ExcitationOptions::Signal::kMultisine
                                   : robot::ExcitationOptions::Signal::kChirp;
  r.GetInRange("amplitude", 0.0, 1e6, &e.amplitude);
  r.GetInRange("f_min", 1e-9, 1e6, &e.f_min_hz);
  r.GetInRange("f_max", 1e-9, 1e6, &e.f_max_hz);
  r.GetInRange("duration", 1e-9, 1e6, &e.duration_s);
  r.GetInRange("ramp", 0.0, 1e6, &e.ramp_s);
  r.GetInRange("components", 1, 10000, &e.multisine_components);
  r.Get("extension", &e.extension_m);
  r.Finish();
  if (s.excite_joint == 0) {
    for (const char* name : {"signal", "amplitude", "f_min", "f_max", "duration", "ramp",
                             "components", "extension"}) {
      if (r.Has(name)) {
        throw std::invalid_argument(std::string("simulate: option '") + name +
                                    "' needs excite (an excitation run)");
      }
    }
  } else if (r.Has("task") || r.Has("corrections")) {
    throw std::invalid_argument("simulate: options 'task' and 'corrections' exclude 'excite'");
  }
  if (!out.empty()) {
    CheckOutDir(out);
    studies::CheckSimulateOutputDir(s, out);
  }
  std::string json;
  Log log;
  {
    py::gil_scoped_release release;
    const studies::SimulateStudyResult result = studies::RunSimulateStudy(s);
    if (!out.empty()) {
      PlotOptions plot;
      plot.quiet = true;
      studies::WriteSimulateOutputs(result, out, plot);
    }
    json = studies::SimulateSummaryJson(result).dump();
    log = robot::SimulationLog(result.run);
  }
  return py::make_tuple(json, LogToDict(log));
}

// ---------------------------------------------------------------------------
// reproduce-paper

py::tuple ReproducePaper(const py::dict& kwargs, const std::string& out) {
  OptionReader r("reproduce_paper", kwargs);
  studies::ReproducePaperOptions o;
  std::string params = DefaultParameterFile();
  r.Get("params", &params);
  o.parameter_file = params;
  r.GetInRange("iterations", 0, 1000, &o.study.iterations);
  r.Get("heights", &o.heights);
  r.Get("seed", &o.study.simulation.sensors.seed);
  r.GetInRange("tracker_noise", 0.0, 1.0, &o.study.simulation.sensors.tracker_noise_m);
  r.GetInRange("q_cutoff", 1e-3, 499.0, &o.study.learning.q_filter.cutoff_hz);
  r.GetInRange("q_order", 1, 20, &o.study.learning.q_filter.order);
  r.GetInRange("gain", 1e-6, 10.0, &o.study.learning.learning_gain);
  r.GetInRange("taper_start", 0.0, 10.0, &o.study.learning.taper_start_s);
  r.GetInRange("taper_end", 0.0, 10.0, &o.study.learning.taper_end_s);
  r.Finish();
  if (!out.empty()) {
    CheckOutDir(out);
    studies::CheckReproducePaperOutputDir(o, out);
  }
  std::string json;
  Log first, last;
  {
    py::gil_scoped_release release;
    const studies::ReproducePaperResult result = studies::RunReproducePaper(o);
    if (!out.empty()) {
      PlotOptions plot;
      plot.quiet = true;
      studies::WriteReproducePaperOutputs(result, o, out, plot);
    }
    json = result.heights.size() == 1
               ? studies::ReproducePaperHeightJson(result.heights.front(), o).dump()
               : studies::ReproducePaperHeightsJson(result, o).dump();
    if (result.heights.size() == 1) {
      first = robot::SimulationLog(result.heights.front().result.first);
      last = robot::SimulationLog(result.heights.front().result.last);
    }
  }
  py::dict logs;
  if (first.NumColumns() > 0) {
    logs["first"] = LogToDict(first);
    logs["last"] = LogToDict(last);
  }
  return py::make_tuple(json, logs);
}

// ---------------------------------------------------------------------------
// compare

std::string Compare(const py::dict& kwargs, const std::string& out) {
  OptionReader r("compare", kwargs);
  studies::CompareWorkflowOptions w;
  studies::ComparisonOptions& c = w.comparison;
  std::string params = DefaultParameterFile();
  r.Get("params", &params);
  w.parameter_file = params;
  r.Get("heights", &c.heights);
  r.GetInRange("iterations", 1, 1000, &c.iterations);
  std::vector<std::string> methods{"paper", "norm-optimal", "constrained", "shaping"};
  r.Get("methods", &methods);
  for (const std::string& m : methods) {
    if (m != "paper" && m != "norm-optimal" && m != "constrained" && m != "shaping") {
      throw std::invalid_argument("compare: option 'methods': unknown method '" + m +
                                  "'; expected paper, norm-optimal, constrained, shaping");
    }
  }
  auto has = [&](const std::string& m) {
    return std::find(methods.begin(), methods.end(), m) != methods.end();
  };
  c.run_paper = has("paper");
  c.run_norm_optimal = has("norm-optimal");
  c.run_constrained = has("constrained");
  c.run_shaping = has("shaping");
  r.GetInRange("s_weight", 1e-300, 1e300, &c.norm_optimal.s_weight);
  r.GetInRange("r_weight", 0.0, 1e300, &c.norm_optimal.r_weight);
  r.GetInRange("error_filter", 0.0, 1e6, &c.norm_optimal.error_filter_hz);
  r.GetInRange("trust_factor", 1.0, 1e6, &c.constrained_trust_factor);
  std::string backend = "riccati";
  r.GetChoice("backend", {"riccati", "cholmod"}, &backend);
  c.norm_optimal.solver.backend = backend == "cholmod" ? design::NormOptimalBackend::kCholmod
                                                       : design::NormOptimalBackend::kRiccati;
  std::string constrained = "both";
  r.GetChoice("constrained_backend", {"both", "ipopt", "ipm"}, &constrained);
  c.constrained_backend = constrained == "ipm" ? design::NormOptimalBackend::kInteriorPoint
                                               : design::NormOptimalBackend::kIpopt;
  c.constrained_cross_check = constrained == "both";
  std::string solver;
  r.Get("solver", &solver);
  w.solver_file = solver;
  r.Get("shaper_height", &c.shaper_height_m);
  r.Get("seed", &c.simulation.sensors.seed);
  r.GetInRange("tracker_noise", 0.0, 1.0, &c.simulation.sensors.tracker_noise_m);
  r.Finish();
  CheckOutDir(out);
  py::gil_scoped_release release;
  const studies::ComparisonResult result = studies::RunCompareWorkflow(w);
  if (!out.empty()) {
    PlotOptions plot;
    plot.quiet = true;
    studies::WriteCompareOutputs(result, w, out, plot);
  }
  return studies::CompareSummaryJson(result, w).dump();
}

// ---------------------------------------------------------------------------
// update, identify

py::dict Update(const std::string& design, const std::string& log, const std::string& state,
                const std::string& out) {
  studies::UpdateSummary s;
  {
    py::gil_scoped_release release;
    s = studies::RunUpdate(studies::UpdateFiles{design, log, state, out});
  }
  py::dict d;
  d["trial"] = s.trial;
  d["channels"] = s.channels;
  d["error_rms"] = s.error_rms;
  d["error_peak_to_peak"] = s.error_peak_to_peak;
  d["correction_max_abs"] = s.correction_max_abs;
  d["correction_change_rms"] = s.correction_change_rms;
  d["report"] = s.BriefReport();
  return d;
}

py::tuple Identify(const std::string& text, const std::string& file, const std::string& out) {
  const ConfigNode root = text.empty() ? ConfigNode::LoadFile(file) : ConfigNode::Parse(text, file);
  const studies::IdentifyConfig config = studies::ReadIdentifyConfig(root);
  bool ok = false;
  std::string report;
  {
    py::gil_scoped_release release;
    const studies::IdentifyResult result = studies::RunIdentify(config, out);
    ok = !result.Failed();
    report = result.BriefReport();
  }
  return py::make_tuple(ok, report);
}

// The options of the robot commands with the C++ defaults (what a function
// uses for a keyword not given), for sweeps to check names and types.
py::dict DefaultOptions(const std::string& command) {
  py::dict d;
  d["params"] = DefaultParameterFile();
  if (command == "simulate") {
    const studies::SimulateStudyOptions s;
    d["height"] = s.height_m;
    d["payload"] = s.payload ? "on" : "off";
    d["task"] = studies::TaskName(s.task);
    d["seed"] = s.sensors.seed;
    d["tracker_noise"] = s.sensors.tracker_noise_m;
    d["link_counts"] = s.sensors.link_encoder_counts_per_rev;
    d["link_resolution"] = s.sensors.link_scale_resolution_m;
    d["excite"] = s.excite_joint;
    d["corrections"] = "";
    d["signal"] = studies::SignalName(s.excitation.signal);
    d["amplitude"] = s.excitation.amplitude;
    d["f_min"] = s.excitation.f_min_hz;
    d["f_max"] = s.excitation.f_max_hz;
    d["duration"] = s.excitation.duration_s;
    d["ramp"] = s.excitation.ramp_s;
    d["components"] = s.excitation.multisine_components;
    d["extension"] = s.excitation.extension_m;
  } else if (command == "reproduce-paper") {
    const studies::ReproducePaperOptions o;
    d["iterations"] = o.study.iterations;
    d["heights"] = o.heights;
    d["seed"] = o.study.simulation.sensors.seed;
    d["tracker_noise"] = o.study.simulation.sensors.tracker_noise_m;
    d["q_cutoff"] = o.study.learning.q_filter.cutoff_hz;
    d["q_order"] = o.study.learning.q_filter.order;
    d["gain"] = o.study.learning.learning_gain;
    d["taper_start"] = o.study.learning.taper_start_s;
    d["taper_end"] = o.study.learning.taper_end_s;
  } else if (command == "compare") {
    const studies::ComparisonOptions c;
    d["heights"] = c.heights;
    d["iterations"] = c.iterations;
    d["methods"] = std::vector<std::string>{"paper", "norm-optimal", "constrained", "shaping"};
    d["s_weight"] = c.norm_optimal.s_weight;
    d["r_weight"] = c.norm_optimal.r_weight;
    d["error_filter"] = c.norm_optimal.error_filter_hz;
    d["trust_factor"] = c.constrained_trust_factor;
    d["backend"] = std::string(design::ToString(c.norm_optimal.solver.backend));
    d["constrained_backend"] = "both";
    d["solver"] = "";
    d["shaper_height"] = c.shaper_height_m;
    d["seed"] = c.simulation.sensors.seed;
    d["tracker_noise"] = c.simulation.sensors.tracker_noise_m;
  } else {
    throw std::invalid_argument("default_options: no options for '" + command +
                                "'; expected simulate, reproduce-paper or compare");
  }
  return d;
}

}  // namespace

void RegisterWorkflows(py::module_& m) {
  m.def("default_options", &DefaultOptions, py::arg("command"),
        "The options of simulate, reproduce-paper or compare with their defaults.");
  m.def(
      "set_install_prefix", [](const std::string& prefix) { InstallPrefix() = prefix; },
      "The prefix whose share/ilc/robots/lcd_robot.yaml is the default parameter file.");
  m.def("default_parameter_file", &DefaultParameterFile,
        "The robot parameter file used when `params` is not given.");
  m.def("lti", &Lti, py::arg("text"), py::arg("file"), py::arg("out"),
        "Runs the LTI sandbox: (summary JSON, completed, report, errors, corrections).");
  m.def("simulate", &Simulate, py::arg("options"), py::arg("out"),
        "One run of the simulated robot: (summary JSON, log).");
  m.def("reproduce_paper", &ReproducePaper, py::arg("options"), py::arg("out"),
        "The paper's serial ILC on the simulated robot: (summary JSON, logs).");
  m.def("compare", &Compare, py::arg("options"), py::arg("out"),
        "The comparison of the learning laws on the simulated robot: summary JSON.");
  m.def("update", &Update, py::arg("design"), py::arg("log"), py::arg("state"), py::arg("out"),
        "One `ilc update` step: writes out/corrections.csv and out/state.json.");
  m.def("identify", &Identify, py::arg("text"), py::arg("file"), py::arg("out"),
        "Runs the identification of a configuration into out: (ok, report).");
  m.def(
      "read_log", [](const std::string& path) { return LogToDict(ReadLog(path)); },
      py::arg("path"), "A CSV or .mat log as {column: array}.");
  m.def(
      "log_units", [](const std::string& path) { return ReadLog(path).units(); }, py::arg("path"),
      "The units of a log's columns, in its column order.");
  m.def(
      "write_log",
      [](const std::string& path, const std::vector<std::string>& names,
         const std::vector<std::string>& units, const Eigen::MatrixXd& data,
         const std::string& time_column) {
        WriteLog(path, Log(names, units, data, time_column));
      },
      py::arg("path"), py::arg("names"), py::arg("units"), py::arg("data"),
      py::arg("time_column") = "t", "Writes a log (CSV) atomically.");
}

}  // namespace ilc::python
