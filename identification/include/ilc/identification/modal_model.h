#pragma once
// A multi-input multi-output model with one shared second-order mode and a
// bank of first-order low-passes, and its estimator from sampled data.
//
// Model (m inputs x_i, p outputs y_p, N samples at sample time T):
//   y_p = sum_i [ g_pi x_i + b1_pi F1 x_i + b2_pi F2 x_i
//                 + sum_k c_pik L_k x_i ],
//   F1 = omega s / D(s),  F2 = s^2 / D(s),  D(s) = s^2 + 2 zeta omega s + omega^2,
//   L_k = a_k / (s + a_k),  a_k = 2 pi f_k,
// with omega = 2 pi f_mode (rad/s) and zeta the damping ratio, common to
// every entry; F1, F2 (one two-output filter, state (v, v'), input x_i) and
// the L_k are discretized by zero-order hold at T, so the regressors are
// exactly the responses of the discrete model (ModalModelStateSpace) to x.
// Each entry (p, i) is thus a biproper second-order transfer function with
// the poles D(s) plus the low-pass terms; the corners f_k are fixed, the
// mode (f_mode, zeta) and the p m (3 + K) gains are estimated.
//
// Estimator (EstimateModalModel): separable least squares (variable
// projection; G. H. Golub and V. Pereyra, "The differentiation of
// pseudo-inverses and nonlinear least squares problems whose variables
// separate", SIAM J. Numer. Anal. 10(2), 1973): for a fixed mode the model
// is linear in the gains, so the gains are eliminated by linear least
// squares and the mode is found by minimising the remaining (projected)
// cost over a grid, here geometric in f_mode and in zeta, first coarse
// over the whole range, then fine over one coarse step on either side of
// the coarse minimum (clamped to the range). The cost of a mode is
//   J = sum_p |y_p - Phi theta_p|^2 / |y_p|^2,
// Phi (N x m (3 + K)) the regressors [x_i, F1 x_i, F2 x_i, L_1 x_i ..
// L_K x_i] for i = 1 .. m (input-major), each column scaled to unit norm,
// theta_p the ridge solution (Phi_s^T Phi_s + ridge I) theta_s = Phi_s^T y_p
// on the scaled columns. The grid search finds the global minimum to
// within the fine grid's spacing if the coarse grid resolves the basin;
// it does not refine below the fine spacing.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ilc/core/lti.h"

namespace ilc::identification {

/// The model of the file comment. Gains per output p (rows) and input i
/// (columns).
struct ModalModel {
  double sample_time = 0.0;  ///< T, s (> 0)
  double mode_hz = 0.0;      ///< f_mode = omega / (2 pi), Hz
  double damping = 0.0;      ///< zeta
  /// Static gain g, p x m (output units per input unit).
  Eigen::MatrixXd g;
  /// Gains of F1 and F2, p x m each.
  Eigen::MatrixXd b1, b2;
  /// Corners f_k of the low-pass bank, Hz (may be empty).
  std::vector<double> lowpass_hz;
  /// Low-pass gains c, p x (m K): column K i + k for input i, corner k.
  Eigen::MatrixXd lowpass;

  Eigen::Index inputs() const { return g.cols(); }
  Eigen::Index outputs() const { return g.rows(); }
  /// Sizes consistent, T > 0, f_mode > 0, 0 < zeta, corners > 0.
  bool IsValid(std::string* why) const;
};

/// The two-output mode filter [F1; F2] (one input, two states), zero-order
/// hold at sample_time.
StateSpace ModeFilter(double mode_hz, double damping, double sample_time);

/// The low-pass bank [L_1; ..; L_K] (one input, K states, K outputs),
/// zero-order hold at sample_time; corners in Hz.
StateSpace LowpassBank(const std::vector<double>& corners_hz, double sample_time);

/// The model as one discrete state-space system, m inputs, p outputs,
/// 2 m + K m states (per input i: the mode filter's two states, then the
/// bank's K).
/// @throws std::invalid_argument if the model is invalid.
StateSpace ModalModelStateSpace(const ModalModel& model);

/// The model's response to x (N x m), N x p, from zero state.
/// @throws std::invalid_argument if the model is invalid or x has not m
///         columns.
Eigen::MatrixXd PredictModalModel(const ModalModel& model,
                                  const Eigen::Ref<const Eigen::MatrixXd>& x);

/// Normalized RMS error per column, |measured_p - predicted_p| / |measured_p|
/// (a vector with one entry per column).
/// @throws std::invalid_argument if the sizes differ.
Eigen::VectorXd NormalizedRmsError(const Eigen::Ref<const Eigen::MatrixXd>& measured,
                                   const Eigen::Ref<const Eigen::MatrixXd>& predicted);

/// Options of EstimateModalModel.
struct ModalModelOptions {
  /// Search range of the mode frequency, Hz (0 < mode_min_hz < mode_max_hz,
  /// mode_max_hz below the Nyquist frequency 1 / (2 T)).
  double mode_min_hz = 1.5;
  double mode_max_hz = 6.0;
  /// Search range of the damping ratio (0 < damping_min < damping_max < 1).
  double damping_min = 0.005;
  double damping_max = 0.3;
  /// Points of the coarse grid over the ranges, geometric (>= 2 each).
  int coarse_frequencies = 60;
  int coarse_dampings = 20;
  /// Points of the fine grid over one coarse step on either side of the
  /// coarse minimum, geometric (>= 2 each).
  int fine_frequencies = 21;
  int fine_dampings = 21;
  /// Ridge on the Gram matrix of the unit-norm regressors (>= 0); keeps the
  /// solve defined when regressors are nearly collinear (e.g. a low-pass
  /// corner close to the mode).
  double ridge = 1e-7;
  /// Corners f_k of the low-pass bank, Hz (each > 0 and finite; may be
  /// empty).
  std::vector<double> lowpass_hz{0.3, 0.7, 1.5, 3.0};

  bool IsValid(std::string* why) const;
};

/// Outcome of EstimateModalModel.
struct ModalModelSummary {
  /// The estimated model (mode at the fine grid's minimum, gains by least
  /// squares at that mode).
  ModalModel model;
  /// The cost J of the file comment at the estimate (dimensionless; 0 for
  /// an exact fit).
  double cost = 0.0;
  /// The coarse grid's minimum (Hz, damping ratio).
  double coarse_mode_hz = 0.0;
  double coarse_damping = 0.0;
  /// The estimate lies on a limit of the search range (then the range is
  /// likely too narrow).
  bool at_range_limit = false;
  /// Modes evaluated (coarse + fine grid + the final solve).
  int evaluations = 0;
  /// NRMSE per output of PredictModalModel on the estimation data, and on
  /// the validation data (empty when none was given).
  Eigen::VectorXd fit_nrmse;
  Eigen::VectorXd validation_nrmse;
  double solve_time_s = 0.0;

  std::string BriefReport() const;
};

/// Estimates the model of the file comment from inputs x (N x m) and
/// outputs y (N x p), sampled at sample_time (s), both from zero initial
/// state of the filters (e.g. responses to excitations that start at
/// rest). x_validation (N' x m) and y_validation (N' x p), if given
/// (non-empty), are only predicted, for Summary::validation_nrmse.
/// @throws std::invalid_argument for invalid options, a non-positive
///         sample time, sizes that disagree, fewer samples than gains per
///         output, non-finite data or an output column that is zero.
ModalModelSummary EstimateModalModel(
    const Eigen::Ref<const Eigen::MatrixXd>& x, const Eigen::Ref<const Eigen::MatrixXd>& y,
    double sample_time, const ModalModelOptions& options = {},
    const Eigen::Ref<const Eigen::MatrixXd>& x_validation = Eigen::MatrixXd(),
    const Eigen::Ref<const Eigen::MatrixXd>& y_validation = Eigen::MatrixXd());

}  // namespace ilc::identification
