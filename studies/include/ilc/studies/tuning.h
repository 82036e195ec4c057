#pragma once
// Tuning of learning-law parameters with NLopt's derivative-free local
// optimisers (BOBYQA by default), against a predicted converged error.
//
// Tune() minimises any objective of a few bounded parameters. Each
// parameter is mapped to x in [0, 1] (linearly, or linearly in its
// logarithm for log_scale parameters such as weights and cutoffs), so the
// optimiser sees a well-scaled unit box.
//
// TuneSandboxLaw() tunes a sandbox law (lti_sandbox.h) for a set of
// plants (the nominal model, or models sampled from an identification
// covariance, convergence.h): the prediction of the converged error is the
// error after `prediction_trials` simulated trials of the law on each
// plant, relative to that plant's uncorrected error,
//
//   J(theta) = max_i |e_K,i(theta)|_2 / |e_0,i|_2,
//
// so J = 1 means "no better than not learning". For the plant-inverse law
// a plant on which the frequency-domain factor max_f |Q (1 - g L P_i)| is
// not below 1 - convergence_margin, or a diverged run, counts as
// J_i = 1 + factor (worse than not learning), so the optimum is a law that
// converges on every plant. Targets:
//  - kQFilter (plant-inverse with a Butterworth Q): cutoff_hz (log scale)
//    and the learning gain g;
//  - kNormOptimalWeights (norm-optimal): R = r I and S = s I with r, s on
//    a log scale (Q as configured).

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "ilc/core/lti.h"
#include "ilc/studies/lti_sandbox.h"

namespace ilc::studies {

/// One tuned parameter: lower <= value <= upper, started at `initial`.
struct TuningParameter {
  std::string name;
  double initial = 1.0;
  double lower = 0.0;
  double upper = 1.0;
  /// Search in log(value) (needs lower > 0).
  bool log_scale = false;
};

enum class TuningAlgorithm {
  kBobyqa,      ///< NLOPT_LN_BOBYQA: quadratic models in a trust region
  kCobyla,      ///< NLOPT_LN_COBYLA: linear approximations
  kNelderMead,  ///< NLOPT_LN_NELDERMEAD
  kSubplex,     ///< NLOPT_LN_SBPLX: Nelder-Mead on subspaces (robust to noise)
};

struct TuningOptions {
  TuningAlgorithm algorithm = TuningAlgorithm::kBobyqa;
  /// Largest number of objective evaluations, >= 1.
  int max_evaluations = 100;
  /// Stop when a step changes every scaled parameter (in [0, 1]) by less
  /// than this (NLopt xtol_abs). > 0.
  double parameter_tolerance = 1e-4;
  /// Stop when the objective changes by less than this relative amount
  /// (NLopt ftol_rel); 0 disables. >= 0.
  double objective_tolerance = 0.0;
  /// Initial step in the scaled coordinates, in (0, 1].
  double initial_step = 0.2;
  bool IsValid(std::string* why) const;
};

struct TuningSummary {
  enum class Termination {
    kNotRun,
    kConverged,       ///< a tolerance was met
    kMaxEvaluations,  ///< max_evaluations reached; parameters are the best found
    kFailed,          ///< NLopt failed (e.g. round-off); parameters are the best found
  };
  struct NloptDetails {
    int status = 0;         ///< nlopt::result, 0 if not run
    std::string algorithm;  ///< e.g. "BOBYQA bound-constrained optimization ..."
  };
  Termination termination = Termination::kNotRun;
  std::string message;
  std::vector<std::string> names;
  Eigen::VectorXd parameters;  ///< the best values found, in the parameters' units
  double objective = std::numeric_limits<double>::quiet_NaN();          ///< at parameters
  double initial_objective = std::numeric_limits<double>::quiet_NaN();  ///< at the start
  int evaluations = 0;
  std::vector<double> history;  ///< objective at each evaluation
  double time_s = 0.0;
  NloptDetails nlopt;
  std::string BriefReport() const;
};
const char* ToString(TuningSummary::Termination termination);

/// Minimises objective(values) over the box of `parameters` (values in the
/// parameters' units, in their order). A non-finite objective counts as
/// 1e300. Exceptions thrown by the objective propagate.
/// @throws std::invalid_argument if there is no parameter, a bound is
///         inconsistent (lower <= initial <= upper, lower > 0 for
///         log_scale) or the options are invalid.
TuningSummary Tune(const std::vector<TuningParameter>& parameters,
                   const std::function<double(const Eigen::VectorXd&)>& objective,
                   const TuningOptions& options = {});

enum class SandboxTuningTarget { kQFilter, kNormOptimalWeights };

struct SandboxTuningOptions {
  SandboxTuningTarget target = SandboxTuningTarget::kQFilter;
  /// Trials simulated per evaluation and plant (the prediction), >= 2.
  int prediction_trials = 20;
  /// kQFilter: cutoff bounds in Hz (0 < min < max < Nyquist) and gain bounds (> 0).
  double cutoff_min_hz = 0.1;
  double cutoff_max_hz = 10.0;
  double gain_min = 0.1;
  double gain_max = 1.0;
  /// kQFilter: a plant whose factor exceeds 1 - margin counts as not converging; in [0, 1).
  double convergence_margin = 0.0;
  /// kNormOptimalWeights: bounds of r and s (> 0).
  double weight_min = 1e-6;
  double weight_max = 1e2;
  TuningOptions optimizer;
  bool IsValid(std::string* why) const;
};

struct SandboxTuningResult {
  TuningSummary summary;
  LtiSandboxConfig tuned;  ///< the configuration with the tuned law
  /// J of the tuned law and, per plant, |e_K,i| / |e_0,i|.
  double predicted_ratio = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd ratios;
  /// kQFilter: the largest frequency-domain factor over the plants.
  double worst_factor = std::numeric_limits<double>::quiet_NaN();
};

/// Tunes config's law for `plants` (each discrete with the plant's sizes and
/// sample time; empty: the design model). The initial point is the
/// configured law, clamped to the bounds.
/// @throws std::invalid_argument if the options are invalid, the law does
///         not match the target (kQFilter needs plant-inverse with a
///         Butterworth Q; kNormOptimalWeights a norm-optimal law), or a
///         plant does not match the configuration.
SandboxTuningResult TuneSandboxLaw(const LtiSandboxConfig& config,
                                   const std::vector<StateSpace>& plants,
                                   const SandboxTuningOptions& options = {});

/// J(theta) and the per-plant ratios for a given configuration (the
/// objective TuneSandboxLaw minimises), for checks and grids.
double PredictedErrorRatio(const LtiSandboxConfig& config, const std::vector<StateSpace>& plants,
                           int prediction_trials, double convergence_margin = 0.0,
                           Eigen::VectorXd* ratios = nullptr, double* worst_factor = nullptr);

}  // namespace ilc::studies
