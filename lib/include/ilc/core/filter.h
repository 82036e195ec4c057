#pragma once
// Discrete-time linear filters: second-order sections (SOS) and SISO
// transfer functions in z^-1, applied causally or forward-backward
// (zero phase), column by column on N x k signals.
//
// Conventions (the same as scipy.signal, so results can be checked
// against sosfilt / sosfiltfilt / lfilter / filtfilt):
// - A signal is an N x k matrix: N samples (rows, oldest first) of k
//   independent channels (columns). Every channel is filtered by the same
//   filter.
// - Second-order sections are the rows [b0 b1 b2 a0 a1 a2] of an
//   n_sections x 6 matrix; section s is
//     H_s(z) = (b0 + b1 z^-1 + b2 z^-2) / (a0 + a1 z^-1 + a2 z^-2)
//   and the filter is H(z) = prod_s H_s(z). Rows are stored normalised so
//   that a0 = 1.
// - A transfer function is b(z^-1) / a(z^-1) with
//   b = [b0 ... b_nb], a = [a0 ... a_na] (coefficients of z^0, z^-1, ...).
// - Both are realised in direct form II transposed. The filter state of one
//   channel is a column of delays: for SOS 2 per section, in the order
//   [z0 of section 0, z1 of section 0, z0 of section 1, ...] (scipy's zi of
//   shape (n_sections, 2) read row by row); for a transfer function
//   max(nb, na) delays (scipy's lfilter zi). States of k channels are the k
//   columns of a matrix.
// - Frequencies are in Hz; each filter carries its sample rate (Hz).
//
// Filtering into a caller-provided output (the Filter and Step overloads
// taking Eigen::Ref<Eigen::MatrixXd> outputs) allocates nothing; the
// overloads returning a matrix (Filter, FiltFilt) allocate the result and a
// few work vectors once per call, never per sample.

#include <Eigen/Core>
#include <string>

#include "ilc/core/enum_names.h"

namespace ilc {

/// Extension of the signal at both ends before forward-backward filtering
/// (scipy's padtype).
enum class PadType {
  kOdd,       ///< 2 x[0] - x[m], point reflection about the end sample (scipy default)
  kEven,      ///< x[m], mirror about the end sample
  kConstant,  ///< the end sample repeated
  kNone,      ///< no extension (the pad length is ignored)
};

/// The names of PadType in configuration files and summaries.
inline constexpr EnumNames<PadType, 4> kPadTypeNames{{{PadType::kConstant, "constant"},
                                                      {PadType::kOdd, "odd"},
                                                      {PadType::kEven, "even"},
                                                      {PadType::kNone, "none"}}};

/// Options of forward-backward (zero-phase) filtering.
struct FiltFiltOptions {
  /// How the signal is extended at both ends.
  PadType pad_type = PadType::kOdd;

  /// Samples added at each end; -1 means the filter's default
  /// (SosFilter::DefaultPadLength(), TransferFunctionFilter::DefaultPadLength(),
  /// the same as scipy's sosfiltfilt / filtfilt). The signal must have more
  /// samples than this (unless pad_type is kNone).
  int pad_length = -1;

  /// True if the options are usable; otherwise names the field in *why.
  bool IsValid(std::string* why) const;
};

class TransferFunctionFilter;

/// A cascade of second-order sections with its sample rate.
///
/// Causal filtering (Filter) is scipy.signal.sosfilt; forward-backward
/// filtering (FiltFilt) with default options is scipy.signal.sosfiltfilt:
/// odd extension by DefaultPadLength() samples, each pass started from the
/// steady state SteadyStateInitialConditions() scaled by the first sample
/// of that pass, and the extension cut off again. The result has the
/// magnitude response |H|^2 and zero phase.
class SosFilter {
 public:
  /// The identity filter (one section [1 0 0 1 0 0]) at 1 Hz.
  SosFilter();

  /// @param sections n_sections x 6, rows [b0 b1 b2 a0 a1 a2], n_sections >= 1.
  ///        Each row is divided by its a0.
  /// @param sample_rate_hz sample rate in Hz, finite and > 0.
  /// @throws std::invalid_argument if sections is not n x 6 with n >= 1, has
  ///         a non-finite entry or a0 == 0 in some row, or the sample rate
  ///         is not finite and positive.
  SosFilter(const Eigen::Ref<const Eigen::MatrixXd>& sections, double sample_rate_hz);

  /// n_sections x 6, rows [b0 b1 b2 1 a1 a2].
  const Eigen::MatrixXd& sections() const { return sections_; }
  Eigen::Index num_sections() const { return sections_.rows(); }
  double sample_rate_hz() const { return sample_rate_hz_; }
  /// Length of the state of one channel: 2 * num_sections().
  Eigen::Index state_size() const { return 2 * sections_.rows(); }

  /// H(z = 1) = prod_s (b0 + b1 + b2) / (1 + a1 + a2).
  double DcGain() const;

  /// H(exp(j 2 pi f / fs)) for each f (Hz) in frequencies_hz (scipy's
  /// sosfreqz(sos, worN=frequencies_hz, fs=fs)[1]). Any real f is accepted.
  Eigen::VectorXcd FrequencyResponse(const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const;

  /// scipy.signal.sosfilt_zi: the state (length state_size()) of the filter
  /// after an infinitely long unit step input, section by section. Scaled
  /// by x[0] it starts the filter without transient on a signal that begins
  /// at a constant x[0].
  /// @throws std::invalid_argument if some section has a pole at z = 1
  ///         (1 + a1 + a2 == 0), which has no steady state.
  Eigen::VectorXd SteadyStateInitialConditions() const;

  /// Causal filtering from zero initial state. x is N x k; returns N x k.
  Eigen::MatrixXd Filter(const Eigen::Ref<const Eigen::MatrixXd>& x) const;

  /// Causal filtering from and into `state` (state_size() x k; on return
  /// the final state, so consecutive blocks chain seamlessly). y must be
  /// N x k like x and may be the same matrix as x. Allocates nothing.
  /// @throws std::invalid_argument on size mismatch (sizes in the message).
  void Filter(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Ref<Eigen::MatrixXd> y,
              Eigen::Ref<Eigen::MatrixXd> state) const;

  /// One sample of k channels: x and y have k entries, state is
  /// state_size() x k. For sample-by-sample use in simulation loops;
  /// allocates nothing when x is contiguous (a vector or a column segment;
  /// a row of a column-major matrix is copied by Eigen::Ref).
  void Step(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y,
            Eigen::Ref<Eigen::MatrixXd> state) const;

  /// scipy's default sosfiltfilt pad length:
  /// 3 * (2 n_sections + 1 - min(#sections with b2 == 0, #sections with a2 == 0)).
  int DefaultPadLength() const;

  /// Zero-phase forward-backward filtering of the N x k signal x.
  /// @throws std::invalid_argument if options are invalid or x has
  ///         N <= pad length samples (the message names both numbers).
  Eigen::MatrixXd FiltFilt(const Eigen::Ref<const Eigen::MatrixXd>& x,
                           const FiltFiltOptions& options = {}) const;

  /// The same polynomial b / a (scipy's sos2tf): products of the sections'
  /// numerators and denominators, each of length 2 n_sections + 1. Meant
  /// for small orders: the expanded polynomial loses relative accuracy
  /// quickly as the order grows and the poles cluster (e.g. an 8th-order
  /// low-pass at 1/500 of the sample rate); keep sections for filtering.
  TransferFunctionFilter ToTransferFunction() const;

 private:
  Eigen::MatrixXd sections_;
  double sample_rate_hz_ = 1.0;
};

/// A SISO transfer function b(z^-1) / a(z^-1) with its sample rate.
///
/// Filter is scipy.signal.lfilter; FiltFilt with default options is
/// scipy.signal.filtfilt (method "pad"): odd extension by
/// DefaultPadLength() = 3 max(len(b), len(a)) samples and initial states
/// from SteadyStateInitialConditions() (lfilter_zi).
class TransferFunctionFilter {
 public:
  /// The identity b = [1], a = [1] at 1 Hz.
  TransferFunctionFilter();

  /// @param b numerator coefficients of z^0, z^-1, ... (at least one).
  /// @param a denominator coefficients of z^0, z^-1, ..., a[0] != 0.
  ///        Both are divided by a[0].
  /// @param sample_rate_hz finite and > 0.
  /// @throws std::invalid_argument naming b, a or sample_rate_hz if empty,
  ///         non-finite, a[0] == 0 or the rate is not positive.
  TransferFunctionFilter(const Eigen::Ref<const Eigen::VectorXd>& b,
                         const Eigen::Ref<const Eigen::VectorXd>& a, double sample_rate_hz);

  /// Normalised numerator (a[0] == 1), as long as given.
  const Eigen::VectorXd& numerator() const { return b_; }
  /// Normalised denominator, a[0] == 1, as long as given.
  const Eigen::VectorXd& denominator() const { return a_; }
  double sample_rate_hz() const { return sample_rate_hz_; }
  /// Delays per channel: max(len(b), len(a)) - 1.
  Eigen::Index state_size() const { return bp_.size() - 1; }

  /// H(1) = sum(b) / sum(a).
  double DcGain() const;

  /// H(exp(j 2 pi f / fs)) for each f (Hz) (scipy's freqz(b, a, worN=f, fs=fs)[1]).
  Eigen::VectorXcd FrequencyResponse(const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const;

  /// scipy.signal.lfilter_zi: the state (length state_size()) after an
  /// infinitely long unit step input.
  /// @throws std::invalid_argument if sum(a) == 0 (pole at z = 1).
  Eigen::VectorXd SteadyStateInitialConditions() const;

  /// Causal filtering from zero initial state; x is N x k.
  Eigen::MatrixXd Filter(const Eigen::Ref<const Eigen::MatrixXd>& x) const;

  /// Causal filtering from and into state (state_size() x k); y is N x k
  /// and may be x. Allocates nothing.
  void Filter(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Ref<Eigen::MatrixXd> y,
              Eigen::Ref<Eigen::MatrixXd> state) const;

  /// One sample of k channels (see SosFilter::Step).
  void Step(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y,
            Eigen::Ref<Eigen::MatrixXd> state) const;

  /// scipy's default filtfilt pad length: 3 max(len(b), len(a)).
  int DefaultPadLength() const;

  /// Zero-phase forward-backward filtering of the N x k signal x.
  /// @throws std::invalid_argument if options are invalid or N <= pad length.
  Eigen::MatrixXd FiltFilt(const Eigen::Ref<const Eigen::MatrixXd>& x,
                           const FiltFiltOptions& options = {}) const;

 private:
  Eigen::VectorXd b_, a_;    // normalised, as given
  Eigen::VectorXd bp_, ap_;  // zero-padded to the same length
  double sample_rate_hz_ = 1.0;
};

/// A zero-phase filtered signal and its time derivatives, each N x k.
struct FilteredDerivatives {
  Eigen::MatrixXd value;   ///< FiltFilt(x), units of x
  Eigen::MatrixXd first;   ///< d/dt of value, units of x per second
  Eigen::MatrixXd second;  ///< d^2/dt^2 of value, units of x per second^2
};

/// Smooths x by zero-phase filtering (filter.FiltFilt) and differentiates
/// the result with FirstDerivative / SecondDerivative at the filter's
/// sample period. Meant for q, q', q'' from noisy positions: the low-pass
/// must remove the noise that differencing amplifies (by about
/// (2 pi f / fs)^-1 and ^-2 at frequency f).
/// @throws std::invalid_argument as FiltFilt, or if x has fewer than 4 rows.
FilteredDerivatives FilterAndDifferentiate(const SosFilter& filter,
                                           const Eigen::Ref<const Eigen::MatrixXd>& x,
                                           const FiltFiltOptions& options = {});

/// First derivative of each column of the N x k signal y sampled every dt
/// seconds: central differences (y[i+1] - y[i-1]) / (2 dt) inside and the
/// second-order one-sided (-3 y0 + 4 y1 - y2) / (2 dt) (mirrored) at the
/// ends, i.e. numpy.gradient(y, dt, axis=0, edge_order=2). Exact for
/// quadratics. @throws std::invalid_argument if N < 3 or dt is not > 0.
Eigen::MatrixXd FirstDerivative(const Eigen::Ref<const Eigen::MatrixXd>& y, double dt);

/// Second derivative: (y[i+1] - 2 y[i] + y[i-1]) / dt^2 inside and the
/// second-order one-sided (2 y0 - 5 y1 + 4 y2 - y3) / dt^2 (mirrored) at
/// the ends. Exact for cubics. @throws std::invalid_argument if N < 4 or
/// dt is not > 0.
Eigen::MatrixXd SecondDerivative(const Eigen::Ref<const Eigen::MatrixXd>& y, double dt);

// ---------------------------------------------------------------------------
// Design

/// Pass band of a low-/high-pass design.
enum class FilterBand { kLowPass, kHighPass };

/// A digital Butterworth filter: the analog prototype's poles
/// s_m = w_a exp(j pi (2m + n + 1) / (2n)), m = 0..n-1, scaled to the
/// prewarped cutoff w_a = 2 fs tan(pi fc / fs) (low-pass; s -> w_a / s for
/// high-pass), mapped by the bilinear transform z = (2 fs + s) / (2 fs - s),
/// and paired into sections directly (never through the expanded
/// polynomial), like scipy.signal.butter(n, fc, btype, fs=fs, output='sos').
/// |H| = 1 at DC (low-pass) or Nyquist (high-pass), |H(fc)| = 1/sqrt(2).
struct ButterworthSpec {
  /// Filter order n >= 1; ceil(n / 2) sections.
  int order = 2;
  /// Cutoff (-3 dB) frequency fc in Hz, 0 < fc < sample_rate_hz / 2.
  double cutoff_hz = 0.0;
  /// Sample rate fs in Hz, finite and > 0.
  double sample_rate_hz = 0.0;
  /// Low- or high-pass.
  FilterBand band = FilterBand::kLowPass;

  /// True if usable; otherwise *why names the field, its value and the
  /// condition, e.g. "cutoff_hz = 600 must be < the Nyquist frequency 500 Hz".
  bool IsValid(std::string* why) const;
};

/// Designs the Butterworth filter of `spec` (see ButterworthSpec).
/// Section layout and order match scipy's zpk2sos(pairing='nearest'): the
/// sections with poles nearest the unit circle last, the gain in the first.
/// @throws std::invalid_argument with the IsValid message.
SosFilter DesignButterworth(const ButterworthSpec& spec);

/// DesignButterworth({order, cutoff_hz, sample_rate_hz, kLowPass}).
SosFilter ButterworthLowPass(int order, double cutoff_hz, double sample_rate_hz);

/// DesignButterworth({order, cutoff_hz, sample_rate_hz, kHighPass}).
SosFilter ButterworthHighPass(int order, double cutoff_hz, double sample_rate_hz);

/// Second-order sections of the digital filter with the given zeros, poles
/// and gain (scipy.signal.zpk2sos with pairing='nearest'):
/// H(z) = gain prod (1 - z_i z^-1) / prod (1 - p_i z^-1), i.e.
/// gain prod (z - z_i) / prod (z - p_i) times z^(#poles - #zeros) (a delay
/// of #zeros - #poles samples when there are more zeros). Complex zeros
/// and poles must come in conjugate pairs (to 100 eps relative). Missing
/// zeros or poles are placed at the origin; ceil(max(#z, #p) / 2) sections.
/// @throws std::invalid_argument if a complex value has no conjugate, an
///         entry is not finite, or both lists are empty and gain is not finite.
SosFilter ZpkToSos(const Eigen::Ref<const Eigen::VectorXcd>& zeros,
                   const Eigen::Ref<const Eigen::VectorXcd>& poles, double gain,
                   double sample_rate_hz);

}  // namespace ilc
