#include "ilc/core/filter.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "filter_internal.h"
#include "ilc/core/errors.h"

namespace ilc {
namespace filter_internal {

void RunSos(const Eigen::MatrixXd& sos, const double* in, double* out, Eigen::Index n, double* z) {
  const Eigen::Index sections = sos.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    double v = in[i];
    for (Eigen::Index s = 0; s < sections; ++s) {
      double* zs = z + 2 * s;
      const double w = sos(s, 0) * v + zs[0];
      zs[0] = sos(s, 1) * v - sos(s, 4) * w + zs[1];
      zs[1] = sos(s, 2) * v - sos(s, 5) * w;
      v = w;
    }
    out[i] = v;
  }
}

void RunTransferFunction(const Eigen::VectorXd& b, const Eigen::VectorXd& a, const double* in,
                         double* out, Eigen::Index n, double* z) {
  const Eigen::Index m = b.size() - 1;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double v = in[i];
    if (m == 0) {
      out[i] = b(0) * v;
      continue;
    }
    const double w = b(0) * v + z[0];
    for (Eigen::Index k = 0; k + 1 < m; ++k) z[k] = z[k + 1] + b(k + 1) * v - a(k + 1) * w;
    z[m - 1] = b(m) * v - a(m) * w;
    out[i] = w;
  }
}

Eigen::Index CheckedPadLength(const FiltFiltOptions& options, int default_pad_length,
                              Eigen::Index samples, const char* who) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), who, ": ", why);
  const Eigen::Index edge = options.pad_type == PadType::kNone ? 0
                            : options.pad_length < 0           ? default_pad_length
                                                               : options.pad_length;
  ILC_CHECK_ARGUMENT(samples > edge, who, ": the signal has ", samples,
                     " samples but must have more than the pad length ", edge,
                     " (use a longer signal or a smaller FiltFiltOptions::pad_length)");
  return edge;
}

}  // namespace filter_internal

namespace {

void CheckStateSizes(const char* who, const Eigen::Ref<const Eigen::MatrixXd>& x,
                     const Eigen::Ref<Eigen::MatrixXd>& y, const Eigen::Ref<Eigen::MatrixXd>& state,
                     Eigen::Index state_size) {
  ILC_CHECK_ARGUMENT(y.rows() == x.rows() && y.cols() == x.cols(), who, ": output is ", y.rows(),
                     "x", y.cols(), " but the input is ", x.rows(), "x", x.cols());
  ILC_CHECK_ARGUMENT(state.rows() == state_size && state.cols() == x.cols(), who, ": state is ",
                     state.rows(), "x", state.cols(), " but must be ", state_size, "x", x.cols(),
                     " (state_size() x channels)");
}

void CheckSampleRate(const char* who, double sample_rate_hz) {
  ILC_CHECK_ARGUMENT(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0, who,
                     ": sample_rate_hz must be finite and > 0, got ", sample_rate_hz);
}

// exp(-j 2 pi f / fs): z^-1 on the unit circle.
std::complex<double> UnitDelay(double f, double fs) {
  return std::polar(1.0, -2.0 * std::numbers::pi * f / fs);
}

// c0 + c1 q + c2 q^2 + ... by Horner from the highest power.
std::complex<double> Polyval(const Eigen::Ref<const Eigen::VectorXd>& c, std::complex<double> q) {
  std::complex<double> acc = 0.0;
  for (Eigen::Index i = c.size() - 1; i >= 0; --i) acc = acc * q + c(i);
  return acc;
}

}  // namespace

bool FiltFiltOptions::IsValid(std::string* why) const {
  if (pad_length < -1) {
    if (why) {
      *why = internal::Concat("pad_length must be >= 0 (or -1 for the default), got ", pad_length);
    }
    return false;
  }
  return true;
}

// ----------------------------------------------------------------------------
// SosFilter

SosFilter::SosFilter() : sections_(1, 6) { sections_ << 1, 0, 0, 1, 0, 0; }

SosFilter::SosFilter(const Eigen::Ref<const Eigen::MatrixXd>& sections, double sample_rate_hz)
    : sections_(sections), sample_rate_hz_(sample_rate_hz) {
  ILC_CHECK_ARGUMENT(
      sections.rows() >= 1 && sections.cols() == 6,
      "SosFilter: sections must be n x 6 with n >= 1 (rows [b0 b1 b2 a0 a1 a2]), got ",
      sections.rows(), "x", sections.cols());
  ILC_CHECK_ARGUMENT(sections.allFinite(), "SosFilter: sections contain a non-finite entry");
  CheckSampleRate("SosFilter", sample_rate_hz);
  for (Eigen::Index s = 0; s < sections_.rows(); ++s) {
    ILC_CHECK_ARGUMENT(sections_(s, 3) != 0.0, "SosFilter: section ", s, " has a0 == 0");
    sections_.row(s) /= sections(s, 3);
  }
}

double SosFilter::DcGain() const {
  double gain = 1.0;
  for (Eigen::Index s = 0; s < num_sections(); ++s) {
    gain *= sections_.row(s).head<3>().sum() / sections_.row(s).tail<3>().sum();
  }
  return gain;
}

Eigen::VectorXcd SosFilter::FrequencyResponse(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const {
  Eigen::VectorXcd h(frequencies_hz.size());
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    const std::complex<double> q = UnitDelay(frequencies_hz(i), sample_rate_hz_);
    std::complex<double> hi = 1.0;
    for (Eigen::Index s = 0; s < num_sections(); ++s) {
      hi *= Polyval(sections_.row(s).head<3>().transpose(), q) /
            Polyval(sections_.row(s).tail<3>().transpose(), q);
    }
    h(i) = hi;
  }
  return h;
}

Eigen::VectorXd SosFilter::SteadyStateInitialConditions() const {
  Eigen::VectorXd zi(state_size());
  double scale = 1.0;  // steady-state input of the current section
  for (Eigen::Index s = 0; s < num_sections(); ++s) {
    const double b0 = sections_(s, 0), b1 = sections_(s, 1), b2 = sections_(s, 2);
    const double a1 = sections_(s, 4), a2 = sections_(s, 5);
    const double a_sum = 1.0 + a1 + a2;
    ILC_CHECK_ARGUMENT(a_sum != 0.0, "SosFilter: section ", s,
                       " has a pole at z = 1 (1 + a1 + a2 == 0): no steady state");
    const double gain = (b0 + b1 + b2) / a_sum;  // unit-step steady-state output
    zi(2 * s) = scale * (gain - b0);
    zi(2 * s + 1) = scale * (b2 - a2 * gain);
    scale *= gain;
  }
  return zi;
}

Eigen::MatrixXd SosFilter::Filter(const Eigen::Ref<const Eigen::MatrixXd>& x) const {
  Eigen::MatrixXd y(x.rows(), x.cols());
  Eigen::MatrixXd state = Eigen::MatrixXd::Zero(state_size(), x.cols());
  Filter(x, y, state);
  return y;
}

void SosFilter::Filter(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Ref<Eigen::MatrixXd> y,
                       Eigen::Ref<Eigen::MatrixXd> state) const {
  CheckStateSizes("SosFilter::Filter", x, y, state, state_size());
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    filter_internal::RunSos(sections_, x.col(j).data(), y.col(j).data(), x.rows(),
                            state.col(j).data());
  }
}

void SosFilter::Step(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y,
                     Eigen::Ref<Eigen::MatrixXd> state) const {
  ILC_CHECK_ARGUMENT(y.size() == x.size(), "SosFilter::Step: output has ", y.size(),
                     " entries but the input has ", x.size());
  ILC_CHECK_ARGUMENT(state.rows() == state_size() && state.cols() == x.size(),
                     "SosFilter::Step: state is ", state.rows(), "x", state.cols(), " but must be ",
                     state_size(), "x", x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double in = x(j);
    filter_internal::RunSos(sections_, &in, &y(j), 1, state.col(j).data());
  }
}

int SosFilter::DefaultPadLength() const {
  const auto zero_b2 = (sections_.col(2).array() == 0.0).count();
  const auto zero_a2 = (sections_.col(5).array() == 0.0).count();
  return static_cast<int>(3 * (2 * num_sections() + 1 - std::min(zero_b2, zero_a2)));
}

Eigen::MatrixXd SosFilter::FiltFilt(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                    const FiltFiltOptions& options) const {
  const Eigen::Index edge = filter_internal::CheckedPadLength(options, DefaultPadLength(), x.rows(),
                                                              "SosFilter::FiltFilt");
  return filter_internal::ForwardBackward(x, edge, options.pad_type, SteadyStateInitialConditions(),
                                          [this](double* data, Eigen::Index n, double* z) {
                                            filter_internal::RunSos(sections_, data, data, n, z);
                                          });
}

TransferFunctionFilter SosFilter::ToTransferFunction() const {
  Eigen::VectorXd b = Eigen::VectorXd::Ones(1), a = Eigen::VectorXd::Ones(1);
  for (Eigen::Index s = 0; s < num_sections(); ++s) {
    Eigen::VectorXd nb = Eigen::VectorXd::Zero(b.size() + 2),
                    na = Eigen::VectorXd::Zero(a.size() + 2);
    for (Eigen::Index i = 0; i < b.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        nb(i + k) += b(i) * sections_(s, k);
        na(i + k) += a(i) * sections_(s, 3 + k);
      }
    }
    b.swap(nb);
    a.swap(na);
  }
  return TransferFunctionFilter(b, a, sample_rate_hz_);
}

// ----------------------------------------------------------------------------
// TransferFunctionFilter

TransferFunctionFilter::TransferFunctionFilter()
    : b_(Eigen::VectorXd::Ones(1)), a_(Eigen::VectorXd::Ones(1)), bp_(b_), ap_(a_) {}

TransferFunctionFilter::TransferFunctionFilter(const Eigen::Ref<const Eigen::VectorXd>& b,
                                               const Eigen::Ref<const Eigen::VectorXd>& a,
                                               double sample_rate_hz)
    : sample_rate_hz_(sample_rate_hz) {
  ILC_CHECK_ARGUMENT(b.size() >= 1, "TransferFunctionFilter: numerator b is empty");
  ILC_CHECK_ARGUMENT(a.size() >= 1, "TransferFunctionFilter: denominator a is empty");
  ILC_CHECK_ARGUMENT(b.allFinite(), "TransferFunctionFilter: numerator b has a non-finite entry");
  ILC_CHECK_ARGUMENT(a.allFinite(), "TransferFunctionFilter: denominator a has a non-finite entry");
  ILC_CHECK_ARGUMENT(a(0) != 0.0, "TransferFunctionFilter: denominator a[0] must be nonzero");
  CheckSampleRate("TransferFunctionFilter", sample_rate_hz);
  b_ = b / a(0);
  a_ = a / a(0);
  const Eigen::Index len = std::max(b.size(), a.size());
  bp_ = Eigen::VectorXd::Zero(len);
  ap_ = Eigen::VectorXd::Zero(len);
  bp_.head(b_.size()) = b_;
  ap_.head(a_.size()) = a_;
}

double TransferFunctionFilter::DcGain() const { return b_.sum() / a_.sum(); }

Eigen::VectorXcd TransferFunctionFilter::FrequencyResponse(
    const Eigen::Ref<const Eigen::VectorXd>& frequencies_hz) const {
  Eigen::VectorXcd h(frequencies_hz.size());
  for (Eigen::Index i = 0; i < frequencies_hz.size(); ++i) {
    const std::complex<double> q = UnitDelay(frequencies_hz(i), sample_rate_hz_);
    h(i) = Polyval(b_, q) / Polyval(a_, q);
  }
  return h;
}

Eigen::VectorXd TransferFunctionFilter::SteadyStateInitialConditions() const {
  const Eigen::Index m = state_size();
  const double a_sum = ap_.sum();
  ILC_CHECK_ARGUMENT(a_sum != 0.0,
                     "TransferFunctionFilter: pole at z = 1 (sum(a) == 0): no steady state");
  const double gain = bp_.sum() / a_sum;
  // Direct form II transposed at rest under a unit step:
  // z[k] = sum_{i > k} (b[i] - a[i] gain).
  Eigen::VectorXd zi(m);
  double acc = 0.0;
  for (Eigen::Index k = m - 1; k >= 0; --k) {
    acc += bp_(k + 1) - ap_(k + 1) * gain;
    zi(k) = acc;
  }
  return zi;
}

Eigen::MatrixXd TransferFunctionFilter::Filter(const Eigen::Ref<const Eigen::MatrixXd>& x) const {
  Eigen::MatrixXd y(x.rows(), x.cols());
  Eigen::MatrixXd state = Eigen::MatrixXd::Zero(state_size(), x.cols());
  Filter(x, y, state);
  return y;
}

void TransferFunctionFilter::Filter(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                    Eigen::Ref<Eigen::MatrixXd> y,
                                    Eigen::Ref<Eigen::MatrixXd> state) const {
  CheckStateSizes("TransferFunctionFilter::Filter", x, y, state, state_size());
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    filter_internal::RunTransferFunction(bp_, ap_, x.col(j).data(), y.col(j).data(), x.rows(),
                                         state.col(j).data());
  }
}

void TransferFunctionFilter::Step(const Eigen::Ref<const Eigen::VectorXd>& x,
                                  Eigen::Ref<Eigen::VectorXd> y,
                                  Eigen::Ref<Eigen::MatrixXd> state) const {
  ILC_CHECK_ARGUMENT(y.size() == x.size(), "TransferFunctionFilter::Step: output has ", y.size(),
                     " entries but the input has ", x.size());
  ILC_CHECK_ARGUMENT(state.rows() == state_size() && state.cols() == x.size(),
                     "TransferFunctionFilter::Step: state is ", state.rows(), "x", state.cols(),
                     " but must be ", state_size(), "x", x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double in = x(j);
    filter_internal::RunTransferFunction(bp_, ap_, &in, &y(j), 1, state.col(j).data());
  }
}

int TransferFunctionFilter::DefaultPadLength() const {
  return static_cast<int>(3 * std::max(b_.size(), a_.size()));
}

Eigen::MatrixXd TransferFunctionFilter::FiltFilt(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                                 const FiltFiltOptions& options) const {
  const Eigen::Index edge = filter_internal::CheckedPadLength(options, DefaultPadLength(), x.rows(),
                                                              "TransferFunctionFilter::FiltFilt");
  return filter_internal::ForwardBackward(x, edge, options.pad_type, SteadyStateInitialConditions(),
                                          [this](double* data, Eigen::Index n, double* z) {
                                            filter_internal::RunTransferFunction(bp_, ap_, data,
                                                                                 data, n, z);
                                          });
}

// ----------------------------------------------------------------------------
// Derivatives

Eigen::MatrixXd FirstDerivative(const Eigen::Ref<const Eigen::MatrixXd>& y, double dt) {
  const Eigen::Index n = y.rows();
  ILC_CHECK_ARGUMENT(n >= 3, "FirstDerivative: the signal needs at least 3 samples, got ", n);
  ILC_CHECK_ARGUMENT(std::isfinite(dt) && dt > 0.0,
                     "FirstDerivative: dt must be finite and > 0, got ", dt);
  Eigen::MatrixXd d(n, y.cols());
  const double h2 = 2.0 * dt;
  d.middleRows(1, n - 2) = (y.bottomRows(n - 2) - y.topRows(n - 2)) / h2;
  d.row(0) = (-3.0 * y.row(0) + 4.0 * y.row(1) - y.row(2)) / h2;
  d.row(n - 1) = (3.0 * y.row(n - 1) - 4.0 * y.row(n - 2) + y.row(n - 3)) / h2;
  return d;
}

Eigen::MatrixXd SecondDerivative(const Eigen::Ref<const Eigen::MatrixXd>& y, double dt) {
  const Eigen::Index n = y.rows();
  ILC_CHECK_ARGUMENT(n >= 4, "SecondDerivative: the signal needs at least 4 samples, got ", n);
  ILC_CHECK_ARGUMENT(std::isfinite(dt) && dt > 0.0,
                     "SecondDerivative: dt must be finite and > 0, got ", dt);
  Eigen::MatrixXd d(n, y.cols());
  const double hh = dt * dt;
  d.middleRows(1, n - 2) =
      (y.bottomRows(n - 2) - 2.0 * y.middleRows(1, n - 2) + y.topRows(n - 2)) / hh;
  d.row(0) = (2.0 * y.row(0) - 5.0 * y.row(1) + 4.0 * y.row(2) - y.row(3)) / hh;
  d.row(n - 1) = (2.0 * y.row(n - 1) - 5.0 * y.row(n - 2) + 4.0 * y.row(n - 3) - y.row(n - 4)) / hh;
  return d;
}

FilteredDerivatives FilterAndDifferentiate(const SosFilter& filter,
                                           const Eigen::Ref<const Eigen::MatrixXd>& x,
                                           const FiltFiltOptions& options) {
  ILC_CHECK_ARGUMENT(x.rows() >= 4,
                     "FilterAndDifferentiate: the signal needs at least 4 samples, got ", x.rows());
  FilteredDerivatives out;
  out.value = filter.FiltFilt(x, options);
  const double dt = 1.0 / filter.sample_rate_hz();
  out.first = FirstDerivative(out.value, dt);
  out.second = SecondDerivative(out.value, dt);
  return out;
}

}  // namespace ilc
