#pragma once
// The NLopt global stage before the local output-error solve (private to
// ilc::identification; GlobalStartOptions in output_error.h): a
// derivative-free search over the listed parameters, each interval
// simulated from node states taken from the data.

#include <nlopt.hpp>

#include <cmath>
#include <exception>
#include <vector>

#include "shooting_problem_internal.h"

namespace ilc::identification::internal {

// NLopt global stage: updates p0 in place.
template <typename Model>
void RunGlobalStage(const Model& model, const ParameterSet& set,
                    const std::vector<DriveData>& experiments, const OutputErrorOptions& options,
                    const std::vector<double>& sigma, Eigen::VectorXd* p0, GlobalDetails* details) {
  const GlobalStartOptions& g = options.global;
  std::vector<int> idx;
  if (g.parameters.empty()) {
    for (int i : set.FreeIndices()) {
      if (std::isfinite(set.at(i).lower) && std::isfinite(set.at(i).upper)) idx.push_back(i);
    }
  } else {
    for (const std::string& name : g.parameters) {
      const ParameterSpec& s = set.at(std::string_view(name));
      ILC_CHECK_ARGUMENT(!s.fixed, "global stage: parameter '", name, "' is fixed");
      ILC_CHECK_ARGUMENT(std::isfinite(s.lower) && std::isfinite(s.upper), "global stage: parameter '",
                         name, "' needs finite lower and upper bounds, has [", s.lower, ", ",
                         s.upper, "]");
      idx.push_back(set.IndexOf(name));
    }
  }
  ILC_CHECK_ARGUMENT(!idx.empty(), "global stage: no free parameter with finite bounds to search");
  const nlopt_algorithm alg = nlopt_algorithm_from_string(g.algorithm.c_str());
  ILC_CHECK_ARGUMENT(static_cast<int>(alg) >= 0, "global stage: unknown NLopt algorithm '",
                     g.algorithm, "'");
  const int K = g.shooting_interval > 0 ? g.shooting_interval : options.shooting_interval;
  Problem<Model> problem(model, set, experiments, options, sigma, *p0, K);

  const unsigned n = static_cast<unsigned>(idx.size());
  std::vector<bool> logspace(n);
  std::vector<double> lb(n), ub(n), x(n);
  for (unsigned i = 0; i < n; ++i) {
    const ParameterSpec& s = set.at(idx[i]);
    logspace[i] = s.lower > 0.0;
    lb[i] = logspace[i] ? std::log(s.lower) : s.lower;
    ub[i] = logspace[i] ? std::log(s.upper) : s.upper;
    x[i] = logspace[i] ? std::log(s.initial) : s.initial;
  }
  struct Context {
    Problem<Model>* problem;
    Eigen::VectorXd p;
    const std::vector<int>* idx;
    const std::vector<bool>* logspace;
    int evaluations = 0;
  } ctx{&problem, *p0, &idx, &logspace};
  auto objective = [](unsigned m, const double* v, double*, void* data) -> double {
    auto* c = static_cast<Context*>(data);
    for (unsigned i = 0; i < m; ++i) {
      c->p[(*c->idx)[i]] = (*c->logspace)[i] ? std::exp(v[i]) : v[i];
    }
    ++c->evaluations;
    return c->problem->DataNodeCost(c->p);
  };
  details->run = true;
  details->algorithm = g.algorithm;
  details->initial_cost = problem.DataNodeCost(*p0);
  nlopt::opt opt(static_cast<nlopt::algorithm>(alg), n);
  opt.set_lower_bounds(lb);
  opt.set_upper_bounds(ub);
  opt.set_min_objective(objective, &ctx);
  opt.set_maxeval(g.max_evaluations);
  double best = details->initial_cost;
  std::vector<double> start = x;
  try {
    details->nlopt_result = static_cast<int>(opt.optimize(x, best));
  } catch (const std::exception& e) {
    details->nlopt_result = static_cast<int>(nlopt::FAILURE);
    x = start;
    best = details->initial_cost;
  }
  details->evaluations = ctx.evaluations;
  details->best_cost = best;
  details->best.resize(n);
  if (best <= details->initial_cost) {
    for (unsigned i = 0; i < n; ++i) {
      (*p0)[idx[i]] = logspace[i] ? std::exp(x[i]) : x[i];
    }
  }
  for (unsigned i = 0; i < n; ++i) {
    details->parameters.push_back(set.at(idx[i]).name);
    details->best[i] = (*p0)[idx[i]];
  }
}

}  // namespace ilc::identification::internal
