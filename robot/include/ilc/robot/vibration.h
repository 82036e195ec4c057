#pragma once
// Kinematic study of the end-effector vibration (paper section II-C,
// III-B; docs/robot.md, Error signals) and the numbers that summarise a run.

#include <Eigen/Core>

namespace ilc::robot {

/// Signed eq. (11): the angle from v_ref to v_act,
/// atan2(v_ref x v_act, v_ref . v_act), rad, positive counter-clockwise.
double SignedAngle(const Eigen::Vector2d& v_ref, const Eigen::Vector2d& v_act);

/// phi_e per sample from the base-to-tip vectors (all N x 2, m).
/// @throws std::invalid_argument on size mismatch.
Eigen::VectorXd AngleError(const Eigen::Ref<const Eigen::MatrixXd>& tip_reference,
                           const Eigen::Ref<const Eigen::MatrixXd>& base_reference,
                           const Eigen::Ref<const Eigen::MatrixXd>& tip,
                           const Eigen::Ref<const Eigen::MatrixXd>& base);

/// delta'(k) = (P_tc(k) - P_tr(k)) . i (eq. 14), with
/// P_tc = O_J2 + R(k) (P_ta - O_J2) (eq. 15) and R(k) the rotation by
/// -phi_e(k) (eq. 16). o_j2: N x 2 Joint 2 axis positions (m).
/// @throws std::invalid_argument on size mismatch.
Eigen::VectorXd OffsetError(const Eigen::Ref<const Eigen::MatrixXd>& tip,
                            const Eigen::Ref<const Eigen::MatrixXd>& tip_reference,
                            const Eigen::Ref<const Eigen::VectorXd>& phi_e,
                            const Eigen::Ref<const Eigen::MatrixXd>& o_j2);

/// One-sensor rotation-centre triangulation (paper section II-C). Over
/// windows of `window` samples the centre c is assumed fixed, so it lies on
/// the perpendicular bisector of each pair (P_ref, P_act):
/// (P_act - P_ref) . (c - (P_ref + P_act) / 2) = 0, a linear least-squares
/// problem in c.
/// Windows whose 2 x 2 normal matrix has a smallest eigenvalue below
/// `min_information` (m^4) are skipped; the centres of the others are
/// averaged, weighted by that eigenvalue.
struct TriangulationResult {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< m
  Eigen::VectorXd phi_e;  ///< signed angle about the centre from P_ref to P_act
  int windows_used = 0;
};
/// @throws std::invalid_argument on size mismatch, window < 2, or if no
///         window is informative.
TriangulationResult TriangulateRotationCentre(const Eigen::Ref<const Eigen::MatrixXd>& point_reference,
                                              const Eigen::Ref<const Eigen::MatrixXd>& point,
                                              int window = 200, double min_information = 1e-14);

/// Pearson correlation coefficient. @throws std::invalid_argument on size
/// mismatch or fewer than 2 samples.
double Correlation(const Eigen::Ref<const Eigen::VectorXd>& a,
                   const Eigen::Ref<const Eigen::VectorXd>& b);

/// Amplitude spectrum of a signal with its mean removed, on a uniform grid
/// of frequencies (Hz) from df to f_max (discrete-time Fourier transform,
/// zero-padding-free, so any df can be used).
struct Spectrum {
  Eigen::VectorXd frequency_hz;
  Eigen::VectorXd amplitude;
  /// Frequency of the largest amplitude, Hz.
  double PeakHz() const;
  /// Share of sum amplitude^2 at frequencies <= f (0..1).
  double EnergyFractionBelow(double f_hz) const;
};
/// @throws std::invalid_argument unless sample_time > 0, 0 < df < f_max.
Spectrum AmplitudeSpectrum(const Eigen::Ref<const Eigen::VectorXd>& signal, double sample_time,
                           double df = 0.02, double f_max = 50.0);

}  // namespace ilc::robot
