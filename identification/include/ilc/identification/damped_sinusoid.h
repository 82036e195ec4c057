#pragma once
// A damped sinusoid on an offset and a drift, and its estimator from samples.
//
// Model (t_k in s, from the window's start; y in any unit):
//   y(t) = e^{-zeta omega t} [c_1 cos(omega_d t) + c_2 sin(omega_d t)] + c_3 + c_4 t,
//   omega = 2 pi f (rad/s, undamped), omega_d = omega sqrt(1 - zeta^2),
// e.g. the residual vibration of a mode after a motion stops.
//
// Estimator (FitDampedSinusoid): separable least squares (variable
// projection; G. H. Golub and V. Pereyra, SIAM J. Numer. Anal. 10(2),
// 1973): for a fixed (f, zeta) the model is linear in c, so c follows from
// the normal equations and (f, zeta) is the minimum of the residual
// |y - Phi c|^2 over a grid, linear in f and geometric in zeta. The
// estimate is exact to the grid's spacing; no refinement below it.

#include <Eigen/Core>
#include <string>

namespace ilc::identification {

/// Options of FitDampedSinusoid: the search grid.
struct DampedSinusoidOptions {
  /// Frequency grid f_min_hz + i (f_max_hz - f_min_hz) / (frequencies - 1),
  /// Hz (0 < f_min_hz < f_max_hz; frequencies >= 2).
  double f_min_hz = 2.5;
  double f_max_hz = 6.0;
  int frequencies = 351;
  /// Damping grid damping_min (damping_max / damping_min)^(j / (dampings -
  /// 1)) (0 < damping_min < damping_max < 1; dampings >= 2).
  double damping_min = 0.005;
  double damping_max = 0.2;
  int dampings = 30;

  bool IsValid(std::string* why) const;
};

/// Outcome of FitDampedSinusoid.
struct DampedSinusoidFit {
  double frequency_hz = 0.0;  ///< f (undamped), Hz, a grid point
  double damping = 0.0;       ///< zeta, a grid point
  /// c_1 .. c_4 of the file comment at (f, zeta) (units of y; c_4 per s).
  Eigen::Vector4d coefficients = Eigen::Vector4d::Zero();
  /// |y - Phi c|^2 at the estimate (units of y squared).
  double cost = 0.0;
  /// The estimate lies on a limit of the grid.
  bool at_range_limit = false;
  int evaluations = 0;  ///< grid points evaluated

  std::string BriefReport() const;
};

/// Fits the model of the file comment to samples y (t_k, y_k), t in s.
/// @throws std::invalid_argument for invalid options, sizes that differ,
///         fewer than 5 samples or non-finite data.
DampedSinusoidFit FitDampedSinusoid(const Eigen::Ref<const Eigen::VectorXd>& t,
                                    const Eigen::Ref<const Eigen::VectorXd>& y,
                                    const DampedSinusoidOptions& options = {});

}  // namespace ilc::identification
