#pragma once
// Linear time-invariant models (SISO and MIMO): validation, discretization,
// interconnection, simulation, Markov parameters, poles and zeros,
// frequency response, stability and DC gain.
//
// Conventions. A system has n states, m inputs and p outputs. Frequencies
// are in Hz; sample times in seconds. Every function that takes a system
// validates it first (ValidateStateSpace) and so may throw
// std::invalid_argument for an inconsistent or non-finite system; this is
// not repeated under each @throws below.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ilc {

/// x' = A x + B u, y = C x + D u (continuous, sample_time == 0) or
/// x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] (discrete, sample_time > 0, seconds).
/// Sizes: A n x n, B n x m, C p x n, D p x m.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  double sample_time = 0.0;  ///< s; 0 means continuous time

  Eigen::Index states() const { return A.rows(); }
  Eigen::Index inputs() const { return B.cols(); }
  Eigen::Index outputs() const { return C.rows(); }
  bool IsDiscrete() const { return sample_time > 0.0; }
};

// ---------------------------------------------------------------------------
// Construction and validation

/// A static gain y = D u (no states), continuous unless sample_time > 0.
StateSpace StaticGain(const Eigen::Ref<const Eigen::MatrixXd>& D, double sample_time = 0.0);

/// True if the sizes agree (A n x n, B n x m, C p x n, D p x m), all
/// entries are finite and sample_time is finite and >= 0. Otherwise false,
/// and *why (if not null) names the matrix, its size and what was expected.
bool IsValid(const StateSpace& sys, std::string* why = nullptr);

/// @throws std::invalid_argument with the message of IsValid, prefixed by
///         `name` (e.g. "plant: B is 3x1 but A is 2x2, expected B with 2 rows").
void ValidateStateSpace(const StateSpace& sys, const std::string& name = "system");

// ---------------------------------------------------------------------------
// Discretization

enum class DiscretizationMethod {
  /// Zero-order hold: exp([[A, B], [0, 0]] Ts) = [[Ad, Bd], [0, I]],
  /// Cd = C, Dd = D. Exact for piecewise-constant inputs.
  kZeroOrderHold,
  /// Tustin / bilinear transform s = (2/Ts) (z - 1)/(z + 1), realized as
  /// scipy.signal.cont2discrete(..., method='bilinear'):
  /// M = I - A Ts/2, Ad = M^-1 (I + A Ts/2), Bd = M^-1 B Ts,
  /// Cd = C M^-1, Dd = D + C M^-1 B Ts/2.
  kTustin,
};

struct DiscretizationOptions {
  /// How the continuous model is mapped to discrete time.
  DiscretizationMethod method = DiscretizationMethod::kZeroOrderHold;

  /// Tustin only: frequency in Hz at which the discrete frequency response
  /// equals the continuous one exactly (prewarping). 0 disables
  /// prewarping. With prewarping the transform is
  /// s = (w / tan(w Ts / 2)) (z - 1)/(z + 1), w = 2 pi f, i.e. the formulas
  /// above with Ts replaced by 2 tan(w Ts/2)/w. Must be >= 0 and below the
  /// Nyquist frequency 1/(2 Ts).
  double prewarp_frequency_hz = 0.0;

  /// Checks the fields on their own (the Nyquist bound is checked by
  /// Discretize, which knows Ts).
  bool IsValid(std::string* why) const;
};

/// Discrete equivalent of a continuous system at sample time `sample_time` (s).
/// @throws std::invalid_argument if sys is already discrete, sample_time is
///         not positive and finite, the options are invalid, the prewarp
///         frequency is not below Nyquist, or (Tustin) I - A Ts/2 is
///         singular (a pole at s = 2/Ts).
StateSpace Discretize(const StateSpace& sys, double sample_time,
                      const DiscretizationOptions& options = {});

/// Continuous system whose discretization by `method` is `sys` (inverse of
/// Discretize). ZOH: the principal matrix logarithm of [[Ad, Bd], [0, I]]
/// divided by Ts; Tustin: the inverse bilinear map (no prewarping).
/// @throws std::invalid_argument if sys is continuous, or (ZOH) Ad has an
///         eigenvalue on the closed negative real axis (no real logarithm),
///         or (Tustin) I + Ad is singular (a pole at z = -1).
StateSpace ContinuousFromDiscrete(
    const StateSpace& sys, DiscretizationMethod method = DiscretizationMethod::kZeroOrderHold);

// ---------------------------------------------------------------------------
// Interconnection. Both systems must have the same sample time (both
// continuous, or both discrete with sample times equal to 1e-12 relative);
// otherwise std::invalid_argument names both sample times.

/// y = G2(G1(u)), i.e. the product G2 * G1. State x = [x1; x2]:
/// A = [[A1, 0], [B2 C1, A2]], B = [B1; B2 D1], C = [D2 C1, C2], D = D2 D1.
/// @throws std::invalid_argument if outputs(g1) != inputs(g2).
StateSpace Series(const StateSpace& g1, const StateSpace& g2);

/// y = G1(u) + G2(u). State x = [x1; x2].
/// @throws std::invalid_argument unless both have the same inputs and outputs.
StateSpace Parallel(const StateSpace& g1, const StateSpace& g2);

enum class FeedbackSign { kNegative, kPositive };

/// Closed loop y = G(e), e = r -/+ H(y) (kNegative: e = r - H y), input r,
/// output y, state x = [x_g; x_h]. With s = -1 (negative) or +1 and
/// E = (I - s D_h D_g)^-1:
/// A = [[A_g + s B_g E D_h C_g, s B_g E C_h],
///      [B_h (C_g + s D_g E D_h C_g), A_h + s B_h D_g E C_h]],
/// B = [B_g E; B_h D_g E], C = [C_g + s D_g E D_h C_g, s D_g E C_h], D = D_g E.
/// @throws std::invalid_argument if the sizes do not chain
///         (inputs(h) == outputs(g), outputs(h) == inputs(g)) or
///         I - s D_h D_g is singular (an algebraic loop, e.g. I + D_g D_h
///         singular for negative feedback).
StateSpace Feedback(const StateSpace& g, const StateSpace& h,
                    FeedbackSign sign = FeedbackSign::kNegative);

/// Unity feedback (H = I). @throws std::invalid_argument unless g is square.
StateSpace Feedback(const StateSpace& g, FeedbackSign sign = FeedbackSign::kNegative);

/// Block-diagonal: inputs [u1; u2], outputs [y1; y2], states [x1; x2].
StateSpace Append(const StateSpace& g1, const StateSpace& g2);

// ---------------------------------------------------------------------------
// Simulation and Markov parameters (discrete systems)

/// Response of a discrete system to the input sequence u (N x m, row k is
/// u[k]) from the initial state x0 (n; zero if empty). Returns y (N x p,
/// row k is y[k]). Equivalent to scipy.signal.dlsim. Does not allocate per
/// step (see LtiSimulator in lti_simulator.h for a reusable workspace).
/// If x_final is not null it receives x[N].
/// @throws std::invalid_argument if sys is continuous or u / x0 have the
///         wrong number of columns / entries.
Eigen::MatrixXd Simulate(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& u,
                         const Eigen::Ref<const Eigen::VectorXd>& x0 = Eigen::VectorXd(),
                         Eigen::VectorXd* x_final = nullptr);

/// Markov parameters h_0 = D, h_k = C A^(k-1) B for k = 1..K (K + 1
/// matrices, each p x m). For a discrete system these are the impulse
/// response; for a continuous one the coefficients of the expansion
/// G(s) = sum_k h_k s^-k. @throws std::invalid_argument if K < 0.
std::vector<Eigen::MatrixXd> MarkovParameters(const StateSpace& sys, int K);

/// Relative degree r: the index of the first Markov parameter h_r that is
/// not zero, i.e. ||h_r||_F > tolerance * max_{k<=n} ||h_k||_F. For SISO
/// discrete systems this is the input-output delay in samples that lifted
/// ILC designs shift by; for MIMO it is the smallest delay over all
/// channels. Always r <= n (Cayley-Hamilton).
/// @throws std::invalid_argument if every h_0..h_n is zero (the zero
///         system has no relative degree) or tolerance is not in [0, 1).
int RelativeDegree(const StateSpace& sys, double tolerance = 1e-12);

// ---------------------------------------------------------------------------
// Poles, zeros, frequency response

/// Eigenvalues of A (n).
Eigen::VectorXcd Poles(const StateSpace& sys);

/// Finite invariant (transmission) zeros: the values z at which the
/// Rosenbrock system matrix [[A - z I, B], [C, D]] loses rank below its
/// normal rank. Computed by the Emami-Naeini & Van Dooren reduction
/// (Automatica 18(4), 1982): orthogonal compressions remove the infinite
/// zeros, then the QZ algorithm (Eigen::GeneralizedEigenSolver) solves the
/// remaining regular pencil. Works for square and non-square systems; for
/// SISO these are the roots of the numerator of the transfer function
/// (including zeros cancelled by poles of a non-minimal realization).
/// Complex zeros come in exact conjugate pairs.
Eigen::VectorXcd Zeros(const StateSpace& sys);

/// Frequency response G at each frequency f_i (Hz): continuous
/// G = C (sI - A)^-1 B + D with s = j 2 pi f, discrete with
/// z = exp(j 2 pi f Ts). Each entry is p x m complex; computed by an LU
/// solve with (sI - A), never by inversion.
/// @throws std::invalid_argument if a frequency is not finite or is a pole
///         (sI - A singular).
std::vector<Eigen::MatrixXcd> FrequencyResponse(
    const StateSpace& sys, const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz);

/// Asymptotic stability: all poles satisfy Re(p) < -margin (continuous) or
/// |p| < 1 - margin (discrete). margin >= 0.
bool IsStable(const StateSpace& sys, double margin = 0.0);

/// Steady-state gain (p x m): continuous D - C A^-1 B, discrete
/// D + C (I - A)^-1 B.
/// @throws std::invalid_argument if there is a pole at s = 0 / z = 1.
Eigen::MatrixXd DcGain(const StateSpace& sys);

}  // namespace ilc
