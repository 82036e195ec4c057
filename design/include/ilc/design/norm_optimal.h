#pragma once
// Norm-optimal iterative learning control on lifted systems.
//
// Trial j applied u_j (supervector, N m entries) and measured the tracking
// error e_j = r - y_j (N p entries). The next input is u_{j+1} = u_j + du
// with du the minimiser of (Amann, Owens, Rogers, "Iterative learning
// control for discrete-time systems with exponential rate of convergence",
// IEE Proc. D 1996, eq. (8); Gunnarsson & Norrlöf 2001, eq. (5))
//
//   J(du) = ||e_{j+1}||_Q^2 + ||du||_S^2 + ||u_j + du||_R^2,
//   e_{j+1} = e_j - G du            (predicted error, G from lifted.h),
//
// whose unconstrained solution is the update law
//
//   du = (G^T Q G + S + R)^{-1} (G^T Q e_j - R u_j).
//
// With relative degree r and input delay d (s = r + d, see lifted.h) only
// the outputs y[s..N-1] are weighted and only the inputs u[0..N-s-1] are
// changed: the first s errors cannot be influenced and the last s inputs
// influence no error of the trial, so they are left as they are.
//
// The problem is solved with the states as variables, never forming the
// dense lifted matrices:
//  - kRiccati: the problem is an LQ tracking problem. Setup runs the
//    backward Riccati sweep once (O(N n^3); for LTI models with constant
//    weights it stops once the Riccati matrix is stationary and reuses the
//    stationary gain, so setup is O(n^3) times the transient length); each
//    Update is one backward sweep for the feed-forward term and one forward
//    simulation, O(N n^2), no allocation.
//  - kCholmod: the equality-constrained QP in (inputs, outputs, states) with
//    block-banded KKT matrix. Its dual-regularised form
//    H + rho E^T E (SPD, banded) is factored once by CHOLMOD (supernodal
//    LL^T); each Update solves the exact KKT system by iterative
//    refinement with that factor.
//  - kDenseReference: the dense normal equations above (LL^T of
//    G^T Q G + S + R). For tests and small N only: it is refused beyond
//    NormOptimalOptions::max_dense_entries.
//  - kIpopt: the QP with bounds (NormOptimalConstraints), solved by Ipopt
//    with exact constant sparse derivatives, warm started from the previous
//    trial. The only backend that accepts constraints. The trial is split
//    into blocks of M samples (ipopt_block_samples, default round(2 n / m));
//    a block's variables are its input changes and the state change at its
//    first sample, and the states inside it and its outputs are condensed
//    (linear in those variables), so the Hessian has one dense
//    (n + M m)-square block per block and the equality constraints are the
//    n state continuity rows between consecutive blocks. Compared with
//    every state and output as a variable this shrinks the KKT system Ipopt
//    factors each iteration from 2 n + 2 p + m to 2 n / M + m rows per
//    sample (46 to 4 at n = 20, m = p = 2, M = 20).
//  - kInteriorPoint ("ipm"): the same constrained QP by a primal-dual
//    interior-point method (Mehrotra's predictor-corrector, Mehrotra 1992)
//    on the LQ structure: every iteration's Newton system is solved by one
//    Riccati factorisation over the trial with the barrier's terms added to
//    the stage weights (Rao, Wright and Rawlings 1998; Frison and Diehl
//    2020, HPIPM), O(N (n + m)^3) per iteration and memory linear in N.
//    Rate bounds use an augmented state w_k = du_{k-1}; output bounds are
//    stage constraints on C x + D du. Rate and input bounds are checked for
//    feasibility exactly (per channel) before the iterations; other
//    infeasibility is detected from a Farkas direction of the multipliers
//    and reported as kInfeasible. Warm started from the previous trial's
//    multipliers.

#include <Eigen/Core>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ilc/core/enum_names.h"
#include "ilc/core/lti.h"
#include "ilc/design/lifted.h"

namespace ilc::design {

/// A weight on c channels over N samples: one c x c symmetric positive
/// semidefinite block per sample, given as a constant diagonal, a constant
/// block, a diagonal per sample, or a block per sample. A default-constructed
/// Weight is zero.
class Weight {
 public:
  Weight() = default;
  /// diag(d) at every sample. d: c entries, >= 0.
  static Weight Diagonal(const Eigen::Ref<const Eigen::VectorXd>& d);
  /// The same c x c block at every sample.
  static Weight Block(const Eigen::Ref<const Eigen::MatrixXd>& block);
  /// diag(d.col(k)) at sample k. d: c x N.
  static Weight DiagonalPerSample(const Eigen::Ref<const Eigen::MatrixXd>& d);
  /// blocks[k] at sample k; N blocks, each c x c.
  static Weight BlockPerSample(std::vector<Eigen::MatrixXd> blocks);

  bool IsZero() const { return blocks_.empty(); }
  bool IsConstant() const { return blocks_.size() <= 1; }
  /// The block at sample k (k is ignored for a constant weight). Not valid
  /// for a zero weight.
  const Eigen::MatrixXd& At(Eigen::Index k) const {
    return blocks_[blocks_.size() == 1 ? 0 : static_cast<std::size_t>(k)];
  }
  /// Checks sizes (c x c blocks, 1 or N of them), symmetry (relative 1e-12)
  /// and positive semidefiniteness (eigenvalues >= -1e-12 |block|).
  bool IsValid(Eigen::Index channels, Eigen::Index samples, std::string* why) const;

 private:
  std::vector<Eigen::MatrixXd> blocks_;  // empty (zero), 1 (constant) or N
};

/// Q on the errors (p channels), S on the trial-to-trial change du and R on
/// the input u_{j+1} (m channels each). All are indexed by sample: Q at
/// output sample k, S and R at input sample i.
struct NormOptimalWeights {
  Weight Q;  ///< on e_{j+1}[k], p x p, must not be zero
  Weight S;  ///< on u_{j+1}[i] - u_j[i], m x m
  Weight R;  ///< on u_{j+1}[i], m x m
};

/// Bounds for the constrained law (backends kIpopt and kInteriorPoint). Each vector is empty (no
/// bound) or has one entry per channel, with -inf / +inf for channels that
/// are not bounded. Units are those of u and y.
struct NormOptimalConstraints {
  /// u_min <= u_{j+1}[i] <= u_max (m entries each).
  Eigen::VectorXd u_min, u_max;
  /// rate_min <= u_{j+1}[i+1] - u_{j+1}[i] <= rate_max, per sample (not per
  /// second), m entries each.
  Eigen::VectorXd rate_min, rate_max;
  /// y_min <= y_{j+1}[k] <= y_max for the predicted outputs
  /// y_{j+1} = y_j + G du (p entries each); needs y_j in Update.
  Eigen::VectorXd y_min, y_max;

  bool empty() const {
    return u_min.size() == 0 && u_max.size() == 0 && rate_min.size() == 0 && rate_max.size() == 0 &&
           y_min.size() == 0 && y_max.size() == 0;
  }
  bool HasOutputBounds() const { return y_min.size() > 0 || y_max.size() > 0; }
  /// Sizes, no NaN, min <= max.
  bool IsValid(Eigen::Index inputs, Eigen::Index outputs, std::string* why) const;
};

enum class NormOptimalBackend { kRiccati, kCholmod, kDenseReference, kIpopt, kInteriorPoint };
/// The names of NormOptimalBackend in configuration files, summaries and
/// benchmarks.
inline constexpr EnumNames<NormOptimalBackend, 5> kNormOptimalBackendNames{
    {{NormOptimalBackend::kRiccati, "riccati"},
     {NormOptimalBackend::kCholmod, "cholmod"},
     {NormOptimalBackend::kDenseReference, "dense-reference"},
     {NormOptimalBackend::kIpopt, "ipopt"},
     {NormOptimalBackend::kInteriorPoint, "ipm"}}};
/// NameOf(kNormOptimalBackendNames, backend).
const char* ToString(NormOptimalBackend backend);

/// Options of NormOptimalIlc; the defaults suit most designs.
struct NormOptimalOptions {
  /// Which solver computes du; see the file comment.
  NormOptimalBackend backend = NormOptimalBackend::kRiccati;

  /// Also compute, after each Update, the predicted error norm |e_{j+1}|_2
  /// and (unconstrained problems) the relative optimality residual
  /// |grad|_inf / max(|G^T Q e_j|_inf, |G^T Q e_{j+1}|_inf, |(S+R) du|_inf,
  /// |R u_j|_inf) of grad = -G^T Q e_{j+1} + (S+R) du + R u_j, with three
  /// extra simulations, O(N n^2). Independent of the backend, so it certifies any of them.
  bool compute_residual = false;

  /// kRiccati: for an LTI model with constant weights the backward sweep
  /// stops when max|P_k - P_{k+1}| <= riccati_stationary_tolerance * max|P_k|
  /// and the stationary gain is reused for all earlier samples. 0 disables
  /// this. In [0, 1e-6].
  double riccati_stationary_tolerance = 1e-12;
  /// kRiccati with an LTV model or time-varying weights: Setup stores per
  /// sample one closed-loop block [A + B K, B; C + D K, D; K, I] and the
  /// factor L of the input block (about (n + p + m)(n + m) + m^2 doubles,
  /// padded to whole 64-byte lines: 4288 bytes at n = 20, m = p = 2) if
  /// these take at least riccati_pack_min_bytes in all; a trial then reads
  /// only them, one stream per sweep (at N = 1e4, n = 20 on the test
  /// machine: 1.8 against 2.1 ms per trial, for a Setup of 14 against
  /// 9.6 ms; benchmarks/README.md).
  /// Below, the trials sweep over the model and the gains, which then stay
  /// in the caches (the default, 16 MiB, is about where the test machine's
  /// read bandwidth drops to memory's). The same du up to rounding. 0: always;
  /// -1: never (less memory: 3.7 MB instead of 45 MB at N = 1e4). >= -1.
  Eigen::Index riccati_pack_min_bytes = Eigen::Index{16} << 20;

  /// kCholmod: dual regularisation rho = cholmod_penalty * (largest diagonal
  /// of the Hessian); > 0. Larger converges in fewer refinement steps but
  /// makes the factor less accurate.
  double cholmod_penalty = 1e6;
  /// kCholmod: refinement stops when the KKT residual is below
  /// cholmod_tolerance relative to the right-hand side; in (0, 1).
  double cholmod_tolerance = 1e-13;
  /// kCholmod: at most this many refinement steps per Update, >= 1.
  int cholmod_max_refinements = 30;

  /// kDenseReference: refused if G has more than this many entries.
  Eigen::Index max_dense_entries = 16'000'000;

  /// kInteriorPoint: the iterations stop when the reduced stationarity
  /// residual is below ipm_tolerance times its value at du = 0, the
  /// constraint residual below ipm_tolerance times the largest bound (at
  /// least 1), the largest complementarity product below ipm_tolerance
  /// times both scales and the duality gap (their sum) below ipm_tolerance
  /// times max(1, |objective|). In (0, 1e-2].
  double ipm_tolerance = 1e-10;
  /// kInteriorPoint: maximum iterations per Update, >= 1.
  int ipm_max_iterations = 100;
  /// kInteriorPoint: start each trial after the first from the previous
  /// trial's multipliers (the previous solution is du = 0 in the next
  /// trial's variables) with slacks pushed less into the interior.
  bool ipm_warm_start = true;

  /// kIpopt: convergence tolerance ("tol"), > 0.
  double ipopt_tolerance = 1e-9;
  /// kIpopt: maximum iterations per Update, >= 1.
  int ipopt_max_iterations = 500;
  /// kIpopt: start each trial after the first from the previous trial's
  /// solution and multipliers (warm_start_init_point).
  bool ipopt_warm_start = true;
  /// kIpopt: cold starts (the first trial, or ipopt_warm_start = false) use
  /// Mehrotra's predictor-corrector (mehrotra_algorithm, adaptive mu) for at
  /// most 40 iterations; if it does not succeed, the solve is repeated with
  /// the monotone barrier method and filter line search, whose restoration
  /// phase detects infeasibility. Summary iterations count both. false: only
  /// the latter.
  bool ipopt_mehrotra = true;
  /// kIpopt: Ipopt's print_level (0 prints nothing), in [0, 12].
  int ipopt_print_level = 0;
  /// kIpopt: samples per block of the condensed QP (see the file comment);
  /// 0 chooses round(2 n / m). >= 0.
  int ipopt_block_samples = 0;
  /// kIpopt: Ipopt's linear solver (e.g. "mumps", "ma27").
  std::string ipopt_linear_solver = "mumps";
  /// kIpopt: further Ipopt options by name with their values as text
  /// (e.g. {"bound_relax_factor", "0"}, {"mu_strategy", "monotone"}),
  /// applied after the ones above; each is read as the type Ipopt registers
  /// for it (number, integer or string) and checked by CheckIpoptOption.
  std::map<std::string, std::string> ipopt_options;

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// What one Setup did.
struct NormOptimalSetupSummary {
  NormOptimalBackend backend = NormOptimalBackend::kRiccati;
  double time_s = 0.0;               ///< wall time of Setup
  Eigen::Index variables = 0;        ///< free inputs (N - s) m
  Eigen::Index factor_nonzeros = 0;  ///< kCholmod: nnz(L); kDenseReference: entries of the factor
  /// kRiccati: stages whose gain was computed (the rest reuse the stationary one).
  Eigen::Index riccati_stages = 0;
  std::string BriefReport() const;
};

/// Outcome of one Update.
struct NormOptimalSummary {
  enum class Termination {
    kNotRun,         ///< Update has not run
    kSolved,         ///< du is the optimum (to the backend's tolerance)
    kMaxIterations,  ///< iteration limit reached; du is the last iterate
    kInfeasible,     ///< the constraints admit no u_{j+1}; u_{j+1} = u_j
    kFailed          ///< numerical failure; u_{j+1} = u_j
  };
  /// Ipopt's own outcome (kIpopt only).
  struct IpoptDetails {
    int status = -1;          ///< Ipopt::SolverReturn, -1 if not run
    std::string status_name;  ///< e.g. "SUCCESS", "LOCAL_INFEASIBILITY"
    int iterations = 0;
    double objective = std::numeric_limits<double>::quiet_NaN();  ///< J(du) minus a constant
    double complementarity = std::numeric_limits<double>::quiet_NaN();
    bool warm_started = false;
  };

  /// The interior-point method's own outcome (kInteriorPoint only).
  struct InteriorPointDetails {
    std::string status_name;  ///< "SOLVED", "INFEASIBLE", "MAX_ITERATIONS", "FAILED"
    int iterations = 0;
    /// 1/2 z^T H z - g^T z at the solution, as IpoptDetails::objective.
    double objective = std::numeric_limits<double>::quiet_NaN();
    /// Largest complementarity product lambda_i s_i over the bound sides.
    double complementarity = std::numeric_limits<double>::quiet_NaN();
    /// Largest constraint residual |a^T z - bound - s| (units of the bounds).
    double primal_residual = std::numeric_limits<double>::quiet_NaN();
    /// Largest reduced stationarity residual (units of the gradient).
    double dual_residual = std::numeric_limits<double>::quiet_NaN();
    bool warm_started = false;
  };

  Termination termination = Termination::kNotRun;
  NormOptimalBackend backend = NormOptimalBackend::kRiccati;
  std::string message;
  /// Refinement steps (kCholmod), Ipopt or interior-point iterations, 0 for direct solves.
  int iterations = 0;
  /// Relative optimality residual: kCholmod the KKT residual; kIpopt the
  /// scaled dual infeasibility; kInteriorPoint the reduced stationarity
  /// residual relative to its value at du = 0; others (and kCholmod) with compute_residual
  /// the relative gradient norm. NaN if not computed.
  double residual = std::numeric_limits<double>::quiet_NaN();
  /// Largest violation of the equality and inequality constraints (kIpopt,
  /// unscaled; kInteriorPoint the constraint residual), NaN otherwise.
  double primal_infeasibility = std::numeric_limits<double>::quiet_NaN();
  /// Largest dual infeasibility (kIpopt, unscaled; kInteriorPoint the
  /// reduced stationarity residual), NaN otherwise.
  double dual_infeasibility = std::numeric_limits<double>::quiet_NaN();
  /// |e_{j+1}|_2 predicted; only with compute_residual. NaN otherwise.
  double predicted_error_norm = std::numeric_limits<double>::quiet_NaN();
  double time_s = 0.0;  ///< wall time of Update
  IpoptDetails ipopt;
  InteriorPointDetails interior_point;

  bool IsSolved() const { return termination == Termination::kSolved; }
  std::string BriefReport() const;
};
const char* ToString(NormOptimalSummary::Termination termination);

/// The norm-optimal learning law. Usage (the init -> solve -> update pattern):
///
///   NormOptimalIlc ilc(options);
///   ilc.Setup(lifted, weights);                 // factor once
///   for each trial j: summary = ilc.Update(u_j, e_j, &u_next);
///
/// Not thread-safe; one instance per learning loop.
/// Whether Ipopt registers an option `name` and `value` (text) is a valid
/// setting of it: a number in its range, an integer in its range, or one of
/// its string values. False with the reason in *why (an unknown name, the
/// expected type and range, the allowed values).
bool CheckIpoptOption(const std::string& name, const std::string& value, std::string* why);

class NormOptimalIlc {
 public:
  /// @throws std::invalid_argument naming the field if options are invalid.
  explicit NormOptimalIlc(NormOptimalOptions options = {});
  ~NormOptimalIlc();
  NormOptimalIlc(NormOptimalIlc&&) noexcept;
  NormOptimalIlc& operator=(NormOptimalIlc&&) noexcept;
  NormOptimalIlc(const NormOptimalIlc&) = delete;
  NormOptimalIlc& operator=(const NormOptimalIlc&) = delete;

  /// Prepares the law for `system` and factors it once. Any previous setup
  /// (and warm-start state) is discarded.
  /// @throws std::invalid_argument if weights or constraints are invalid for
  ///         the system's sizes, Q is zero, constraints are given to a
  ///         backend other than kIpopt or kInteriorPoint, the dense reference would exceed
  ///         max_dense_entries, or the problem is singular (some input
  ///         changes no weighted error and is not weighted by S or R).
  NormOptimalSetupSummary Setup(const LiftedSystem& system, const NormOptimalWeights& weights,
                                const NormOptimalConstraints& constraints = {});
  /// Same for an LTI model over `samples` samples, lifted with `lifting`.
  NormOptimalSetupSummary Setup(const StateSpace& model, Eigen::Index samples,
                                const NormOptimalWeights& weights,
                                const NormOptimalConstraints& constraints = {},
                                const LiftedSystemOptions& lifting = {});

  /// Computes u_{j+1} from trial j's input u_j (N m) and error e_j (N p).
  /// On kInfeasible or kFailed, *u_next = u_j.
  /// @throws std::invalid_argument if Setup was not called, sizes are wrong,
  ///         inputs hold NaN, or output bounds are set (use the overload
  ///         with y_j).
  NormOptimalSummary Update(const Eigen::Ref<const Eigen::VectorXd>& u_j,
                            const Eigen::Ref<const Eigen::VectorXd>& e_j, Eigen::VectorXd* u_next);
  /// Same with trial j's measured output y_j (N p), needed for output bounds.
  NormOptimalSummary Update(const Eigen::Ref<const Eigen::VectorXd>& u_j,
                            const Eigen::Ref<const Eigen::VectorXd>& e_j,
                            const Eigen::Ref<const Eigen::VectorXd>& y_j, Eigen::VectorXd* u_next);

  /// Forgets the warm-start state (kIpopt, kInteriorPoint); the next Update starts cold.
  void ResetWarmStart();

  const NormOptimalOptions& options() const { return options_; }
  /// @throws std::logic_error before Setup.
  const LiftedSystem& system() const;

 private:
  struct Impl;
  NormOptimalOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ilc::design
