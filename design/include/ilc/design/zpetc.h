#pragma once
// Non-causal inversion of a discrete SISO model, applied offline to a whole
// trial: the exact inverse (minimum-phase models), the zero-phase error
// tracking controller (ZPETC) and stable inversion (non-minimum-phase
// models).
//
// The model is G(z) = b * prod_i (z - z_i) / prod_j (z - p_j), n poles,
// m zeros, relative degree r = n - m >= 0, sample time Ts. Its zeros are
// split into the cancellable ones Z_s (|z_i| < cancellable_zero_radius) and
// the others Z_u, s = #Z_u. With B_s(z) = prod_{Z_s} (z - z_i),
// B_u(z) = prod_{Z_u} (z - z_i) and A(z) = prod_j (z - p_j):
//
// - kExact: F(z) = A(z) / (b B_s(z)) = G^-1(z); requires Z_u empty.
// - kZpetc (Tomizuka, "Zero phase error tracking algorithm for digital
//   control", ASME J. Dyn. Syst. Meas. Control 109, 1987, eq. 9):
//     F(z) = A(z) B_u(z^-1) / (b B_s(z) B_u(1)^2),
//   so that G(z) F(z) = B_u(z) B_u(z^-1) / B_u(1)^2 = |B_u(e^jw)|^2 / B_u(1)^2
//   on the unit circle: real and >= 0 (zero phase error at every frequency)
//   and 1 at DC. The gain error grows with frequency (for a zero at
//   z = -3.73, the ZOH sampling zero of a relative-degree-3 plant, it is
//   0.33 at Nyquist and 1 - 1e-5 at 2 Hz of 1 kHz). Requires B_u(1) != 0.
// - kStableInversion (Devasia, Chen, Paden, IEEE TAC 41(7), 1996, discrete
//   form): F(z) = G^-1(z) split into a causal part with the poles Z_s (run
//   forward in time) and an anti-causal part with the poles Z_u outside the
//   unit circle, prod_{Z_u} 1/(z - z_i) = prod (-1/z_i) / (1 - z/z_i), run
//   backward in time from the end of the trial. The result is the bounded
//   (two-sided) exact inverse: G u = y holds exactly for a signal that is
//   at rest long enough before and after the trial. Requires no zero on
//   the unit circle (|1 - |z_i|| > 1e-9); cancellable_zero_radius is not
//   used (every zero inside the unit circle goes into the causal part).
//
// All three are improper by d = n - #Z_s = r + s samples (the preview):
// F(z) = z^d F'(z) with F' proper; u[k] needs y up to y[k + d]. Apply
// realises F as second-order sections (ilc::SosFilter, built by
// ilc::ZpkToSos from the factored zeros and poles, never from expanded
// polynomials, which lose accuracy when poles cluster near z = 1 at 1 kHz),
// on the trial extended at both ends (see EndExtension): every section is
// started at its steady state and the extension is long enough for the
// sections' transients to decay to machine precision before the trial
// starts, so the result is that of the infinitely extended signal.

#include <Eigen/Core>
#include <string>

#include "ilc/core/filter.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"

namespace ilc::design {

enum class InversionMethod {
  kExact,            ///< G^-1; refuses a zero with |z| >= cancellable_zero_radius
  kZpetc,            ///< Tomizuka's ZPETC (zero phase, unit DC gain)
  kStableInversion,  ///< exact bounded inverse, anti-causal part run backward
};

/// The names of InversionMethod in configuration files and summaries.
inline constexpr EnumNames<InversionMethod, 3> kInversionMethodNames{
    {{InversionMethod::kZpetc, "zpetc"},
     {InversionMethod::kStableInversion, "stable_inversion"},
     {InversionMethod::kExact, "exact"}}};

/// How a trial is continued beyond its first and last sample before the
/// non-causal filter runs over it (the trial is y[0..N-1]).
enum class EndExtension {
  /// y[-k] = y[0], y[N-1+k] = y[N-1]: the trial starts and ends at rest.
  kHold,
  /// Point reflection y[-k] = 2 y[0] - y[k] (and likewise at the end, held
  /// beyond N-1 samples): continues slope and curvature sign smoothly, as
  /// scipy's filtfilt padtype='odd'; the choice for errors that do not end
  /// at rest.
  kOddReflection,
  /// y = 0 outside the trial.
  kZero,
};

/// The names of EndExtension in configuration files and summaries.
inline constexpr EnumNames<EndExtension, 3> kEndExtensionNames{
    {{EndExtension::kOddReflection, "odd_reflection"},
     {EndExtension::kHold, "hold"},
     {EndExtension::kZero, "zero"}}};

struct PlantInverseOptions {
  /// Which inverse; see the file comment.
  InversionMethod method = InversionMethod::kZpetc;

  /// Zeros with |z| < this radius are cancelled (become poles of the
  /// inverse); the others are treated by ZPETC's zero-phase factor. In
  /// (0, 1]. 1 cancels every stable zero; a smaller value (e.g. 0.9) keeps
  /// lightly damped zeros near z = -1 (the ZOH sampling zero of a
  /// relative-degree-2 plant) out of the inverse, whose pole there would
  /// ring at the Nyquist frequency. Used by kExact and kZpetc.
  double cancellable_zero_radius = 1.0;

  /// Continuation of the signal beyond the trial (see EndExtension).
  EndExtension extension = EndExtension::kOddReflection;

  /// Largest number of samples added at each end. The extension needed for
  /// the transients to decay to 1e-16 is ceil(log(1e-16) / log(rho)) + d,
  /// rho the largest pole radius of the causal and of the reversed
  /// anti-causal part; a model with poles of the inverse closer to the unit
  /// circle than this allows is still applied, with a start-up error
  /// ~ rho^max_extension. >= 1.
  int max_extension = 100000;

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// The non-causal inverse F of a discrete SISO model (see the file
/// comment), factored once and applied to any number of trials.
class PlantInverse {
 public:
  /// G = gain * prod (z - zeros_i) / prod (z - poles_j), sample time Ts.
  /// zeros and poles must be closed under conjugation; #zeros <= #poles.
  /// @throws std::invalid_argument if the options are invalid, Ts is not
  ///         > 0, gain is 0 or not finite, #zeros > #poles, a value is not
  ///         finite or has no conjugate, or the method cannot invert this
  ///         model: kExact with a zero outside the cancellable radius
  ///         (named in the message), kZpetc with an uncancelled zero at
  ///         z = 1 (B_u(1) = 0), kStableInversion with a zero on the unit
  ///         circle.
  PlantInverse(const Eigen::Ref<const Eigen::VectorXcd>& zeros,
               const Eigen::Ref<const Eigen::VectorXcd>& poles, double gain, double sample_time,
               const PlantInverseOptions& options = {});

  /// From a discrete transfer function in descending powers of z.
  /// @throws std::invalid_argument if it is invalid, continuous or
  ///         improper, plus the conditions above.
  static PlantInverse FromTransferFunction(const TransferFunction& model,
                                           const PlantInverseOptions& options = {});

  /// From a discrete SISO state-space model: poles = eig(A), zeros =
  /// ilc::Zeros (Rosenbrock pencil, accurate where the expanded numerator
  /// is not), gain = the first non-zero Markov parameter h_r = C A^(r-1) B.
  /// @throws std::invalid_argument if sys is not discrete SISO or is zero.
  static PlantInverse FromStateSpace(const StateSpace& model,
                                     const PlantInverseOptions& options = {});

  /// u = F y for a trial y (N samples); u has N samples. Allocates its work
  /// buffer (N + 2 x extension samples) once per call.
  /// @throws std::invalid_argument if y is empty or not finite.
  Eigen::VectorXd Apply(const Eigen::Ref<const Eigen::VectorXd>& y) const;

  /// F(exp(j 2 pi f Ts)) at each frequency (Hz), including the preview
  /// z^d. Computed from the factored form.
  Eigen::VectorXcd FrequencyResponse(const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const;

  /// The model's response G(exp(j 2 pi f Ts)), from the same factors.
  Eigen::VectorXcd ModelFrequencyResponse(
      const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const;

  InversionMethod method() const { return options_.method; }
  const PlantInverseOptions& options() const { return options_; }
  double sample_time() const { return sample_time_; }
  /// d = r + s, samples by which the inverse looks ahead.
  int preview() const { return preview_; }
  /// r = n - m of the model.
  int relative_degree() const { return relative_degree_; }
  /// Zeros of G that became poles of F (run causally).
  const Eigen::VectorXcd& cancelled_zeros() const { return cancelled_zeros_; }
  /// Zeros of G that F does not cancel: ZPETC's B_u, or stable inversion's
  /// anti-causal poles.
  const Eigen::VectorXcd& uncancelled_zeros() const { return uncancelled_zeros_; }
  /// Samples added at each end by Apply.
  int extension_length() const { return extension_length_; }

 private:
  PlantInverseOptions options_;
  double sample_time_ = 0.0;
  int preview_ = 0;
  int relative_degree_ = 0;
  int extension_length_ = 0;
  double gain_ = 1.0;  // of the model
  Eigen::VectorXcd zeros_, poles_, cancelled_zeros_, uncancelled_zeros_;
  SosFilter causal_;       // F' without the anti-causal part
  SosFilter anticausal_;   // in reversed time
  bool has_anticausal_ = false;
};

}  // namespace ilc::design
