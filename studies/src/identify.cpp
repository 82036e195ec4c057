#include "ilc/studies/identify.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilc/io/atomic_file.h"
#include "ilc/core/errors.h"
#include "ilc/core/run_errors.h"
#include "ilc/io/log.h"
#include "ilc/io/output_folder.h"
#include "ilc/plot/plot.h"

namespace ilc::studies {

using namespace ::ilc::identification;

using ::ilc::internal::Concat;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Samples of `log` with t in [start, end].
Log Crop(const Log& log, double start, double end) {
  const auto t = log.Time();
  Eigen::Index a = 0, b = log.NumSamples();
  while (a < b && t[a] < start) ++a;
  while (b > a && t[b - 1] > end) --b;
  Log out(log.names(), log.units(), log.data().middleRows(a, b - a), log.time_column());
  out.set_source(log.source());
  return out;
}

int MinSamples(const IdentifyConfig& c) {
  int m = 10;
  if (c.method != IdentifyMethod::kEquationError) m = std::max(m, 2 * c.output_error.shooting_interval);
  if (c.method != IdentifyMethod::kOutputError) m = std::max(m, 2 * c.equation_error.trim_samples + 10);
  return m;
}

json FitJson(const std::vector<ChannelFit>& fit) {
  json a = json::array();
  for (const ChannelFit& c : fit) {
    a.push_back({{"channel", c.channel},
                 {"nrmse", c.nrmse},
                 {"fit_percent", 100.0 * (1.0 - c.nrmse)},
                 {"relative_error_percent", c.relative_error_percent},
                 {"rms_error", c.rms_error}});
  }
  return a;
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json ParametersJson(const EstimatedParameters& r) {
  json p = json::object();
  for (const ParameterEstimate& e : r.parameters) {
    p[e.name] = {{"estimate", e.estimate},
                 {"std", NumberOrNull(e.std)},
                 {"unit", e.unit},
                 {"fixed", e.fixed},
                 {"at_bound", e.at_bound}};
  }
  return p;
}

json MatrixOrNull(const Eigen::MatrixXd& m) {
  if (m.size() == 0 || !m.allFinite()) return nullptr;
  return MatrixToJson(m);
}

void WriteFitCsv(const fs::path& path, const DriveData& d, const Eigen::MatrixXd& predicted,
                 const std::vector<std::string>& names, const std::vector<ColumnSpec>& outputs) {
  Log log = Log::WithUniformTime(d.samples(), d.sample_time);
  for (std::size_t c = 0; c < names.size(); ++c) {
    const Eigen::Index j = static_cast<Eigen::Index>(c);
    log.AddColumn("measured_" + names[c], outputs[c].unit, d.outputs.col(j));
    log.AddColumn("predicted_" + names[c], outputs[c].unit, predicted.col(j));
  }
  WriteLog(path, log);
}

const char* KindName(DriveKind kind) {
  switch (kind) {
    case DriveKind::kRigid:
      return "rigid";
    case DriveKind::kTwoMass:
      return "two_mass";
    case DriveKind::kTwoStage:
      return "two_stage";
    case DriveKind::kTorsion:
      return "torsion";
    case DriveKind::kTwoMassTorsion:
      return "two_mass_torsion";
    case DriveKind::kTwoMassGear:
      return "two_mass_gear";
  }
  return "unknown";
}

std::string SafeStem(const fs::path& p) {
  std::string s = p.stem().string();
  for (char& ch : s) {
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
  }
  return s;
}

}  // namespace

DriveData LoadDriveData(const IdentifyConfig& config, const fs::path& path) {
  LogReadOptions read;
  read.time_column = config.time_column;
  auto want = [&](const std::string& name) {
    if (std::find(read.columns.begin(), read.columns.end(), name) == read.columns.end()) {
      read.columns.push_back(name);
    }
  };
  want(config.input.name);
  for (const ColumnTerm& t : config.input.plus) want(t.name);
  for (const ColumnSpec& o : config.outputs) {
    want(o.name);
    for (const ColumnTerm& t : o.plus) want(t.name);
  }
  Log log = ReadLog(path, read);
  log = Crop(log, config.start_s, config.end_s);
  const std::string file = path.string();
  if (log.NumSamples() < 2) {
    throw InputError({file, 0, ""}, Concat("no samples between start_s ", config.start_s,
                                           " and end_s ", config.end_s, " s"));
  }
  if (config.decimate > 1) {
    try {
      log = DecimateLog(log, config.decimate);
    } catch (const std::invalid_argument& e) {
      throw InputError({file, 0, ""}, Concat("cannot decimate by ", config.decimate, ": ", e.what()));
    }
  }
  DriveData d;
  d.name = path.filename().string();
  d.sample_time = log.SampleTime();
  auto signal = [&log](const ColumnSpec& c) {
    Eigen::VectorXd v = log.Column(c.name) * c.scale;
    for (const ColumnTerm& t : c.plus) v += log.Column(t.name) * t.scale;
    return v;
  };
  d.input = signal(config.input);
  d.outputs.resize(log.NumSamples(), static_cast<Eigen::Index>(config.outputs.size()));
  for (std::size_t c = 0; c < config.outputs.size(); ++c) {
    d.outputs.col(static_cast<Eigen::Index>(c)) = signal(config.outputs[c]);
  }
  const int min_samples = MinSamples(config);
  if (d.samples() < min_samples) {
    throw InputError({file, 0, ""},
                     Concat("too short: ", d.samples(), " samples (after cropping and decimation); "
                            "at least ", min_samples, " are needed (2 x estimator.shooting_interval)"));
  }
  if (d.input.maxCoeff() == d.input.minCoeff()) {
    throw InputError({file, 0, config.input.name},
                     Concat("the input is constant (", d.input[0], " in all ", d.samples(),
                            " samples); the experiment must excite the drive"));
  }
  try {
    ValidateDriveData(d, NumOutputs(config.model.kind), min_samples);
  } catch (const std::invalid_argument& e) {
    throw InputError({file, 0, ""}, e.what());
  }
  return d;
}

IdentifyResult RunIdentify(const IdentifyConfig& config, const fs::path& out_dir,
                           const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  // The folder is replaced whole (after the fit, failed or not); one that
  // holds the configuration or a log is refused before any work.
  std::vector<fs::path> inputs{config.source};
  inputs.insert(inputs.end(), config.estimation_logs.begin(), config.estimation_logs.end());
  inputs.insert(inputs.end(), config.validation_logs.begin(), config.validation_logs.end());
  OutputFolder folder(out_dir, inputs, "--out");
  const fs::path& staging = folder.staging();
  IdentifyResult result;
  std::vector<DriveData> estimation, validation;
  for (const fs::path& p : config.estimation_logs) {
    estimation.push_back(LoadDriveData(config, p));
    say(Concat("read ", p.string(), ": ", estimation.back().samples(), " samples at ",
               1.0 / estimation.back().sample_time, " Hz"));
  }
  for (const fs::path& p : config.validation_logs) validation.push_back(LoadDriveData(config, p));

  ParameterSet start = config.parameters;
  const bool ee_possible =
      config.model.kind != DriveKind::kTwoStage && config.model.kind != DriveKind::kTorsion &&
      config.model.kind != DriveKind::kTwoMassTorsion &&
      config.model.kind != DriveKind::kTwoMassGear && !config.model.controller.enabled &&
      (config.model.kind == DriveKind::kRigid ||
       (start.at(TwoMassDrive::kN).fixed && start.at(TwoMassDrive::kEl).fixed));
  if (config.method == IdentifyMethod::kEquationError ||
      (config.method == IdentifyMethod::kBoth && ee_possible)) {
    say("equation error");
    result.equation_error = EstimateEquationError(config.model, start, estimation, config.equation_error);
    result.ran_equation_error = true;
    say(result.equation_error.BriefReport());
    if (config.method == IdentifyMethod::kBoth &&
        result.equation_error.termination == Termination::kConverged &&
        result.equation_error.result.estimates.allFinite()) {
      for (int i : start.FreeIndices()) {
        ParameterSpec& s = start.at(i);
        const double v = std::clamp(result.equation_error.result.estimates[i], s.lower, s.upper);
        // A physical parameter the equation error put on its bound keeps the
        // configured start (0 would stall a scaled optimisation).
        if (!(v == 0.0 && s.initial != 0.0)) s.initial = v;
      }
    }
  } else if (config.method == IdentifyMethod::kBoth) {
    say("equation error skipped (needs a rigid or two_mass model with N and e_l fixed)");
  }
  result.result = result.equation_error.result;
  if (config.method != IdentifyMethod::kEquationError) {
    say("output error");
    OutputErrorOptions o = config.output_error;
    o.progress = progress;
    result.output_error = EstimateOutputError(config.model, start, estimation, o);
    result.ran_output_error = true;
    result.result = result.output_error.result;
    say(result.output_error.BriefReport());
    for (const DriveData& v : validation) {
      result.validation.push_back(
          ValidateOutputError(config.model, result.result.ToParameterSet(config.parameters), v, o));
    }
  }

  // Did the fit fail? One line, what and where.
  auto first_failure = [&]() -> std::string {
    const char* who = result.ran_output_error ? "output error" : "equation error";
    const Termination t = result.ran_output_error ? result.output_error.termination
                                                  : result.equation_error.termination;
    const std::string& msg =
        result.ran_output_error ? result.output_error.message : result.equation_error.message;
    if (t == Termination::kFailure) {
      if (msg.find("evaluation failed") != std::string::npos) {
        // Ceres could not evaluate the residuals (its message is in solver.log).
        return Concat(who, ": non-finite model residuals at the starting values or along the "
                           "search; check the starting values and bounds under 'parameters'");
      }
      return Concat(who, ": solver failure: ", msg);
    }
    if (!result.result.estimates.allFinite()) return Concat(who, ": non-finite estimates");
    if (result.ran_output_error) {
      for (const ExperimentFit& f : result.output_error.fit) {
        if (!f.predicted.allFinite()) return Concat(who, ": non-finite residuals on log ", f.name);
      }
    }
    if (!result.result.covariance_ok) {
      const std::string why = result.ran_output_error ? result.output_error.ceres.covariance_message
                                                      : std::string();
      return Concat(who, ": covariance is singular or NaN",
                    why.empty() ? std::string() : " (" + why + ")");
    }
    for (const ParameterEstimate& pe : result.result.parameters) {
      if (pe.at_bound) {
        return Concat(who, ": parameter '", pe.name, "' = ", pe.estimate, " ", pe.unit,
                      " is at its bound (config parameters.", pe.name, ")");
      }
    }
    return {};
  };
  result.failure = first_failure();
  if (result.ran_output_error) result.warnings = result.output_error.warnings;

  // parameters.json
  json j;
  j["status"] = result.failure.empty() ? "ok" : "failed";
  j["failed"] = !result.failure.empty();
  if (!result.failure.empty()) j["failure"] = result.failure;
  j["warnings"] = result.warnings;
  j["config"] = config.source.string();
  j["model"] = {{"kind", KindName(config.model.kind)},
                {"load_motion", config.model.load_motion == LoadMotion::kLinear ? "linear" : "rotary"},
                {"friction_velocity_scale", config.model.friction_velocity_scale},
                {"friction_law",
                 config.model.friction_law == FrictionLaw::kAlgebraic ? "algebraic" : "tanh"},
                {"motor_output_on_load_side", config.model.motor_output_on_load_side},
                {"motor_equation_only", config.output_error.motor_equation_only}};
  j["parameters"] = ParametersJson(result.result);
  j["parameter_order"] = json::array();
  for (const auto& p : result.result.parameters) j["parameter_order"].push_back(p.name);
  j["correlation"] = MatrixOrNull(result.result.correlation);
  j["covariance"] = MatrixOrNull(result.result.covariance);
  // The fitted outputs: the motor position alone for motor_equation_only.
  std::vector<std::string> names = OutputNames(config.model.kind);
  if (config.output_error.motor_equation_only) names.resize(1);
  json fit = {{"estimation", json::array()}, {"validation", json::array()}};
  if (result.ran_output_error) {
    for (const ExperimentFit& f : result.output_error.fit) {
      fit["estimation"].push_back({{"log", f.name},
                                   {"prediction", FitJson(f.prediction)},
                                   {"simulation", FitJson(f.simulation)}});
    }
    for (const ExperimentFit& f : result.validation) {
      fit["validation"].push_back({{"log", f.name},
                                   {"prediction", FitJson(f.prediction)},
                                   {"simulation", FitJson(f.simulation)}});
    }
  }
  j["fit"] = fit;
  json solver = json::object();
  if (result.ran_equation_error) {
    const EquationErrorSummary& e = result.equation_error;
    solver["equation_error"] = {{"termination", ToString(e.termination)},
                                {"message", e.message},
                                {"iterations", e.iterations},
                                {"rows", e.rows},
                                {"residual_rms", e.residual_rms},
                                {"time_s", e.solve_time_s},
                                {"parameters", ParametersJson(e.result)}};
  }
  if (result.ran_output_error) {
    const OutputErrorSummary& s = result.output_error;
    solver["output_error"] = {{"termination", ToString(s.termination)},
                              {"message", s.message},
                              {"iterations", s.iterations},
                              {"initial_cost", s.ceres.initial_cost},
                              {"final_cost", s.ceres.final_cost},
                              {"variance_factor", s.variance_factor},
                              {"covariance", s.white_noise_std.size() ? "colored" : "white"},
                              {"covariance_window_samples", s.covariance_bandwidth_used},
                              {"noise_std_used", s.noise_std_used},
                              {"residual_rms", s.residual_rms},
                              {"solve_time_s", s.solve_time_s},
                              {"covariance_time_s", s.covariance_time_s},
                              {"covariance_message", s.ceres.covariance_message},
                              {"ceres_brief_report", s.ceres.brief_report},
                              {"method", config.output_error.continuity == Continuity::kEnforced
                                             ? "output_error"
                                             : "prediction_error"},
                              {"shooting_interval", config.output_error.shooting_interval},
                              {"continuity_met", s.continuity_met},
                              {"max_defect_sigma", s.max_defect}};
    json cont = json::array();
    for (const auto& c : s.continuation) {
      cont.push_back({{"weight", c.weight}, {"max_defect_sigma", c.max_defect},
                      {"iterations", c.iterations}, {"cost", c.cost}});
    }
    solver["output_error"]["continuation"] = cont;
    if (!s.local_minima.empty()) {
      json minima = json::array();
      for (const auto& m : s.local_minima) {
        json par = json::object();
        for (std::size_t i = 0; i < result.result.parameters.size(); ++i) {
          if (result.result.parameters[i].fixed) continue;
          par[result.result.parameters[i].name] = NumberOrNull(m.estimates[static_cast<Eigen::Index>(i)]);
        }
        minima.push_back({{"start", m.start}, {"cost", m.cost},
                          {"termination", ToString(m.termination)},
                          {"iterations", m.iterations}, {"parameters", par}});
      }
      solver["output_error"]["local_minima"] = minima;
    }
    if (s.segment_std.size() == result.result.estimates.size()) {
      json seg = json::object();
      for (std::size_t i = 0; i < result.result.parameters.size(); ++i) {
        if (result.result.parameters[i].fixed) continue;
        std::vector<double> v;
        for (Eigen::Index g = 0; g < s.segment_estimates.rows(); ++g) {
          v.push_back(s.segment_estimates(g, static_cast<Eigen::Index>(i)));
        }
        seg[result.result.parameters[i].name] = {
            {"std", NumberOrNull(s.segment_std[static_cast<Eigen::Index>(i)])}, {"estimates", v}};
      }
      solver["output_error"]["segments"] = {{"count", s.segment_estimates.rows()},
                                            {"parameters", seg}};
    }
    if (s.global.run) {
      solver["global"] = {{"algorithm", s.global.algorithm},
                          {"nlopt_result", s.global.nlopt_result},
                          {"evaluations", s.global.evaluations},
                          {"initial_cost", s.global.initial_cost},
                          {"best_cost", s.global.best_cost},
                          {"parameters", s.global.parameters},
                          {"time_s", s.global_time_s}};
    }
  }
  j["solver"] = solver;

  // A failed estimation's predictions are not usable (often not finite):
  // parameters.json alone records it.
  if (result.ran_output_error && !result.Failed()) {
    Figure figure;
    figure.title = "identification: measured and predicted outputs";
    std::vector<std::pair<const DriveData*, const ExperimentFit*>> shown;
    shown.emplace_back(&estimation.front(), &result.output_error.fit.front());
    if (!validation.empty()) shown.emplace_back(&validation.front(), &result.validation.front());
    const bool no_deflection = config.model.kind == DriveKind::kRigid ||
                               config.model.kind == DriveKind::kTorsion ||
                               config.output_error.motor_equation_only;
    const double f = no_deflection ? 0.0
                     : config.model.motor_output_on_load_side
                         ? 1.0
                         : 1.0 / (config.model.kind == DriveKind::kTwoMass ||
                                          config.model.kind == DriveKind::kTwoMassTorsion ||
                                          config.model.kind == DriveKind::kTwoMassGear
                                      ? result.result.estimates[TwoMassDrive::kN]
                                      : result.result.estimates[TwoStageDrive::kN1] *
                                            result.result.estimates[TwoStageDrive::kN2]);
    int panels_per_log = 0;
    for (const auto& [data, efit] : shown) {
      const Eigen::VectorXd t =
          Eigen::VectorXd::LinSpaced(data->samples(), 0.0, data->sample_time * static_cast<double>(data->samples() - 1));
      const std::string role = data == &estimation.front() ? "estimation" : "validation";
      int count = 0;
      for (std::size_t c = 0; c < names.size(); ++c) {
        const Eigen::Index jc = static_cast<Eigen::Index>(c);
        PlotPanel& p = figure.AddPanel(role + " " + data->name + ": " + names[c], PlotAxis::Make("time", "s"),
                                       PlotAxis::Make(names[c], config.outputs[c].unit));
        p.AddLine("measured", t, data->outputs.col(jc));
        p.AddLine("predicted", t, efit->predicted.col(jc));
        ++count;
      }
      if (f != 0.0) {
        PlotPanel& p = figure.AddPanel(role + " " + data->name + ": deflection", PlotAxis::Make("time", "s"),
                                       PlotAxis::Make("deflection", config.outputs[1].unit));
        p.AddLine("measured", t, data->outputs.col(0) * f - data->outputs.col(1));
        p.AddLine("predicted", t, efit->predicted.col(0) * f - efit->predicted.col(1));
        ++count;
      }
      panels_per_log = count;
    }
    figure.columns = panels_per_log;
    figure.width_px = 450 * panels_per_log;
    figure.height_px = 350 * static_cast<int>(shown.size());
    PlotOptions po;
    po.quiet = true;
    const PlotSummary ps = RenderFigure(figure, staging / "fit.png", po);
    PlotSummary shown_ps = ps;  // reported where the file ends up, not in the staging folder
    shown_ps.output = folder.target() / "fit.png";
    result.plot_message = shown_ps.BriefReport();
    j["plot"] = {{"file", "fit.png"}, {"status", ToString(ps.status)}, {"message", ps.message}};
    for (std::size_t e = 0; e < estimation.size(); ++e) {
      WriteFitCsv(staging / ("fit_" + SafeStem(config.estimation_logs[e]) + ".csv"), estimation[e],
                  result.output_error.fit[e].predicted, names, config.outputs);
    }
    for (std::size_t e = 0; e < validation.size(); ++e) {
      WriteFitCsv(staging / ("fit_" + SafeStem(config.validation_logs[e]) + ".csv"), validation[e],
                  result.validation[e].predicted, names, config.outputs);
    }
  }
  {
    // The solvers' internals go to a file, never to the terminal.
    std::ostringstream log;
    if (result.ran_equation_error) log << result.equation_error.BriefReport() << "\n\n";
    if (result.ran_output_error) log << result.output_error.FullReport() << "\n";
    if (!result.failure.empty()) log << "FAILED: " << result.failure << "\n";
    WriteFileAtomically(staging / "solver.log", log.str());
    j["solver_log"] = "solver.log";
  }
  if (!config.robot_export.empty() && result.failure.empty()) {
    WriteFileAtomically(staging / "robot_drive.yaml",
                        RobotDriveParameters(config.model, config.robot_export,
                                             result.result.estimates, result.result.std));
    j["robot_export"] = "robot_drive.yaml";
  }
  WriteJson(staging / "parameters.json", j);
  folder.Commit();
  return result;
}

bool IdentifyResult::Failed() const { return !failure.empty(); }

std::string IdentifyResult::BriefReport() const {
  return ran_output_error ? output_error.BriefReport() : equation_error.BriefReport();
}

std::string RobotDriveParameters(const DriveModelOptions& model, const std::string& joint,
                                 const Eigen::Ref<const Eigen::VectorXd>& estimates,
                                 const Eigen::Ref<const Eigen::VectorXd>& std) {
  ILC_CHECK_ARGUMENT(model.kind != DriveKind::kRigid && model.kind != DriveKind::kTorsion,
                     "RobotDriveParameters: the ", KindName(model.kind),
                     " model has no drive parameters");
  const int P = NumParameters(model.kind);
  ILC_CHECK_ARGUMENT(estimates.size() == P && std.size() == P, "RobotDriveParameters: expected ",
                     P, " estimates and standard deviations, got ", estimates.size(), " and ",
                     std.size());
  auto section = [&](const Eigen::Ref<const Eigen::VectorXd>& v, bool is_std) {
    json d = json::object();
    auto put = [&](const char* key, double value) { d[key] = NumberOrNull(value); };
    if (model.kind == DriveKind::kTwoStage) {
      using S = TwoStageDrive;
      put("n1", v[S::kN1]);
      put("n2", v[S::kN2]);
      put("jm_kgm2", v[S::kJm]);
      put("ji_kgm2", v[S::kJi]);
      put("kr1_nm_per_rad", v[S::kKr1]);
      put("dr1_nms_per_rad", v[S::kDr1]);
      put("kr2", v[S::kKr2]);
      put("dr2", v[S::kDr2]);
      put("dm_nms_per_rad", v[S::kDm]);
      put("di_nms_per_rad", v[S::kDi]);
      put("dl", v[S::kDl]);
      // The robot plant lumps the intermediate stage into the motor
      // (lib/include/ilc/robot/plant.h), so the intermediate Coulomb
      // friction enters as its motor-side equivalent fic / n1; its standard
      // deviation is combined as if fmc and fic were uncorrelated.
      if (is_std) {
        put("fmc_nm", std::hypot(v[S::kFmc], v[S::kFic] / estimates[S::kN1]));
      } else {
        put("fmc_nm", v[S::kFmc] + v[S::kFic] / v[S::kN1]);
      }
      put("flc", v[S::kFlc]);
    } else {
      using M = TwoMassDrive;
      put("n_eq", v[M::kN]);
      put("j_eq_kgm2", v[M::kJm]);
      put("d_eq_nms_per_rad", v[M::kDm]);
      put("k_req", v[M::kKr]);
      put("d_req", v[M::kDr]);
      put("jl", v[M::kJl]);
      put("dl", v[M::kDl]);
      put("fmc_nm", v[M::kFmc]);
      put("flc", v[M::kFlc]);
    }
    return d;
  };
  const char* group = model.kind == DriveKind::kTwoStage ? "drives" : "equivalent_drives";
  json doc;
  doc[group][joint] = section(estimates, false);
  doc[group][joint + "_std"] = section(std, true);
  std::string header =
      "# Identified drive parameters in the robot parameter file's format\n"
      "# (data/robots/lcd_robot.yaml): SI units as the key names say; for a\n"
      "# prismatic joint n2 / n_eq are in rad/m and kr2, dr2, dl, flc, k_req,\n"
      "# d_req, jl in N/m, N s/m, N s/m, N, N/m, N s/m, kg. The <joint>_std\n"
      "# entries are one standard deviation (0: held fixed).\n";
  return header + ToYamlString(doc);
}

}  // namespace ilc::studies
