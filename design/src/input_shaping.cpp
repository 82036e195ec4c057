#include "ilc/design/input_shaping.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ilc::design {

const char* ToString(ShaperKind kind) {
  switch (kind) {
    case ShaperKind::kZv:
      return "zv";
    case ShaperKind::kZvd:
      return "zvd";
  }
  return "?";
}

InputShaper DesignShaper(ShaperKind kind, double frequency_hz, double damping) {
  if (!(std::isfinite(frequency_hz) && frequency_hz > 0.0)) {
    throw std::invalid_argument("DesignShaper: frequency_hz = " + std::to_string(frequency_hz) +
                                " must be finite and > 0");
  }
  if (!(damping >= 0.0 && damping < 1.0)) {
    throw std::invalid_argument("DesignShaper: damping = " + std::to_string(damping) +
                                " must be in [0, 1)");
  }
  const double root = std::sqrt(1.0 - damping * damping);
  const double k = std::exp(-damping * std::numbers::pi / root);
  const double half_period = 0.5 / (frequency_hz * root);
  InputShaper s;
  s.kind = kind;
  s.frequency_hz = frequency_hz;
  s.damping = damping;
  if (kind == ShaperKind::kZv) {
    s.times = Eigen::Vector2d(0.0, half_period);
    s.amplitudes = Eigen::Vector2d(1.0, k) / (1.0 + k);
  } else {
    s.times = Eigen::Vector3d(0.0, half_period, 2.0 * half_period);
    s.amplitudes = Eigen::Vector3d(1.0, 2.0 * k, k * k) / ((1.0 + k) * (1.0 + k));
  }
  return s;
}

double ResidualVibration(const InputShaper& shaper, double frequency_hz, double damping) {
  const double w = 2.0 * std::numbers::pi * frequency_hz;
  const double wd = w * std::sqrt(1.0 - damping * damping);
  double c = 0.0, s = 0.0;
  for (Eigen::Index i = 0; i < shaper.times.size(); ++i) {
    const double t = shaper.times(i);
    const double a = shaper.amplitudes(i) * std::exp(damping * w * t);
    c += a * std::cos(wd * t);
    s += a * std::sin(wd * t);
  }
  return std::exp(-damping * w * shaper.duration()) * std::hypot(c, s);
}

Eigen::MatrixXd ApplyShaper(const InputShaper& shaper, const Eigen::Ref<const Eigen::MatrixXd>& x,
                            double sample_time) {
  if (!(sample_time > 0.0) || shaper.times.size() == 0 ||
      shaper.times.size() != shaper.amplitudes.size()) {
    throw std::invalid_argument("ApplyShaper: sample_time must be > 0 and the shaper non-empty");
  }
  const Eigen::Index n = x.rows();
  Eigen::MatrixXd y = Eigen::MatrixXd::Zero(n, x.cols());
  if (n == 0) return y;
  for (Eigen::Index i = 0; i < shaper.times.size(); ++i) {
    // x(t_k - t_i): a shift by whole samples plus a linear interpolation.
    const double shift = shaper.times(i) / sample_time;
    const auto whole = static_cast<Eigen::Index>(std::floor(shift));
    const double frac = shift - static_cast<double>(whole);
    const double a = shaper.amplitudes(i);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index k0 = std::max<Eigen::Index>(k - whole, 0);      // x at t_k - whole Ts
      const Eigen::Index k1 = std::max<Eigen::Index>(k - whole - 1, 0);  // one sample earlier
      y.row(k) += a * ((1.0 - frac) * x.row(k0) + frac * x.row(k1));
    }
  }
  return y;
}

}  // namespace ilc::design
