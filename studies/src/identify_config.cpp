#include "ilc/studies/identify.h"

// Reading and checking the `ilc identify` configuration
// (ReadIdentifyConfig; schema in docs/identify.md), apart from the
// workflow that runs the estimators on it (identify.cpp).
#include <cmath>

#include "ilc/core/errors.h"

namespace ilc::studies {

using namespace ::ilc::identification;

using ::ilc::internal::Concat;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> ReadPaths(const ConfigNode& node) {
  std::vector<fs::path> out;
  if (node.IsScalar()) {
    out.push_back(node.AsPath());
  } else {
    for (const ConfigNode& e : node.Elements()) out.push_back(e.AsPath());
  }
  return out;
}

ColumnSpec ReadColumn(const ConfigNode& node) {
  ColumnSpec c;
  if (node.IsScalar()) {
    c.name = node.As<std::string>();
    return c;
  }
  node.RequireOnlyKeys({"name", "scale", "unit", "plus"});
  c.name = node.Get<std::string>("name");
  c.scale = node.Get<double>("scale", 1.0);
  if (!std::isfinite(c.scale) || c.scale == 0.0) {
    throw node["scale"].Error(Concat("must be finite and non-zero, got ", c.scale));
  }
  c.unit = node.Get("unit", "");
  if (node.Has("plus")) {
    for (const ConfigNode& t : node["plus"].Elements()) {
      t.RequireOnlyKeys({"name", "scale"});
      ColumnTerm term{t.Get<std::string>("name"), t.Get<double>("scale", 1.0)};
      if (!std::isfinite(term.scale) || term.scale == 0.0) {
        throw t["scale"].Error(Concat("must be finite and non-zero, got ", term.scale));
      }
      c.plus.push_back(std::move(term));
    }
  }
  return c;
}

// Sane magnitudes of a drive model's physical parameters (inertias,
// stiffnesses, damping, friction) in SI: a starting value outside makes the
// model's equations singular (an inertia of 0) or overflow (a stiffness of
// 1e300) before the estimator takes a step.
constexpr double kMinPhysical = 1e-12;
constexpr double kMaxPhysical = 1e12;

// The model's parameters bounded below by 0 (ParameterSpec::lower) are
// physical: those whose default starting value is > 0 (inertias,
// stiffnesses) must be > 0, the others (damping, friction) may be 0.
void CheckPhysicalMagnitude(const ConfigNode& p, const ParameterSpec& s, double default_initial) {
  const bool strictly_positive = default_initial > 0.0;
  const double v = s.initial;
  if (v == 0.0 && !strictly_positive) return;
  if (std::isfinite(v) && v >= kMinPhysical && v <= kMaxPhysical) return;
  const ConfigNode at = p.IsMap() && p.Has("value") ? p["value"] : p;
  const std::string range = Concat("[", kMinPhysical, ", ", kMaxPhysical, "] ", s.unit);
  throw at.Error(Concat(s.name, " (", s.description, ") must ",
                        strictly_positive ? "be in " : "be 0 or in ", range,
                        (strictly_positive && v == 0.0 ? " (0 makes the model singular)" : ""),
                        ", got ", v));
}

void ReadParameters(const ConfigNode& node, ParameterSet* set) {
  for (const std::string& name : node.Keys()) {
    const ConfigNode p = node[name];
    const int i = set->IndexOf(name);
    if (i < 0) {
      std::string known;
      for (const auto& s : set->specs()) known += (known.empty() ? "" : ", ") + s.name;
      throw p.Error("the model has no parameter '" + name + "'; it has: " + known);
    }
    ParameterSpec& s = set->at(i);
    const bool physical = s.lower == 0.0;
    const double default_initial = s.initial;
    if (p.IsScalar()) {
      s.initial = p.As<double>();
    } else {
      p.RequireOnlyKeys({"value", "fixed", "lower", "upper", "scale", "prior"});
      s.initial = p.Get<double>("value", s.initial);
      s.fixed = p.Get<bool>("fixed", s.fixed);
      s.lower = p.Get<double>("lower", s.lower);
      s.upper = p.Get<double>("upper", s.upper);
      s.scale = p.Get<double>("scale", s.scale);
      if (p.Has("prior")) {
        const ConfigNode pr = p["prior"];
        pr.RequireOnlyKeys({"mean", "std"});
        s.prior = GaussianPrior{pr.Get<double>("mean"), pr.Get<double>("std")};
      }
    }
    std::string why;
    if (!s.IsValid(&why)) throw p.Error(why);
    if (physical) CheckPhysicalMagnitude(p, s, default_initial);
  }
}

OutputErrorOptions ReadOutputError(const ConfigNode& e, int outputs) {
  OutputErrorOptions o;
  o.shooting_interval = e.Get<int>("shooting_interval", o.shooting_interval);
  o.continuity_weight = e.Get<double>("continuity_weight", o.continuity_weight);
  o.substeps = e.Get<int>("substeps", o.substeps);
  if (e.Has("input_hold")) {
    o.input_hold = e.GetChoice("input_hold", {"zero_order", "linear"}) == "linear"
                       ? InputHold::kLinear
                       : InputHold::kZeroOrder;
  }
  if (e.Has("output_noise_std")) {
    o.output_noise_std = e.Get<std::vector<double>>("output_noise_std");
    if (static_cast<int>(o.output_noise_std.size()) != outputs) {
      throw e["output_noise_std"].Error(Concat("expected ", outputs, " values (one per output), got ",
                                               o.output_noise_std.size()));
    }
  }
  if (e.Has("loss")) {
    const std::string l = e.GetChoice("loss", {"none", "huber", "cauchy"});
    o.loss = l == "huber" ? RobustLoss::kHuber : l == "cauchy" ? RobustLoss::kCauchy : RobustLoss::kNone;
  }
  o.loss_scale = e.Get<double>("loss_scale", o.loss_scale);
  if (e.Has("covariance")) {
    o.covariance_model = e.GetChoice("covariance", {"white", "colored"}) == "colored"
                             ? CovarianceModel::kColoredNoise
                             : CovarianceModel::kWhiteNoise;
  }
  o.covariance_bandwidth = e.Get<int>("covariance_window", o.covariance_bandwidth);
  if (o.covariance_bandwidth < 0) {
    throw e["covariance_window"].Error(
        Concat("expected a window >= 0 samples (0: chosen from the data), got ",
               o.covariance_bandwidth));
  }
  // An iteration costs about 0.1-0.3 s on a KUKA log: 10,000 are hours.
  if (e.Has("max_iterations")) o.max_iterations = e["max_iterations"].AsInRange(0, 10000);
  o.function_tolerance = e.Get<double>("function_tolerance", o.function_tolerance);
  o.motor_equation_only = e.Get<bool>("motor_equation_only", false);
  o.continuity_tolerance = e.Get<double>("continuity_tolerance", o.continuity_tolerance);
  // The workflow reports the spread over 4 segments unless told otherwise.
  o.segments = e.Has("segments") ? e.GetInRange<int>("segments", 0, 100) : 4;
  if (o.segments == 1) throw e["segments"].Error("expected 0 (off) or >= 2 segments, got 1");
  if (e.Has("starts")) o.starts = e.GetInRange<int>("starts", 0, 100);
  o.start_spread = e.Get<double>("start_spread", o.start_spread);
  if (e.Has("global")) {
    const ConfigNode g = e["global"];
    g.RequireOnlyKeys({"parameters", "algorithm", "max_evaluations", "shooting_interval"});
    o.global.enabled = true;
    o.global.parameters = g.Get<std::vector<std::string>>("parameters", {});
    o.global.algorithm = g.Get("algorithm", o.global.algorithm.c_str());
    o.global.max_evaluations = g.Get<int>("max_evaluations", o.global.max_evaluations);
    o.global.shooting_interval = g.Get<int>("shooting_interval", o.global.shooting_interval);
  }
  std::string why;
  if (!o.IsValid(&why)) throw e.Error(why);
  return o;
}

}  // namespace

IdentifyConfig ReadIdentifyConfig(const ConfigNode& root) {
  root.RequireOnlyKeys({"logs", "columns", "preprocess", "model", "parameters", "estimator",
                        "robot_export"});
  IdentifyConfig c;
  c.source = root.file();
  c.output_error.segments = 4;  // the workflow reports the segment spread by default

  const ConfigNode logs = root["logs"];
  logs.RequireOnlyKeys({"estimation", "validation"});
  c.estimation_logs = ReadPaths(logs["estimation"]);
  if (c.estimation_logs.empty()) throw logs["estimation"].Error("needs at least one log");
  if (logs.Has("validation")) c.validation_logs = ReadPaths(logs["validation"]);

  const ConfigNode model = root["model"];
  model.RequireOnlyKeys({"kind", "load_motion", "friction_velocity_scale", "friction_law",
                         "motor_output_on_load_side", "gear", "controller"});
  const std::string kind = model.GetChoice(
      "kind", {"rigid", "two_mass", "two_stage", "torsion", "two_mass_torsion", "two_mass_gear"});
  c.model.kind = kind == "rigid"            ? DriveKind::kRigid
                 : kind == "two_mass"       ? DriveKind::kTwoMass
                 : kind == "two_stage"      ? DriveKind::kTwoStage
                 : kind == "torsion"        ? DriveKind::kTorsion
                 : kind == "two_mass_gear"  ? DriveKind::kTwoMassGear
                                            : DriveKind::kTwoMassTorsion;
  if (model.Has("gear")) {
    const ConfigNode g = model["gear"];
    if (c.model.kind != DriveKind::kTwoMassGear) throw g.Error("applies to kind: two_mass_gear only");
    g.RequireOnlyKeys({"stiffness", "hysteresis", "band_smoothing", "rate_smoothing"});
    const std::string st = g.GetChoice("stiffness", {"linear", "cubic", "backlash"}, "linear");
    c.model.gear_stiffness = st == "cubic"      ? GearStiffness::kCubic
                             : st == "backlash" ? GearStiffness::kBacklash
                                                : GearStiffness::kLinear;
    c.model.gear_hysteresis = g.GetChoice("hysteresis", {"none", "dahl"}, "none") == "dahl"
                                  ? GearHysteresis::kDahl
                                  : GearHysteresis::kNone;
    if (g.Has("band_smoothing")) c.model.band_smoothing = g.GetPositive<double>("band_smoothing");
    if (g.Has("rate_smoothing")) c.model.rate_smoothing = g.GetPositive<double>("rate_smoothing");
  }
  if (model.Has("controller")) {
    const ConfigNode k = model["controller"];
    k.RequireOnlyKeys({"kind", "kp", "ki", "kd"});
    const std::string ck = k.GetChoice("kind", {"p", "pi", "pid"});
    c.model.controller.enabled = true;
    c.model.controller.kp = k.Get<double>("kp");
    c.model.controller.ki = ck == "p" ? 0.0 : k.Get<double>("ki");
    c.model.controller.kd = ck == "pid" ? k.Get<double>("kd") : 0.0;
    if ((ck == "p" && (k.Has("ki") || k.Has("kd"))) || (ck == "pi" && k.Has("kd"))) {
      throw k.Error(Concat("a ", ck, " controller takes kp", ck == "pi" ? " and ki" : "", " only"));
    }
    if (c.model.kind != DriveKind::kRigid && c.model.kind != DriveKind::kTwoMass) {
      throw k.Error("a closed-loop controller applies to the rigid and two_mass models");
    }
  }
  c.model.load_motion = model.GetChoice("load_motion", {"rotary", "linear"}, "rotary") == "linear"
                            ? LoadMotion::kLinear
                            : LoadMotion::kRotary;
  if (model.Has("friction_velocity_scale")) {
    c.model.friction_velocity_scale = model.GetPositive<double>("friction_velocity_scale");
  }
  c.model.friction_law = model.GetChoice("friction_law", {"tanh", "algebraic"}, "tanh") == "algebraic"
                             ? FrictionLaw::kAlgebraic
                             : FrictionLaw::kTanh;
  c.model.motor_output_on_load_side = model.Get<bool>("motor_output_on_load_side", false);
  std::string why;
  if (!c.model.IsValid(&why)) throw model.Error(why);
  const int outputs = NumOutputs(c.model.kind);

  const ConfigNode columns = root["columns"];
  columns.RequireOnlyKeys({"time", "input", "outputs"});
  c.time_column = columns.Get("time", "t");
  if (c.time_column.empty()) throw columns["time"].Error("expected a column name, got \"\"");
  c.input = ReadColumn(columns["input"]);
  for (const ConfigNode& o : columns["outputs"].Elements()) c.outputs.push_back(ReadColumn(o));
  if (static_cast<int>(c.outputs.size()) != outputs) {
    std::string names;
    for (const std::string& n : OutputNames(c.model.kind)) names += (names.empty() ? "" : ", ") + n;
    throw columns["outputs"].Error(Concat("the ", kind, " model has ", outputs, " outputs (", names,
                                          "), got ", c.outputs.size(), " columns"));
  }

  if (root.Has("preprocess")) {
    const ConfigNode p = root["preprocess"];
    p.RequireOnlyKeys({"start_s", "end_s", "decimate"});
    c.start_s = p.Get<double>("start_s", c.start_s);
    c.end_s = p.Get<double>("end_s", c.end_s);
    c.decimate = p.Has("decimate") ? p.GetInRange<int>("decimate", 1, 1000) : 1;
    if (!(c.start_s < c.end_s)) {
      throw p.Error(Concat("start_s ", c.start_s, " must be < end_s ", c.end_s));
    }
  }

  c.parameters = DefaultParameters(c.model);
  if (root.Has("parameters")) ReadParameters(root["parameters"], &c.parameters);

  if (root.Has("estimator")) {
    const ConfigNode e = root["estimator"];
    e.RequireOnlyKeys({"method", "shooting_interval", "continuity_weight", "substeps",
                       "input_hold", "output_noise_std", "loss", "loss_scale", "covariance",
                       "covariance_window", "max_iterations", "function_tolerance",
                       "motor_equation_only", "global", "equation_error", "continuity_tolerance",
                       "segments", "starts", "start_spread"});
    const std::string method = e.GetChoice(
        "method", {"output_error", "prediction_error", "equation_error", "both"}, "both");
    c.method = method == "output_error" || method == "prediction_error" ? IdentifyMethod::kOutputError
               : method == "equation_error"                            ? IdentifyMethod::kEquationError
                                                                       : IdentifyMethod::kBoth;
    c.output_error = ReadOutputError(e, outputs);
    if (method == "prediction_error") c.output_error.continuity = Continuity::kPenalty;
    if (c.model.controller.enabled && c.method != IdentifyMethod::kOutputError) {
      throw e["method"].Error(
          "a closed-loop log (model.controller) is fitted by output_error or prediction_error");
    }
    if (c.output_error.motor_equation_only) {
      if (c.model.kind != DriveKind::kTwoMass && c.model.kind != DriveKind::kTwoMassGear) {
        throw e["motor_equation_only"].Error("applies to the two_mass and two_mass_gear models only");
      }
      // The equation-error start of method `both` fits the same equation.
      c.equation_error.motor_equation_only = true;
    }
    if (e.Has("equation_error")) {
      const ConfigNode q = e["equation_error"];
      q.RequireOnlyKeys({"lowpass_hz", "lowpass_order", "trim_samples", "motor_equation_only"});
      c.equation_error.motor_equation_only =
          q.Get<bool>("motor_equation_only", c.equation_error.motor_equation_only);
      if (c.equation_error.motor_equation_only && c.model.kind != DriveKind::kTwoMass) {
        throw q["motor_equation_only"].Error("applies to the two_mass model only");
      }
      c.equation_error.lowpass_cutoff_hz = q.Get<double>("lowpass_hz", 0.0);
      c.equation_error.lowpass_order = q.Get<int>("lowpass_order", c.equation_error.lowpass_order);
      c.equation_error.trim_samples = q.Get<int>("trim_samples", c.equation_error.trim_samples);
      if (!c.equation_error.IsValid(&why)) throw q.Error(why);
    }
  }
  if (c.model.kind == DriveKind::kTwoStage && c.method == IdentifyMethod::kEquationError) {
    throw root["estimator"]["method"].Error(
        "equation error is not available for the two_stage model (its intermediate stage is not "
        "measured); use output_error");
  }
  if ((c.model.kind == DriveKind::kTorsion || c.model.kind == DriveKind::kTwoMassTorsion) &&
      c.method == IdentifyMethod::kEquationError) {
    throw root["estimator"]["method"].Error(
        Concat("equation error is not available for the ", kind, " model; use output_error"));
  }
  if (root.Has("robot_export")) {
    const ConfigNode r = root["robot_export"];
    r.RequireOnlyKeys({"joint"});
    c.robot_export = r.GetChoice("joint", {"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"});
    if (c.model.kind == DriveKind::kRigid || c.model.kind == DriveKind::kTorsion) {
      throw r.Error(Concat("the ", kind,
                           " model has no drive parameters to export; use two_mass or two_stage"));
    }
  }
  return c;
}

}  // namespace ilc::studies
