#include "ilc/design/zpetc.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "ilc/core/errors.h"

namespace ilc::design {
namespace {

using Complex = std::complex<double>;

Eigen::VectorXcd Concatenate(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  Eigen::VectorXcd out(a.size() + b.size());
  out << a, b;
  return out;
}

Eigen::VectorXcd FromList(const std::vector<Complex>& list) {
  Eigen::VectorXcd out(static_cast<Eigen::Index>(list.size()));
  for (std::size_t i = 0; i < list.size(); ++i) out(static_cast<Eigen::Index>(i)) = list[i];
  return out;
}

// Real part of a product over a conjugate-closed set (the imaginary part is
// round-off).
double RealProduct(const Eigen::VectorXcd& values, const std::function<Complex(Complex)>& f) {
  Complex product = 1.0;
  for (const Complex& v : values) product *= f(v);
  return product.real();
}

void CheckFinite(const Eigen::VectorXcd& values, const char* what) {
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    ILC_CHECK_ARGUMENT(std::isfinite(values(i).real()) && std::isfinite(values(i).imag()),
                       "PlantInverse: ", what, "[", i, "] = ", values(i), " is not finite");
  }
}

// Samples for a transient of a filter with largest pole radius rho to decay
// below 1e-16.
int DecaySamples(double rho) {
  if (!(rho > 0.0)) return 0;
  if (rho >= 1.0) return std::numeric_limits<int>::max() / 4;
  const double samples = std::ceil(std::log(1e-16) / std::log(rho));
  return samples > 1e9 ? std::numeric_limits<int>::max() / 4 : static_cast<int>(samples);
}

double MaxAbs(const Eigen::VectorXcd& values) {
  return values.size() == 0 ? 0.0 : values.cwiseAbs().maxCoeff();
}

}  // namespace

bool PlantInverseOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (!(cancellable_zero_radius > 0.0 && cancellable_zero_radius <= 1.0)) {
    return fail(internal::Concat("cancellable_zero_radius = ", cancellable_zero_radius,
                                 " must be in (0, 1]"));
  }
  if (max_extension < 1) {
    return fail(internal::Concat("max_extension = ", max_extension, " must be >= 1"));
  }
  return true;
}

PlantInverse::PlantInverse(const Eigen::Ref<const Eigen::VectorXcd>& zeros,
                           const Eigen::Ref<const Eigen::VectorXcd>& poles, double gain,
                           double sample_time, const PlantInverseOptions& options)
    : options_(options), sample_time_(sample_time), gain_(gain), zeros_(zeros), poles_(poles) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "PlantInverse: invalid options: ", why);
  ILC_CHECK_ARGUMENT(std::isfinite(sample_time) && sample_time > 0.0,
                     "PlantInverse: sample_time = ", sample_time,
                     " s, expected a discrete model (sample_time > 0)");
  ILC_CHECK_ARGUMENT(std::isfinite(gain) && gain != 0.0, "PlantInverse: gain = ", gain,
                     ", expected a finite non-zero gain (the zero model has no inverse)");
  CheckFinite(zeros_, "zeros");
  CheckFinite(poles_, "poles");
  ILC_CHECK_ARGUMENT(zeros_.size() <= poles_.size(), "PlantInverse: ", zeros_.size(), " zeros and ",
                     poles_.size(), " poles, expected a proper model (#zeros <= #poles)");
  relative_degree_ = static_cast<int>(poles_.size() - zeros_.size());

  std::vector<Complex> cancelled, uncancelled;
  for (const Complex& z : zeros_) {
    const double radius = std::abs(z);
    if (options_.method == InversionMethod::kStableInversion) {
      ILC_CHECK_ARGUMENT(std::abs(radius - 1.0) > 1e-9, "PlantInverse (stable inversion): zero ", z,
                         " lies on the unit circle (|z| = ", radius,
                         "); neither direction of time inverts it stably, use ZPETC");
      (radius < 1.0 ? cancelled : uncancelled).push_back(z);
    } else {
      (radius < options_.cancellable_zero_radius ? cancelled : uncancelled).push_back(z);
    }
  }
  cancelled_zeros_ = FromList(cancelled);
  uncancelled_zeros_ = FromList(uncancelled);
  if (options_.method == InversionMethod::kExact) {
    ILC_CHECK_ARGUMENT(uncancelled.empty(), "PlantInverse (exact inverse): zero ",
                       uncancelled.empty() ? Complex() : uncancelled.front(),
                       " has |z| = ", uncancelled.empty() ? 0.0 : std::abs(uncancelled.front()),
                       " >= cancellable_zero_radius = ", options_.cancellable_zero_radius,
                       " (non-minimum phase); use ZPETC or stable inversion");
  }
  preview_ = static_cast<int>(poles_.size() - cancelled_zeros_.size());

  const double fs = 1.0 / sample_time_;
  const Eigen::VectorXcd no_values(0);
  switch (options_.method) {
    case InversionMethod::kExact:
      causal_ = ZpkToSos(poles_, cancelled_zeros_, 1.0 / gain_, fs);
      break;
    case InversionMethod::kZpetc: {
      const double bu_at_one = RealProduct(uncancelled_zeros_, [](Complex z) { return 1.0 - z; });
      ILC_CHECK_ARGUMENT(std::abs(bu_at_one) > 1e-12,
                         "PlantInverse (ZPETC): an uncancelled zero at z = 1 blocks DC, so "
                         "the gain cannot be normalised (B_u(1) = ",
                         bu_at_one, ")");
      const double bu_lead = RealProduct(uncancelled_zeros_, [](Complex z) { return -z; });
      Eigen::VectorXcd reflected = uncancelled_zeros_.cwiseInverse();
      causal_ = ZpkToSos(Concatenate(poles_, reflected), cancelled_zeros_,
                         bu_lead / (gain_ * bu_at_one * bu_at_one), fs);
      break;
    }
    case InversionMethod::kStableInversion: {
      const double bu_lead = RealProduct(uncancelled_zeros_, [](Complex z) { return -z; });
      causal_ = ZpkToSos(poles_, cancelled_zeros_, 1.0 / (gain_ * bu_lead), fs);
      if (uncancelled_zeros_.size() > 0) {
        has_anticausal_ = true;
        anticausal_ = ZpkToSos(no_values, uncancelled_zeros_.cwiseInverse(), 1.0, fs);
      }
      break;
    }
  }

  double rho = MaxAbs(cancelled_zeros_);
  if (has_anticausal_) rho = std::max(rho, MaxAbs(uncancelled_zeros_.cwiseInverse()));
  const long long needed = static_cast<long long>(preview_) + 2 * causal_.num_sections() + 2 +
                           static_cast<long long>(DecaySamples(rho));
  extension_length_ = static_cast<int>(std::min<long long>(needed, options_.max_extension));
  extension_length_ = std::max(extension_length_, preview_ + 1);
}

PlantInverse PlantInverse::FromTransferFunction(const TransferFunction& model,
                                                const PlantInverseOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(IsValid(model, &why), "PlantInverse: invalid transfer function: ", why);
  ILC_CHECK_ARGUMENT(model.IsDiscrete(),
                     "PlantInverse: the transfer function is continuous; "
                     "discretize it first (sample_time > 0 expected)");
  ILC_CHECK_ARGUMENT(IsProper(model), "PlantInverse: the model is improper (numerator degree ",
                     PolynomialDegree(model.numerator), " > denominator degree ",
                     PolynomialDegree(model.denominator), ")");
  ILC_CHECK_ARGUMENT(PolynomialDegree(model.numerator) >= 0,
                     "PlantInverse: the numerator is zero (the zero model has no inverse)");
  auto leading = [](const Eigen::VectorXd& p) {
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      if (p(i) != 0.0) return p(i);
    }
    return 0.0;
  };
  const double gain = leading(model.numerator) / leading(model.denominator);
  return PlantInverse(Zeros(model), Poles(model), gain, model.sample_time, options);
}

PlantInverse PlantInverse::FromStateSpace(const StateSpace& model,
                                          const PlantInverseOptions& options) {
  ValidateStateSpace(model, "PlantInverse");
  ILC_CHECK_ARGUMENT(model.IsDiscrete(),
                     "PlantInverse: the model is continuous; discretize it "
                     "first (sample_time > 0 expected)");
  ILC_CHECK_ARGUMENT(model.inputs() == 1 && model.outputs() == 1, "PlantInverse: the model has ",
                     model.inputs(), " inputs and ", model.outputs(),
                     " outputs, expected a SISO model (1 and 1)");
  const int r = RelativeDegree(model);
  const double gain = MarkovParameters(model, r)[static_cast<std::size_t>(r)](0, 0);
  const Eigen::VectorXcd zeros = Zeros(model);
  ILC_CHECK_ARGUMENT(zeros.size() == model.states() - r, "PlantInverse: the model has ",
                     zeros.size(), " finite zeros but relative degree ", r, " with ",
                     model.states(), " states (expected ", model.states() - r,
                     " zeros); reduce it to a minimal realisation first");
  return PlantInverse(zeros, Poles(model), gain, model.sample_time, options);
}

Eigen::VectorXd PlantInverse::Apply(const Eigen::Ref<const Eigen::VectorXd>& y) const {
  const Eigen::Index n = y.size();
  ILC_CHECK_ARGUMENT(n > 0, "PlantInverse::Apply: the signal is empty");
  ILC_CHECK_ARGUMENT(y.allFinite(), "PlantInverse::Apply: the signal holds NaN or Inf");
  const Eigen::Index p = extension_length_;
  Eigen::MatrixXd buffer(n + 2 * p, 1);
  buffer.col(0).segment(p, n) = y;
  for (Eigen::Index k = 1; k <= p; ++k) {
    const Eigen::Index m = std::min<Eigen::Index>(k, n - 1);
    double before = 0.0, after = 0.0;
    switch (options_.extension) {
      case EndExtension::kHold:
        before = y(0);
        after = y(n - 1);
        break;
      case EndExtension::kOddReflection:
        before = 2.0 * y(0) - y(m);
        after = 2.0 * y(n - 1) - y(n - 1 - m);
        break;
      case EndExtension::kZero:
        break;
    }
    buffer(p - k, 0) = before;
    buffer(p + n - 1 + k, 0) = after;
  }
  // Start every section at the steady state of the first sample it sees;
  // the extension lets the remaining mismatch decay before the trial.
  Eigen::MatrixXd state = causal_.SteadyStateInitialConditions() * buffer(0, 0);
  causal_.Filter(buffer, buffer, state);
  if (has_anticausal_) {
    buffer.col(0).reverseInPlace();
    Eigen::MatrixXd back_state = anticausal_.SteadyStateInitialConditions() * buffer(0, 0);
    anticausal_.Filter(buffer, buffer, back_state);
    buffer.col(0).reverseInPlace();
  }
  return buffer.col(0).segment(p + preview_, n);
}

Eigen::VectorXcd PlantInverse::FrequencyResponse(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const {
  Eigen::VectorXcd response = causal_.FrequencyResponse(frequencies_hz);
  if (has_anticausal_) {
    // Time reversal maps H(z) to H(1/z): the response at -f.
    response.array() *= anticausal_.FrequencyResponse(-frequencies_hz).array();
  }
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    const double w = 2.0 * std::numbers::pi * frequencies_hz(i) * sample_time_;
    response(i) *= std::polar(1.0, w * preview_);
  }
  return response;
}

Eigen::VectorXcd PlantInverse::ModelFrequencyResponse(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const {
  Eigen::VectorXcd response(frequencies_hz.size());
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    const Complex z = std::polar(1.0, 2.0 * std::numbers::pi * frequencies_hz(i) * sample_time_);
    Complex value = gain_;
    for (const Complex& zero : zeros_) value *= z - zero;
    for (const Complex& pole : poles_) value /= z - pole;
    response(i) = value;
  }
  return response;
}

}  // namespace ilc::design
