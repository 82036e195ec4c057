// Butterworth design and zero/pole pairing into second-order sections.
// The pairing follows scipy.signal.zpk2sos(pairing='nearest') step by step
// so that designs can be compared with scipy section by section.

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

#include "ilc/core/errors.h"
#include "ilc/core/filter.h"

namespace ilc {
namespace {

using Complex = std::complex<double>;
constexpr double kConjugateTolerance = 100.0 * std::numeric_limits<double>::epsilon();

bool IsReal(Complex c) { return c.imag() == 0.0; }

// One member of each conjugate pair (positive imaginary part, the pair's
// average), sorted by real part, followed by the real values in ascending
// order (scipy's _cplxreal).
std::vector<Complex> ConjugatePairsThenReals(const Eigen::Ref<const Eigen::VectorXcd>& values,
                                             const char* what) {
  std::vector<Complex> sorted(values.data(), values.data() + values.size());
  std::stable_sort(sorted.begin(), sorted.end(), [](Complex l, Complex r) {
    if (l.real() != r.real()) return l.real() < r.real();
    return std::abs(l.imag()) < std::abs(r.imag());
  });
  std::vector<Complex> reals, positive, negative;
  for (Complex c : sorted) {
    if (std::abs(c.imag()) <= kConjugateTolerance * std::abs(c)) {
      reals.emplace_back(c.real(), 0.0);
    } else {
      (c.imag() > 0.0 ? positive : negative).push_back(c);
    }
  }
  std::vector<Complex> out;
  std::vector<bool> used(negative.size(), false);
  for (Complex c : positive) {
    std::size_t best = negative.size();
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < negative.size(); ++k) {
      const double d = std::abs(c - std::conj(negative[k]));
      if (!used[k] && d < best_distance) {
        best = k;
        best_distance = d;
      }
    }
    ILC_CHECK_ARGUMENT(
        best < negative.size() && best_distance <= kConjugateTolerance * std::abs(negative[best]),
        "ZpkToSos: the ", what, " contain the complex value ", c.real(), "+", c.imag(),
        "j without its conjugate");
    used[best] = true;
    out.push_back((c + std::conj(negative[best])) / 2.0);
  }
  for (std::size_t k = 0; k < negative.size(); ++k) {
    ILC_CHECK_ARGUMENT(used[k], "ZpkToSos: the ", what, " contain the complex value ",
                       negative[k].real(), negative[k].imag(), "j without its conjugate");
  }
  out.insert(out.end(), reals.begin(), reals.end());
  return out;
}

// Index of the pole nearest the unit circle (first of equals).
std::size_t Worst(const std::vector<Complex>& p) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (std::abs(1.0 - std::abs(p[i])) < std::abs(1.0 - std::abs(p[best]))) best = i;
  }
  return best;
}

enum class Kind { kAny, kReal, kComplex };

// Index of the element of `from` of the wanted kind nearest `to`.
std::size_t Nearest(const std::vector<Complex>& from, Complex to, Kind kind) {
  std::size_t best = from.size();
  for (std::size_t i = 0; i < from.size(); ++i) {
    if (kind == Kind::kReal && !IsReal(from[i])) continue;
    if (kind == Kind::kComplex && IsReal(from[i])) continue;
    if (best == from.size() || std::abs(from[i] - to) < std::abs(from[best] - to)) best = i;
  }
  return best;
}

Complex Take(std::vector<Complex>& v, std::size_t i) {
  const Complex c = v[i];
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(i));
  return c;
}

// Monic polynomial (highest power first) with up to two roots, right-aligned
// into three coefficients.
void RootsToCoefficients(const std::vector<Complex>& roots, double* out3) {
  Complex c[3] = {1.0, 0.0, 0.0};
  for (Complex r : roots) {
    c[2] = c[2] - r * c[1];
    c[1] = c[1] - r * c[0];
  }
  const std::size_t len = roots.size() + 1;
  out3[0] = out3[1] = out3[2] = 0.0;
  for (std::size_t i = 0; i < len; ++i) out3[3 - len + i] = c[i].real();
}

void SetSection(Eigen::MatrixXd& sos, Eigen::Index row, const std::vector<Complex>& zeros,
                const std::vector<Complex>& poles) {
  double b[3], a[3];
  RootsToCoefficients(zeros, b);
  RootsToCoefficients(poles, a);
  sos.row(row) << b[0], b[1], b[2], a[0], a[1], a[2];
}

std::string Describe(double v) { return internal::Concat(v); }

}  // namespace

SosFilter ZpkToSos(const Eigen::Ref<const Eigen::VectorXcd>& zeros,
                   const Eigen::Ref<const Eigen::VectorXcd>& poles, double gain,
                   double sample_rate_hz) {
  ILC_CHECK_ARGUMENT(zeros.allFinite(), "ZpkToSos: zeros contain a non-finite value");
  ILC_CHECK_ARGUMENT(poles.allFinite(), "ZpkToSos: poles contain a non-finite value");
  ILC_CHECK_ARGUMENT(std::isfinite(gain), "ZpkToSos: gain must be finite, got ", gain);
  if (zeros.size() == 0 && poles.size() == 0) {
    Eigen::MatrixXd sos(1, 6);
    sos << gain, 0, 0, 1, 0, 0;
    return SosFilter(sos, sample_rate_hz);
  }
  // Equal numbers of zeros and poles (extra ones at the origin), even.
  Eigen::Index count = std::max(zeros.size(), poles.size());
  const Eigen::Index n_sections = (count + 1) / 2;
  count = 2 * n_sections;
  Eigen::VectorXcd z = Eigen::VectorXcd::Zero(count), p = Eigen::VectorXcd::Zero(count);
  z.head(zeros.size()) = zeros;
  p.head(poles.size()) = poles;
  std::vector<Complex> zc = ConjugatePairsThenReals(z, "zeros");
  std::vector<Complex> pc = ConjugatePairsThenReals(p, "poles");

  auto count_real = [](const std::vector<Complex>& v) {
    return std::count_if(v.begin(), v.end(), IsReal);
  };
  Eigen::MatrixXd sos = Eigen::MatrixXd::Zero(n_sections, 6);
  // The sections with poles nearest the unit circle are built first and go last.
  for (Eigen::Index si = n_sections - 1; si >= 0; --si) {
    const Complex p1 = Take(pc, Worst(pc));
    if (IsReal(p1) && count_real(pc) == 0) {
      // Last real pole (with its partner at the origin).
      const Complex z1 = Take(zc, Nearest(zc, p1, Kind::kReal));
      SetSection(sos, si, {z1, 0.0}, {p1, 0.0});
    } else if (pc.size() + 1 == zc.size() && !IsReal(p1) && count_real(pc) == 1 &&
               count_real(zc) == 1) {
      // One real pole and one real zero left: this pole must take a complex zero.
      const Complex z1 = Take(zc, Nearest(zc, p1, Kind::kComplex));
      SetSection(sos, si, {z1, std::conj(z1)}, {p1, std::conj(p1)});
    } else {
      Complex p2 = std::conj(p1);
      if (IsReal(p1)) {
        std::vector<Complex> reals;
        std::vector<std::size_t> index;
        for (std::size_t i = 0; i < pc.size(); ++i) {
          if (IsReal(pc[i])) {
            reals.push_back(pc[i]);
            index.push_back(i);
          }
        }
        p2 = Take(pc, index[Worst(reals)]);
      }
      if (zc.empty()) {
        SetSection(sos, si, {}, {p1, p2});
        continue;
      }
      const Complex z1 = Take(zc, Nearest(zc, p1, Kind::kAny));
      if (!IsReal(z1)) {
        SetSection(sos, si, {z1, std::conj(z1)}, {p1, p2});
      } else if (!zc.empty()) {
        const Complex z2 = Take(zc, Nearest(zc, p1, Kind::kReal));
        SetSection(sos, si, {z1, z2}, {p1, p2});
      } else {
        SetSection(sos, si, {z1}, {p1, p2});
      }
    }
  }
  sos.row(0).head<3>() *= gain;
  return SosFilter(sos, sample_rate_hz);
}

bool ButterworthSpec::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (order < 1) return fail(internal::Concat("order must be >= 1, got ", order));
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0)) {
    return fail("sample_rate_hz must be finite and > 0, got " + Describe(sample_rate_hz));
  }
  if (!std::isfinite(cutoff_hz))
    return fail("cutoff_hz must be finite, got " + Describe(cutoff_hz));
  if (!(cutoff_hz > 0.0)) return fail("cutoff_hz must be > 0, got " + Describe(cutoff_hz));
  if (!(cutoff_hz < 0.5 * sample_rate_hz)) {
    return fail("cutoff_hz = " + Describe(cutoff_hz) + " must be < the Nyquist frequency " +
                Describe(0.5 * sample_rate_hz) + " Hz (half of sample_rate_hz)");
  }
  return true;
}

SosFilter DesignButterworth(const ButterworthSpec& spec) {
  std::string why;
  ILC_CHECK_ARGUMENT(spec.IsValid(&why), "Butterworth design: ", why);
  const int n = spec.order;
  // Work in the normalised frequency of scipy (Nyquist = 1, "fs" = 2) so the
  // sections agree with scipy.signal.butter to rounding.
  const double wn = 2.0 * spec.cutoff_hz / spec.sample_rate_hz;
  const double fs2 = 4.0;                                             // 2 * fs
  const double warped = fs2 * std::tan(std::numbers::pi * wn / 2.0);  // prewarped cutoff
  const bool low = spec.band == FilterBand::kLowPass;

  Eigen::VectorXcd poles(n);
  Complex denominator = 1.0;  // prod(2 fs - s_m)
  for (int i = 0; i < n; ++i) {
    const int m = -n + 1 + 2 * i;
    const Complex prototype = -std::exp(Complex(0.0, std::numbers::pi * m / (2.0 * n)));
    const Complex s = low ? warped * prototype : warped / prototype;
    denominator *= fs2 - s;
    poles(i) = (fs2 + s) / (fs2 - s);
  }
  // Low-pass: analog gain warped^n, n zeros at s = inf -> z = -1.
  // High-pass: analog gain 1, n zeros at s = 0 -> z = 1.
  const Eigen::VectorXcd zeros = Eigen::VectorXcd::Constant(n, low ? -1.0 : 1.0);
  const double analog_numerator = low ? std::pow(warped, n) : std::pow(fs2, n);
  const double gain = (analog_numerator / denominator).real();
  return ZpkToSos(zeros, poles, gain, spec.sample_rate_hz);
}

SosFilter ButterworthLowPass(int order, double cutoff_hz, double sample_rate_hz) {
  return DesignButterworth({order, cutoff_hz, sample_rate_hz, FilterBand::kLowPass});
}

SosFilter ButterworthHighPass(int order, double cutoff_hz, double sample_rate_hz) {
  return DesignButterworth({order, cutoff_hz, sample_rate_hz, FilterBand::kHighPass});
}

}  // namespace ilc
