#pragma once
// Equation-error identification (inverse dynamics): the drive equations are
// linear in the parameters once positions, velocities and accelerations are
// known, so with derivatives of zero-phase filtered positions the
// parameters follow from one linear least-squares problem. Fast and without
// starting values, but biased when the derivatives are noisy (errors in the
// regressors); use it as the starting point of EstimateOutputError.
//
// Regression (S(v) the model's smooth sign, FrictionLaw, N and every parameter held fixed moved
// to the right-hand side):
//   rigid:    J q'' + d q' + f_c S(q') + tau_0 = gain u
//   two-mass: the motor equation (5) multiplied by N and the load equation
//             (6), stacked, with delta = th_m/N - th_l (th_l = y_1 - e_l):
//     N (J_m th_m'' + d_m th_m' + f_mc S(th_m'/N) + tau_m) + k_r delta + d_r delta' = N gain u
//     J_l th_l'' + d_l th_l' + f_lc S(th_l') + tau_l - k_r delta - d_r delta' = 0
//   (EquationErrorOptions::motor_equation_only: the first row alone.)
//   two-stage: not available (the intermediate stage is not measured).
// Bounds and priors are honoured (the linear problem is solved by Ceres with
// the same parameter wiring as the output-error estimator). The standard
// deviations are those of ordinary least squares, sigma_e^2 (A^T A)^-1 with
// sigma_e^2 the residual variance; they ignore the filtering's correlation
// and the noise in the regressors, so take them as optimistic.

#include <string>
#include <vector>

#include "ilc/identification/drive_data.h"
#include "ilc/identification/drive_models.h"
#include "ilc/identification/estimate.h"
#include "ilc/identification/parameters.h"

namespace ilc::identification {

/// Options of EstimateEquationError.
struct EquationErrorOptions {
  /// Cutoff of the zero-phase Butterworth low-pass applied to positions and
  /// input before differentiation, Hz; 0 differentiates the raw samples
  /// (noise-free data only). Must be below the Nyquist frequency.
  double lowpass_cutoff_hz = 0.0;

  /// Order of that low-pass (>= 1); the forward-backward pass doubles it.
  int lowpass_order = 4;

  /// Samples dropped at each end after differentiation (filter and
  /// differencing end effects), >= 0.
  int trim_samples = 10;

  /// Two-mass drive: regress the motor equation (5) alone. It holds the
  /// drive's stiffness and damping between the measured motor and load
  /// positions whatever the load is (e.g. Joint 2 of the LCD robot, whose
  /// load turns the upper assembly through the twist springs, which the
  /// load equation (6) cannot describe). The load's parameters (J_l, d_l,
  /// f_lc, tau_l) then do not enter and are held at their starting values.
  bool motor_equation_only = false;

  /// Compute standard deviations and correlations.
  bool compute_covariance = true;

  bool IsValid(std::string* why) const;
};

/// Outcome of EstimateEquationError.
struct EquationErrorSummary {
  Termination termination = Termination::kNotRun;
  std::string message;
  int iterations = 0;
  EstimatedParameters result;
  /// Regression rows used and RMS of the equation residual (torque units).
  int rows = 0;
  double residual_rms = 0.0;
  double solve_time_s = 0.0;

  std::string BriefReport() const;
};

/// Estimates the free parameters by equation error.
/// @throws std::invalid_argument if options, model or parameters are invalid,
///         the model is a two-stage drive, the gear ratio N or the encoder
///         offset e_l is not fixed,
///         every parameter multiplying a measured signal is free together
///         with the gain (the scale is then undetermined), or an experiment
///         fails ValidateDriveData (fewer than 2 trim_samples + 10 samples,
///         constant input, non-finite values).
EquationErrorSummary EstimateEquationError(const DriveModelOptions& model,
                                           const ParameterSet& parameters,
                                           const std::vector<DriveData>& experiments,
                                           const EquationErrorOptions& options);

}  // namespace ilc::identification
