#pragma once
// Input shapers for a lightly damped mode (Singer and Seering, "Preshaping
// command inputs to reduce system vibration", ASME J. Dyn. Sys. Meas.
// Control 112, 1990): a command convolved with a few impulses of positive
// amplitudes A_i at times t_i, sum A_i = 1, so that the mode
// (frequency f, damping ratio zeta) is left at rest after the last impulse.
//
// With omega = 2 pi f, omega_d = omega sqrt(1 - zeta^2), T_d = 2 pi / omega_d
// and K = exp(-zeta pi / sqrt(1 - zeta^2)):
//   ZV : A = [1, K] / (1 + K),               t = [0, T_d / 2]
//   ZVD: A = [1, 2K, K^2] / (1 + K)^2,       t = [0, T_d / 2, T_d]
// The residual vibration of the mode after the last impulse, relative to
// the unshaped command's (Singer and Seering eq. 8), is
//   V(omega, zeta) = exp(-zeta omega t_n) sqrt(C^2 + S^2),
//   C = sum A_i exp(zeta omega t_i) cos(omega_d t_i),
//   S = sum A_i exp(zeta omega t_i) sin(omega_d t_i),
// zero at the design mode for both; ZVD also has dV/domega = 0 there, so it
// is more robust to an error in the frequency.
//
// The robot's baseline (robot_comparison.h) applies a shaper to the Joint 6
// load reference (position, velocity and acceleration, all shaped by the
// same linear operator, so they stay consistent).

#include <Eigen/Core>
#include <string>

namespace ilc::design {

enum class ShaperKind { kZv, kZvd };
const char* ToString(ShaperKind kind);

/// Impulse times (s, ascending, first 0) and amplitudes (sum 1).
struct InputShaper {
  ShaperKind kind = ShaperKind::kZv;
  double frequency_hz = 0.0;  ///< design mode (undamped natural frequency)
  double damping = 0.0;       ///< design damping ratio
  Eigen::VectorXd times;
  Eigen::VectorXd amplitudes;
  double duration() const { return times.size() ? times(times.size() - 1) : 0.0; }
};

/// The shaper for the mode (frequency_hz > 0, damping in [0, 1)).
/// @throws std::invalid_argument naming the argument otherwise.
InputShaper DesignShaper(ShaperKind kind, double frequency_hz, double damping);

/// V(omega, zeta) of the file comment for a mode at `frequency_hz` with
/// damping ratio `damping` (which need not be the shaper's): 0 leaves the
/// mode at rest, 1 is the unshaped command's residual vibration.
double ResidualVibration(const InputShaper& shaper, double frequency_hz, double damping);

/// y(t_k) = sum_i A_i x(t_k - t_i) for the samples x (rows, sample time
/// `sample_time`, every column shaped), with x(t) = x(0) before the first
/// sample and linear interpolation between samples (the impulse times need
/// not be multiples of the sample time). The result has the same size, so
/// the last samples of x should be at rest for at least duration(). A
/// signal at rest is unchanged, so derivatives (zero at rest) are shaped by
/// the same call.
/// @throws std::invalid_argument for sample_time <= 0 or an empty shaper.
Eigen::MatrixXd ApplyShaper(const InputShaper& shaper, const Eigen::Ref<const Eigen::MatrixXd>& x,
                            double sample_time);

}  // namespace ilc::design
