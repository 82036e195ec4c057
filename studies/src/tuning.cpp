#include "ilc/studies/tuning.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlopt.hpp>
#include <sstream>
#include <stdexcept>

#include "ilc/core/errors.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

using ::ilc::internal::Fail;

nlopt::algorithm ToNlopt(TuningAlgorithm algorithm) {
  switch (algorithm) {
    case TuningAlgorithm::kBobyqa:
      return nlopt::LN_BOBYQA;
    case TuningAlgorithm::kCobyla:
      return nlopt::LN_COBYLA;
    case TuningAlgorithm::kNelderMead:
      return nlopt::LN_NELDERMEAD;
    case TuningAlgorithm::kSubplex:
      return nlopt::LN_SBPLX;
  }
  return nlopt::LN_BOBYQA;
}

// Parameter value <-> scaled coordinate in [0, 1].
double ToValue(const TuningParameter& p, double x) {
  x = std::clamp(x, 0.0, 1.0);
  if (p.log_scale) return std::exp(std::log(p.lower) + x * (std::log(p.upper) - std::log(p.lower)));
  return p.lower + x * (p.upper - p.lower);
}
double ToScaled(const TuningParameter& p, double value) {
  if (p.upper == p.lower) return 0.0;
  if (p.log_scale) {
    return (std::log(value) - std::log(p.lower)) / (std::log(p.upper) - std::log(p.lower));
  }
  return (value - p.lower) / (p.upper - p.lower);
}

struct Evaluation {
  const std::vector<TuningParameter>* parameters;
  const std::function<double(const Eigen::VectorXd&)>* objective;
  TuningSummary* summary;
  Eigen::VectorXd values;
  int max_evaluations = 0;
};

double Objective(const std::vector<double>& x, std::vector<double>& /*gradient*/, void* data) {
  auto* e = static_cast<Evaluation*>(data);
  const auto& parameters = *e->parameters;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    e->values(static_cast<Eigen::Index>(i)) = ToValue(parameters[i], x[i]);
  }
  double f = (*e->objective)(e->values);
  if (!std::isfinite(f)) f = 1e300;
  TuningSummary& s = *e->summary;
  s.history.push_back(f);
  ++s.evaluations;
  if (s.evaluations == 1) s.initial_objective = f;
  if (!(f >= s.objective)) {  // also replaces the initial NaN
    s.objective = f;
    s.parameters = e->values;
  }
  return f;
}

}  // namespace

bool TuningOptions::IsValid(std::string* why) const {
  if (max_evaluations < 1) {
    return Fail(why, internal::Concat("max_evaluations = ", max_evaluations, " must be >= 1"));
  }
  if (!(parameter_tolerance > 0.0)) {
    return Fail(why,
                internal::Concat("parameter_tolerance = ", parameter_tolerance, " must be > 0"));
  }
  if (!(objective_tolerance >= 0.0)) {
    return Fail(why,
                internal::Concat("objective_tolerance = ", objective_tolerance, " must be >= 0"));
  }
  if (!(initial_step > 0.0 && initial_step <= 1.0)) {
    return Fail(why, internal::Concat("initial_step = ", initial_step, " must be in (0, 1]"));
  }
  return true;
}

const char* ToString(TuningSummary::Termination termination) {
  switch (termination) {
    case TuningSummary::Termination::kNotRun:
      return "not run";
    case TuningSummary::Termination::kConverged:
      return "converged";
    case TuningSummary::Termination::kMaxEvaluations:
      return "max evaluations";
    case TuningSummary::Termination::kFailed:
      return "failed";
  }
  return "?";
}

std::string TuningSummary::BriefReport() const {
  std::ostringstream os;
  os << "tuning: " << ToString(termination) << " after " << evaluations << " evaluations, J "
     << initial_objective << " -> " << objective;
  for (std::size_t i = 0; i < names.size() && static_cast<Eigen::Index>(i) < parameters.size();
       ++i) {
    os << ", " << names[i] << " = " << parameters(static_cast<Eigen::Index>(i));
  }
  if (!message.empty()) os << " (" << message << ")";
  return os.str();
}

TuningSummary Tune(const std::vector<TuningParameter>& parameters,
                   const std::function<double(const Eigen::VectorXd&)>& objective,
                   const TuningOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "Tune: invalid options: ", why);
  ILC_CHECK_ARGUMENT(!parameters.empty(), "Tune: no parameter to tune");
  ILC_CHECK_ARGUMENT(static_cast<bool>(objective), "Tune: the objective is empty");
  for (const TuningParameter& p : parameters) {
    ILC_CHECK_ARGUMENT(std::isfinite(p.lower) && std::isfinite(p.upper) && p.lower <= p.initial &&
                           p.initial <= p.upper,
                       "Tune: parameter '", p.name,
                       "': expected finite lower <= initial <= upper, "
                       "got ",
                       p.lower, " <= ", p.initial, " <= ", p.upper);
    ILC_CHECK_ARGUMENT(!p.log_scale || p.lower > 0.0, "Tune: parameter '", p.name,
                       "' is on a log scale and needs lower > 0, got ", p.lower);
  }
  const double start = Now();
  const std::size_t n = parameters.size();
  TuningSummary summary;
  for (const auto& p : parameters) summary.names.push_back(p.name);
  Evaluation evaluation{&parameters, &objective, &summary,
                        Eigen::VectorXd(static_cast<Eigen::Index>(n)), options.max_evaluations};

  // BOBYQA needs at least two variables' worth of interpolation points;
  // a single parameter is searched by Subplex instead.
  const nlopt::algorithm algorithm = n == 1 && options.algorithm == TuningAlgorithm::kBobyqa
                                         ? nlopt::LN_SBPLX
                                         : ToNlopt(options.algorithm);
  nlopt::opt opt(algorithm, static_cast<unsigned>(n));  // owns the nlopt_opt (RAII)
  summary.nlopt.algorithm = opt.get_algorithm_name();
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_min_objective(Objective, &evaluation);
  opt.set_maxeval(std::max(options.max_evaluations - 1, 1));
  opt.set_xtol_abs(options.parameter_tolerance);
  if (options.objective_tolerance > 0.0) opt.set_ftol_rel(options.objective_tolerance);
  opt.set_initial_step(options.initial_step);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = ToScaled(parameters[i], parameters[i].initial);
  // The start, evaluated first so that initial_objective is J(initial)
  // (BOBYQA moves its first point away from the bounds).
  std::vector<double> unused;
  Objective(x, unused, &evaluation);
  double f = 0.0;
  try {
    const nlopt::result result = opt.optimize(x, f);
    summary.nlopt.status = static_cast<int>(result);
    summary.termination = result == nlopt::MAXEVAL_REACHED
                              ? TuningSummary::Termination::kMaxEvaluations
                              : TuningSummary::Termination::kConverged;
  } catch (const nlopt::roundoff_limited&) {
    summary.nlopt.status = static_cast<int>(nlopt::ROUNDOFF_LIMITED);
    summary.termination = TuningSummary::Termination::kFailed;
    summary.message = "NLopt stopped by round-off; the best point found is kept";
  } catch (const nlopt::forced_stop&) {
    summary.nlopt.status = static_cast<int>(nlopt::FORCED_STOP);
    summary.termination = TuningSummary::Termination::kFailed;
    summary.message = "NLopt was stopped";
  } catch (const std::invalid_argument&) {
    throw;  // from the objective or NLopt's argument checks: misuse
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::runtime_error& e) {
    // NLopt's generic failure; the objective's own errors are runtime_errors too.
    if (summary.evaluations == 0) throw;
    summary.nlopt.status = static_cast<int>(nlopt::FAILURE);
    summary.termination = TuningSummary::Termination::kFailed;
    summary.message = e.what();
  }
  summary.time_s = Now() - start;
  return summary;
}

// --- Sandbox ------------------------------------------------------------------------

bool SandboxTuningOptions::IsValid(std::string* why) const {
  if (prediction_trials < 2) {
    return Fail(why, internal::Concat("prediction_trials = ", prediction_trials, " must be >= 2"));
  }
  if (!(cutoff_min_hz > 0.0 && cutoff_min_hz < cutoff_max_hz)) {
    return Fail(why, internal::Concat("cutoff bounds [", cutoff_min_hz, ", ", cutoff_max_hz,
                                      "] Hz must satisfy 0 < min < max"));
  }
  if (!(gain_min > 0.0 && gain_min <= gain_max)) {
    return Fail(why, internal::Concat("gain bounds [", gain_min, ", ", gain_max,
                                      "] must satisfy 0 < min <= max"));
  }
  if (!(convergence_margin >= 0.0 && convergence_margin < 1.0)) {
    return Fail(
        why, internal::Concat("convergence_margin = ", convergence_margin, " must be in [0, 1)"));
  }
  if (!(weight_min > 0.0 && weight_min < weight_max)) {
    return Fail(why, internal::Concat("weight bounds [", weight_min, ", ", weight_max,
                                      "] must satisfy 0 < min < max"));
  }
  return optimizer.IsValid(why);
}

double PredictedErrorRatio(const LtiSandboxConfig& config, const std::vector<StateSpace>& plants,
                           int prediction_trials, double convergence_margin,
                           Eigen::VectorXd* ratios, double* worst_factor) {
  ILC_CHECK_ARGUMENT(prediction_trials >= 2,
                     "PredictedErrorRatio: prediction_trials = ", prediction_trials,
                     " must be >= 2");
  const std::vector<StateSpace> models =
      plants.empty() ? std::vector<StateSpace>{config.model} : plants;
  Eigen::VectorXd r(static_cast<Eigen::Index>(models.size()));
  double worst = 0.0, factor_max = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < models.size(); ++i) {
    LtiSandboxConfig c = config;
    c.plant = models[i];
    c.trials = prediction_trials;
    const LtiSandboxResult result = RunLtiSandbox(c);
    const LtiSandboxSummary& s = result.summary;
    const double e0 = s.error_norms(0), ek = s.error_norms(s.error_norms.size() - 1);
    double ratio = e0 > 0.0 ? ek / e0 : 0.0;
    if (!s.IsCompleted() || !std::isfinite(ratio))
      ratio = std::max(std::isfinite(ratio) ? ratio : 0.0, 2.0);
    if (std::isfinite(s.frequency_factor)) {
      factor_max =
          std::isnan(factor_max) ? s.frequency_factor : std::max(factor_max, s.frequency_factor);
      if (s.frequency_factor >= 1.0 - convergence_margin) {
        ratio = std::max(ratio, 1.0 + s.frequency_factor);
      }
    }
    r(static_cast<Eigen::Index>(i)) = ratio;
    worst = std::max(worst, ratio);
  }
  if (ratios != nullptr) *ratios = r;
  if (worst_factor != nullptr) *worst_factor = factor_max;
  return worst;
}

SandboxTuningResult TuneSandboxLaw(const LtiSandboxConfig& config,
                                   const std::vector<StateSpace>& plants,
                                   const SandboxTuningOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "TuneSandboxLaw: invalid options: ", why);
  ILC_CHECK_ARGUMENT(config.IsValid(&why), "TuneSandboxLaw: invalid configuration: ", why);
  for (std::size_t i = 0; i < plants.size(); ++i) {
    LtiSandboxConfig c = config;
    c.plant = plants[i];
    ILC_CHECK_ARGUMENT(c.IsValid(&why), "TuneSandboxLaw: plant ", i, ": ", why);
  }
  std::vector<TuningParameter> parameters;
  // Applies the scaled parameters to a copy of the configuration.
  std::function<void(const Eigen::VectorXd&, LtiSandboxConfig*)> apply;
  if (options.target == SandboxTuningTarget::kQFilter) {
    ILC_CHECK_ARGUMENT(config.law.kind == SandboxLawKind::kPlantInverse &&
                           config.law.q_filter.kind == QFilterKind::kButterworth,
                       "TuneSandboxLaw: kQFilter tunes a plant-inverse law with a Butterworth Q "
                       "filter, got ",
                       ToString(config.law.kind));
    const double nyquist = 0.5 / config.sample_time();
    ILC_CHECK_ARGUMENT(options.cutoff_max_hz < nyquist,
                       "TuneSandboxLaw: cutoff_max_hz = ", options.cutoff_max_hz,
                       " must be below the Nyquist frequency ", nyquist, " Hz");
    parameters.push_back(
        {"cutoff_hz",
         std::clamp(config.law.q_filter.cutoff_hz, options.cutoff_min_hz, options.cutoff_max_hz),
         options.cutoff_min_hz, options.cutoff_max_hz, true});
    parameters.push_back({"gain", std::clamp(config.law.gain, options.gain_min, options.gain_max),
                          options.gain_min, options.gain_max, false});
    apply = [](const Eigen::VectorXd& v, LtiSandboxConfig* c) {
      c->law.q_filter.cutoff_hz = v(0);
      c->law.gain = v(1);
    };
  } else {
    ILC_CHECK_ARGUMENT(config.law.kind == SandboxLawKind::kNormOptimal,
                       "TuneSandboxLaw: kNormOptimalWeights tunes a norm-optimal law, got ",
                       ToString(config.law.kind));
    const Eigen::Index c = config.corrections();
    auto scalar = [&](const Eigen::MatrixXd& w) {
      const double value = w.size() == 0 ? 0.0 : w.trace() / static_cast<double>(c);
      return std::clamp(value, options.weight_min, options.weight_max);
    };
    parameters.push_back({"r", scalar(config.law.R), options.weight_min, options.weight_max, true});
    parameters.push_back({"s", scalar(config.law.S), options.weight_min, options.weight_max, true});
    apply = [c](const Eigen::VectorXd& v, LtiSandboxConfig* cfg) {
      cfg->law.R = v(0) * Eigen::MatrixXd::Identity(c, c);
      cfg->law.S = v(1) * Eigen::MatrixXd::Identity(c, c);
    };
  }
  const auto objective = [&](const Eigen::VectorXd& v) {
    LtiSandboxConfig c = config;
    apply(v, &c);
    return PredictedErrorRatio(c, plants, options.prediction_trials, options.convergence_margin);
  };
  SandboxTuningResult result;
  result.summary = Tune(parameters, objective, options.optimizer);
  result.tuned = config;
  apply(result.summary.parameters, &result.tuned);
  result.predicted_ratio =
      PredictedErrorRatio(result.tuned, plants, options.prediction_trials,
                          options.convergence_margin, &result.ratios, &result.worst_factor);
  return result;
}

}  // namespace ilc::studies
