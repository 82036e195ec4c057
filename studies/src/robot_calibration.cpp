#include "ilc/studies/robot_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <nlopt.hpp>
#include <sstream>

#include "ilc/core/enum_names.h"
#include "ilc/core/errors.h"
#include "ilc/io/atomic_file.h"
#include "ilc/io/output_folder.h"
#include "ilc/robot/parameters_io.h"

namespace ilc::studies {
namespace {
namespace fs = std::filesystem;

constexpr EnumNames<CalibrationValue, 5> kValueNames{{
    {CalibrationValue::kTorsionDampingRatio, "torsion_damping_ratio"},
    {CalibrationValue::kCoulombFrictionPercent, "coulomb_friction_percent"},
    {CalibrationValue::kTorsionStiffnessScale, "torsion_stiffness_scale"},
    {CalibrationValue::kMoveTime, "move_s"},
    {CalibrationValue::kNominalModelErrorPercent, "nominal_model_error_percent"},
}};

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Number(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", x);
  return buffer;
}

std::string Fixed(double x, int digits) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, x);
  return buffer;
}

// Twist stiffness at the top of the lift (docs/robot.md, Torsion).
double TopStiffness(const robot::RobotParameters& p, double k) {
  return k * p.torsion.l0 / (p.torsion.l0 + p.geometry.lift_max);
}

double DampingRatio(const robot::RobotParameters& p, double k, double d, double inertia) {
  return d / (2.0 * std::sqrt(TopStiffness(p, k) * inertia));
}

double LoadGear(const robot::DriveParameters& d) { return d.n1 * d.n2; }

bool BandValid(const std::array<double, 2>& band) {
  return std::isfinite(band[0]) && std::isfinite(band[1]) && band[0] < band[1];
}

std::string BandText(const std::array<double, 2>& band) {
  return "[" + Number(band[0]) + ", " + Number(band[1]) + "]";
}

// Squared violation of [lo, hi], relative to `scale`.
double Violation(double x, double lo, double hi, double scale) {
  const double v = x < lo ? lo - x : (x > hi ? x - hi : 0.0);
  return (v / scale) * (v / scale);
}

}  // namespace

std::string CalibrationValueName(CalibrationValue value) {
  return std::string(NameOf(kValueNames, value));
}

bool IsPlantValue(CalibrationValue value) {
  return value == CalibrationValue::kTorsionDampingRatio ||
         value == CalibrationValue::kCoulombFrictionPercent ||
         value == CalibrationValue::kTorsionStiffnessScale;
}

bool RobotCalibrationTargets::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(max_rms_after_iteration_1_mm > 0.0 && std::isfinite(max_rms_after_iteration_1_mm)))
    return fail("targets.rms_after_iteration_1_mm must be finite and > 0");
  if (!(max_rms_last_mm > 0.0 && std::isfinite(max_rms_last_mm)))
    return fail("targets.rms_last_mm must be finite and > 0");
  if (!(min_peak_to_peak_reduction_percent >= 0.0 && min_peak_to_peak_reduction_percent < 100.0))
    return fail("targets.peak_to_peak_reduction_percent must lie in [0, 100)");
  if (!(max_rms_rise_percent >= 0.0 && std::isfinite(max_rms_rise_percent)))
    return fail("targets.rms_rise_percent must be finite and >= 0");
  if (!BandValid(first_rms_mm)) return fail("targets.first_rms_mm must be [low, high], low < high");
  if (!BandValid(first_min_mm)) return fail("targets.first_min_mm must be [low, high], low < high");
  if (!BandValid(first_max_mm)) return fail("targets.first_max_mm must be [low, high], low < high");
  return true;
}

bool RobotCalibrationOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (parameter_file.empty()) return fail("parameter_file: give the robot parameter file");
  if (fit.empty()) return fail("fit: give at least one value to calibrate");
  std::vector<CalibrationValue> seen;
  auto check_range = [&](const CalibrationRange& r, const std::string& section) {
    const std::string name = section + "." + CalibrationValueName(r.value);
    if (std::find(seen.begin(), seen.end(), r.value) != seen.end())
      return fail(name + ": given twice (a value is either fitted or only varied)");
    seen.push_back(r.value);
    if (!(std::isfinite(r.min) && std::isfinite(r.max) && r.min < r.max))
      return fail(name + ": the range must be [min, max] with min < max, got [" + Number(r.min) +
                  ", " + Number(r.max) + "]");
    const bool positive = r.value != CalibrationValue::kNominalModelErrorPercent;
    if (positive && !(r.min > 0.0))
      return fail(name + ": the range must lie above 0, got [" + Number(r.min) + ", " +
                  Number(r.max) + "]");
    if (r.value == CalibrationValue::kNominalModelErrorPercent && !(r.min > -100.0 && r.max < 100.0))
      return fail(name + ": the range must lie in (-100, 100) %");
    return true;
  };
  for (const CalibrationRange& r : fit) {
    if (!IsPlantValue(r.value))
      return fail("fit." + CalibrationValueName(r.value) +
                  ": not a value of the parameter file, so it cannot be calibrated into it "
                  "(vary it under sensitivity.values)");
    if (!check_range(r, "fit")) return false;
  }
  for (const CalibrationRange& r : sensitivity) {
    if (!check_range(r, "sensitivity.values")) return false;
  }
  if (!(sensitivity_points == 0 || (sensitivity_points >= 2 && sensitivity_points <= 101)))
    return fail("sensitivity.points must be 0 (no table) or in [2, 101], got " +
                std::to_string(sensitivity_points));
  std::string inner;
  if (!targets.IsValid(&inner)) return fail(inner);
  if (!(paper.rms_after_iteration_1_mm > 0.0 && paper.rms_last_mm > 0.0 &&
        paper.peak_to_peak_reduction_percent > 0.0 && paper.peak_to_peak_reduction_percent < 100.0))
    return fail("paper: RMS values must be > 0 and the reduction in (0, 100) %");
  if (!(max_evaluations >= 2 && max_evaluations <= 10000))
    return fail("optimizer.max_evaluations must lie in [2, 10000], got " +
                std::to_string(max_evaluations));
  if (!(relative_tolerance > 0.0 && relative_tolerance <= 0.5))
    return fail("optimizer.relative_tolerance must lie in (0, 0.5], got " +
                Number(relative_tolerance));
  for (double t : rated_motor_torque_nm) {
    if (!(t > 0.0 && std::isfinite(t)))
      return fail("robot.rated_motor_torque_nm: every torque must be finite and > 0");
  }
  if (!(twist_inertia_kgm2 > 0.0 && std::isfinite(twist_inertia_kgm2)))
    return fail("robot.twist_inertia_kgm2 must be finite and > 0");
  if (study.iterations < 1)
    return fail("study.iterations must be >= 1 (the targets need a learning update)");
  if (!study.IsValid(&inner)) return fail("study: " + inner);
  return true;
}

CalibrationMetrics MeasureCalibrationMetrics(const RobotStudyResult& study) {
  CalibrationMetrics m;
  const auto& it = study.iterations;
  ILC_CHECK_ARGUMENT(!it.empty(), "MeasureCalibrationMetrics: the study has no trials");
  m.first_rms_mm = it.front().summary.tip_x_rms_mm;
  m.first_min_mm = it.front().summary.tip_x_min_mm;
  m.first_max_mm = it.front().summary.tip_x_max_mm;
  m.rms_after_iteration_1_mm = it.size() > 1 ? it[1].summary.tip_x_rms_mm : m.first_rms_mm;
  m.rms_last_mm = it.back().summary.tip_x_rms_mm;
  m.peak_to_peak_reduction_percent = study.peak_to_peak_reduction_percent;
  m.max_rms_rise_percent = study.max_rms_rise_percent;
  m.floor_rms_mm = study.analysis.tip_x_floor_rms_mm;
  m.torsional_mode_hz = it.front().summary.torsional_mode_hz;
  return m;
}

std::vector<CalibrationTargetCheck> CheckCalibrationTargets(
    const CalibrationMetrics& m, const RobotCalibrationTargets& t) {
  std::vector<CalibrationTargetCheck> checks = {
      {"rms_after_iteration_1_mm", m.rms_after_iteration_1_mm, -kInf,
       t.max_rms_after_iteration_1_mm, false},
      {"rms_last_mm", m.rms_last_mm, -kInf, t.max_rms_last_mm, false},
      {"peak_to_peak_reduction_percent", m.peak_to_peak_reduction_percent,
       t.min_peak_to_peak_reduction_percent, kInf, false},
      {"rms_rise_percent", m.max_rms_rise_percent, -kInf, t.max_rms_rise_percent, false},
      {"first_rms_mm", m.first_rms_mm, t.first_rms_mm[0], t.first_rms_mm[1], false},
      {"first_min_mm", m.first_min_mm, t.first_min_mm[0], t.first_min_mm[1], false},
      {"first_max_mm", m.first_max_mm, t.first_max_mm[0], t.first_max_mm[1], false},
  };
  for (CalibrationTargetCheck& c : checks) c.met = c.value >= c.lower && c.value <= c.upper;
  return checks;
}

double CalibrationCost(const CalibrationMetrics& m, const PaperLearningResult& p,
                       const RobotCalibrationTargets& t) {
  auto relative = [](double x, double ref, double scale) {
    const double r = (x - ref) / scale;
    return r * r;
  };
  double cost = relative(m.rms_after_iteration_1_mm, p.rms_after_iteration_1_mm,
                         p.rms_after_iteration_1_mm) +
                relative(m.rms_last_mm, p.rms_last_mm, p.rms_last_mm) +
                relative(m.peak_to_peak_reduction_percent, p.peak_to_peak_reduction_percent,
                         100.0 - p.peak_to_peak_reduction_percent);
  auto band = [&](double x, const std::array<double, 2>& b) {
    return Violation(x, b[0], b[1], b[1] - b[0]);
  };
  double penalty = band(m.first_rms_mm, t.first_rms_mm) + band(m.first_min_mm, t.first_min_mm) +
                   band(m.first_max_mm, t.first_max_mm) +
                   Violation(m.max_rms_rise_percent, -kInf, t.max_rms_rise_percent,
                             std::max(t.max_rms_rise_percent, 1.0));
  cost += 100.0 * penalty;
  return std::isfinite(cost) ? cost : 1e30;
}

double CurrentCalibrationValue(CalibrationValue value, const robot::RobotParameters& p,
                               const RobotStudyOptions& study,
                               const RobotCalibrationOptions& options) {
  switch (value) {
    case CalibrationValue::kTorsionDampingRatio:
      return 0.5 * (DampingRatio(p, p.torsion.k3, p.torsion.d3, options.twist_inertia_kgm2) +
                    DampingRatio(p, p.torsion.k4, p.torsion.d4, options.twist_inertia_kgm2));
    case CalibrationValue::kCoulombFrictionPercent: {
      double sum = 0.0;
      for (std::size_t j = 0; j < p.drives.size(); ++j) {
        sum += 100.0 * p.drives[j].fmc / options.rated_motor_torque_nm[j];
      }
      return sum / static_cast<double>(p.drives.size());
    }
    case CalibrationValue::kTorsionStiffnessScale:
      return 1.0;
    case CalibrationValue::kMoveTime:
      return study.task.move_s;
    case CalibrationValue::kNominalModelErrorPercent:
      return 50.0 * ((1.0 - study.simulation.nominal.inertia_scale) +
                     (study.simulation.nominal.stiffness_scale - 1.0));
  }
  return 0.0;
}

void ApplyCalibrationValues(const std::vector<CalibrationSetting>& settings,
                            const RobotCalibrationOptions& options,
                            const robot::RobotParameters& base,
                            const RobotStudyOptions& base_study, robot::RobotParameters* plant,
                            RobotStudyOptions* study) {
  *plant = base;
  *study = base_study;
  std::vector<CalibrationSetting> ordered = settings;
  std::stable_sort(ordered.begin(), ordered.end(), [](const auto& a, const auto& b) {
    return (a.value == CalibrationValue::kTorsionStiffnessScale) >
           (b.value == CalibrationValue::kTorsionStiffnessScale);
  });
  for (const CalibrationSetting& s : ordered) {
    switch (s.value) {
      case CalibrationValue::kTorsionStiffnessScale:
        plant->torsion.k3 = base.torsion.k3 * s.x;
        plant->torsion.k4 = base.torsion.k4 * s.x;
        break;
      case CalibrationValue::kTorsionDampingRatio: {
        const double inertia = options.twist_inertia_kgm2;
        plant->torsion.d3 = 2.0 * s.x * std::sqrt(TopStiffness(*plant, plant->torsion.k3) * inertia);
        plant->torsion.d4 = 2.0 * s.x * std::sqrt(TopStiffness(*plant, plant->torsion.k4) * inertia);
        break;
      }
      case CalibrationValue::kCoulombFrictionPercent:
        for (std::size_t j = 0; j < plant->drives.size(); ++j) {
          robot::DriveParameters& d = plant->drives[j];
          d.fmc = s.x / 100.0 * options.rated_motor_torque_nm[j];
          d.flc = d.fmc * LoadGear(d);
        }
        break;
      case CalibrationValue::kMoveTime:
        study->task.move_s = s.x;
        break;
      case CalibrationValue::kNominalModelErrorPercent:
        study->simulation.nominal.inertia_scale = 1.0 - s.x / 100.0;
        study->simulation.nominal.stiffness_scale = 1.0 + s.x / 100.0;
        break;
    }
  }
}

namespace {

// Runs one study with the settings and records it.
class Evaluator {
 public:
  Evaluator(const RobotCalibrationOptions& options, const robot::RobotParameters& base,
            RobotCalibrationResult* result)
      : options_(options), base_(base), result_(result) {
    base_study_ = options.study;
    base_study_.on_trial = nullptr;
    base_study_.on_run = nullptr;
  }

  CalibrationEvaluation Run(const std::vector<CalibrationSetting>& settings,
                            const std::string& phase, RobotStudyResult* study_out = nullptr,
                            robot::RobotParameters* plant_out = nullptr,
                            const CalibrationSetting* varied = nullptr) {
    const auto start = std::chrono::steady_clock::now();
    robot::RobotParameters plant;
    RobotStudyOptions study;
    ApplyCalibrationValues(settings, options_, base_, base_study_, &plant, &study);
    RobotStudyResult r = RunRobotStudy(plant, study);
    CalibrationEvaluation e;
    e.index = static_cast<int>(result_->evaluations.size());
    e.phase = phase;
    for (const CalibrationSetting& s : settings) e.values.push_back(s.x);
    if (varied) {
      e.varied = CalibrationValueName(varied->value);
      e.varied_value = varied->x;
    }
    e.metrics = MeasureCalibrationMetrics(r);
    e.cost = CalibrationCost(e.metrics, options_.paper, options_.targets);
    e.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (study_out) *study_out = std::move(r);
    if (plant_out) *plant_out = plant;
    result_->evaluations.push_back(e);
    if (options_.on_evaluation) options_.on_evaluation(e);
    return e;
  }

  const RobotStudyOptions& base_study() const { return base_study_; }

 private:
  const RobotCalibrationOptions& options_;
  const robot::RobotParameters& base_;
  RobotStudyOptions base_study_;
  RobotCalibrationResult* result_;
};

std::string StopReason(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "maximum evaluations reached";
    case nlopt::MAXTIME_REACHED:
      return "maximum time reached";
    default:
      return "stopped (" + std::to_string(static_cast<int>(r)) + ")";
  }
}

std::string RangeText(const CalibrationRange& r) {
  return "[" + Number(r.min) + ", " + Number(r.max) + "]";
}

}  // namespace

RobotCalibrationResult RunRobotCalibration(const RobotCalibrationOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), why);
  const auto start = std::chrono::steady_clock::now();
  RobotCalibrationResult result;
  result.original_plant = robot::LoadRobotParameters(options.parameter_file);
  const robot::RobotParameters& base = result.original_plant;
  Evaluator evaluator(options, base, &result);

  // The input file's values, and ranges that exclude them.
  const std::size_t n = options.fit.size();
  std::vector<double> x0(n);
  for (std::size_t i = 0; i < n; ++i) {
    const CalibrationRange& r = options.fit[i];
    const double v = CurrentCalibrationValue(r.value, base, evaluator.base_study(), options);
    result.start_values.push_back(v);
    if (v < r.min || v > r.max) {
      result.warnings.push_back("fit." + CalibrationValueName(r.value) + ": the range " +
                                RangeText(r) + " excludes the value of " +
                                options.parameter_file.filename().string() + ", " + Number(v) +
                                "; the fit starts at the nearest end");
    }
    x0[i] = std::clamp((v - r.min) / (r.max - r.min), 0.0, 1.0);
  }
  auto settings_of = [&](const std::vector<double>& x) {
    std::vector<CalibrationSetting> s;
    for (std::size_t i = 0; i < n; ++i) {
      const CalibrationRange& r = options.fit[i];
      s.push_back({r.value, r.min + x[i] * (r.max - r.min)});
    }
    return s;
  };
  std::vector<CalibrationSetting> original_settings;
  for (std::size_t i = 0; i < n; ++i) {
    original_settings.push_back({options.fit[i].value, result.start_values[i]});
  }
  const CalibrationEvaluation original =
      evaluator.Run(original_settings, "start", &result.original_study);
  result.original = original.metrics;
  result.original_cost = original.cost;
  result.original_targets = CheckCalibrationTargets(original.metrics, options.targets);

  // The fit (NLopt BOBYQA on the values scaled to [0, 1]; COBYLA for one
  // value, where BOBYQA's quadratic model has too few points).
  nlopt::opt opt(n >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_COBYLA, static_cast<unsigned>(n));
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_maxeval(options.max_evaluations);
  opt.set_xtol_rel(options.relative_tolerance);
  opt.set_initial_step(std::vector<double>(n, 0.2));
  std::exception_ptr failure;
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<double> best_x = x0;
  struct Context {
    std::function<double(const std::vector<double>&)> f;
  } context;
  context.f = [&](const std::vector<double>& x) {
    try {
      std::vector<double> clamped = x;
      for (double& v : clamped) v = std::clamp(v, 0.0, 1.0);
      const CalibrationEvaluation e = evaluator.Run(settings_of(clamped), "fit");
      ++result.fit_evaluations;
      if (e.cost < best_cost) {
        best_cost = e.cost;
        best_x = clamped;
      }
      return e.cost;
    } catch (...) {
      failure = std::current_exception();
      opt.force_stop();
      return 1e30;
    }
  };
  opt.set_min_objective(
      [](const std::vector<double>& x, std::vector<double>& /*grad*/, void* data) {
        return static_cast<Context*>(data)->f(x);
      },
      &context);
  std::vector<double> x = x0;
  double f = 0.0;
  try {
    result.stop_reason = StopReason(opt.optimize(x, f));
  } catch (const nlopt::forced_stop&) {
    result.stop_reason = "stopped by an error";
  } catch (const std::runtime_error& e) {
    if (!failure) result.stop_reason = std::string("NLopt failed: ") + e.what();
  }
  if (failure) std::rethrow_exception(failure);

  // The calibrated plant: the best point any evaluation saw.
  const std::vector<CalibrationSetting> best = settings_of(best_x);
  for (const CalibrationSetting& s : best) result.calibrated_values.push_back(s.x);
  const CalibrationEvaluation calibrated =
      evaluator.Run(best, "calibrated", &result.calibrated_study, &result.calibrated_plant);
  result.calibrated = calibrated.metrics;
  result.calibrated_cost = calibrated.cost;
  result.calibrated_targets = CheckCalibrationTargets(calibrated.metrics, options.targets);
  result.all_targets_met = std::all_of(result.calibrated_targets.begin(),
                                       result.calibrated_targets.end(),
                                       [](const CalibrationTargetCheck& c) { return c.met; });
  for (std::size_t i = 0; i < n; ++i) {
    const CalibrationRange& r = options.fit[i];
    const double tol = 1e-3;
    if (best_x[i] <= tol || best_x[i] >= 1.0 - tol) {
      result.warnings.push_back(
          "fit." + CalibrationValueName(r.value) + ": ended at the " +
          (best_x[i] <= tol ? "lower" : "upper") + " edge of its range " + RangeText(r) + " (" +
          Number(result.calibrated_values[i]) +
          "): the fit would go further; the value is a bound, not an estimate");
    }
  }
  for (const CalibrationTargetCheck& c : result.calibrated_targets) {
    if (c.met) continue;
    std::string bound = std::isfinite(c.lower) && std::isfinite(c.upper)
                            ? "in [" + Number(c.lower) + ", " + Number(c.upper) + "]"
                        : std::isfinite(c.upper) ? "<= " + Number(c.upper)
                                                 : ">= " + Number(c.lower);
    result.warnings.push_back("target " + c.name + " " + bound +
                              " not reached within the ranges: " + Number(c.value) +
                              " at the calibrated values");
  }

  // One value at a time around the calibrated plant.
  if (options.sensitivity_points > 0) {
    std::vector<CalibrationRange> varied = options.fit;
    varied.insert(varied.end(), options.sensitivity.begin(), options.sensitivity.end());
    for (const CalibrationRange& r : varied) {
      for (int k = 0; k < options.sensitivity_points; ++k) {
        const double at = r.min + (r.max - r.min) * k / (options.sensitivity_points - 1);
        std::vector<CalibrationSetting> s;
        for (const CalibrationSetting& b : best) {
          if (b.value != r.value) s.push_back(b);
        }
        s.push_back({r.value, at});
        const CalibrationEvaluation e =
            evaluator.Run(s, "sensitivity", nullptr, nullptr, &s.back());
        result.sensitivity.push_back({r.value, at, e.metrics});
      }
    }
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

// ---------------------------------------------------------------------------
// Config

namespace {

CalibrationRange ParseRange(const ConfigNode& node, const std::string& name) {
  CalibrationRange r;
  r.value = *FromName(kValueNames, name);
  const ConfigNode& range = node[name];
  const std::vector<double> v = range.As<std::vector<double>>();
  if (v.size() != 2) throw range.Error("expected [min, max], got " + std::to_string(v.size()) + " numbers");
  r.min = v[0];
  r.max = v[1];
  return r;
}

std::vector<CalibrationRange> ParseRanges(const ConfigNode& node) {
  node.RequireOnlyKeys(AllNames(kValueNames));
  std::vector<CalibrationRange> ranges;
  for (const std::string& key : node.Keys()) ranges.push_back(ParseRange(node, key));
  return ranges;
}

std::array<double, 2> ParseBand(const ConfigNode& node, const std::string& key,
                                const std::array<double, 2>& fallback) {
  if (!node.Has(key)) return fallback;
  const std::vector<double> v = node[key].As<std::vector<double>>();
  if (v.size() != 2) throw node[key].Error("expected [low, high]");
  return {v[0], v[1]};
}

}  // namespace

RobotCalibrationOptions ParseRobotCalibrationConfig(const ConfigNode& root) {
  RobotCalibrationOptions o;
  root.RequireOnlyKeys({"fit", "sensitivity", "targets", "paper", "study", "optimizer", "robot"});
  o.fit = ParseRanges(root["fit"]);
  if (o.fit.empty()) throw root["fit"].Error("give at least one value to calibrate");
  for (const CalibrationRange& r : o.fit) {
    if (!IsPlantValue(r.value)) {
      throw root["fit"][CalibrationValueName(r.value)].Error(
          "not a value of the parameter file, so it cannot be calibrated into it; vary it under "
          "sensitivity.values (calibrated: torsion_damping_ratio, coulomb_friction_percent, "
          "torsion_stiffness_scale)");
    }
  }
  if (root.Has("sensitivity")) {
    const ConfigNode s = root["sensitivity"];
    s.RequireOnlyKeys({"points", "values"});
    o.sensitivity_points = s.Get<int>("points", o.sensitivity_points);
    if (s.Has("values")) o.sensitivity = ParseRanges(s["values"]);
    for (const CalibrationRange& r : o.sensitivity) {
      for (const CalibrationRange& f : o.fit) {
        if (f.value == r.value) {
          throw s["values"][CalibrationValueName(r.value)].Error(
              "already fitted; the fitted values are varied over their fit ranges");
        }
      }
    }
  }
  if (root.Has("targets")) {
    const ConfigNode t = root["targets"];
    t.RequireOnlyKeys({"rms_after_iteration_1_mm", "rms_last_mm",
                       "peak_to_peak_reduction_percent", "rms_rise_percent", "first_rms_mm",
                       "first_min_mm", "first_max_mm"});
    RobotCalibrationTargets& g = o.targets;
    g.max_rms_after_iteration_1_mm =
        t.Get<double>("rms_after_iteration_1_mm", g.max_rms_after_iteration_1_mm);
    g.max_rms_last_mm = t.Get<double>("rms_last_mm", g.max_rms_last_mm);
    g.min_peak_to_peak_reduction_percent =
        t.Get<double>("peak_to_peak_reduction_percent", g.min_peak_to_peak_reduction_percent);
    g.max_rms_rise_percent = t.Get<double>("rms_rise_percent", g.max_rms_rise_percent);
    g.first_rms_mm = ParseBand(t, "first_rms_mm", g.first_rms_mm);
    g.first_min_mm = ParseBand(t, "first_min_mm", g.first_min_mm);
    g.first_max_mm = ParseBand(t, "first_max_mm", g.first_max_mm);
  }
  if (root.Has("paper")) {
    const ConfigNode p = root["paper"];
    p.RequireOnlyKeys({"rms_after_iteration_1_mm", "rms_last_mm", "peak_to_peak_reduction_percent"});
    o.paper.rms_after_iteration_1_mm =
        p.Get<double>("rms_after_iteration_1_mm", o.paper.rms_after_iteration_1_mm);
    o.paper.rms_last_mm = p.Get<double>("rms_last_mm", o.paper.rms_last_mm);
    o.paper.peak_to_peak_reduction_percent =
        p.Get<double>("peak_to_peak_reduction_percent", o.paper.peak_to_peak_reduction_percent);
  }
  if (root.Has("study")) {
    const ConfigNode s = root["study"];
    s.RequireOnlyKeys({"iterations", "height_m", "seed", "tracker_noise_m"});
    if (s.Has("iterations")) o.study.iterations = s["iterations"].AsInRange(1, 1000);
    if (s.Has("height_m")) o.study.task.height_m = s["height_m"].As<double>();
    if (s.Has("seed")) o.study.simulation.sensors.seed = static_cast<std::uint64_t>(s["seed"].AsInRange(0, 2147483647));
    if (s.Has("tracker_noise_m")) o.study.simulation.sensors.tracker_noise_m = s["tracker_noise_m"].AsInRange(0.0, 1.0);
  }
  if (root.Has("optimizer")) {
    const ConfigNode p = root["optimizer"];
    p.RequireOnlyKeys({"max_evaluations", "relative_tolerance"});
    if (p.Has("max_evaluations")) o.max_evaluations = p["max_evaluations"].AsInRange(2, 10000);
    if (p.Has("relative_tolerance"))
      o.relative_tolerance = p["relative_tolerance"].AsInRange(1e-12, 0.5);
  }
  if (root.Has("robot")) {
    const ConfigNode r = root["robot"];
    r.RequireOnlyKeys({"rated_motor_torque_nm", "twist_inertia_kgm2"});
    if (r.Has("rated_motor_torque_nm")) {
      const std::vector<double> t = r["rated_motor_torque_nm"].As<std::vector<double>>();
      if (t.size() != 6) throw r["rated_motor_torque_nm"].Error("expected 6 torques, Joints 1..6");
      std::copy(t.begin(), t.end(), o.rated_motor_torque_nm.begin());
    }
    if (r.Has("twist_inertia_kgm2")) o.twist_inertia_kgm2 = r["twist_inertia_kgm2"].AsPositive<double>();
  }
  o.parameter_file = "(set by the caller)";
  std::string why;
  if (!o.IsValid(&why)) throw root.Error(why);
  o.parameter_file.clear();
  return o;
}

// ---------------------------------------------------------------------------
// Outputs

namespace {

nlohmann::json RangesJson(const std::vector<CalibrationRange>& ranges) {
  nlohmann::json j = nlohmann::json::object();
  for (const CalibrationRange& r : ranges) j[CalibrationValueName(r.value)] = {r.min, r.max};
  return j;
}

nlohmann::json MetricsJson(const CalibrationMetrics& m) {
  return {{"first_rms_mm", m.first_rms_mm},
          {"first_min_mm", m.first_min_mm},
          {"first_max_mm", m.first_max_mm},
          {"rms_after_iteration_1_mm", m.rms_after_iteration_1_mm},
          {"rms_last_mm", m.rms_last_mm},
          {"peak_to_peak_reduction_percent", m.peak_to_peak_reduction_percent},
          {"rms_rise_percent", m.max_rms_rise_percent},
          {"floor_rms_mm", m.floor_rms_mm},
          {"torsional_mode_hz", m.torsional_mode_hz}};
}

nlohmann::json TargetsJson(const std::vector<CalibrationTargetCheck>& checks) {
  nlohmann::json j = nlohmann::json::object();
  for (const CalibrationTargetCheck& c : checks) {
    nlohmann::json t = {{"value", c.value}, {"met", c.met}};
    if (std::isfinite(c.lower)) t["lower"] = c.lower;
    if (std::isfinite(c.upper)) t["upper"] = c.upper;
    j[c.name] = t;
  }
  return j;
}

const char* kMetricColumns =
    "first_rms_mm,first_min_mm,first_max_mm,rms_after_iteration_1_mm,rms_last_mm,"
    "peak_to_peak_reduction_percent,rms_rise_percent,floor_rms_mm,torsional_mode_hz";

std::string MetricsCsv(const CalibrationMetrics& m) {
  std::ostringstream s;
  s.precision(10);
  s << m.first_rms_mm << ',' << m.first_min_mm << ',' << m.first_max_mm << ','
    << m.rms_after_iteration_1_mm << ',' << m.rms_last_mm << ','
    << m.peak_to_peak_reduction_percent << ',' << m.max_rms_rise_percent << ','
    << m.floor_rms_mm << ',' << m.torsional_mode_hz;
  return s.str();
}

std::string EvaluationsCsv(const RobotCalibrationResult& r, const RobotCalibrationOptions& o) {
  std::ostringstream s;
  s.precision(10);
  s << "index,phase";
  for (const CalibrationRange& f : o.fit) s << ',' << CalibrationValueName(f.value);
  s << ",varied,varied_value," << kMetricColumns << ",cost,wall_time_s\n";
  for (const CalibrationEvaluation& e : r.evaluations) {
    s << e.index << ',' << e.phase;
    // The sensitivity phase lists the fitted values with the varied one last.
    for (std::size_t i = 0; i < o.fit.size(); ++i) {
      double v = i < e.values.size() ? e.values[i] : 0.0;
      if (e.phase == "sensitivity") {
        v = r.calibrated_values[i];
        if (e.varied == CalibrationValueName(o.fit[i].value)) v = e.varied_value;
      }
      s << ',' << v;
    }
    s << ',' << e.varied << ',';
    if (!e.varied.empty()) s << e.varied_value;
    s << ',' << MetricsCsv(e.metrics) << ',' << e.cost << ',' << e.wall_time_s << '\n';
  }
  return s.str();
}

std::string SensitivityCsv(const RobotCalibrationResult& r) {
  std::ostringstream s;
  s.precision(10);
  s << "value,at," << kMetricColumns << "\n";
  for (const CalibrationSensitivityRow& row : r.sensitivity) {
    s << CalibrationValueName(row.value) << ',' << row.at << ',' << MetricsCsv(row.metrics)
      << '\n';
  }
  return s.str();
}

Eigen::VectorXd RmsPerIteration(const RobotStudyResult& study, Eigen::VectorXd* iteration) {
  const auto n = static_cast<Eigen::Index>(study.iterations.size());
  Eigen::VectorXd rms(n);
  iteration->resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    (*iteration)(k) = study.iterations[static_cast<std::size_t>(k)].iteration;
    rms(k) = study.iterations[static_cast<std::size_t>(k)].summary.tip_x_rms_mm;
  }
  return rms;
}

Figure FitFigure(const RobotCalibrationResult& r, const RobotCalibrationOptions& o) {
  Figure f;
  f.title = "Calibration to the paper's serial ILC result (figs. 8-9) at " +
            Number(o.study.task.height_m) + " m";
  f.width_px = 1200;
  f.height_px = 900;
  f.columns = 1;
  PlotPanel& p = f.AddPanel("tip X RMS per iteration", PlotAxis::Make("iteration"),
                            PlotAxis::Make("RMS X error of the tip", "mm", true));
  Eigen::VectorXd it;
  const Eigen::VectorXd original = RmsPerIteration(r.original_study, &it);
  p.AddLine("original plant", it, original).style = SeriesStyle::kLinesPoints;
  const Eigen::VectorXd calibrated = RmsPerIteration(r.calibrated_study, &it);
  p.AddLine("calibrated plant", it, calibrated).style = SeriesStyle::kLinesPoints;
  const double last = static_cast<double>(o.study.iterations);
  p.AddScatter("paper", Eigen::Vector3d(0.0, 1.0, last),
               Eigen::Vector3d(2.0, o.paper.rms_after_iteration_1_mm, o.paper.rms_last_mm))
      .point_size = 2.0;
  PlotPanel& e = f.AddPanel("tip X error, trial 0 and the last trial",
                            PlotAxis::Make("time", "s"), PlotAxis::Make("tip X error", "mm"));
  auto add = [&](const char* label, const robot::SimulationResult& run) {
    e.AddLine(label, run.time, run.tip_x_error_true * 1e3);
  };
  add("original, trial 0", r.original_study.first);
  add("original, last", r.original_study.last);
  add("calibrated, trial 0", r.calibrated_study.first);
  add("calibrated, last", r.calibrated_study.last);
  const Eigen::Index n = r.calibrated_study.first.time.size();
  if (n >= 2) {
    const Eigen::Vector2d t(r.calibrated_study.first.time(0), r.calibrated_study.first.time(n - 1));
    e.AddLine("paper's last trial [-0.5, +0.8] mm", t, Eigen::Vector2d(0.8, 0.8)).color = "#555555";
    e.AddLine("", t, Eigen::Vector2d(-0.5, -0.5)).color = "#555555";
  }
  e.legend = "bottom right";
  return f;
}

Figure SensitivityFigure(const RobotCalibrationResult& r) {
  Figure f;
  f.title = "The paper's scheme, one value at a time around the calibrated plant";
  std::vector<CalibrationValue> values;
  for (const CalibrationSensitivityRow& row : r.sensitivity) {
    if (std::find(values.begin(), values.end(), row.value) == values.end())
      values.push_back(row.value);
  }
  f.columns = 2;
  f.width_px = 1200;
  f.height_px = 360 * static_cast<int>((values.size() + 1) / 2);
  for (CalibrationValue v : values) {
    std::vector<double> at, last, first_iteration;
    for (const CalibrationSensitivityRow& row : r.sensitivity) {
      if (row.value != v) continue;
      at.push_back(row.at);
      last.push_back(row.metrics.rms_last_mm);
      first_iteration.push_back(row.metrics.rms_after_iteration_1_mm);
    }
    const auto m = static_cast<Eigen::Index>(at.size());
    PlotPanel& p = f.AddPanel(CalibrationValueName(v), PlotAxis::Make(CalibrationValueName(v)),
                              PlotAxis::Make("tip X RMS", "mm"));
    p.AddLine("after iteration 1", Eigen::Map<Eigen::VectorXd>(at.data(), m),
              Eigen::Map<Eigen::VectorXd>(first_iteration.data(), m))
        .style = SeriesStyle::kLinesPoints;
    p.AddLine("last iteration", Eigen::Map<Eigen::VectorXd>(at.data(), m),
              Eigen::Map<Eigen::VectorXd>(last.data(), m))
        .style = SeriesStyle::kLinesPoints;
  }
  return f;
}

// The scalar token that starts at (line, column) of `lines` (1-based),
// replaced by `value`; a comment after it keeps its column where the line
// has room (at least one space before it).
void ReplaceScalar(std::vector<std::string>* lines, std::size_t line, std::size_t column,
                   const std::string& value) {
  std::string& text = (*lines)[line - 1];
  const std::size_t begin = column - 1;
  std::size_t end = begin;
  while (end < text.size() && text[end] != ',' && text[end] != '}' && text[end] != ']' &&
         text[end] != ' ' && text[end] != '#' && text[end] != '\t') {
    ++end;
  }
  std::size_t spaces_end = end;
  while (spaces_end < text.size() && text[spaces_end] == ' ') ++spaces_end;
  const bool comment_follows = spaces_end < text.size() && text[spaces_end] == '#' && spaces_end > end;
  if (comment_follows) {
    const std::size_t room = spaces_end - begin;
    const std::size_t pad = room > value.size() ? room - value.size() : 1;
    text.replace(begin, spaces_end - begin, value + std::string(pad, ' '));
  } else {
    text.replace(begin, end - begin, value);
  }
}

// %.6g without the exponent's plus sign and leading zeros (4.347e6).
std::string YamlNumber(double x) {
  std::string s = Number(x);
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string mantissa = s.substr(0, e), exponent = s.substr(e + 1);
  std::string sign;
  if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-')) {
    if (exponent[0] == '-') sign = "-";
    exponent = exponent.substr(1);
  }
  while (exponent.size() > 1 && exponent[0] == '0') exponent = exponent.substr(1);
  return mantissa + "e" + sign + exponent;
}

}  // namespace

std::string CalibratedParameterFileText(const std::string& source_text,
                                        const ConfigNode& root, const std::string& source_name,
                                        const robot::RobotParameters& original,
                                        const robot::RobotParameters& calibrated,
                                        const RobotCalibrationOptions& options,
                                        const RobotCalibrationResult& result) {
  struct Edit {
    std::size_t line, column;
    std::string value;
  };
  std::vector<Edit> edits;
  auto edit = [&](const ConfigNode& node, double before, double after) {
    if (before == after) return;
    edits.push_back({node.line(), node.column(), YamlNumber(after)});
  };
  const ConfigNode torsion = root["torsion"];
  edit(torsion["k3_nm_per_rad"], original.torsion.k3, calibrated.torsion.k3);
  edit(torsion["k4_nm_per_rad"], original.torsion.k4, calibrated.torsion.k4);
  edit(torsion["d3_nms_per_rad"], original.torsion.d3, calibrated.torsion.d3);
  edit(torsion["d4_nms_per_rad"], original.torsion.d4, calibrated.torsion.d4);
  for (std::size_t j = 0; j < original.drives.size(); ++j) {
    const ConfigNode drive = root["drives"]["joint" + std::to_string(j + 1)];
    edit(drive["fmc_nm"], original.drives[j].fmc, calibrated.drives[j].fmc);
    edit(drive["flc"], original.drives[j].flc, calibrated.drives[j].flc);
  }
  std::vector<std::string> lines;
  {
    std::istringstream in(source_text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  std::sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) {
    return a.line != b.line ? a.line > b.line : a.column > b.column;
  });
  for (const Edit& e : edits) ReplaceScalar(&lines, e.line, e.column, e.value);

  std::ostringstream out;
  out << "# CALIBRATED by `ilc calibrate-robot` (docs/calibration.md) from " << source_name
      << ":\n# the paper's serial ILC at " << Number(options.study.task.height_m) << " m, "
      << options.study.iterations
      << " iterations, fitted to the paper's figs. 8-9 with fig. 4 kept in its band.\n";
  for (std::size_t i = 0; i < options.fit.size(); ++i) {
    const CalibrationRange& r = options.fit[i];
    out << "#   " << CalibrationValueName(r.value) << ": " << Number(result.calibrated_values[i])
        << " (range " << RangeText(r) << ", " << source_name << ": "
        << Number(result.start_values[i]) << ")\n";
  }
  out << "# Values changed: torsion (k3, k4, d3, d4) and drives (fmc_nm, flc) as these imply;\n"
         "# every other value is the source file's, with its origin in the comments below.\n"
         "# Targets met: "
      << (result.all_targets_met ? "all" : "not all (see the calibration's summary.json)")
      << ".\n#\n";
  for (const std::string& l : lines) out << l << '\n';
  return out.str();
}

nlohmann::json RobotCalibrationOptionsJson(const RobotCalibrationOptions& o) {
  return {{"parameter_file", fs::absolute(o.parameter_file).lexically_normal().string()},
          {"fit", RangesJson(o.fit)},
          {"sensitivity", {{"points", o.sensitivity_points}, {"values", RangesJson(o.sensitivity)}}},
          {"targets",
           {{"rms_after_iteration_1_mm", o.targets.max_rms_after_iteration_1_mm},
            {"rms_last_mm", o.targets.max_rms_last_mm},
            {"peak_to_peak_reduction_percent", o.targets.min_peak_to_peak_reduction_percent},
            {"rms_rise_percent", o.targets.max_rms_rise_percent},
            {"first_rms_mm", o.targets.first_rms_mm},
            {"first_min_mm", o.targets.first_min_mm},
            {"first_max_mm", o.targets.first_max_mm}}},
          {"paper",
           {{"rms_after_iteration_1_mm", o.paper.rms_after_iteration_1_mm},
            {"rms_last_mm", o.paper.rms_last_mm},
            {"peak_to_peak_reduction_percent", o.paper.peak_to_peak_reduction_percent}}},
          {"study",
           {{"iterations", o.study.iterations},
            {"height_m", o.study.task.height_m},
            {"move_s", o.study.task.move_s},
            {"seed", o.study.simulation.sensors.seed},
            {"tracker_noise_m", o.study.simulation.sensors.tracker_noise_m},
            {"nominal_inertia_scale", o.study.simulation.nominal.inertia_scale},
            {"nominal_stiffness_scale", o.study.simulation.nominal.stiffness_scale}}},
          {"optimizer",
           {{"algorithm", o.fit.size() >= 2 ? "bobyqa" : "cobyla"},
            {"max_evaluations", o.max_evaluations},
            {"relative_tolerance", o.relative_tolerance}}},
          {"robot",
           {{"rated_motor_torque_nm", o.rated_motor_torque_nm},
            {"twist_inertia_kgm2", o.twist_inertia_kgm2}}}};
}

nlohmann::json RobotCalibrationSummaryJson(const RobotCalibrationResult& r,
                                           const RobotCalibrationOptions& o) {
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t i = 0; i < o.fit.size(); ++i) {
    const CalibrationRange& f = o.fit[i];
    values[CalibrationValueName(f.value)] = {{"start", r.start_values[i]},
                                             {"calibrated", r.calibrated_values[i]},
                                             {"range", {f.min, f.max}}};
  }
  nlohmann::json sensitivity = nlohmann::json::array();
  for (const CalibrationSensitivityRow& row : r.sensitivity) {
    nlohmann::json j = MetricsJson(row.metrics);
    j["value"] = CalibrationValueName(row.value);
    j["at"] = row.at;
    sensitivity.push_back(j);
  }
  return {{"options", RobotCalibrationOptionsJson(o)},
          {"values", values},
          {"original", {{"metrics", MetricsJson(r.original)}, {"cost", r.original_cost},
                        {"targets", TargetsJson(r.original_targets)}}},
          {"calibrated", {{"metrics", MetricsJson(r.calibrated)}, {"cost", r.calibrated_cost},
                          {"targets", TargetsJson(r.calibrated_targets)}}},
          {"all_targets_met", r.all_targets_met},
          {"warnings", r.warnings},
          {"fit_evaluations", r.fit_evaluations},
          {"stop_reason", r.stop_reason},
          {"sensitivity", sensitivity},
          {"wall_time_s", r.wall_time_s}};
}

std::string RobotCalibrationReport(const RobotCalibrationResult& r,
                                   const RobotCalibrationOptions& o) {
  std::ostringstream s;
  s << "values (range; start -> calibrated):\n";
  for (std::size_t i = 0; i < o.fit.size(); ++i) {
    s << "  " << CalibrationValueName(o.fit[i].value) << " " << RangeText(o.fit[i]) << ": "
      << Number(r.start_values[i]) << " -> " << Number(r.calibrated_values[i]) << "\n";
  }
  s << "fit: " << r.fit_evaluations << " studies, " << r.stop_reason << ", cost "
    << Number(r.original_cost) << " -> " << Number(r.calibrated_cost) << "\n";
  s << "                                original  calibrated  paper   target\n";
  auto row = [&](const char* name, double a, double b, const std::string& paper,
                 const std::string& target) {
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, "  %-28s %9s %11s  %-7s %s\n", name, Fixed(a, 3).c_str(),
                  Fixed(b, 3).c_str(), paper.c_str(), target.c_str());
    s << buffer;
  };
  const RobotCalibrationTargets& t = o.targets;
  row("trial 0 RMS, mm", r.original.first_rms_mm, r.calibrated.first_rms_mm, "~2",
      BandText(t.first_rms_mm));
  row("trial 0 min, mm", r.original.first_min_mm, r.calibrated.first_min_mm, "-7",
      BandText(t.first_min_mm));
  row("trial 0 max, mm", r.original.first_max_mm, r.calibrated.first_max_mm, "+2",
      BandText(t.first_max_mm));
  row("RMS after iteration 1, mm", r.original.rms_after_iteration_1_mm,
      r.calibrated.rms_after_iteration_1_mm, Number(o.paper.rms_after_iteration_1_mm),
      "<= " + Number(t.max_rms_after_iteration_1_mm));
  row(("RMS at iteration " + std::to_string(o.study.iterations) + ", mm").c_str(),
      r.original.rms_last_mm, r.calibrated.rms_last_mm, Number(o.paper.rms_last_mm),
      "<= " + Number(t.max_rms_last_mm));
  row("peak-to-peak reduction, %", r.original.peak_to_peak_reduction_percent,
      r.calibrated.peak_to_peak_reduction_percent, Number(o.paper.peak_to_peak_reduction_percent),
      ">= " + Number(t.min_peak_to_peak_reduction_percent));
  row("largest RMS rise, %", r.original.max_rms_rise_percent, r.calibrated.max_rms_rise_percent,
      "", "<= " + Number(t.max_rms_rise_percent));
  row("floor RMS (1 - Q) e_0, mm", r.original.floor_rms_mm, r.calibrated.floor_rms_mm, "", "");
  row("torsional mode, Hz", r.original.torsional_mode_hz, r.calibrated.torsional_mode_hz, "",
      "[3, 4] (spec)");
  s << "targets: " << (r.all_targets_met ? "all met" : "NOT all met") << "\n";
  for (const std::string& w : r.warnings) s << "warning: " << w << "\n";
  if (!r.sensitivity.empty()) {
    s << "sensitivity (one value at a time around the calibrated plant):\n"
      << "  value                          at        RMS it. 1  RMS last  p-p red. %  floor\n";
    for (const CalibrationSensitivityRow& row : r.sensitivity) {
      char buffer[160];
      std::snprintf(buffer, sizeof buffer, "  %-28s %9s %10s %9s %11s %6s\n",
                    CalibrationValueName(row.value).c_str(), Number(row.at).c_str(),
                    Fixed(row.metrics.rms_after_iteration_1_mm, 3).c_str(),
                    Fixed(row.metrics.rms_last_mm, 3).c_str(),
                    Fixed(row.metrics.peak_to_peak_reduction_percent, 1).c_str(),
                    Fixed(row.metrics.floor_rms_mm, 3).c_str());
      s << buffer;
    }
  }
  return s.str();
}

void WriteRobotCalibrationOutputs(const RobotCalibrationResult& result,
                                  const RobotCalibrationOptions& options,
                                  const fs::path& out_dir, const PlotOptions& plot_options) {
  OutputFolder out(out_dir, {options.parameter_file}, "--out");
  const std::string source_text = ReadTextFile(options.parameter_file);
  const ConfigNode source_root = ConfigNode::LoadFile(options.parameter_file);
  WriteFileAtomically(out.Path("robot.yaml"),
                      CalibratedParameterFileText(source_text, source_root,
                                                  options.parameter_file.filename().string(),
                                                  result.original_plant, result.calibrated_plant,
                                                  options, result));
  nlohmann::json summary = RobotCalibrationSummaryJson(result, options);
  PlotSummary fit = RenderFigure(FitFigure(result, options), out.Path("fit.png"), plot_options);
  nlohmann::json plots = {{"fit.png", fit.ok() ? "written" : fit.message}};
  WriteFileAtomically(out.Path("evaluations.csv"), EvaluationsCsv(result, options));
  if (!result.sensitivity.empty()) {
    WriteFileAtomically(out.Path("sensitivity.csv"), SensitivityCsv(result));
    PlotSummary s =
        RenderFigure(SensitivityFigure(result), out.Path("sensitivity.png"), plot_options);
    plots["sensitivity.png"] = s.ok() ? "written" : s.message;
  }
  summary["plots"] = plots;
  WriteJson(out.Path("summary.json"), summary);
  out.Commit();
}

}  // namespace ilc::studies
