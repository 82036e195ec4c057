#include "ilc/robot/vibration.h"

#include <Eigen/Dense>
#include <cmath>
#include <complex>

#include "ilc/core/errors.h"

namespace ilc::robot {

double SignedAngle(const Eigen::Vector2d& r, const Eigen::Vector2d& a) {
  return std::atan2(r.x() * a.y() - r.y() * a.x(), r.dot(a));
}

Eigen::VectorXd AngleError(const Eigen::Ref<const Eigen::MatrixXd>& tip_reference,
                           const Eigen::Ref<const Eigen::MatrixXd>& base_reference,
                           const Eigen::Ref<const Eigen::MatrixXd>& tip,
                           const Eigen::Ref<const Eigen::MatrixXd>& base) {
  const Eigen::Index n = tip.rows();
  ILC_CHECK_ARGUMENT(tip.cols() == 2 && base.cols() == 2 && tip_reference.cols() == 2 &&
                         base_reference.cols() == 2 && base.rows() == n &&
                         tip_reference.rows() == n && base_reference.rows() == n,
                     "AngleError: expected four N x 2 arrays, got ", tip_reference.rows(), "x",
                     tip_reference.cols(), ", ", base_reference.rows(), "x", base_reference.cols(),
                     ", ", tip.rows(), "x", tip.cols(), ", ", base.rows(), "x", base.cols());
  Eigen::VectorXd phi(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    phi(k) = SignedAngle((tip_reference.row(k) - base_reference.row(k)).transpose(),
                         (tip.row(k) - base.row(k)).transpose());
  }
  return phi;
}

Eigen::VectorXd OffsetError(const Eigen::Ref<const Eigen::MatrixXd>& tip,
                            const Eigen::Ref<const Eigen::MatrixXd>& tip_reference,
                            const Eigen::Ref<const Eigen::VectorXd>& phi_e,
                            const Eigen::Ref<const Eigen::MatrixXd>& o_j2) {
  const Eigen::Index n = tip.rows();
  ILC_CHECK_ARGUMENT(tip.cols() == 2 && tip_reference.cols() == 2 && o_j2.cols() == 2 &&
                         tip_reference.rows() == n && o_j2.rows() == n && phi_e.size() == n,
                     "OffsetError: expected N x 2 tip, tip_reference, o_j2 and N phi_e, got N = ",
                     n, ", ", tip_reference.rows(), ", ", o_j2.rows(), ", ", phi_e.size());
  Eigen::VectorXd delta(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    // R(k) of eq. (16) rotates by -phi_e.
    const double c = std::cos(phi_e(k)), s = std::sin(phi_e(k));
    const Eigen::Vector2d r = (tip.row(k) - o_j2.row(k)).transpose();
    const double x_tc = o_j2(k, 0) + c * r.x() + s * r.y();
    delta(k) = x_tc - tip_reference(k, 0);
  }
  return delta;
}

TriangulationResult TriangulateRotationCentre(const Eigen::Ref<const Eigen::MatrixXd>& ref,
                                              const Eigen::Ref<const Eigen::MatrixXd>& act,
                                              int window, double min_information) {
  const Eigen::Index n = ref.rows();
  ILC_CHECK_ARGUMENT(ref.cols() == 2 && act.cols() == 2 && act.rows() == n,
                     "TriangulateRotationCentre: expected two N x 2 arrays, got ", ref.rows(), "x",
                     ref.cols(), " and ", act.rows(), "x", act.cols());
  ILC_CHECK_ARGUMENT(window >= 2, "TriangulateRotationCentre: window must be >= 2, got ", window);
  TriangulationResult out;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0.0;
  for (Eigen::Index start = 0; start + window <= n; start += window) {
    // The centre is on the perpendicular bisector of P_ref and P_act:
    // d . c = d . (P_ref + P_act) / 2, d = P_act - P_ref (exact for any angle).
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (Eigen::Index k = start; k < start + window; ++k) {
      const Eigen::Vector2d d = (act.row(k) - ref.row(k)).transpose();
      A += d * d.transpose();
      b += d * d.dot(0.5 * (ref.row(k) + act.row(k)).transpose());
    }
    const double tr = A.trace(), det = A.determinant();
    const double lmin = 0.5 * tr - std::sqrt(std::max(0.25 * tr * tr - det, 0.0));
    if (!(lmin > min_information)) continue;
    sum += lmin * A.inverse() * b;
    weight += lmin;
    ++out.windows_used;
  }
  ILC_CHECK_ARGUMENT(out.windows_used > 0,
                     "TriangulateRotationCentre: no window is informative (the point barely "
                     "moves or its deviation keeps one direction); use longer windows");
  out.centre = sum / weight;
  out.phi_e.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    out.phi_e(k) = SignedAngle(ref.row(k).transpose() - out.centre, act.row(k).transpose() - out.centre);
  }
  return out;
}

double Correlation(const Eigen::Ref<const Eigen::VectorXd>& a,
                   const Eigen::Ref<const Eigen::VectorXd>& b) {
  ILC_CHECK_ARGUMENT(a.size() == b.size() && a.size() >= 2,
                     "Correlation: expected two vectors of the same size >= 2, got ", a.size(),
                     " and ", b.size());
  const Eigen::VectorXd x = a.array() - a.mean(), y = b.array() - b.mean();
  const double den = std::sqrt(x.squaredNorm() * y.squaredNorm());
  return den > 0.0 ? x.dot(y) / den : 0.0;
}

double Spectrum::PeakHz() const {
  Eigen::Index i = 0;
  amplitude.maxCoeff(&i);
  return frequency_hz(i);
}

double Spectrum::EnergyFractionBelow(double f_hz) const {
  const double total = amplitude.squaredNorm();
  double below = 0.0;
  for (Eigen::Index i = 0; i < amplitude.size(); ++i) {
    if (frequency_hz(i) <= f_hz) below += amplitude(i) * amplitude(i);
  }
  return total > 0.0 ? below / total : 0.0;
}

Spectrum AmplitudeSpectrum(const Eigen::Ref<const Eigen::VectorXd>& signal, double sample_time,
                           double df, double f_max) {
  ILC_CHECK_ARGUMENT(sample_time > 0 && df > 0 && f_max > df,
                     "AmplitudeSpectrum: need sample_time > 0 and 0 < df < f_max, got ",
                     sample_time, ", ", df, ", ", f_max);
  const Eigen::VectorXd x = signal.array() - signal.mean();
  const int m = static_cast<int>(std::floor(f_max / df));
  Spectrum s;
  s.frequency_hz.resize(m);
  s.amplitude.resize(m);
  for (int i = 0; i < m; ++i) {
    const double f = (i + 1) * df;
    // exp(-j 2 pi f t_k) by recurrence.
    const std::complex<double> step = std::polar(1.0, -2.0 * M_PI * f * sample_time);
    std::complex<double> w = 1.0, acc = 0.0;
    for (Eigen::Index k = 0; k < x.size(); ++k) {
      acc += x(k) * w;
      w *= step;
    }
    s.frequency_hz(i) = f;
    s.amplitude(i) = 2.0 * std::abs(acc) / static_cast<double>(x.size());
  }
  return s;
}

}  // namespace ilc::robot
