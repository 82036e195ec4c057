#include "ilc/identification/output_error.h"

#include <ceres/ceres.h>
#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "covariance_internal.h"
#include "global_start_internal.h"
#include "ilc/core/errors.h"
#include "shooting_problem_internal.h"

// The driver of the output-error estimator: noise levels, the optional
// NLopt start (global_start_internal.h), the Ceres solve of the shooting
// problem (shooting_problem_internal.h), fits and covariance
// (covariance_internal.h).

namespace ilc::identification {

using ::ilc::internal::Concat;
using internal::CheckInputs;
using internal::FitWithDeflection;
using internal::FittedOutputNames;
using internal::FromCeres;
using internal::NoiseLevels;
using internal::SolverOptions;
using internal::VisitOutputErrorModel;

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

class ProgressCallback : public ceres::IterationCallback {
 public:
  explicit ProgressCallback(const std::function<void(const std::string&)>& f) : f_(f) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    f_(Concat("iteration ", s.iteration, ": cost ", s.cost, ", change ", s.cost_change,
              ", |gradient| ", s.gradient_max_norm, ", step ", s.step_norm));
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<void(const std::string&)>& f_;
};

// The coloured-noise covariance of problem's scaled parameters (P x P).
template <typename Model>
bool ColoredCovariance(internal::Problem<Model>& problem, ceres::Problem* ceres_problem,
                       const ParameterSet& set, const std::vector<DriveData>& experiments,
                       int bandwidth, Eigen::MatrixXd* cov_z, int* bandwidth_used) {
  // Residuals and Jacobian in Build's row order: the prior rows first (one
  // per free parameter with a prior), then the interval blocks. The
  // columns of z are its free parameters (the tangent space of its subset
  // manifold), then the node states.
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = problem.VariableBlocks();
  std::vector<double> residuals;
  ceres::CRSMatrix crs;
  if (!ceres_problem->Evaluate(eo, nullptr, &residuals, nullptr, &crs)) return false;
  const std::vector<internal::ResidualRow> origin = problem.RowOrigins();
  internal::SandwichInputs in;
  in.jacobian = &crs;
  in.residuals = &residuals;
  for (int j : set.PriorIndices()) in.prior_rows += set.at(j).fixed ? 0 : 1;
  in.origin = &origin;
  in.free = set.FreeIndices();
  in.parameters = Model::kParameters;
  in.outputs = Model::kOutputs;
  for (const DriveData& d : experiments) in.samples.push_back(d.samples());
  in.bandwidth = bandwidth;
  return internal::ColoredNoiseCovariance(in, cov_z, bandwidth_used);
}

// The Halton sequence's coordinate in base `base` of point `index`: the
// radical inverse, in [0, 1).
constexpr std::array<int, 20> kHaltonPrimes{2,  3,  5,  7,  11, 13, 17, 19, 23, 29,
                                            31, 37, 41, 43, 47, 53, 59, 61, 67, 71};
double RadicalInverse(int index, int base) {
  double result = 0.0, f = 1.0 / base;
  for (int i = index; i > 0; i /= base, f /= base) result += f * (i % base);
  return result;
}

// Rows of the prior block AddParameterBlock adds (one per free parameter
// with a prior), ahead of the interval blocks.
Eigen::Index PriorRows(const ParameterSet& set) {
  Eigen::Index priors = 0;
  for (int j : set.PriorIndices()) priors += set.at(j).fixed ? 0 : 1;
  return priors;
}

// The largest continuity defect |x_j(k_{i+1}; s_i, p) - s_{i+1,j}| / sigma_x_j
// of the problem's current point (the continuity rows divided by w).
template <typename Model>
double MaxDefect(internal::Problem<Model>& problem, ceres::Problem* ceres_problem,
                 Eigen::Index priors, double* output_cost = nullptr) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = problem.VariableBlocks();
  eo.apply_loss_function = false;
  std::vector<double> residuals;
  if (!ceres_problem->Evaluate(eo, nullptr, &residuals, nullptr, nullptr)) {
    return std::numeric_limits<double>::infinity();
  }
  const std::vector<internal::ResidualRow> origin = problem.RowOrigins();
  double worst = 0.0, outputs = 0.0;
  for (std::size_t t = 0; t < origin.size(); ++t) {
    const double r = residuals[static_cast<std::size_t>(priors) + t];
    if (origin[t].sample >= 0) {
      outputs += 0.5 * r * r;
      continue;
    }
    if (!std::isfinite(r)) return std::numeric_limits<double>::infinity();
    worst = std::max(worst, std::abs(r));
  }
  if (output_cost != nullptr) *output_cost = outputs;
  return worst / problem.continuity_weight();
}

// Relative cost above the lowest single-shooting end point within which a
// start is taken to have reached that minimum (OutputErrorOptions::starts):
// at the KUKA example's variance factor, 1e-7 of its cost is a step of 0.016
// of the covariance's standard deviation.
constexpr double kSameMinimum = 1e-7;

// Stops a solve once its cost lies in (lowest, stop_below]: in the basin of
// the lowest point found so far, and not below it.
struct StopInBand final : ceres::IterationCallback {
  StopInBand(double stop_below, double lowest) : stop_below_(stop_below), lowest_(lowest) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration > 0 && s.cost > lowest_ && s.cost <= stop_below_) {
      stopped = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool stopped = false;

 private:
  double stop_below_, lowest_;
};

template <typename Model>
OutputErrorSummary Estimate(const Model& model, const DriveModelOptions& model_options,
                            const ParameterSet& set, const std::vector<DriveData>& experiments,
                            const OutputErrorOptions& options, bool segment_fit = false) {
  constexpr int P = Model::kParameters, S = Model::kStates, O = Model::kOutputs;
  OutputErrorSummary summary;
  bool estimated = false;
  const std::vector<double> sigma = NoiseLevels(experiments, options, &estimated);
  summary.noise_std_used = sigma;
  Eigen::VectorXd p0 = set.InitialValues();

  if (options.global.enabled) {
    if (options.progress) options.progress("global stage (" + options.global.algorithm + ")");
    const auto t0 = Clock::now();
    internal::RunGlobalStage(model, set, experiments, options, sigma, &p0, &summary.global);
    summary.global_time_s = Seconds(t0);
    if (options.progress) {
      options.progress(Concat("global stage: cost ", summary.global.initial_cost, " -> ",
                              summary.global.best_cost, " in ", summary.global.evaluations,
                              " evaluations"));
    }
  }

  internal::Problem<Model> shooting(model, set, experiments, options, sigma, p0,
                                    options.shooting_interval);
  ceres::Problem shooting_ceres;
  shooting.Build(&shooting_ceres, false);

  ceres::Solver::Options solver_options = SolverOptions(options);
  ProgressCallback callback(options.progress);
  if (options.progress) solver_options.callbacks.push_back(&callback);
  ceres::Solver::Summary cs;
  const auto t0 = Clock::now();
  const bool enforce = options.continuity == Continuity::kEnforced;
  double weight = options.continuity_weight;
  int iterations = 0;
  double initial_cost = 0.0;
  // With the continuity enforced the penalty solves only carry the start of
  // the single-shooting solve, which converges to the tolerances asked for:
  // they stop at a relative cost change of 1e-6 or after 50 iterations.
  ceres::Solver::Options path_options = solver_options;
  if (enforce) {
    path_options.function_tolerance = std::max(options.function_tolerance, 1e-6);
    path_options.parameter_tolerance = std::max(options.parameter_tolerance, 1e-8);
    path_options.max_num_iterations = std::min(options.max_iterations, 50);
  }
  // Enforced continuity: the defects eliminated. From a penalty solve's
  // end, the same data fitted by one interval per experiment (single
  // shooting: the nodes after the first are functions of it and of p), so
  // that the estimate and its covariance are those of the simulation
  // error itself, whatever the shooting interval and weights were. The
  // elimination is tried after every penalty solve and accepted when its
  // simulation error is within kAcceptRatio of the penalised cost, which
  // (the penalty relaxes the continuity) is at most the smallest
  // simulation error reachable from there: the penalty's iterate is then
  // in the simulation error's basin and the continuation stops early.
  // Otherwise the weight grows and the penalty solve goes on from its own
  // end (not the trial's). The last solve's elimination is kept as it is.
  constexpr double kAcceptRatio = 1.01, kNoiseFitRms = 2.0, kOutputRatio = 1.2;
  double outputs_total = 0.0;
  for (const DriveData& d : experiments) outputs_total += static_cast<double>(d.samples() * O);
  // A simulation error over a long log of real data has long curved
  // valleys (friction against stiffness); stop on the gradient, not on a
  // small relative change of the cost.
  ceres::Solver::Options final_options = solver_options;
  final_options.function_tolerance = std::min(options.function_tolerance, 1e-12);
  final_options.parameter_tolerance = std::min(options.parameter_tolerance, 1e-12);
  // A segment fit of the spread (OutputErrorOptions::segments) only gives
  // an error bar: it stops at max_iterations.
  final_options.max_num_iterations =
      segment_fit ? options.max_iterations : std::max(options.max_iterations, 500);
  Eigen::Index longest = 0;
  for (const DriveData& d : experiments) longest = std::max(longest, d.samples());
  std::unique_ptr<internal::Problem<Model>> single;
  std::unique_ptr<ceres::Problem> single_ceres;
  auto record = [&](const ceres::Solver::Summary& run, bool skip_first) {
    for (const ceres::IterationSummary& it : run.iterations) {
      if (skip_first && it.iteration == 0) continue;
      if (it.iteration > 0) ++iterations;
      summary.iteration_records.push_back({iterations, it.cost, it.gradient_max_norm,
                                           it.step_norm, Seconds(t0)});
    }
  };
  // Each weight's penalty solve runs in two parts, the first 10 iterations
  // and the rest, with an elimination tried after each: a far start's
  // penalty iterate creeps along the continuity (small trust-region steps)
  // long after it is in the simulation error's basin.
  int weight_step = 0;
  bool first_part = true;
  for (int solve = 0;; ++solve) {
    shooting.SetContinuityWeight(weight);
    ceres::Solver::Options part_options = path_options;
    if (enforce) {
      part_options.max_num_iterations =
          first_part ? std::min(path_options.max_num_iterations, 10)
                     : std::max(path_options.max_num_iterations - 10, 0);
      // The second part goes on with the first's trust region.
      if (!first_part && !cs.iterations.empty() && cs.iterations.back().trust_region_radius > 0.0) {
        part_options.initial_trust_region_radius = cs.iterations.back().trust_region_radius;
      }
    }
    ceres::Solve(part_options, &shooting_ceres, &cs);
    if (solve == 0) initial_cost = cs.initial_cost;
    const int it0 = iterations;
    record(cs, solve > 0);
    double output_cost = 0.0;
    summary.max_defect = MaxDefect(shooting, &shooting_ceres, PriorRows(set), &output_cost);
    summary.continuation.push_back({weight, summary.max_defect, iterations - it0, cs.final_cost});
    if (options.progress && enforce) {
      options.progress(Concat("continuity weight ", weight, ": largest defect ",
                              summary.max_defect, " sigma"));
    }
    if (!enforce || FromCeres(cs.termination_type) == Termination::kFailure) break;
    const bool weight_done = !first_part || cs.termination_type == ceres::CONVERGENCE ||
                             part_options.max_num_iterations >= path_options.max_num_iterations;
    const bool last = summary.max_defect <= options.continuity_tolerance ||
                      (weight_done && weight_step + 1 >= options.max_continuation_solves);
    const double penalised = cs.final_cost;
    auto trial = std::make_unique<internal::Problem<Model>>(
        model, set, experiments, options, sigma, shooting.Parameters(), static_cast<int>(longest));
    for (std::size_t e = 0; e < experiments.size(); ++e) {
      trial->SetNodes(e, shooting.Nodes(e).topRows(1));
    }
    auto trial_ceres = std::make_unique<ceres::Problem>();
    trial->Build(trial_ceres.get(), false);
    // A trial that is not kept costs at most 50 iterations, 10 before the
    // weight's penalty solve has converged.
    ceres::Solver::Options trial_options = final_options;
    if (!last) {
      trial_options.max_num_iterations =
          std::min(weight_done ? 50 : 10, final_options.max_num_iterations);
    }
    ceres::Solver::Summary ts;
    ceres::Solve(trial_options, trial_ceres.get(), &ts);
    const bool usable = FromCeres(ts.termination_type) != Termination::kFailure &&
                        std::isfinite(ts.final_cost);
    // Before a weight's penalty solve has converged its cost bounds nothing:
    // the elimination is then kept only if it also fits to the noise (RMS
    // whitened output residual <= kNoiseFitRms), as a model that contains
    // the system does at the simulation error's minimum, or if joining the
    // intervals costs the fit little (its simulation error within
    // kOutputRatio of the penalty iterate's output residuals alone).
    const bool fits_noise = 2.0 * ts.final_cost <= kNoiseFitRms * kNoiseFitRms * outputs_total ||
                            ts.final_cost <= kOutputRatio * output_cost;
    const bool accept = last || (usable && ts.final_cost <= kAcceptRatio * penalised &&
                                 (weight_done || fits_noise));
    if (options.progress) {
      options.progress(Concat("single shooting from weight ", weight, " (defect ",
                              summary.max_defect, " sigma): cost ", ts.initial_cost, " -> ",
                              ts.final_cost, accept ? ", kept" : ", above the penalised cost ",
                              accept ? "" : Concat(penalised)));
    }
    if (accept) {
      if (!last && ts.termination_type == ceres::NO_CONVERGENCE) {
        // Kept before converging: solved on to the final tolerances.
        record(ts, true);
        ceres::Solve(final_options, trial_ceres.get(), &ts);
      }
      record(ts, true);
      summary.continuation.push_back({0.0, 0.0, static_cast<int>(ts.iterations.size()) - 1,
                                      ts.final_cost});
      cs = ts;
      single = std::move(trial);
      single_ceres = std::move(trial_ceres);
      summary.continuity_met = usable;
      summary.max_defect = 0.0;
      break;
    }
    if (weight_done) {
      weight *= options.continuation_factor;
      ++weight_step;
      first_part = true;
    } else {
      first_part = false;
    }
  }
  if (!enforce) summary.continuation.clear();

  // Active bounds. Ceres' trust-region solver keeps the bounds by
  // projecting each step onto the box: with a parameter on its bound the
  // projected steps along the other parameters' valleys shrink and the solve
  // stops on the parameter tolerance short of the minimum, at a point that
  // depends on the path (on K and the weight). So an active set: a
  // parameter that ends on its bound is held there and the single-shooting
  // problem solved again from that point; a held parameter whose gradient
  // there points into the box (the cost falls moving it inside) is released
  // again; until the set does not change. The estimate is then the minimiser
  // of the simulation error on a face of the box (the parameters on it stay
  // reported at their bound).
  // The single-shooting problem of `ps` at p, every experiment from the
  // current estimate's initial state, solved to the final tolerances.
  struct SingleTrial {
    std::unique_ptr<internal::Problem<Model>> problem;
    std::unique_ptr<ceres::Problem> ceres;
    ceres::Solver::Summary run;
  };
  auto solve_single = [&](const ParameterSet& ps, const Eigen::VectorXd& p, double stop_below) {
    SingleTrial t;
    t.problem = std::make_unique<internal::Problem<Model>>(model, ps, experiments, options, sigma,
                                                           p, static_cast<int>(longest));
    for (std::size_t e = 0; e < experiments.size(); ++e) t.problem->SetNodes(e, single->Nodes(e));
    t.ceres = std::make_unique<ceres::Problem>();
    t.problem->Build(t.ceres.get(), false);
    StopInBand stop(stop_below, cs.final_cost);
    ceres::Solver::Options o = final_options;
    if (stop_below > 0.0) o.callbacks.push_back(&stop);
    ceres::Solve(o, t.ceres.get(), &t.run);
    if (stop.stopped) t.run.termination_type = ceres::CONVERGENCE;
    return t;
  };
  // The problems keep a reference to their parameter set: each lives to the end.
  std::vector<std::unique_ptr<ParameterSet>> held_sets;
  const ParameterSet* active = &set;
  if (enforce && single && FromCeres(cs.termination_type) != Termination::kFailure) {
    std::vector<int> held;
    for (int round = 0; round < 2 * P; ++round) {
      const Eigen::VectorXd p = single->Parameters();
      std::vector<int> next = held;
      bool changed = false;
      for (int j : active->FreeIndices()) {
        const ParameterSpec& sp = active->at(j);
        const double tol = 1e-9 * std::max(std::abs(p[j]), sp.EffectiveScale());
        if (std::abs(p[j] - sp.lower) <= tol || std::abs(p[j] - sp.upper) <= tol) {
          next.push_back(j);
          changed = true;
        }
      }
      if (!held.empty()) {
        // The gradient of the simulation error in every free parameter of
        // the configured set at this point.
        internal::Problem<Model> full(model, set, experiments, options, sigma, p,
                                      static_cast<int>(longest));
        for (std::size_t e = 0; e < experiments.size(); ++e) full.SetNodes(e, single->Nodes(e));
        ceres::Problem full_ceres;
        full.Build(&full_ceres, false);
        ceres::Problem::EvaluateOptions eo;
        eo.parameter_blocks = {full.z()};
        std::vector<double> gradient;
        if (full_ceres.Evaluate(eo, nullptr, nullptr, &gradient, nullptr)) {
          const std::vector<int> free = set.FreeIndices();
          for (int j : held) {
            const auto at = std::find(free.begin(), free.end(), j) - free.begin();
            const double g = gradient[static_cast<std::size_t>(at)];
            const bool on_lower = std::abs(p[j] - set.at(j).lower) <= std::abs(p[j] - set.at(j).upper);
            if ((on_lower && g < 0.0) || (!on_lower && g > 0.0)) {
              next.erase(std::find(next.begin(), next.end(), j));
              changed = true;
            }
          }
        }
      }
      if (!changed) break;
      held_sets.push_back(std::make_unique<ParameterSet>(set));
      ParameterSet& trial_set = *held_sets.back();
      for (int j : next) trial_set.at(j).fixed = true;
      SingleTrial trial = solve_single(trial_set, p, 0.0);
      const ceres::Solver::Summary& ts = trial.run;
      if (options.progress) {
        options.progress(Concat("single shooting with ", next.size(),
                                " parameter(s) held on their bound: cost ", ts.initial_cost,
                                " -> ", ts.final_cost));
      }
      if (FromCeres(ts.termination_type) == Termination::kFailure || !std::isfinite(ts.final_cost) ||
          ts.final_cost > cs.final_cost) {
        break;
      }
      record(ts, true);
      summary.continuation.push_back({0.0, 0.0, static_cast<int>(ts.iterations.size()) - 1,
                                      ts.final_cost});
      cs = ts;
      held = next;
      active = &trial_set;
      single = std::move(trial.problem);
      single_ceres = std::move(trial.ceres);
    }
    for (int j : held) summary.held_at_bound.push_back(set.at(j).name);
  }

  // Multi-start (monotonic basin hopping): the single-shooting problem
  // solved again from starts points spread around the lowest simulation
  // error found so far (its parameters times factors of a Halton sequence,
  // its initial states), each improvement the new centre.
  if (enforce && options.starts > 0 && single &&
      FromCeres(cs.termination_type) != Termination::kFailure) {
    auto minimum = [&](const std::string& from, const ceres::Solver::Summary& run,
                       const Eigen::VectorXd& p) {
      OutputErrorSummary::LocalMinimum m;
      m.start = from;
      m.cost = run.final_cost;
      m.termination = FromCeres(run.termination_type);
      m.iterations = static_cast<int>(run.iterations.size()) - 1;
      m.estimates = p;
      summary.local_minima.push_back(std::move(m));
    };
    minimum("continuation", cs, single->Parameters());
    const std::vector<int> free = active->FreeIndices();
    for (int start = 1; start <= options.starts; ++start) {
      Eigen::VectorXd q = single->Parameters();
      for (std::size_t f = 0; f < free.size(); ++f) {
        const int j = free[f];
        const double h = RadicalInverse(start, kHaltonPrimes[f % kHaltonPrimes.size()]);
        q[j] = std::clamp(q[j] * std::pow(options.start_spread, 2.0 * h - 1.0), active->at(j).lower,
                          active->at(j).upper);
      }
      // A start whose cost comes within kSameMinimum above the lowest is in
      // its basin: stopped there (it would end at that minimum, not below).
      SingleTrial trial = solve_single(*active, q, cs.final_cost * (1.0 + kSameMinimum));
      const ceres::Solver::Summary& ts = trial.run;
      const bool usable = FromCeres(ts.termination_type) != Termination::kFailure &&
                          std::isfinite(ts.final_cost);
      const std::string from = Concat("start ", start);
      if (options.progress) {
        options.progress(Concat("single shooting from ", from, ": cost ", ts.initial_cost, " -> ",
                                ts.final_cost, " (", static_cast<int>(ts.iterations.size()) - 1, " it.)",
                                usable && ts.final_cost < cs.final_cost ? ", the lowest"
                                : ts.final_cost <= cs.final_cost * (1.0 + kSameMinimum)
                                    ? ", stopped at the lowest cost"
                                    : ""));
      }
      if (!usable) continue;
      minimum(from, ts, trial.problem->Parameters());
      if (ts.final_cost < cs.final_cost) {
        iterations += static_cast<int>(ts.iterations.size()) - 1;
        cs = ts;
        single = std::move(trial.problem);
        single_ceres = std::move(trial.ceres);
      }
    }
    std::stable_sort(summary.local_minima.begin(), summary.local_minima.end(),
                     [](const auto& a, const auto& b) { return a.cost < b.cost; });
  }

  summary.solve_time_s = Seconds(t0);
  internal::Problem<Model>& problem = single ? *single : shooting;
  ceres::Problem& ceres_problem = single ? *single_ceres : shooting_ceres;

  summary.termination = FromCeres(cs.termination_type);
  summary.message = cs.message;
  if (!std::isfinite(cs.final_cost)) {
    summary.termination = Termination::kFailure;
    summary.message = "the simulation error is not finite at the solver's end: " + cs.message;
  }
  summary.iterations = iterations;
  summary.ceres.brief_report = cs.BriefReport();
  summary.ceres.full_report = cs.FullReport();
  summary.ceres.termination_type = ceres::TerminationTypeToString(cs.termination_type);
  summary.ceres.successful_steps = cs.num_successful_steps;
  summary.ceres.unsuccessful_steps = cs.num_unsuccessful_steps;
  summary.ceres.initial_cost = initial_cost;
  summary.ceres.final_cost = cs.final_cost;
  summary.ceres.num_residuals = cs.num_residuals;
  summary.ceres.num_parameters = cs.num_parameters;

  const Eigen::VectorXd p = problem.Parameters();
  const std::vector<std::string> names = FittedOutputNames(model_options, options);

  // Output residuals, fits, variance factor.
  double ssq = 0.0;
  Eigen::Index n_out = 0;
  std::vector<double> chan_ssq(O, 0.0);
  std::vector<Eigen::Index> chan_n(O, 0);
  for (std::size_t e = 0; e < experiments.size(); ++e) {
    ExperimentFit fit;
    fit.name = experiments[e].name;
    fit.predicted = problem.Predict(e);
    fit.simulated = problem.Simulate(e);
    const double f = problem.deflection_factor();
    const auto& measured = experiments[e].outputs;
    fit.prediction = FitWithDeflection(measured, fit.predicted, names, f);
    fit.simulation = FitWithDeflection(measured, fit.simulated, names, f);
    for (int c = 0; c < O; ++c) {
      const double s = (fit.predicted.col(c) - experiments[e].outputs.col(c)).squaredNorm();
      chan_ssq[static_cast<std::size_t>(c)] += s;
      chan_n[static_cast<std::size_t>(c)] += experiments[e].samples();
      ssq += s / (sigma[static_cast<std::size_t>(c)] * sigma[static_cast<std::size_t>(c)]);
      n_out += experiments[e].samples();
    }
    summary.fit.push_back(std::move(fit));
    summary.nodes.push_back(problem.Nodes(e));
  }
  for (int c = 0; c < O; ++c) {
    summary.residual_rms.push_back(std::sqrt(chan_ssq[static_cast<std::size_t>(c)] /
                                             static_cast<double>(chan_n[static_cast<std::size_t>(c)])));
  }
  const int n_free = static_cast<int>(active->FreeIndices().size());
  // Enforced continuity leaves one free initial state per experiment.
  const Eigen::Index free_states =
      options.continuity == Continuity::kEnforced
          ? static_cast<Eigen::Index>(experiments.size()) * S
          : static_cast<Eigen::Index>(problem.num_nodes_total()) * S;
  const Eigen::Index dof = n_out - n_free - free_states;
  summary.variance_factor = estimated && dof > 0 ? ssq / static_cast<double>(dof) : 1.0;

  // Estimates and covariance.
  EstimatedParameters& r = summary.result;
  r.estimates = p;
  if (options.compute_covariance && n_free > 0 && summary.termination != Termination::kFailure) {
    const auto tc = Clock::now();
    Eigen::MatrixXd cz;
    if (internal::GaussNewtonCovariance(&ceres_problem, problem.z(), P, ceres::SPARSE_QR,
                                        options.num_threads, &cz)) {
      const Eigen::VectorXd s = problem.Scales();
      r.covariance = summary.variance_factor * (s.asDiagonal() * cz * s.asDiagonal());
      r.covariance_ok = r.covariance.allFinite();
    } else {
      // Single shooting: J^T J may be singular along an initial state alone
      // (a velocity that decays within a sample when the damping is large).
      ceres::Problem::EvaluateOptions eo;
      eo.parameter_blocks = problem.VariableBlocks();
      std::vector<double> res;
      ceres::CRSMatrix crs;
      int nulls = 0;
      if (single && ceres_problem.Evaluate(eo, nullptr, &res, nullptr, &crs) &&
          internal::NullSpaceCovariance(crs, active->FreeIndices(), P, &cz, &nulls)) {
        const Eigen::VectorXd s = problem.Scales();
        r.covariance = summary.variance_factor * (s.asDiagonal() * cz * s.asDiagonal());
        r.covariance_ok = r.covariance.allFinite();
        summary.ceres.covariance_message =
            Concat("J^T J is singular along ", nulls,
                   " direction(s) of the initial states alone (states the data do not see); the "
                   "parameters' covariance is that block of its pseudo-inverse");
      } else {
        summary.ceres.covariance_message =
            "covariance not computed: the Jacobian is rank deficient (some free parameters are "
            "not identifiable from these data; fix them or add priors)";
      }
    }
    summary.covariance_time_s = Seconds(tc);
  }
  if (r.covariance_ok && options.covariance_model == CovarianceModel::kColoredNoise) {
    const auto tc = Clock::now();
    summary.white_noise_std = r.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    Eigen::MatrixXd cz;
    if (ColoredCovariance(problem, &ceres_problem, *active, experiments, options.covariance_bandwidth,
                          &cz, &summary.covariance_bandwidth_used)) {
      const Eigen::VectorXd s = problem.Scales();
      r.covariance = s.asDiagonal() * cz * s.asDiagonal();
    } else {
      r.covariance_ok = false;
      summary.ceres.covariance_message =
          "coloured-noise covariance not computed: the residual Jacobian could not be evaluated "
          "or J^T J is singular";
    }
    summary.covariance_time_s += Seconds(tc);
  }
  internal::FinishEstimates(set, options.compute_covariance, &r);
  return summary;
}

}  // namespace

std::string OutputErrorSummary::BriefReport() const {
  std::ostringstream os;
  os << "output error: " << ToString(termination) << " after " << iterations << " iterations, cost "
     << ceres.initial_cost << " -> " << ceres.final_cost << ", " << solve_time_s << " s";
  for (const ExperimentFit& f : fit) {
    os << "; " << (f.name.empty() ? std::string("data") : f.name) << " NRMSE";
    for (const ChannelFit& c : f.prediction) os << " " << c.channel << " " << c.nrmse;
  }
  return os.str();
}

std::string OutputErrorSummary::FullReport() const {
  std::ostringstream os;
  os << BriefReport() << "\n" << message << "\n";
  if (global.run) {
    os << "global stage (" << global.algorithm << "): cost " << global.initial_cost << " -> "
       << global.best_cost << " in " << global.evaluations << " evaluations, "
       << global_time_s << " s\n";
  }
  if (!continuation.empty()) {
    os << "continuity " << (continuity_met ? "enforced" : "NOT enforced") << ":";
    for (const ContinuationStep& c : continuation) {
      os << " w " << c.weight << " -> defect " << c.max_defect << " sigma (" << c.iterations
         << " it.);";
    }
    os << "\n";
  } else {
    os << "prediction error (penalised continuity), largest defect " << max_defect << " sigma\n";
  }
  if (!local_minima.empty()) {
    os << "single-shooting end points (lowest first, the estimate the first):\n";
    for (const LocalMinimum& m : local_minima) {
      os << "  " << m.start << ": cost " << m.cost << ", " << ToString(m.termination) << " after "
         << m.iterations << " it.:";
      for (Eigen::Index j = 0; j < m.estimates.size(); ++j) {
        const ParameterEstimate& pe = result.parameters[static_cast<std::size_t>(j)];
        if (!pe.fixed) os << " " << pe.name << " " << m.estimates[j];
      }
      os << "\n";
    }
  }
  os << "parameters (variance factor " << variance_factor << "):\n" << result.Table();
  if (segment_std.size() == result.estimates.size()) {
    os << "spread over " << segment_estimates.rows() << " segments:";
    for (Eigen::Index j = 0; j < segment_std.size(); ++j) {
      if (segment_std[j] > 0.0) os << " " << result.parameters[static_cast<std::size_t>(j)].name << " " << segment_std[j];
    }
    os << "\n";
  }
  for (const std::string& w : warnings) os << "warning: " << w << "\n";
  if (!ceres.covariance_message.empty()) os << ceres.covariance_message << "\n";
  for (const ExperimentFit& f : fit) {
    os << "fit " << f.name << ":\n";
    for (std::size_t i = 0; i < f.prediction.size(); ++i) {
      os << "  " << f.prediction[i].channel << ": prediction NRMSE " << f.prediction[i].nrmse
         << ", relative error " << f.prediction[i].relative_error_percent
         << " %; free-run NRMSE " << f.simulation[i].nrmse << "\n";
    }
  }
  os << ceres.full_report;
  return os.str();
}

std::vector<Eigen::Index> ShootingNodes(Eigen::Index samples, int shooting_interval) {
  ILC_CHECK_ARGUMENT(shooting_interval >= 1, "shooting_interval must be >= 1, got ",
                     shooting_interval);
  std::vector<Eigen::Index> nodes;
  for (Eigen::Index k = 0; k < samples; k += shooting_interval) nodes.push_back(k);
  // A last interval of a single sample has nothing to fit: merge it.
  if (nodes.size() >= 2 && samples - nodes.back() < 2) nodes.pop_back();
  return nodes;
}

std::vector<double> EstimateNoiseStd(const Eigen::Ref<const Eigen::MatrixXd>& outputs) {
  const Eigen::Index n = outputs.rows();
  ILC_CHECK_ARGUMENT(n >= 3, "EstimateNoiseStd needs at least 3 samples, got ", n);
  std::vector<double> out;
  for (Eigen::Index c = 0; c < outputs.cols(); ++c) {
    const auto y = outputs.col(c);
    const Eigen::VectorXd d2 = y.segment(2, n - 2) - 2.0 * y.segment(1, n - 2) + y.head(n - 2);
    const double s = std::sqrt(d2.squaredNorm() / (6.0 * static_cast<double>(n - 2)));
    const double range = y.maxCoeff() - y.minCoeff();
    out.push_back(std::max({s, 1e-9 * range, 1e-300}));
  }
  return out;
}

OutputErrorSummary EstimateOutputError(const DriveModelOptions& model,
                                       const ParameterSet& given,
                                       const std::vector<DriveData>& experiments,
                                       const OutputErrorOptions& options) {
  CheckInputs(model, given, experiments, options);
  // The motor equation alone does not see the load's parameters: held.
  ParameterSet parameters = given;
  if (options.motor_equation_only) {
    for (int j : {TwoMassDrive::kJl, TwoMassDrive::kDl, TwoMassDrive::kFlc, TwoMassDrive::kTaul}) {
      const bool through_gear =
          model.gear_output_friction && (j == TwoMassDrive::kDl || j == TwoMassDrive::kFlc);
      if (!through_gear) parameters.at(j).fixed = true;
    }
  }
  OutputErrorSummary summary = VisitOutputErrorModel(model, options, [&](const auto& m) {
    return Estimate(m, model, parameters, experiments, options);
  });
  const EstimatedParameters& r = summary.result;
  for (const ParameterEstimate& pe : r.parameters) {
    if (pe.at_bound) {
      const bool held = std::find(summary.held_at_bound.begin(), summary.held_at_bound.end(),
                                  pe.name) != summary.held_at_bound.end();
      summary.warnings.push_back(Concat("parameter '", pe.name, "' = ", pe.estimate, " ", pe.unit,
                                        held ? " is at its bound; held there, the other estimates "
                                               "and their std are those on the bound"
                                             : " is at its bound; its std ignores the bound"));
    }
  }
  if (options.segments >= 2 && summary.termination != Termination::kFailure) {
    // The same estimator on disjoint consecutive parts of every experiment,
    // started from the whole-log estimate.
    OutputErrorOptions so = options;
    so.segments = 0;
    so.compute_covariance = false;
    so.global.enabled = false;
    so.starts = 0;
    so.progress = nullptr;
    // Started at the whole-log estimate: one penalty solve to settle the
    // nodes, then the defects eliminated.
    if (options.continuity == Continuity::kEnforced) {
      so.max_continuation_solves = 1;
      so.continuity_weight = std::max(options.continuity_weight, 1e4);
    }
    const ParameterSet start = r.ToParameterSet(parameters);
    const auto P = static_cast<Eigen::Index>(r.estimates.size());
    summary.segment_estimates.resize(options.segments, P);
    for (int g = 0; g < options.segments; ++g) {
      std::vector<DriveData> part;
      Eigen::Index shortest = std::numeric_limits<Eigen::Index>::max();
      for (const DriveData& d : experiments) {
        const Eigen::Index a = d.samples() * g / options.segments;
        const Eigen::Index b = d.samples() * (g + 1) / options.segments;
        DriveData s;
        s.name = Concat(d.name, " segment ", g + 1, "/", options.segments);
        s.sample_time = d.sample_time;
        s.input = d.input.segment(a, b - a);
        s.outputs = d.outputs.middleRows(a, b - a);
        shortest = std::min(shortest, b - a);
        part.push_back(std::move(s));
      }
      ILC_CHECK_ARGUMENT(shortest >= 10, "segments: ", options.segments,
                         " segments leave ", shortest, " samples per segment; at least 10 are needed");
      so.shooting_interval = static_cast<int>(std::min<Eigen::Index>(options.shooting_interval, shortest / 2));
      const OutputErrorSummary ss = VisitOutputErrorModel(model, so, [&](const auto& m) {
        return Estimate(m, model, start, part, so, true);
      });
      summary.segment_estimates.row(g) = ss.result.estimates.transpose();
    }
    summary.segment_std = internal::SegmentSpread(summary.segment_estimates);
    for (int j = 0; j < P; ++j) {
      if (parameters.at(j).fixed) {
        summary.segment_std[j] = 0.0;
        continue;
      }
      const double a = r.std[j], b = summary.segment_std[j];
      if (std::isfinite(a) && std::isfinite(b) && (a > 2.0 * b || b > 2.0 * a)) {
        summary.warnings.push_back(Concat("parameter '", parameters.at(j).name, "': std ", a,
                                          " from the covariance, ", b, " from the spread over ",
                                          options.segments, " segments (differ by more than 2x)"));
      }
    }
  }
  if (options.continuity == Continuity::kEnforced && !summary.continuity_met &&
      summary.termination != Termination::kFailure) {
    summary.warnings.push_back(summary.message);
  }
  return summary;
}

ExperimentFit ValidateOutputError(const DriveModelOptions& model, const ParameterSet& parameters,
                                  const DriveData& experiment, const OutputErrorOptions& options) {
  const std::vector<DriveData> experiments{experiment};
  CheckInputs(model, parameters, experiments, options);
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    bool estimated = false;
    const std::vector<double> sigma = NoiseLevels(experiments, options, &estimated);
    internal::Problem<Model> shooting(m, parameters, experiments, options, sigma,
                                      parameters.InitialValues(), options.shooting_interval);
    ceres::Problem shooting_ceres;
    shooting.Build(&shooting_ceres, true);
    ceres::Solver::Summary cs;
    // Node states with the parameters held; with enforced continuity one
    // penalty solve gives the first node, from which the single-shooting
    // problem (the initial state its only variable) is solved: the fit is
    // then the free run from the estimated initial state.
    shooting.SetContinuityWeight(options.continuity_weight);
    ceres::Solve(SolverOptions(options), &shooting_ceres, &cs);
    std::unique_ptr<internal::Problem<Model>> single;
    ceres::Problem single_ceres;
    if (options.continuity == Continuity::kEnforced) {
      single = std::make_unique<internal::Problem<Model>>(
          m, parameters, experiments, options, sigma, parameters.InitialValues(),
          static_cast<int>(experiment.samples()));
      single->SetNodes(0, shooting.Nodes(0).topRows(1));
      single->Build(&single_ceres, true);
      ceres::Solve(SolverOptions(options), &single_ceres, &cs);
    }
    const internal::Problem<Model>& problem = single ? *single : shooting;
    ExperimentFit fit;
    fit.name = experiment.name;
    fit.predicted = problem.Predict(0);
    fit.simulated = problem.Simulate(0);
    const std::vector<std::string> names = FittedOutputNames(model, options);
    const auto& measured = experiment.outputs;
    fit.prediction = FitWithDeflection(measured, fit.predicted, names, problem.deflection_factor());
    fit.simulation = FitWithDeflection(measured, fit.simulated, names, problem.deflection_factor());
    return fit;
  });
}

Eigen::MatrixXd InitialNodeStates(const DriveModelOptions& model,
                                  const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                  const DriveData& experiment, int shooting_interval) {
  OutputErrorOptions options;
  options.shooting_interval = shooting_interval;
  return InitialNodeStates(model, parameters, experiment, options);
}

Eigen::MatrixXd InitialNodeStates(const DriveModelOptions& model,
                                  const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                  const DriveData& experiment, const OutputErrorOptions& options) {
  ParameterSet set = DefaultParameters(model);
  ILC_CHECK_ARGUMENT(parameters.size() == set.size(), "expected ", set.size(),
                     " parameters, got ", parameters.size());
  const std::vector<DriveData> experiments{experiment};
  ValidateDriveData(experiment, NumOutputs(model.kind), 3);
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    const std::vector<double> sigma(Model::kOutputs, 1.0);
    const Eigen::VectorXd p = parameters;
    internal::Problem<Model> problem(m, set, experiments, options, sigma, p, options.shooting_interval);
    return problem.InitialNodeStates(p, experiment);
  });
}

Eigen::VectorXd OutputErrorResiduals(const DriveModelOptions& model,
                                     const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                     const Eigen::Ref<const Eigen::MatrixXd>& nodes,
                                     const DriveData& experiment,
                                     const std::vector<double>& noise_std,
                                     const OutputErrorOptions& options,
                                     Eigen::MatrixXd* jacobian) {
  const ParameterSet set = DefaultParameters(model);
  ILC_CHECK_ARGUMENT(parameters.size() == set.size(), "expected ", set.size(),
                     " parameters, got ", parameters.size());
  const auto fitted = FittedOutputNames(model, options).size();
  ILC_CHECK_ARGUMENT(noise_std.size() == fitted, "expected ", fitted, " noise levels, got ",
                     noise_std.size());
  const std::vector<DriveData> experiments{experiment};
  ValidateDriveData(experiment, NumOutputs(model.kind), 3);
  return VisitOutputErrorModel(model, options, [&](const auto& m) {
    using Model = std::remove_cvref_t<decltype(m)>;
    constexpr int P = Model::kParameters, S = Model::kStates;
    // Scales from the given point so that z = 1 there (any scale would do).
    ParameterSet scaled = set;
    for (int j = 0; j < P; ++j) {
      scaled.at(j).fixed = false;
      scaled.at(j).lower = -std::numeric_limits<double>::infinity();
      scaled.at(j).upper = std::numeric_limits<double>::infinity();
      scaled.at(j).initial = parameters[j];
      scaled.at(j).scale = parameters[j] != 0.0 ? std::abs(parameters[j]) : 1.0;
    }
    const Eigen::VectorXd p = parameters;
    internal::Problem<Model> problem(m, scaled, experiments, options, noise_std, p,
                           options.shooting_interval);
    problem.SetNodes(0, nodes);
    ceres::Problem ceres_problem;
    problem.Build(&ceres_problem, false);
    std::vector<double*> blocks{problem.z()};
    const Eigen::Index num_nodes = nodes.rows();
    for (Eigen::Index i = 0; i < num_nodes; ++i) blocks.push_back(problem.node(0, static_cast<std::size_t>(i)));
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    eo.apply_loss_function = false;
    std::vector<double> res;
    ceres::CRSMatrix crs;
    ceres_problem.Evaluate(eo, nullptr, &res, nullptr, jacobian != nullptr ? &crs : nullptr);
    const Eigen::VectorXd r = Eigen::Map<const Eigen::VectorXd>(res.data(), static_cast<Eigen::Index>(res.size()));
    if (jacobian != nullptr) {
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
      for (int row = 0; row < crs.num_rows; ++row) {
        for (int q = crs.rows[static_cast<std::size_t>(row)]; q < crs.rows[static_cast<std::size_t>(row) + 1]; ++q) {
          J(row, crs.cols[static_cast<std::size_t>(q)]) = crs.values[static_cast<std::size_t>(q)];
        }
      }
      // Chain rule back to units: z = p / pscale, s = x / xscale.
      const Eigen::VectorXd ps = problem.Scales();
      for (int j = 0; j < P; ++j) J.col(j) /= ps[j];
      const Eigen::VectorXd xs = problem.NodeScales();
      for (Eigen::Index i = 0; i < num_nodes; ++i) {
        for (int j = 0; j < S; ++j) J.col(P + i * S + j) /= xs[j];
      }
      *jacobian = J;
    }
    return r;
  });
}

}  // namespace ilc::identification
