#pragma once
// Output-error (simulation-error) identification of a drive model by
// multiple shooting, solved with Ceres (exact derivatives by automatic
// differentiation through the RK4 simulation), optionally seeded by an
// NLopt global stage; uncertainty from ceres::Covariance.
//
// Problem. Experiments e = 1..E with inputs u_e and outputs y_e (DriveData)
// are cut into shooting intervals of K samples starting at node samples
// k_0 = 0, k_1 = K, ... Each interval i has its own initial state s_i
// (unknown, estimated with the parameters p). Over interval i the model is
// simulated from s_i with the measured input, and Ceres minimises
//   sum_i sum_{k in interval i} sum_c rho( ((y_hat_c(k) - y_c(k)) / sigma_c)^2 )
//   + sum_i w^2 sum_j ((x_j(k_{i+1}; s_i, p) - s_{i+1,j}) / sigma_x_j)^2
//   + priors  sum_j ((p_j - mean_j) / std_j)^2
// where sigma_c is the output noise level of channel c, sigma_x_j the
// noise-equivalent scale of state j (sigma of the position it is measured
// by, and that divided by Ts for a velocity), w = continuity_weight and rho
// the optional robust loss. Multiple shooting keeps the simulation of a
// drive that is not stable by itself (closed-loop data: an inertia driven
// by the measured torque drifts without feedback) bounded, and makes the
// cost far less non-convex than single shooting; the continuity residuals
// (zero at an exact fit) join the intervals into one trajectory.
//
// Uncertainty. The covariance of the parameters is the Gauss-Newton
// (J^T J)^-1 over all free parameters and node states (ceres::Covariance),
// marginalised to the parameters and multiplied by the variance factor
// s^2 = (sum of squared whitened output residuals) / (outputs - unknowns)
// when the noise levels were estimated rather than given
// (CovarianceModel::kWhiteNoise). That describes white, independent
// residuals. When they are correlated in time (a coloured disturbance, or
// the misfit of a model structure that does not contain the system, which
// repeats along the excitation) it is too small, by about
// sqrt((1 + a) / (1 - a)) for AR(1) residuals of lag-one correlation a.
// CovarianceModel::kColoredNoise then propagates the residuals' measured
// autocovariance through the linearised estimator: with x = (z, node
// states), J the Jacobian of all residual rows, H = J^T J and m_t =
// [H^-1 J^T]_{z,t} the influence of output row t on the scaled parameters,
//   Cov(z) = sum_e sum_{k, k'} m_{k}^T R(k - k') m_{k'},   |k - k'| <= L,
// R(l) the output residuals' autocovariance (channels x channels, pooled
// over the experiments, whitened units), k, k' samples of one experiment;
// continuity rows carry no noise (they vanish at the true state) and prior
// rows unit variance. R(l) beyond lag 0 is each channel's autoregressive
// model's autocovariance (Levinson-Durbin, order <= 20 by Akaike's
// criterion), out to the lag where it falls below 1e-3 of R(0) (that lag
// is the window L); channels are correlated at lag 0 only. The AR model
// because the fitted residuals of a model with free node states lose some
// of the noise's slow content, which a windowed sample autocovariance
// would miss (its long lags turn negative). A given window L uses the
// sample autocovariances up to L instead. For white residuals this is the
// Gauss-Newton value without the continuity rows' share. Checked against
// Monte Carlo spreads (drive_output_error_test): AR(1) noise with a = 0.9,
// 0.88-0.91 of the spread on 1000 samples (white-noise covariance 0.22-0.24).

#include <functional>
#include <string>
#include <vector>

#include "ilc/identification/drive_data.h"
#include "ilc/identification/drive_models.h"
#include "ilc/identification/estimate.h"
#include "ilc/identification/parameters.h"

namespace ilc::identification {

/// Robust loss applied to each whitened output residual.
enum class RobustLoss {
  kNone,    ///< plain least squares
  kHuber,   ///< ceres::HuberLoss(loss_scale)
  kCauchy,  ///< ceres::CauchyLoss(loss_scale)
};

/// Global stage before the local solve (NLopt). Searches the listed
/// parameters within their bounds (in log space when both bounds are > 0),
/// the others at their starting values, minimising the output-error cost
/// with the node states taken from the data (positions measured,
/// velocities by local quadratic fits), and starts Ceres from the best
/// point found.
struct GlobalStartOptions {
  /// Run the global stage.
  bool enabled = false;

  /// Names of the searched parameters; each must be free with finite
  /// bounds. Empty means every free parameter with finite bounds.
  std::vector<std::string> parameters;

  /// NLopt algorithm name as nlopt_algorithm_from_string knows it, e.g.
  /// "GN_DIRECT_L", "GN_CRS2_LM", "GN_ISRES" (global, derivative-free).
  std::string algorithm = "GN_DIRECT_L";

  /// Budget of cost evaluations, >= 1.
  int max_evaluations = 300;

  /// Shooting interval of the global stage's cost, samples; 0 means the
  /// local shooting_interval.
  int shooting_interval = 0;
};

/// How the parameter covariance treats the output residuals (file comment).
enum class CovarianceModel {
  kWhiteNoise,    ///< (J^T J)^-1, times the variance factor for estimated noise
  kColoredNoise,  ///< Newey-West sandwich over the residuals' time correlation
};

/// How the shooting intervals are joined.
enum class Continuity {
  /// Output error: the continuity is enforced. The penalty weight w starts
  /// at continuity_weight and grows by continuation_factor, each solve
  /// warm-started from the last, until every defect
  /// |x_j(k_{i+1}; s_i, p) - s_{i+1,j}| / sigma_x_j is below
  /// continuity_tolerance or max_continuation_solves are done (a
  /// quadratic-penalty continuation, Nocedal and Wright, Numerical
  /// Optimization, 2nd ed., sec. 17.1); then the defects are eliminated:
  /// from that point, each experiment is one interval simulated from its
  /// first node (single shooting), solved to convergence, and the
  /// covariance is that problem's. The elimination is also tried after
  /// the first 10 iterations of each weight's penalty solve and at its end,
  /// and kept early when its simulation error is within 1 % of the
  /// penalised cost and (before the penalty solve has converged) fits to
  /// the noise or within 1.2x of the penalty iterate's output residuals;
  /// else the continuation goes on (docs/identify.md). A free parameter
  /// that ends on a bound is then held there and the single-shooting
  /// problem solved again, and released when its gradient points into the
  /// box (an active set: Ceres' projected steps stall along a valley while
  /// a bound is active; OutputErrorSummary::held_at_bound). The estimate is the minimiser of the
  /// simulation error of the whole log, the same for every shooting
  /// interval and starting weight: the intervals only carry the early
  /// iterates of a drive that is not stable by itself (docs/identify.md
  /// argues the choice).
  kEnforced,
  /// Prediction error with horizon K = shooting_interval: the defects stay
  /// a soft penalty of weight continuity_weight, each interval predicts K
  /// samples from its own estimated state. The estimate depends on K and on
  /// the weight; it is not the output-error estimate.
  kPenalty,
};

/// Options of EstimateOutputError.
struct OutputErrorOptions {
  /// Output error (enforced continuity) or the K-step prediction-error
  /// method (penalised continuity); see Continuity.
  Continuity continuity = Continuity::kEnforced;

  /// kEnforced: the largest defect allowed at the end, in units of the
  /// state's noise-equivalent scale sigma_x_j (> 0).
  double continuity_tolerance = 1e-3;

  /// kEnforced: factor by which the weight grows between solves (> 1) and
  /// the largest number of solves (>= 1).
  double continuation_factor = 100.0;
  int max_continuation_solves = 4;

  /// Spread over disjoint segments: the estimate is repeated on each of
  /// `segments` equal consecutive parts of every experiment (0 or 1: off;
  /// else >= 2), started from the whole-log estimate, and
  /// OutputErrorSummary::segment_std reports the standard deviation of
  /// the segment estimates divided by sqrt(segments). A warning is raised
  /// when it and the covariance's standard deviation differ by more than
  /// a factor 2 for any free parameter.
  int segments = 0;

  /// kEnforced: further starts of the final single-shooting solve (>= 0),
  /// a monotonic basin hopping to look for other local minima of the
  /// simulation error (a model that does not contain the system can have
  /// several). Start i multiplies every free parameter of the lowest point
  /// found so far by start_spread^(2 h_i - 1), h_i the i-th point of a
  /// Halton sequence (one base per parameter), clamped into the bounds,
  /// from that point's initial states; a lower end point becomes the new
  /// centre. OutputErrorSummary::local_minima lists every end point with
  /// its cost. 0: off.
  int starts = 0;
  /// Factor of the starts' spread either side of the centre (> 1).
  double start_spread = 2.0;

  /// Shooting interval K, samples (>= 2). Roughly: long enough to span a
  /// good part of the slowest oscillation to be identified, short enough
  /// that a simulation with wrong starting parameters does not drift far.
  int shooting_interval = 50;

  /// Weight w of the continuity residuals relative to whitened outputs
  /// (> 0): with kPenalty the weight itself, with kEnforced the first
  /// weight of the continuation.
  double continuity_weight = 100.0;

  /// RK4 steps per sample (>= 1).
  int substeps = 1;

  /// Input between samples.
  InputHold input_hold = InputHold::kZeroOrder;

  /// two_mass only: fit the motor equation (5) alone, the data's second
  /// output column (the load-side encoder) an input of the model
  /// (TwoMassMotorEquation in drive_models.h) and only the motor position
  /// fitted; J_l, d_l, f_lc, tau_l are held (d_l and f_lc estimated with
  /// DriveModelOptions::gear_output_friction). The output-error counterpart
  /// of EquationErrorOptions::motor_equation_only, without its derivative
  /// filters: for a drive whose load is not a rigid body. The load encoder
  /// is then an input: its noise drives the model (errors in variables), so
  /// it must be small against the motor encoder's reflected through the
  /// spring (tests/identification/drive_output_error_test.cpp: 2e-7 rad
  /// against 2e-5 is unbiased; 2e-6 biases J_m and k_r by 5-6 sigma).
  bool motor_equation_only = false;

  /// Output noise standard deviations sigma_c (one per output channel, in
  /// the output's unit, > 0). Empty: estimated from each channel's second
  /// differences (white-noise estimate, floored at 1e-9 of the channel's
  /// range), and the covariance is scaled by the variance factor.
  std::vector<double> output_noise_std;

  /// Robust loss on output residuals and its scale in units of sigma_c (> 0).
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 3.0;

  /// Local solver (Ceres Levenberg-Marquardt) limits.
  int max_iterations = 200;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  int num_threads = 1;

  /// Compute the covariance, standard deviations and correlations.
  bool compute_covariance = true;
  CovarianceModel covariance_model = CovarianceModel::kWhiteNoise;
  /// Largest lag L of the residual autocovariance of kColoredNoise,
  /// samples (>= 0); 0 chooses it from an autoregressive model of the
  /// residuals (file comment).
  int covariance_bandwidth = 0;

  /// Global stage.
  GlobalStartOptions global;

  /// Called with one line of progress per solver iteration (and stage);
  /// may be empty.
  std::function<void(const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

/// One iteration of the local solver.
struct IterationRecord {
  int iteration = 0;
  double cost = 0.0;               ///< 1/2 sum of squared residuals
  double gradient_max_norm = 0.0;  ///< in the scaled variables
  double step_norm = 0.0;          ///< in the scaled variables
  double cumulative_time_s = 0.0;
};

/// Raw details of the Ceres solve (ceres::Solver::Summary, copied so that
/// Ceres stays a private dependency).
struct CeresDetails {
  std::string brief_report;
  std::string full_report;
  std::string termination_type;  ///< ceres::TerminationTypeToString
  int successful_steps = 0;
  int unsuccessful_steps = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_residuals = 0;
  int num_parameters = 0;   ///< including node states
  std::string covariance_message;
};

/// Raw details of the NLopt global stage.
struct GlobalDetails {
  bool run = false;
  std::string algorithm;
  int nlopt_result = 0;  ///< nlopt_result code
  int evaluations = 0;
  double initial_cost = 0.0;
  double best_cost = 0.0;
  std::vector<std::string> parameters;  ///< searched names
  Eigen::VectorXd best;                 ///< their best values, units
};

/// Fits of one experiment.
struct ExperimentFit {
  std::string name;
  /// Multiple-shooting prediction (each interval from its node), per
  /// output channel, then "deflection" (motor position / N - load
  /// position) for elastic models.
  std::vector<ChannelFit> prediction;
  /// Free-run simulation of the whole experiment from its first node
  /// (drifts on closed-loop data of a drive that is not stable alone).
  std::vector<ChannelFit> simulation;
  /// n x outputs of the prediction and the simulation.
  Eigen::MatrixXd predicted;
  Eigen::MatrixXd simulated;
};

/// Outcome of EstimateOutputError.
struct OutputErrorSummary {
  Termination termination = Termination::kNotRun;
  std::string message;
  int iterations = 0;
  std::vector<IterationRecord> iteration_records;

  EstimatedParameters result;

  /// Output noise levels used (given or estimated), and estimated from the
  /// final residuals (RMS of the output residuals per channel).
  std::vector<double> noise_std_used;
  std::vector<double> residual_rms;
  /// s^2 (see the file comment); 1 when the noise levels were given.
  double variance_factor = 1.0;
  /// With CovarianceModel::kColoredNoise: the window L used (samples), and
  /// the white-noise standard deviations (size P) for comparison with
  /// result.std; else 0 and empty.
  int covariance_bandwidth_used = 0;
  Eigen::VectorXd white_noise_std;

  std::vector<ExperimentFit> fit;

  /// Continuity (Continuity::kEnforced): one entry per solve, its weight,
  /// the largest defect after it (units of sigma_x) and its iterations;
  /// continuity_met when the last defect is within the tolerance.
  struct ContinuationStep {
    double weight = 0.0;
    double max_defect = 0.0;
    int iterations = 0;
    double cost = 0.0;
  };
  std::vector<ContinuationStep> continuation;
  bool continuity_met = false;
  /// Largest defect at the end (units of sigma_x), either continuity.
  double max_defect = 0.0;

  /// kEnforced: free parameters that ended on a bound and were held there
  /// for a last single-shooting solve of the others (Ceres' projected steps
  /// stall along a valley while a bound is active); they stay reported at
  /// their bound, with std 0.
  std::vector<std::string> held_at_bound;

  /// OutputErrorOptions::starts: the end point of every single-shooting
  /// solve, sorted by cost (lowest first; the estimate is the first): where
  /// it started ("continuation" = the end of the continuation and active
  /// bounds, "start 1", ... the spread starts), its simulation
  /// error (1/2 sum of squared whitened residuals, priors included), its
  /// termination and iterations, and the parameters (size P, units).
  struct LocalMinimum {
    std::string start;
    double cost = 0.0;
    Termination termination = Termination::kNotRun;
    int iterations = 0;
    Eigen::VectorXd estimates;
  };
  std::vector<LocalMinimum> local_minima;

  /// OutputErrorOptions::segments: the estimates on each segment (rows,
  /// P columns) and their spread (size P, 0 for fixed parameters; empty
  /// when not run).
  Eigen::MatrixXd segment_estimates;
  Eigen::VectorXd segment_std;

  /// Warnings for the user (spread against covariance, continuity not met,
  /// parameters at a bound, ...), one line each.
  std::vector<std::string> warnings;

  /// Node states per experiment (nodes x NumStates).
  std::vector<Eigen::MatrixXd> nodes;

  double global_time_s = 0.0;
  double solve_time_s = 0.0;
  double covariance_time_s = 0.0;

  CeresDetails ceres;
  GlobalDetails global;

  /// One line: termination, iterations, cost, time, fits.
  std::string BriefReport() const;
  /// BriefReport, the parameter table, fits and the Ceres report.
  std::string FullReport() const;
};

/// Estimates the free parameters of `model` from `experiments`.
/// @throws std::invalid_argument if options, model or parameters are invalid
///         (message from IsValid, naming the field or parameter), the
///         parameter set does not have the model's NumParameters() entries,
///         or an experiment fails ValidateDriveData (too short: fewer than
///         max(2 K, 10) samples; constant input; non-finite values).
/// A solver that does not converge is reported in the summary.
OutputErrorSummary EstimateOutputError(const DriveModelOptions& model,
                                       const ParameterSet& parameters,
                                       const std::vector<DriveData>& experiments,
                                       const OutputErrorOptions& options);

/// Fit of given parameters on another experiment (validation): the node
/// states are estimated with the parameters held fixed (their starting
/// values in `parameters`), then the prediction and free-run simulation fits
/// are computed as in EstimateOutputError.
/// @throws std::invalid_argument as EstimateOutputError.
ExperimentFit ValidateOutputError(const DriveModelOptions& model, const ParameterSet& parameters,
                                  const DriveData& experiment, const OutputErrorOptions& options);

// --- Access to the residuals (tests, diagnostics) ---------------------------

/// Node samples 0, K, 2K, ... (< n) of an experiment of n samples.
std::vector<Eigen::Index> ShootingNodes(Eigen::Index samples, int shooting_interval);

/// Node states estimated from the data: positions from the measured outputs
/// (intermediate stage from the load side), velocities from local quadratic
/// fits over +-5 samples. nodes x NumStates.
Eigen::MatrixXd InitialNodeStates(const DriveModelOptions& model,
                                  const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                  const DriveData& experiment, int shooting_interval);
/// The same for the model `options` select (TwoMassMotorEquation's two
/// states with motor_equation_only), every options.shooting_interval samples.
Eigen::MatrixXd InitialNodeStates(const DriveModelOptions& model,
                                  const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                  const DriveData& experiment, const OutputErrorOptions& options);

/// The unweighted-by-loss residual vector of one experiment (outputs of
/// interval 0, its continuity, outputs of interval 1, ...; whitened by
/// `noise_std`, one per output) at `parameters` (P, units) and `nodes`
/// (nodes x NumStates, units). With `jacobian`, also d residuals / d
/// [parameters, nodes row by row] by automatic differentiation
/// (residuals x (P + nodes * NumStates)).
Eigen::VectorXd OutputErrorResiduals(const DriveModelOptions& model,
                                     const Eigen::Ref<const Eigen::VectorXd>& parameters,
                                     const Eigen::Ref<const Eigen::MatrixXd>& nodes,
                                     const DriveData& experiment,
                                     const std::vector<double>& noise_std,
                                     const OutputErrorOptions& options,
                                     Eigen::MatrixXd* jacobian = nullptr);

/// The noise estimate used when OutputErrorOptions::output_noise_std is
/// empty: per column, sqrt(sum (y[k+1] - 2 y[k] + y[k-1])^2 / (6 (n - 2))),
/// exact in expectation for white noise on a signal whose second differences
/// are negligible; floored at 1e-9 of the column's range (and at 1e-300).
std::vector<double> EstimateNoiseStd(const Eigen::Ref<const Eigen::MatrixXd>& outputs);

}  // namespace ilc::identification
