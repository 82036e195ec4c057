#include "ilc/studies/lti_sandbox.h"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "design_config.h"
#include "ilc/core/errors.h"
#include "ilc/io/log.h"
#include "ilc/io/output_folder.h"
#include "ilc/plot/plot.h"
#include "ilc/design/convergence.h"
#include "ilc/design/learning_law.h"
#include "ilc/design/lifted.h"
#include "ilc/studies/trial_loop.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// --- Running -----------------------------------------------------------------

PdLawOptions PdOptions(const SandboxLaw& law) {
  PdLawOptions options;
  options.kp = law.kp;
  options.kd = law.kd;
  options.preview = law.preview;
  return options;
}

// sigma_max of I - L G_plant restricted to the inputs that change the error.
double LiftedFactor(const LtiSandboxConfig& config, const StateSpace& model_c) {
  const Eigen::Index n = config.samples(), c = config.corrections();
  const LiftedSystem plant(CorrectionModel(config.plant, config.correction_inputs), n);
  LinearOperator l;
  Eigen::Index frozen = plant.shift();
  if (config.law.kind == SandboxLawKind::kGradient) {
    l = Scale(config.law.step, Transpose(LinearOperator::FromLifted(LiftedSystem(model_c, n))));
  } else {
    l = LinearOperator::FromSparse(PdLawMatrix(PdOptions(config.law), n));
    frozen = std::max<Eigen::Index>(frozen, config.law.preview);
  }
  if (frozen >= n) return std::numeric_limits<double>::quiet_NaN();
  const LiftedConvergenceReport report =
      LiftedConvergence(LinearOperator{}, l, {LinearOperator::FromLifted(plant)}, frozen * c);
  return report.estimates.front().IsConverged() ? report.worst
                                                : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

const char* ToString(LtiSandboxSummary::Termination termination) {
  switch (termination) {
    case LtiSandboxSummary::Termination::kNotRun:
      return "not run";
    case LtiSandboxSummary::Termination::kCompleted:
      return "completed";
    case LtiSandboxSummary::Termination::kLawFailed:
      return "law failed";
    case LtiSandboxSummary::Termination::kDiverged:
      return "diverged";
  }
  return "?";
}

namespace {

InputError LawSetupError(const LtiSandboxConfig& config, const std::string& what) {
  const SandboxLaw& law = config.law;
  const bool norm_optimal =
      law.kind == SandboxLawKind::kNormOptimal || law.kind == SandboxLawKind::kConstrainedNormOptimal;
  if (what.find("depends on the") != std::string::npos &&
      what.find("Markov parameters vanish") != std::string::npos) {
    return InputError({config.file, config.model_line, ""},
                      internal::Concat("no output of the ", config.samples(),
                                       "-sample trial depends on the correction inputs (all "
                                       "Markov parameters C A^k B, D vanish within the trial): "
                                       "check B, C, D and correction_inputs"));
  }
  if (norm_optimal && what.find("singular") != std::string::npos) {
    const bool unweighted = law.R.isZero(0.0) && law.S.isZero(0.0);
    const bool no_feedthrough = config.model.D.isZero(0.0);
    std::string text =
        unweighted ? std::string("law.R and law.S are 0") +
                         (no_feedthrough ? " and the plant has no feedthrough (D = 0)" : "") +
                         ": G^T Q G is singular on this plant (an input changes no weighted error, "
                         "or nearly none); set law.S or law.R > 0, e.g. S: 1e-6"
                   : "G^T Q G + S + R is singular on this plant (an input changes no weighted "
                     "error, or nearly none); increase law.S or law.R";
    return InputError({config.file, config.law_line, unweighted ? "law.R" : "law"}, text);
  }
  return InputError({config.file, config.law_line, "law"},
                    "cannot set up the " + std::string(ToString(law.kind)) +
                        " law on the model: " + WithoutApiPrefix(what));
}

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

// Where trial `trial` (input u, N x c; error e, N x p) diverged: the first
// non-finite value in time order (the input before the error at a sample),
// else the largest |e|.
LtiSandboxSummary::Divergence LocateDivergence(const LtiSandboxConfig& config, int trial,
                                               const Eigen::MatrixXd& u, const Eigen::MatrixXd& e) {
  LtiSandboxSummary::Divergence d;
  d.trial = trial;
  const auto at = [&](Eigen::Index k, std::string signal, double value, bool non_finite) {
    d.sample = k;
    d.time_s = static_cast<double>(k) * config.sample_time();
    d.signal = std::move(signal);
    d.value = value;
    d.non_finite = non_finite;
  };
  for (Eigen::Index k = 0; k < e.rows(); ++k) {
    for (Eigen::Index l = 0; l < u.cols(); ++l) {
      if (!std::isfinite(u(k, l))) {
        at(k, internal::Concat("u_", config.correction_inputs[static_cast<std::size_t>(l)]),
           u(k, l), true);
        return d;
      }
    }
    for (Eigen::Index i = 0; i < e.cols(); ++i) {
      if (!std::isfinite(e(k, i))) {
        at(k, internal::Concat("e_", i), e(k, i), true);
        return d;
      }
    }
  }
  Eigen::Index k = 0, i = 0;
  if (e.size() > 0) e.cwiseAbs().maxCoeff(&k, &i);
  at(k, internal::Concat("e_", i), e.size() > 0 ? e(k, i) : 0.0, false);
  return d;
}

// "first value not finite: u_0 = inf at sample 218 (t = 0.218 s)".
std::string DivergenceText(const LtiSandboxSummary::Divergence& d) {
  std::ostringstream os;
  os << (d.non_finite ? "first value not finite: " : "largest error: ") << d.signal << " = "
     << d.value << " at sample " << d.sample << " (t = " << d.time_s << " s)";
  return os.str();
}

}  // namespace

std::string LtiSandboxSummary::BriefReport() const {
  std::ostringstream os;
  os << ToString(law) << ": " << trials_run << " trials";
  if (error_norms.size() > 0) {
    os.precision(2);
    os << std::scientific << ", |e| " << error_norms(0) << " -> "
       << error_norms(error_norms.size() - 1);
    os << std::defaultfloat;
  }
  os << " (" << ToString(termination) << (message.empty() ? "" : ": " + message) << ")";
  os.precision(3);
  os << ", " << total_time_s << " s";
  return os.str();
}

LtiSandboxResult RunLtiSandbox(const LtiSandboxConfig& config,
                               const SandboxTrialCallback& on_trial) {
  std::string why;
  ILC_CHECK_ARGUMENT(config.IsValid(&why), "RunLtiSandbox: invalid configuration: ", why);
  const double start = Now();
  const Eigen::Index n = config.samples(), p = config.outputs();
  const SandboxLaw& law = config.law;
  LtiSandboxResult result;
  LtiSandboxSummary& summary = result.summary;
  summary.law = law.kind;

  // The law, built once.
  const StateSpace model_c = CorrectionModel(config.model, config.correction_inputs);
  std::unique_ptr<LearningLaw> learning_law;
  try {
  switch (law.kind) {
    case SandboxLawKind::kNormOptimal:
    case SandboxLawKind::kConstrainedNormOptimal: {
      NormOptimalLawOptions options;
      options.solver = law.solver;
      options.weights.Q = Weight::Block(law.Q);
      if (law.R.size() > 0 && !law.R.isZero(0.0)) options.weights.R = Weight::Block(law.R);
      if (law.S.size() > 0 && !law.S.isZero(0.0)) options.weights.S = Weight::Block(law.S);
      options.constraints = law.constraints;
      auto norm_optimal = std::make_unique<NormOptimalLaw>(LiftedSystem(model_c, n), options);
      summary.setup = norm_optimal->setup();
      learning_law = std::move(norm_optimal);
      break;
    }
    case SandboxLawKind::kPlantInverse: {
      SerialIlcChannel channel("sandbox", PlantInverse::FromStateSpace(model_c, law.inversion),
                               QFilter(law.q_filter, config.sample_time()),
                               SerialIlcOptions{law.order, law.gain, 0.0, 0.0});
      const StateSpace plant_c = CorrectionModel(config.plant, config.correction_inputs);
      const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(1024, 0.0, 0.5 / config.sample_time());
      summary.frequency_factor = ConvergenceFactor(channel, plant_c, f).max_factor;
      learning_law = std::make_unique<SerialLaw>(SerialIlc({std::move(channel)}));
      break;
    }
    case SandboxLawKind::kGradient:
      learning_law =
          std::make_unique<GradientLaw>(LiftedSystem(model_c, n), GradientLawOptions{law.step});
      summary.lifted_factor = LiftedFactor(config, model_c);
      break;
    case SandboxLawKind::kPd:
      learning_law = std::make_unique<PdLaw>(PdOptions(law));
      summary.lifted_factor = LiftedFactor(config, model_c);
      break;
  }
  } catch (const std::invalid_argument& e) {
    // The configuration parsed, but its law cannot be built on its model:
    // said in the configuration's keys.
    throw LawSetupError(config, e.what());
  }
  summary.setup_time_s = Now() - start;

  summary.error_norms.resize(config.trials);
  summary.error_rms.resize(config.trials);
  summary.correction_norms.resize(config.trials);
  summary.termination = LtiSandboxSummary::Termination::kCompleted;
  LtiTrialPlant plant(config.plant, config.reference, config.reference_inputs,
                      config.correction_inputs);
  TrialLoopOptions loop;
  loop.trials = config.trials;
  // The loop reuses its signals' storage; the history of every trial is
  // allocated here, before the first trial, and the trials copy into it:
  // a trial allocates nothing (fresh blocks this large are fresh mappings,
  // whose page faults cost as much as the trial's arithmetic).
  loop.keep_signals = false;
  const auto trials = static_cast<std::size_t>(config.trials);
  std::vector<Eigen::MatrixXd> error_history(trials), correction_history(trials);
  for (std::size_t j = 0; j < trials; ++j) {
    error_history[j].resize(n, p);
    correction_history[j].resize(n, config.corrections());
  }
  result.errors.reserve(trials);
  result.corrections.reserve(trials);
  TrialLoopHooks hooks;
  hooks.on_trial = [&](const TrialRecord& trial) {
    const int j = trial.trial;
    const auto slot = static_cast<std::size_t>(j);
    summary.error_norms(j) = trial.error_norm;
    summary.error_rms(j) = trial.error_norm / std::sqrt(static_cast<double>(n * p));
    summary.correction_norms(j) = trial.input.norm();
    summary.trials_run = j + 1;
    result.errors.push_back(std::move(error_history[slot]));
    result.errors.back() = trial.error;
    result.corrections.push_back(std::move(correction_history[slot]));
    result.corrections.back() = trial.input;
    if (on_trial) on_trial(j, result);
  };
  const TrialLoopResult run = RunTrialLoop(*learning_law, plant, loop, hooks);
  summary.updates.reserve(run.updates.size());
  for (const LearningLawSummary& update : run.updates) {
    if (update.norm_optimal) summary.updates.push_back(*update.norm_optimal);
  }
  switch (run.termination) {
    case TrialLoopResult::Termination::kDiverged:
      summary.termination = LtiSandboxSummary::Termination::kDiverged;
      break;
    case TrialLoopResult::Termination::kLawFailed:
      summary.termination = LtiSandboxSummary::Termination::kLawFailed;
      break;
    case TrialLoopResult::Termination::kNotRun:
    case TrialLoopResult::Termination::kCompleted:
      break;
  }
  summary.message = run.message;
  for (int j = summary.trials_run - 1; j >= 0; --j) {
    if (AllFinite(result.errors[static_cast<std::size_t>(j)]) &&
        AllFinite(result.corrections[static_cast<std::size_t>(j)])) {
      summary.last_finite_trial = j;
      break;
    }
  }
  if (summary.termination == LtiSandboxSummary::Termination::kDiverged &&
      summary.trials_run > 0) {
    const auto last = static_cast<std::size_t>(summary.trials_run - 1);
    summary.divergence = LocateDivergence(config, summary.trials_run - 1,
                                          result.corrections[last], result.errors[last]);
    summary.message += "; " + DivergenceText(summary.divergence);
  }
  summary.error_norms.conservativeResize(summary.trials_run);
  summary.error_rms.conservativeResize(summary.trials_run);
  summary.correction_norms.conservativeResize(summary.trials_run);
  summary.total_time_s = Now() - start;
  return result;
}

nlohmann::json SandboxSummaryJson(const LtiSandboxConfig& config, const LtiSandboxResult& result) {
  const LtiSandboxSummary& s = result.summary;
  const SandboxLaw& law = config.law;
  nlohmann::json j;
  j["name"] = config.name;
  j["config"] = config.file;
  j["reference"] = config.reference_file.string();
  j["samples"] = config.samples();
  j["sample_time_s"] = config.sample_time();
  j["outputs"] = config.outputs();
  j["correction_inputs"] = config.correction_inputs;
  j["reference_inputs"] = config.reference_inputs;
  j["trials"] = config.trials;
  j["trials_run"] = s.trials_run;
  nlohmann::json l;
  l["type"] = ToString(law.kind);
  switch (law.kind) {
    case SandboxLawKind::kNormOptimal:
    case SandboxLawKind::kConstrainedNormOptimal:
      l["Q"] = MatrixToJson(law.Q);
      l["R"] = MatrixToJson(law.R);
      l["S"] = MatrixToJson(law.S);
      l["backend"] = ToString(law.solver.backend);
      l["solver"] = SolverOptionsJson(law.solver);
      if (!law.constraints.empty()) {
        nlohmann::json bounds;
        const auto put = [&](const char* key, const Eigen::VectorXd& v) {
          if (v.size() > 0) bounds[key] = VectorToJson(v);
        };
        put("u_min", law.constraints.u_min);
        put("u_max", law.constraints.u_max);
        put("rate_min", law.constraints.rate_min);
        put("rate_max", law.constraints.rate_max);
        put("y_min", law.constraints.y_min);
        put("y_max", law.constraints.y_max);
        l["constraints"] = bounds;
      }
      break;
    case SandboxLawKind::kPlantInverse:
      l["gain"] = law.gain;
      l["inversion"] = NameOf(kInversionMethodNames, law.inversion.method);
      l["q_filter"] = NameOf(kQFilterKindNames, law.q_filter.kind);
      if (law.q_filter.kind == QFilterKind::kButterworth) {
        l["q_order"] = law.q_filter.order;
        l["q_cutoff_hz"] = law.q_filter.cutoff_hz;
      }
      l["q_zero_phase"] = law.q_filter.zero_phase;
      l["frequency_factor"] = s.frequency_factor;
      break;
    case SandboxLawKind::kGradient:
      l["step"] = law.step;
      l["lifted_factor"] = s.lifted_factor;
      break;
    case SandboxLawKind::kPd:
      l["kp"] = MatrixToJson(law.kp);
      l["kd"] = MatrixToJson(law.kd);
      l["preview"] = law.preview;
      l["lifted_factor"] = s.lifted_factor;
      break;
  }
  j["law"] = l;
  j["error_norms"] = VectorToJson(s.error_norms);
  j["error_rms"] = VectorToJson(s.error_rms);
  j["correction_norms"] = VectorToJson(s.correction_norms);
  j["termination"] = ToString(s.termination);
  j["failed"] = !s.IsCompleted();
  j["message"] = s.message;
  if (s.termination == LtiSandboxSummary::Termination::kDiverged && s.divergence.trial >= 0) {
    std::ostringstream value;
    value << s.divergence.value;
    j["divergence"] = {{"trial", s.divergence.trial},
                       {"sample", s.divergence.sample},
                       {"time_s", s.divergence.time_s},
                       {"signal", s.divergence.signal},
                       {"value", value.str()},
                       {"non_finite", s.divergence.non_finite}};
    j["last_logged_trial"] = s.last_finite_trial;
  }
  j["setup_time_s"] = s.setup_time_s;
  j["total_time_s"] = s.total_time_s;
  j["report"] = s.BriefReport();
  j["warnings"] = SandboxWarnings(config);
  if (law.kind == SandboxLawKind::kNormOptimal ||
      law.kind == SandboxLawKind::kConstrainedNormOptimal) {
    nlohmann::json solver;
    solver["setup"] = s.setup.BriefReport();
    solver["setup_time_s"] = s.setup.time_s;
    nlohmann::json updates = nlohmann::json::array();
    for (const NormOptimalSummary& u : s.updates) {
      nlohmann::json x;
      x["termination"] = ToString(u.termination);
      x["message"] = u.message;
      x["iterations"] = u.iterations;
      x["residual"] = u.residual;
      x["time_s"] = u.time_s;
      x["report"] = u.BriefReport();
      if (u.backend == NormOptimalBackend::kIpopt) x["ipopt_status"] = u.ipopt.status_name;
      if (u.backend == NormOptimalBackend::kInteriorPoint) {
        x["ipm_status"] = u.interior_point.status_name;
      }
      updates.push_back(x);
    }
    solver["updates"] = updates;
    j["solver"] = solver;
  }
  return j;
}

SandboxOutputs WriteSandboxOutputs(const LtiSandboxConfig& config, const LtiSandboxResult& result,
                                   const std::filesystem::path& dir, bool quiet_plot) {
  ILC_CHECK_ARGUMENT(!result.errors.empty(), "WriteSandboxOutputs: no trial was run");
  // The folder is replaced whole; one that holds the config or the
  // reference is refused.
  OutputFolder folder(dir, {config.file, config.reference_file}, "--out");
  SandboxOutputs out;
  out.summary = folder.Path("summary.json");
  out.errors = folder.Path("errors.csv");
  out.corrections = folder.Path("corrections.csv");
  out.plot = folder.Path("errors.png");
  const Eigen::Index n = config.samples(), p = config.outputs();
  const double ts = config.sample_time();
  const LtiSandboxSummary& s = result.summary;
  // The last trial the logs hold: the last one run, or for a diverged run
  // the last with finite values only (logs hold finite values only).
  int last = static_cast<int>(std::min(result.errors.size(), result.corrections.size())) - 1;
  while (last >= 0 && !(AllFinite(result.errors[static_cast<std::size_t>(last)]) &&
                        AllFinite(result.corrections[static_cast<std::size_t>(last)]))) {
    --last;
  }
  PlotSummary plot;
  if (last >= 0) {
    const Eigen::MatrixXd& e_first = result.errors.front();
    const Eigen::MatrixXd& e_last = result.errors[static_cast<std::size_t>(last)];
    const Eigen::MatrixXd& u_last = result.corrections[static_cast<std::size_t>(last)];
    Log errors = Log::WithUniformTime(n, ts);
    for (Eigen::Index i = 0; i < p; ++i) {
      errors.AddColumn(internal::Concat("e_first_", i), "", e_first.col(i));
      errors.AddColumn(internal::Concat("e_last_", i), "", e_last.col(i));
    }
    WriteLog(out.errors, errors);
    Log corrections = Log::WithUniformTime(n, ts);
    for (Eigen::Index l = 0; l < config.corrections(); ++l) {
      corrections.AddColumn(
          internal::Concat("u_", config.correction_inputs[static_cast<std::size_t>(l)]), "",
          u_last.col(l));
    }
    WriteLog(out.corrections, corrections);

    // The norms up to the first that is not finite (one overflows while
    // every value is finite): without any, no plot.
    Eigen::Index shown = 0;
    while (shown < s.error_norms.size() && std::isfinite(s.error_norms(shown))) ++shown;
    if (shown == 0) {
      plot.message = "no trial with a finite error norm to plot";
      out.plot_report = "no plot: " + plot.message;
    } else {
      Figure figure;
      figure.title = config.name.empty() ? "LTI sandbox" : "LTI sandbox: " + config.name;
      figure.columns = 1;
      PlotPanel& norms =
          figure.AddPanel(std::string("error norm per trial (") + ToString(s.law) + ")",
                          PlotAxis::Make("trial"), PlotAxis::Make("|e|_2", "", /*log_scale=*/true));
      norms
          .AddLine("|e_j|_2",
                   Eigen::VectorXd::LinSpaced(shown, 0.0, static_cast<double>(shown - 1)),
                   s.error_norms.head(shown))
          .style = SeriesStyle::kLinesPoints;
      PlotPanel& signals = figure.AddPanel("first and last error", PlotAxis::Make("time", "s"),
                                           PlotAxis::Make("error"));
      const Eigen::VectorXd t = errors.Time();
      for (Eigen::Index i = 0; i < p; ++i) {
        signals.AddLine(internal::Concat("trial 0, output ", i), t, e_first.col(i));
        signals.AddLine(internal::Concat("trial ", last, ", output ", i), t, e_last.col(i));
      }
      PlotOptions plot_options;
      plot_options.quiet = quiet_plot;
      plot = RenderFigure(figure, out.plot, plot_options);
      PlotSummary shown_plot = plot;  // reported where the file ends up, not in the staging folder
      shown_plot.output = dir / out.plot.filename();
      out.plot_report = shown_plot.BriefReport();
    }
  } else {
    plot.message = "no trial with finite values to log or plot";
    out.plot_report = "no plot: " + plot.message;
  }

  nlohmann::json summary = SandboxSummaryJson(config, result);
  const bool drawn = plot.status != PlotStatus::kNotRun;
  summary["plot"] = {{"file", drawn ? out.plot.filename().string() : std::string()},
                     {"status", ToString(plot.status)},
                     {"message", plot.message}};
  WriteJson(out.summary, summary);
  folder.Commit();
  out.summary = dir / out.summary.filename();
  if (last >= 0) {
    out.errors = dir / out.errors.filename();
    out.corrections = dir / out.corrections.filename();
  } else {
    out.errors.clear();
    out.corrections.clear();
  }
  if (drawn) {
    out.plot = dir / out.plot.filename();
  } else {
    out.plot.clear();
  }
  return out;
}

}  // namespace ilc::studies
