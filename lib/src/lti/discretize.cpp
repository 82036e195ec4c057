// Continuous <-> discrete conversion by zero-order hold and Tustin.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "ilc/core/errors.h"
#include "ilc/core/lti.h"

namespace ilc {
namespace {

// True if the square matrix M is numerically invertible.
bool Invertible(const Eigen::MatrixXd& M) {
  if (M.rows() == 0) return true;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  lu.setThreshold(1e3 * std::numeric_limits<double>::epsilon());
  return lu.isInvertible();
}

}  // namespace

bool DiscretizationOptions::IsValid(std::string* why) const {
  if (!std::isfinite(prewarp_frequency_hz) || prewarp_frequency_hz < 0.0) {
    if (why != nullptr) {
      *why = internal::Concat("prewarp_frequency_hz = ", prewarp_frequency_hz,
                              ", expected a finite value >= 0 (0 disables prewarping)");
    }
    return false;
  }
  if (prewarp_frequency_hz > 0.0 && method != DiscretizationMethod::kTustin) {
    if (why != nullptr) *why = "prewarp_frequency_hz > 0 is only meaningful with method kTustin";
    return false;
  }
  return true;
}

StateSpace Discretize(const StateSpace& sys, double sample_time,
                      const DiscretizationOptions& options) {
  ValidateStateSpace(sys, "Discretize");
  ILC_CHECK_ARGUMENT(!sys.IsDiscrete(),
                     "Discretize: the system is already discrete (sample_time = ", sys.sample_time,
                     " s)");
  ILC_CHECK_ARGUMENT(std::isfinite(sample_time) && sample_time > 0.0,
                     "Discretize: sample_time = ", sample_time,
                     ", expected a finite value > 0 (s)");
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "Discretize: options: ", why);

  const Eigen::Index n = sys.states(), m = sys.inputs();
  StateSpace d;
  d.sample_time = sample_time;
  if (options.method == DiscretizationMethod::kZeroOrderHold) {
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
    M.topLeftCorner(n, n) = sys.A * sample_time;
    M.topRightCorner(n, m) = sys.B * sample_time;
    const Eigen::MatrixXd E = M.exp();
    d.A = E.topLeftCorner(n, n);
    d.B = E.topRightCorner(n, m);
    d.C = sys.C;
    d.D = sys.D;
    return d;
  }

  double T = sample_time;
  if (options.prewarp_frequency_hz > 0.0) {
    const double nyquist = 0.5 / sample_time;
    ILC_CHECK_ARGUMENT(options.prewarp_frequency_hz < nyquist,
                       "Discretize: prewarp_frequency_hz = ", options.prewarp_frequency_hz,
                       " Hz, expected below the Nyquist frequency ", nyquist, " Hz");
    const double w = 2.0 * std::numbers::pi * options.prewarp_frequency_hz;
    T = 2.0 * std::tan(w * sample_time / 2.0) / w;
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd ima = I - 0.5 * T * sys.A;
  ILC_CHECK_ARGUMENT(Invertible(ima),
                     "Discretize: I - A Ts/2 is singular (a pole at s = 2/Ts = ", 2.0 / T,
                     "); Tustin cannot map it");
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(ima);
  d.A = lu.solve(I + 0.5 * T * sys.A);
  d.B = lu.solve(T * sys.B);
  d.C = ima.transpose().partialPivLu().solve(sys.C.transpose()).transpose();
  d.D = sys.D + 0.5 * sys.C * d.B;
  return d;
}

StateSpace ContinuousFromDiscrete(const StateSpace& sys, DiscretizationMethod method) {
  ValidateStateSpace(sys, "ContinuousFromDiscrete");
  ILC_CHECK_ARGUMENT(sys.IsDiscrete(), "ContinuousFromDiscrete: the system is continuous");
  const Eigen::Index n = sys.states(), m = sys.inputs();
  const double T = sys.sample_time;
  StateSpace c;
  c.sample_time = 0.0;
  if (method == DiscretizationMethod::kZeroOrderHold) {
    if (n > 0) {
      const Eigen::VectorXcd ev = sys.A.eigenvalues();
      for (Eigen::Index i = 0; i < n; ++i) {
        const bool bad = std::abs(ev(i).imag()) <= 1e-12 * std::max(1.0, std::abs(ev(i))) &&
                         ev(i).real() <= 1e-12;
        ILC_CHECK_ARGUMENT(!bad, "ContinuousFromDiscrete: Ad has the eigenvalue ", ev(i).real(),
                           " on the closed negative real axis; no real ZOH equivalent exists");
      }
    }
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n + m, n + m);
    M.topLeftCorner(n, n) = sys.A;
    M.topRightCorner(n, m) = sys.B;
    const Eigen::MatrixXd L = M.log() / T;
    c.A = L.topLeftCorner(n, n);
    c.B = L.topRightCorner(n, m);
    c.C = sys.C;
    c.D = sys.D;
    return c;
  }
  // Inverse of the bilinear realization of Discretize. With M = I - A T/2,
  // Ad = M^-1 (2I - M) gives M = 2 (I + Ad)^-1; then A = (2/T)(I - M),
  // B = M Bd / T, C = Cd M, D = Dd - Cd B T / 2.
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd P = I + sys.A;
  ILC_CHECK_ARGUMENT(Invertible(P),
                     "ContinuousFromDiscrete: I + Ad is singular (a pole at z = -1); Tustin "
                     "cannot map it back");
  const Eigen::MatrixXd M = P.partialPivLu().solve(2.0 * I);
  c.A = (2.0 / T) * (I - M);
  c.B = M * sys.B / T;
  c.C = sys.C * M;
  c.D = sys.D - 0.5 * T * sys.C * c.B;
  return c;
}

}  // namespace ilc
