#include "ilc/design/serial_ilc.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <set>
#include <utility>

#include "ilc/core/errors.h"
#include "ilc/core/transfer_function.h"

namespace ilc::design {
namespace {

using ::ilc::internal::Fail;

double SlowestPoleRadius(const SosFilter& filter) {
  double rho = 0.0;
  for (Eigen::Index s = 0; s < filter.num_sections(); ++s) {
    const Eigen::Vector3d a = filter.sections().row(s).tail<3>().transpose();
    if (PolynomialDegree(a) <= 0) continue;
    rho = std::max(rho, PolynomialRoots(a).cwiseAbs().maxCoeff());
  }
  return rho;
}

}  // namespace

bool QFilterOptions::IsValid(std::string* why) const {
  return IsValid(std::numeric_limits<double>::quiet_NaN(), why, nullptr);
}

bool QFilterOptions::IsValid(double sample_time, std::string* why, std::string* field) const {
  // NaN sample_time (the overload without it) skips the checks that need it.
  const bool at_sample_time = !std::isnan(sample_time);
  auto fail = [&](const char* name, const std::string& message) {
    if (field) *field = name;
    return Fail(why, message);
  };
  if (at_sample_time && !(std::isfinite(sample_time) && sample_time > 0.0)) {
    return fail("sample_time", internal::Concat("sample_time = ", sample_time, " s, expected > 0"));
  }
  switch (kind) {
    case QFilterKind::kNone:
      return true;
    case QFilterKind::kButterworth:
      if (order < 1 || order > 20) {
        return fail("order", internal::Concat("order = ", order, " must lie in [1, 20]"));
      }
      if (!std::isfinite(cutoff_hz) || !(cutoff_hz > 0.0)) {
        return fail("cutoff_hz",
                    internal::Concat("cutoff_hz = ", cutoff_hz, " must be finite and > 0"));
      }
      if (at_sample_time && !(cutoff_hz < 0.5 / sample_time)) {
        return fail("cutoff_hz", internal::Concat("cutoff_hz = ", cutoff_hz,
                                                  " must be below the Nyquist frequency ",
                                                  0.5 / sample_time, " Hz"));
      }
      break;
    case QFilterKind::kContinuous:
      if (numerator.size() == 0 || !numerator.allFinite()) {
        return fail("numerator", "numerator must be a non-empty list of finite coefficients");
      }
      if (denominator.size() == 0 || !denominator.allFinite() ||
          PolynomialDegree(denominator) < 0) {
        return fail("denominator",
                    "denominator must be a non-empty list of finite coefficients, not all 0");
      }
      if (PolynomialDegree(numerator) > PolynomialDegree(denominator)) {
        return fail("numerator",
                    internal::Concat("numerator degree ", PolynomialDegree(numerator),
                                     " > denominator degree ", PolynomialDegree(denominator),
                                     ": Q(s) must be proper"));
      }
      if (at_sample_time &&
          !IsStable(ToStateSpace(TransferFunction{numerator, denominator, 0.0}))) {
        return fail("denominator",
                    "Q(s) has a pole with Re(s) >= 0; a Q filter must be stable");
      }
      break;
  }
  if (pad_length < -1) {
    return fail("pad_length", internal::Concat("pad_length = ", pad_length,
                                               " must be >= 0 (or -1: automatic)"));
  }
  return true;
}

QFilter::QFilter() { options_.kind = QFilterKind::kNone; }

QFilter::QFilter(const QFilterOptions& options, double sample_time)
    : options_(options), sample_time_(sample_time) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(sample_time, &why), "QFilter: invalid options: ", why);
  const double fs = 1.0 / sample_time;
  switch (options.kind) {
    case QFilterKind::kNone:
      filter_ = SosFilter(SosFilter().sections(), fs);
      break;
    case QFilterKind::kButterworth:
      filter_ = ButterworthLowPass(options.order, options.cutoff_hz, fs);
      break;
    case QFilterKind::kContinuous: {
      const StateSpace continuous =
          ToStateSpace(TransferFunction{options.numerator, options.denominator, 0.0});
      const StateSpace discrete = Discretize(continuous, sample_time);
      if (discrete.states() == 0) {
        Eigen::MatrixXd gain = SosFilter().sections();
        gain(0, 0) = discrete.D(0, 0);
        filter_ = SosFilter(gain, fs);
        break;
      }
      // Factored form (accurate where the expanded ZOH numerator is not).
      // A strictly proper Q(s) gives a discrete relative degree r >= 1, i.e.
      // a delay z^-r that ZpkToSos cannot hold: it cancels in the
      // forward-backward pass and is added back for causal filtering.
      const int r = RelativeDegree(discrete);
      const double gain = MarkovParameters(discrete, r)[static_cast<std::size_t>(r)](0, 0);
      filter_ = ZpkToSos(Zeros(discrete), Poles(discrete), gain, fs);
      delay_ = r;
      break;
    }
  }
  slowest_pole_radius_ = SlowestPoleRadius(filter_);
}

Eigen::VectorXd QFilter::Apply(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const Eigen::Index n = x.size();
  ILC_CHECK_ARGUMENT(n > 0, "QFilter::Apply: the signal is empty");
  ILC_CHECK_ARGUMENT(x.allFinite(), "QFilter::Apply: the signal holds NaN or Inf");
  if (options_.kind == QFilterKind::kNone) return x;
  if (!options_.zero_phase) {
    Eigen::MatrixXd state = filter_.SteadyStateInitialConditions() * x(0);
    Eigen::MatrixXd y(n, 1);
    filter_.Filter(x, y, state);
    if (delay_ == 0) return y.col(0);
    Eigen::VectorXd delayed(n);
    const Eigen::Index d = std::min<Eigen::Index>(delay_, n);
    delayed.head(d).setConstant(filter_.DcGain() * x(0));
    delayed.tail(n - d) = y.col(0).head(n - d);
    return delayed;
  }
  FiltFiltOptions ff;
  ff.pad_type = options_.pad_type;
  if (options_.pad_length >= 0) {
    ff.pad_length = options_.pad_length;
  } else if (options_.pad_type != PadType::kNone) {
    int decay = 0;
    if (slowest_pole_radius_ > 0.0 && slowest_pole_radius_ < 1.0) {
      decay = static_cast<int>(std::ceil(std::log(1e-3) / std::log(slowest_pole_radius_)));
    }
    const Eigen::Index length =
        std::min<Eigen::Index>(n - 1, std::max(decay, filter_.DefaultPadLength()));
    ff.pad_length = static_cast<int>(length);
  }
  return filter_.FiltFilt(x, ff).col(0);
}

Eigen::VectorXcd QFilter::FrequencyResponse(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const {
  if (options_.kind == QFilterKind::kNone) {
    return Eigen::VectorXcd::Ones(frequencies_hz.size());
  }
  Eigen::VectorXcd h = filter_.FrequencyResponse(frequencies_hz);
  if (options_.zero_phase) return h.cwiseAbs2().cast<std::complex<double>>();
  for (Eigen::Index i = 0; i < h.size(); ++i) {
    h(i) *= std::polar(1.0, -2.0 * std::numbers::pi * frequencies_hz(i) * sample_time_ * delay_);
  }
  return h;
}

bool SerialIlcOptions::IsValid(std::string* why) const {
  if (!std::isfinite(learning_gain) || !(learning_gain > 0.0)) {
    return Fail(why,
                internal::Concat("learning_gain = ", learning_gain, " must be finite and > 0"));
  }
  if (!std::isfinite(taper_start_s) || taper_start_s < 0.0) {
    return Fail(why,
                internal::Concat("taper_start_s = ", taper_start_s, " must be finite and >= 0"));
  }
  if (!std::isfinite(taper_end_s) || taper_end_s < 0.0) {
    return Fail(why, internal::Concat("taper_end_s = ", taper_end_s, " must be finite and >= 0"));
  }
  return true;
}

SerialIlcChannel::SerialIlcChannel(std::string name, PlantInverse learning_filter, QFilter q_filter,
                                   SerialIlcOptions options)
    : name_(std::move(name)),
      l_(std::move(learning_filter)),
      q_(std::move(q_filter)),
      options_(options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options_.IsValid(&why), "SerialIlcChannel '", name_,
                     "': invalid options: ", why);
  const double fs = 1.0 / l_.sample_time();
  ILC_CHECK_ARGUMENT(q_.options().kind == QFilterKind::kNone ||
                         std::abs(q_.filter().sample_rate_hz() - fs) <= 1e-9 * fs,
                     "SerialIlcChannel '", name_, "': L runs at ", fs, " Hz but Q at ",
                     q_.filter().sample_rate_hz(), " Hz");
}

Eigen::VectorXd SerialIlcChannel::Update(const Eigen::Ref<const Eigen::VectorXd>& correction,
                                         const Eigen::Ref<const Eigen::VectorXd>& error) const {
  const Eigen::Index n = error.size();
  ILC_CHECK_ARGUMENT(n > 0 && correction.size() == n, "SerialIlcChannel '", name_,
                     "': the correction has ", correction.size(), " samples and the error ", n,
                     "; both must have the trial's length (> 0)");
  ILC_CHECK_ARGUMENT(correction.allFinite() && error.allFinite(), "SerialIlcChannel '", name_,
                     "': the correction or the error holds NaN or Inf");
  const double ts = sample_time();
  const auto taper_start = static_cast<Eigen::Index>(std::lround(options_.taper_start_s / ts));
  const auto taper_end = static_cast<Eigen::Index>(std::lround(options_.taper_end_s / ts));
  ILC_CHECK_ARGUMENT(taper_start + taper_end <= n, "SerialIlcChannel '", name_, "': tapers of ",
                     taper_start, " + ", taper_end, " samples do not fit in a trial of ", n);
  const double g = options_.learning_gain;
  Eigen::VectorXd next;
  if (options_.order == LearningOrder::kFilterAfterLearning) {
    next = q_.Apply(correction + g * l_.Apply(error));
  } else {
    next = q_.Apply(correction) + g * l_.Apply(q_.Apply(error));
  }
  for (Eigen::Index k = 0; k < taper_start; ++k) {
    next(k) *= 0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(k) /
                                     static_cast<double>(taper_start)));
  }
  for (Eigen::Index k = 0; k < taper_end; ++k) {
    next(n - 1 - k) *= 0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(k) /
                                             static_cast<double>(taper_end)));
  }
  return next;
}

SerialIlc::SerialIlc(std::vector<SerialIlcChannel> channels) : channels_(std::move(channels)) {
  ILC_CHECK_ARGUMENT(!channels_.empty(), "SerialIlc: no channels");
  std::set<std::string> names;
  for (const SerialIlcChannel& c : channels_) {
    ILC_CHECK_ARGUMENT(names.insert(c.name()).second, "SerialIlc: channel name '", c.name(),
                       "' is used twice");
    ILC_CHECK_ARGUMENT(std::abs(c.sample_time() - sample_time()) <= 1e-12 * sample_time(),
                       "SerialIlc: channel '", c.name(), "' has sample time ", c.sample_time(),
                       " s, channel '", channels_.front().name(), "' ", sample_time(), " s");
  }
}

Eigen::MatrixXd SerialIlc::Update(const Eigen::Ref<const Eigen::MatrixXd>& corrections,
                                  const Eigen::Ref<const Eigen::MatrixXd>& errors) const {
  const auto c = static_cast<Eigen::Index>(channels_.size());
  ILC_CHECK_ARGUMENT(
      corrections.cols() == c && errors.cols() == c && corrections.rows() == errors.rows(),
      "SerialIlc::Update: corrections are ", corrections.rows(), "x", corrections.cols(),
      " and errors ", errors.rows(), "x", errors.cols(), ", expected both N x ", c,
      " (one column per channel)");
  Eigen::MatrixXd next(errors.rows(), c);
  for (Eigen::Index i = 0; i < c; ++i) {
    next.col(i) = channels_[static_cast<std::size_t>(i)].Update(corrections.col(i), errors.col(i));
  }
  return next;
}

ConvergenceReport ConvergenceFactor(const SerialIlcChannel& channel,
                                    const Eigen::Ref<const Eigen::VectorXcd>& plant_response,
                                    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) {
  const double ts = channel.sample_time();
  ILC_CHECK_ARGUMENT(plant_response.size() == frequencies_hz.size(),
                     "ConvergenceFactor: ", plant_response.size(), " plant response values for ",
                     frequencies_hz.size(), " frequencies");
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    ILC_CHECK_ARGUMENT(frequencies_hz(i) >= 0.0 && frequencies_hz(i) <= 0.5 / ts,
                       "ConvergenceFactor: frequency ", frequencies_hz(i),
                       " Hz is not in [0, Nyquist = ", 0.5 / ts, " Hz]");
    ILC_CHECK_ARGUMENT(
        std::isfinite(plant_response(i).real()) && std::isfinite(plant_response(i).imag()),
        "ConvergenceFactor: plant response at ", frequencies_hz(i), " Hz is not finite");
  }
  ConvergenceReport report;
  report.frequencies_hz = frequencies_hz;
  report.factor.resize(frequencies_hz.size());
  const Eigen::VectorXcd q = channel.q_filter().FrequencyResponse(frequencies_hz);
  const Eigen::VectorXcd l = channel.learning_filter().FrequencyResponse(frequencies_hz);
  const double g = channel.options().learning_gain;
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    report.factor(i) = std::abs(q(i)) * std::abs(1.0 - g * l(i) * plant_response(i));
    if (report.factor(i) > report.max_factor || i == 0) {
      report.max_factor = report.factor(i);
      report.max_at_hz = frequencies_hz(i);
    }
  }
  return report;
}

ConvergenceReport ConvergenceFactor(const SerialIlcChannel& channel, const StateSpace& plant,
                                    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) {
  ValidateStateSpace(plant, "ConvergenceFactor: plant");
  const double ts = channel.sample_time();
  ILC_CHECK_ARGUMENT(plant.IsDiscrete() && plant.inputs() == 1 && plant.outputs() == 1 &&
                         std::abs(plant.sample_time - ts) <= 1e-12 * ts,
                     "ConvergenceFactor: the plant must be discrete SISO at the channel's sample "
                     "time ",
                     ts, " s; got ", plant.inputs(), " inputs, ", plant.outputs(),
                     " outputs, sample time ", plant.sample_time, " s");
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    ILC_CHECK_ARGUMENT(frequencies_hz(i) >= 0.0 && frequencies_hz(i) <= 0.5 / ts,
                       "ConvergenceFactor: frequency ", frequencies_hz(i),
                       " Hz is not in [0, Nyquist = ", 0.5 / ts, " Hz]");
  }
  const std::vector<Eigen::MatrixXcd> p = FrequencyResponse(plant, frequencies_hz);
  Eigen::VectorXcd response(frequencies_hz.size());
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    response(i) = p[static_cast<std::size_t>(i)](0, 0);
  }
  return ConvergenceFactor(channel, response, frequencies_hz);
}

}  // namespace ilc::design
