#pragma once
// The serial ILC law of the paper, eqs. (12)-(13):
//
//   r_{j+1}^ILC(k) = Q(z) [ r_j^ILC(k) + L(z) e_j(k) ],     r_{j+1}(k) = r(k) + r_{j+1}^ILC(k),
//
// j the trial (iteration) index, k the sample, r the original reference,
// r^ILC the learned correction added to it, e_j the error of trial j,
// L the learning filter (learning_filter.h, eq. 24) and Q a low-pass
// robustness filter (the paper: 5th-order, 2 Hz, zero phase). For the LCD
// robot the law runs on two channels (eqs. 17-18): the motor-side
// reference of Joint 1 learns from e = -delta' (eq. 14) and that of Joint 2
// from e = -phi_e (eq. 11); the sign and the choice of error are the
// caller's (the design file's `error_sign`, see learning_workflow.h).
// Sign convention: e = reference - output, so that with y = P (r + r^ILC)
// the error evolves as e_{j+1} = e_j - P (r_{j+1}^ILC - r_j^ILC).
//
// Variants (SerialIlcOptions):
// - learning_gain g scales L: r_{j+1} = Q [r_j + g L e_j].
// - order kFilterBeforeLearning applies Q to the error before L:
//   r_{j+1} = Q r_j + g L Q e_j. For infinitely long trials L and Q commute
//   and this is eq. (12); on a finite trial the two differ near the ends.
//   L is improper (it differentiates, by up to ~ (2 pi f Ts)^-3 for a
//   relative-degree-3 model) and amplifies measurement noise by orders of
//   magnitude; applied first, its output near the ends of the trial is
//   dominated by amplified noise, which Q's end extension then turns into
//   end transients that grow over the iterations. Filtering first feeds L a
//   smooth signal. This is the default. (serial_ilc_test.cpp: with noise
//   of 0.5 % of the reference's peak on a relative-degree-2 plant, Q L e
//   makes the error grow while L Q e converges to the noise-free floor.)
// - End of trial: L and Q run on the trial extended beyond its ends
//   (PlantInverseOptions::extension, QFilterOptions::pad_type, odd
//   reflection by default: the continuation keeps value and slope, so
//   neither the differentiating L nor Q sees an artificial step), and the
//   new correction can be tapered to zero over taper_start_s / taper_end_s
//   by a raised cosine, so the reference the robot receives starts and
//   ends with the original reference.
//
// Convergence (for trials long compared with the filters' transients):
// the correction evolves as r_{j+1} = Q (1 - g L P) r_j + const, so the
// iteration converges monotonically in the frequency-domain sense if
//   max_f |Q(f)| |1 - g L(f) P(f)| < 1
// (ConvergenceFactor), and then the error converges to
//   e_inf = (1 - Q) / (1 - Q + g Q L P) e_0
// at each frequency: zero where Q = 1 and L = P^-1, e_0 where Q = 0.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ilc/core/filter.h"
#include "ilc/core/lti.h"
#include "ilc/design/zpetc.h"

namespace ilc::design {

enum class QFilterKind {
  kNone,         ///< Q = 1
  kButterworth,  ///< Butterworth low-pass of `order` at `cutoff_hz`
  kContinuous,   ///< Q(s) = numerator / denominator, discretized by ZOH
};

/// The names of QFilterKind in configuration files and summaries.
inline constexpr EnumNames<QFilterKind, 3> kQFilterKindNames{
    {{QFilterKind::kButterworth, "butterworth"},
     {QFilterKind::kContinuous, "continuous"},
     {QFilterKind::kNone, "none"}}};

struct QFilterOptions {
  /// Which filter.
  QFilterKind kind = QFilterKind::kButterworth;

  /// kButterworth: order >= 1 (the paper: 5).
  int order = 5;

  /// kButterworth: cutoff (-3 dB of the filter run once) in Hz, below
  /// Nyquist (the paper: 2 Hz).
  double cutoff_hz = 2.0;

  /// kContinuous: Q(s) coefficients in descending powers of s, proper, with
  /// stable poles, e.g. {1}, {1/(2 pi 2), 1} for a first-order 2 Hz low-pass.
  Eigen::VectorXd numerator, denominator;

  /// True: forward-backward (ilc::SosFilter::FiltFilt), zero phase and
  /// magnitude |H|^2 (so a Butterworth filter is -6 dB at cutoff_hz).
  /// False: causal, magnitude |H| with its phase lag.
  bool zero_phase = true;

  /// Zero phase only: how the trial is extended at both ends. The default
  /// holds the end values: odd reflection (scipy's default) preserves
  /// ramps exactly, so corrections drift at the ends over the iterations,
  /// and together with an L that holds the ends (EndExtension::kHold) the
  /// iteration diverges on a finite trial (serial_ilc_test.cpp).
  PadType pad_type = PadType::kConstant;

  /// Zero phase only: samples of extension at each end; negative chooses
  /// the time for the slowest pole (radius rho) to decay to 1e-3,
  /// log(1e-3) / log(rho), capped at N - 1 for a trial of N samples
  /// (scipy's default, 3 (2 sections + 1), is far too short for a cutoff at
  /// 1/500 of the sample rate).
  int pad_length = -1;

  /// False with the field and the violated condition in *why (order in
  /// [1, 20], cutoff_hz finite and > 0, Q(s) proper, pad_length >= -1).
  bool IsValid(std::string* why) const;
  /// The same and, at `sample_time` (s, > 0), cutoff_hz below the Nyquist
  /// frequency and Q(s) stable: exactly the conditions under which QFilter
  /// can be built. *field (if not null) receives the offending field's name
  /// ("cutoff_hz", "numerator", ...), so that a reader can point at its key.
  bool IsValid(double sample_time, std::string* why, std::string* field = nullptr) const;
};

/// The Q filter of one channel at a sample time.
class QFilter {
 public:
  /// Q = 1 at 1 kHz.
  QFilter();
  /// @throws std::invalid_argument for invalid options, a cutoff at or
  ///         above Nyquist, an improper or unstable continuous Q.
  QFilter(const QFilterOptions& options, double sample_time);

  /// Q x for a trial x (N samples). @throws std::invalid_argument if x is
  /// empty or not finite.
  Eigen::VectorXd Apply(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  /// Q at frequencies (Hz): |H|^2 (real) for zero phase, H otherwise; 1 for kNone.
  Eigen::VectorXcd FrequencyResponse(const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const;

  const QFilterOptions& options() const { return options_; }
  /// The discrete filter (identity for kNone).
  const SosFilter& filter() const { return filter_; }

 private:
  QFilterOptions options_;
  double sample_time_ = 1e-3;
  SosFilter filter_;
  double slowest_pole_radius_ = 0.0;
  int delay_ = 0;  // samples of pure delay of a ZOH-discretized Q(s)
};

enum class LearningOrder {
  kFilterAfterLearning,   ///< eq. (12): r_{j+1} = Q [r_j + g L e_j]
  kFilterBeforeLearning,  ///< r_{j+1} = Q r_j + g L Q e_j (default; see the file comment)
};

/// The names of LearningOrder in configuration files and summaries.
inline constexpr EnumNames<LearningOrder, 2> kLearningOrderNames{
    {{LearningOrder::kFilterBeforeLearning, "filter_before_learning"},
     {LearningOrder::kFilterAfterLearning, "filter_after_learning"}}};

struct SerialIlcOptions {
  /// Where Q acts; see LearningOrder.
  LearningOrder order = LearningOrder::kFilterBeforeLearning;
  /// g, finite and > 0 (1: the full plant inverse).
  double learning_gain = 1.0;
  /// Duration (s) over which the new correction is faded in at the start
  /// of the trial by w = (1 - cos(pi t / T)) / 2; 0: no taper. >= 0.
  double taper_start_s = 0.0;
  /// The same at the end of the trial (faded out). >= 0.
  double taper_end_s = 0.0;
  bool IsValid(std::string* why) const;
};

/// L, Q and options of one channel.
class SerialIlcChannel {
 public:
  /// @throws std::invalid_argument if the options are invalid or the
  ///         sample times of L and Q differ.
  SerialIlcChannel(std::string name, PlantInverse learning_filter, QFilter q_filter,
                   SerialIlcOptions options = {});

  /// r_{j+1}^ILC from r_j^ILC and e_j (both N samples).
  /// @throws std::invalid_argument naming the channel on a size mismatch,
  ///         an empty trial, NaN or Inf, or tapers longer than the trial.
  Eigen::VectorXd Update(const Eigen::Ref<const Eigen::VectorXd>& correction,
                         const Eigen::Ref<const Eigen::VectorXd>& error) const;

  const std::string& name() const { return name_; }
  const PlantInverse& learning_filter() const { return l_; }
  const QFilter& q_filter() const { return q_; }
  const SerialIlcOptions& options() const { return options_; }
  double sample_time() const { return l_.sample_time(); }

 private:
  std::string name_;
  PlantInverse l_;
  QFilter q_;
  SerialIlcOptions options_;
};

/// The law on several channels (e.g. Joint 1 and Joint 2).
class SerialIlc {
 public:
  /// @throws std::invalid_argument if there are no channels, names repeat
  ///         or sample times differ.
  explicit SerialIlc(std::vector<SerialIlcChannel> channels);

  /// corrections and errors are N x c (column i is channel i); returns
  /// the N x c corrections of the next trial.
  /// @throws std::invalid_argument on size mismatch (sizes in the message).
  Eigen::MatrixXd Update(const Eigen::Ref<const Eigen::MatrixXd>& corrections,
                         const Eigen::Ref<const Eigen::MatrixXd>& errors) const;

  const std::vector<SerialIlcChannel>& channels() const { return channels_; }
  double sample_time() const { return channels_.front().sample_time(); }

 private:
  std::vector<SerialIlcChannel> channels_;
};

/// The frequency-domain convergence factor of a channel on a plant.
struct ConvergenceReport {
  Eigen::VectorXd frequencies_hz;  ///< where it was evaluated
  Eigen::VectorXd factor;          ///< |Q| |1 - g L P| at each frequency
  double max_factor = 0.0;         ///< its largest value
  double max_at_hz = 0.0;          ///< where the largest value is
  /// max_factor < 1.
  bool Converges() const { return max_factor < 1.0; }
};

/// |Q(f)| |1 - g L(f) P(f)| for the channel's L, Q, g and the true map P
/// from the correction to the output whose error is learned (a discrete
/// SISO system at the channel's sample time).
/// @throws std::invalid_argument if P is not discrete SISO at that sample
///         time or a frequency is not in [0, Nyquist].
ConvergenceReport ConvergenceFactor(const SerialIlcChannel& channel, const StateSpace& plant,
                                    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz);

/// The same from P's frequency response, one value per frequency (e.g. a
/// ratio of two responses, or a measured one).
/// @throws std::invalid_argument on a size mismatch, a non-finite value or
///         a frequency not in [0, Nyquist].
ConvergenceReport ConvergenceFactor(const SerialIlcChannel& channel,
                                    const Eigen::Ref<const Eigen::VectorXcd>& plant_response,
                                    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz);

}  // namespace ilc::design
