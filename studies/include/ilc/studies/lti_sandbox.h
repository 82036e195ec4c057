#pragma once
// The LTI sandbox: a learning law tried on a linear plant before it touches
// a robot (`ilc lti CONFIG --out DIR`, docs/lti-sandbox.md).
//
// A discrete plant P with m inputs and p outputs, x[k+1] = A x[k] + B w[k],
// y[k] = C x[k] + D w[k], x[0] = 0, runs `trials` trials of N samples. Its
// input w is assembled from the reference r (N x p, one column per output)
// and the learned correction u_j (N x c):
//
//   w[k] = sum_i e_{ri} r_i[k] + sum_l e_{cl} u_{j,l}[k],
//
// ri = reference_inputs[i] (p entries, or none when the reference drives
// no input), cl = correction_inputs[l] (c entries); the same index in both
// lists means the correction is added to the reference. The error is
// e_j = r - y_j (N x p). Trial 0 is uncorrected (u_0 = 0); after each trial
// but the last the law computes u_{j+1} from (u_j, e_j) with the design
// model M (by default the plant), restricted to the correction inputs,
// M_c = (A_M, B_M[:, c], C_M, D_M[:, c]), and its lifted map G (lifted.h,
// sample-major supervectors):
//
//  - kNormOptimal: NormOptimalIlc (norm_optimal.h) with constant weights
//    Q (p x p), R and S (c x c), u_{j+1} = u_j + (G^T Q G + S + R)^-1
//    (G^T Q e_j - R u_j) (Amann, Owens, Rogers 1996, eq. 8).
//  - kConstrainedNormOptimal: the same with bounds on u, its rate and the
//    predicted output (NormOptimalConstraints), solved by the
//    interior-point backend (default) or Ipopt.
//  - kPlantInverse (SISO, c = p = 1): the serial law of serial_ilc.h,
//    u_{j+1} = Q [u_j + g L e_j] (or Q u_j + g L Q e_j), L = M_c^-1 by
//    exact inversion, ZPETC or stable inversion (zpetc.h), Q a Butterworth
//    low-pass or a continuous Q(s) discretized by ZOH, zero phase or causal.
//  - kGradient: u_{j+1} = u_j + step G^T e_j (steepest descent of
//    |e_{j+1}|^2 / 2; G^T applied by the backward adjoint simulation of
//    M_c, never as a dense matrix). Monotone on the model for
//    0 < step < 2 / sigma_max(G)^2.
//  - kPd: the PD-type law with a preview of d samples (d = 1 by default:
//    one-step preview, for a plant of relative degree 1),
//      u_{j+1}[k] = u_j[k] + Kp e_j[k+d] + Kd (e_j[k+d] - e_j[k+d-1]),
//    for k + d <= N - 1, u unchanged at the last d samples; Kp, Kd are c x p.
//
// The run stops early (kDiverged) if the error becomes non-finite or grows
// beyond 1e12 times the first trial's. The laws are the LearningLaw
// implementations of learning_law.h (SerialLaw, NormOptimalLaw,
// GradientLaw, PdLaw); the trials run in the trial loop of trial_loop.h
// with its LtiTrialPlant. The history of the run (LtiSandboxResult's errors
// and corrections) is allocated before the first trial and the loop reuses
// its work storage: with the norm-optimal law on the Riccati backend and
// the PD law a trial after the first allocates nothing, with the gradient
// law two state-sized vectors (the adjoint simulation).

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "ilc/io/config.h"
#include "ilc/core/lti.h"
#include "ilc/design/norm_optimal.h"
#include "ilc/design/serial_ilc.h"
#include "ilc/design/zpetc.h"

namespace ilc::studies {

enum class SandboxLawKind { kNormOptimal, kConstrainedNormOptimal, kPlantInverse, kGradient, kPd };
/// "norm-optimal", "constrained-norm-optimal", "plant-inverse", "gradient", "pd".
const char* ToString(SandboxLawKind kind);

/// The learning law and its parameters; only the fields of `kind` are used.
struct SandboxLaw {
  SandboxLawKind kind = SandboxLawKind::kNormOptimal;

  /// Norm-optimal: constant weights. Q is p x p (not zero), R and S are
  /// c x c; all symmetric positive semidefinite. An empty R or S is zero.
  Eigen::MatrixXd Q, R, S;
  /// Norm-optimal: the backend (solver.backend; config key `backend`:
  /// riccati by default, ipm by default for kConstrainedNormOptimal, which
  /// takes ipm or ipopt only) and its numerical options (config key
  /// `solver`, design_config.h's ParseSolverOptions).
  design::NormOptimalOptions solver;
  /// kConstrainedNormOptimal: the bounds (u_min, u_max, rate_min,
  /// rate_max: c entries; y_min, y_max: p entries; or empty).
  design::NormOptimalConstraints constraints;

  /// kPlantInverse: the learning gain g (> 0; config key learning_gain, as
  /// in the learning-design file), how the model is inverted, the Q filter
  /// and where Q acts; the defaults are those of the serial law
  /// (design::SerialIlcOptions, design::QFilterOptions: the paper's 2 Hz
  /// 5th-order zero-phase Butterworth).
  double gain = design::SerialIlcOptions{}.learning_gain;
  design::PlantInverseOptions inversion;
  design::QFilterOptions q_filter;
  design::LearningOrder order = design::SerialIlcOptions{}.order;

  /// kGradient: the step (> 0).
  double step = 0.0;

  /// kPd: c x p gains and the preview d >= 1 in samples.
  Eigen::MatrixXd kp, kd;
  int preview = 1;
};

/// A parsed sandbox configuration (see docs/lti-sandbox.md for the file).
struct LtiSandboxConfig {
  std::string name;
  std::string file;                             ///< the configuration file ("" if built in code)
  StateSpace plant;                             ///< discrete, m inputs, p outputs
  StateSpace model;                             ///< discrete, same sizes and sample time as plant
  Eigen::MatrixXd reference;                    ///< N x p, N >= 2
  std::filesystem::path reference_file;         ///< "" if given in code
  std::vector<Eigen::Index> reference_inputs;   ///< p entries or none, in [0, m)
  std::vector<Eigen::Index> correction_inputs;  ///< c >= 1 distinct entries in [0, m)
  SandboxLaw law;
  int trials = 10;  ///< >= 1; trial 0 is uncorrected
  /// Lines of the `law` key and of the design model's key (`model`, or
  /// `plant` without one) in `file`, for messages; 0 if built in code.
  std::size_t law_line = 0;
  std::size_t model_line = 0;

  Eigen::Index samples() const { return reference.rows(); }  ///< N
  Eigen::Index outputs() const { return plant.outputs(); }   ///< p
  Eigen::Index corrections() const {                         ///< c
    return static_cast<Eigen::Index>(correction_inputs.size());
  }
  double sample_time() const { return plant.sample_time; }  ///< Ts, s

  /// Every size, index and parameter agrees (the checks of the parser, for
  /// configurations built in code); otherwise false with the reason.
  bool IsValid(std::string* why) const;
};

/// M_c: the model restricted to the correction inputs (A, B[:, c], C, D[:, c]).
StateSpace CorrectionModel(const StateSpace& model, const std::vector<Eigen::Index>& inputs);

/// Parses a configuration from its root node. Relative reference paths are
/// resolved against the configuration file's directory.
/// @throws ilc::InputError naming the file, line and field: unknown or
///         missing keys, matrices of mismatched sizes (naming the matrix and
///         both sizes), an unstable Q(s), the reference CSV's columns not
///         matching the plant's outputs (or its time column the sample
///         time), input indices out of range or repeated, law parameters of
///         the wrong size or range, a model the inversion cannot invert.
LtiSandboxConfig ParseLtiSandboxConfig(const ConfigNode& root);

/// Reads and parses a configuration file. @throws ilc::InputError as above.
LtiSandboxConfig LoadLtiSandboxConfig(const std::filesystem::path& path);

/// What is valid but most likely not meant, one sentence each naming the
/// key: a single trial (the law never acts), a PD preview not shorter than
/// the trial (the law changes no input), a plant-inverse learning gain of
/// 2 or more (|1 - g| >= 1: the error does not shrink even with an exact
/// model). SandboxSummaryJson writes them under `warnings`.
std::vector<std::string> SandboxWarnings(const LtiSandboxConfig& config);

/// Outcome of a sandbox run.
struct LtiSandboxSummary {
  enum class Termination {
    kNotRun,     ///< RunLtiSandbox has not run
    kCompleted,  ///< all trials ran
    kLawFailed,  ///< a norm-optimal solve did not succeed; later trials not run
    kDiverged,   ///< the error became non-finite or exploded; later trials not run
  };
  Termination termination = Termination::kNotRun;
  std::string message;
  SandboxLawKind law = SandboxLawKind::kNormOptimal;
  int trials_run = 0;
  /// Per trial: |e_j|_2 over all samples and outputs, and
  /// |e_j|_2 / sqrt(N p).
  Eigen::VectorXd error_norms, error_rms;
  /// Per trial: |u_j|_2 of the correction applied.
  Eigen::VectorXd correction_norms;
  /// Norm-optimal laws: the setup and one summary per update.
  design::NormOptimalSetupSummary setup;
  std::vector<design::NormOptimalSummary> updates;
  /// Plant-inverse: the frequency-domain factor max_f |Q| |1 - g L P_c| on
  /// the plant's correction channel (serial_ilc.h, ConvergenceFactor) over
  /// 0..Nyquist; NaN for the other laws.
  double frequency_factor = std::numeric_limits<double>::quiet_NaN();
  /// Gradient and PD laws: sigma_max of the iteration operator
  /// I - L G_plant of the correction on the inputs that change the error
  /// (convergence.h, LiftedConvergence; Lanczos), < 1: the correction
  /// converges monotonically. NaN for the other laws or if not converged.
  double lifted_factor = std::numeric_limits<double>::quiet_NaN();
  double setup_time_s = 0.0;  ///< building the law
  double total_time_s = 0.0;  ///< the whole run

  /// Where a diverged run (kDiverged) diverged: its last trial, the first
  /// sample (0-based, in time order) holding a non-finite value and the
  /// signal holding it ("u_<input>" before "e_<output>" at one sample, the
  /// column names of corrections.csv and errors.csv), or, when every value
  /// is finite (the norm grew 10^12-fold or overflowed), the sample and
  /// output of the largest |e|. trial -1 otherwise.
  struct Divergence {
    int trial = -1;
    Eigen::Index sample = -1;
    double time_s = 0.0;  ///< sample * Ts, s
    std::string signal;
    double value = 0.0;   ///< the value there (NaN, +-Inf or the largest error)
    bool non_finite = false;
  };
  Divergence divergence;
  /// The last trial whose error and correction hold finite values only:
  /// what errors.csv and corrections.csv hold as the last trial; -1 if none
  /// (then they are not written).
  int last_finite_trial = -1;

  bool IsCompleted() const { return termination == Termination::kCompleted; }
  /// e.g. "plant-inverse: 10/10 trials, |e| 1.2e+00 -> 3.4e-06 (completed), 0.02 s".
  std::string BriefReport() const;
};
const char* ToString(LtiSandboxSummary::Termination termination);

struct LtiSandboxResult {
  LtiSandboxSummary summary;
  /// e_j (N x p) and u_j (N x c) of each trial run.
  std::vector<Eigen::MatrixXd> errors, corrections;
};

/// Called after each trial j (0-based) with the result so far.
using SandboxTrialCallback = std::function<void(int trial, const LtiSandboxResult& result)>;

/// Runs the trials of `config`.
/// @throws std::invalid_argument if !config.IsValid() (with the reason) or
///         the law cannot be built for the model (e.g. a singular
///         norm-optimal problem).
LtiSandboxResult RunLtiSandbox(const LtiSandboxConfig& config,
                               const SandboxTrialCallback& on_trial = {});

/// The summary as JSON: name, law (type and parameters), samples, outputs,
/// trials, error_norms, error_rms, correction_norms, termination, failed
/// (true unless completed), message, timings and the solver summaries; for
/// a diverged run also divergence (trial, sample, time_s, signal, value as
/// text) and last_logged_trial.
nlohmann::json SandboxSummaryJson(const LtiSandboxConfig& config, const LtiSandboxResult& result);

/// What WriteSandboxOutputs wrote.
struct SandboxOutputs {
  std::filesystem::path summary;      ///< DIR/summary.json
  std::filesystem::path errors;       ///< DIR/errors.csv: t, first and last error per output
  std::filesystem::path corrections;  ///< DIR/corrections.csv: t, last correction per input
  std::filesystem::path plot;         ///< DIR/errors.png (may be missing without gnuplot)
  std::string plot_report;            ///< PlotSummary::BriefReport()
};

/// Writes summary.json, errors.csv, corrections.csv and errors.png (error
/// norm against trial, log scale; first and last error against time) into
/// `dir` (created if missing), every file atomically. A plot that cannot be
/// rendered (no gnuplot) is reported in plot_report and summary.json, not
/// thrown. For a run that diverged the logs and the plot hold the finite
/// trials (the last is summary.last_finite_trial); with none, only
/// summary.json is written (errors, corrections and plot are then empty
/// paths). The folder is replaced whole either way.
/// @throws std::runtime_error if a file cannot be written.
SandboxOutputs WriteSandboxOutputs(const LtiSandboxConfig& config, const LtiSandboxResult& result,
                                   const std::filesystem::path& dir, bool quiet_plot = false);

}  // namespace ilc::studies
