// The Joint 6 loading/unloading task under the uncompensated controller,
// against the calibration targets of docs/robot.md, Calibration, and the
// paper's fig. 4 (phi_e follows ph3 + ph4).
#include <gtest/gtest.h>

#include <cmath>

#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"
#include "ilc/robot/vibration.h"

namespace ilc::robot {
namespace {

RobotParameters Shipped() {
  return ReadRobotParameters(ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

double Rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / v.size()); }

SimulationResult RunTask(double height, int substeps = 10, double noise = 20e-6) {
  const RobotParameters p = Shipped();
  const RobotModel model(p, true);
  TaskOptions task;
  task.height_m = height;
  SimulationOptions options;
  options.integration.substeps = substeps;
  options.sensors.tracker_noise_m = noise;
  return Simulate(p, BuildTaskReference(model, task), options);
}

TEST(RobotTask, TopPositionMatchesCalibrationTargets) {
  const SimulationResult r = RunTask(6.1);
  const Eigen::VectorXd e = r.tip_x_error * 1e3;  // mm
  EXPECT_GT(e.minCoeff(), -8.0);
  EXPECT_LT(e.minCoeff(), -6.0);
  EXPECT_GT(e.maxCoeff(), 1.0);
  EXPECT_LT(e.maxCoeff(), 3.0);
  EXPECT_GT(Rms(e), 1.5);
  EXPECT_LT(Rms(e), 2.5);
  const Spectrum s = AmplitudeSpectrum(e, 1e-3);
  EXPECT_LT(s.PeakHz(), 2.0);
  EXPECT_GT(s.EnergyFractionBelow(2.0), 0.8);
  // Fig. 4: phi_e follows the twist ph3 + ph4.
  const Eigen::VectorXd twist = r.q.col(kPh3) + r.q.col(kPh4);
  EXPECT_GT(Correlation(r.phi_e, twist), 0.98);
}

// The ground-truth errors differ from the measured ones by the tracker's
// noise alone: tip X by N(0, sigma^2) per sample; without noise they are
// the same numbers.
TEST(RobotTask, TrueErrorsDifferFromTheMeasuredOnesByTheTrackerNoise) {
  const double sigma = 20e-6;
  const SimulationResult noisy = RunTask(6.1, 10, sigma);
  const Eigen::VectorXd d = noisy.tip_x_error - noisy.tip_x_error_true;
  const auto n = static_cast<double>(d.size());
  EXPECT_NEAR(d.mean(), 0.0, 4.0 * sigma / std::sqrt(n));
  EXPECT_NEAR(Rms(d), sigma, 4.0 * sigma / std::sqrt(2.0 * n));  // std of a sample RMS
  EXPECT_LT(Rms(noisy.phi_e - noisy.phi_e_true), 2.0 * sigma / 2.2);
  const SimulationResult clean = RunTask(6.1, 10, 0.0);
  EXPECT_EQ(clean.tip_x_error, clean.tip_x_error_true);
  EXPECT_EQ(clean.phi_e, clean.phi_e_true);
  EXPECT_EQ(clean.delta_prime, clean.delta_prime_true);
  // The plant's motion does not depend on the tracker noise.
  EXPECT_EQ(clean.tip_x_error_true, noisy.tip_x_error_true);
}

// Load-side encoders: off by default (the true load positions), quantised
// to their steps when given (2^23 counts per turn, 0.5 um scales): within
// half a step of the truth, on the step grid, and the plant unchanged.
TEST(RobotTask, LinkEncodersQuantiseTheLoadPositions) {
  const RobotParameters p = Shipped();
  const RobotModel model(p, true);
  TaskOptions task;
  const Reference ref = BuildTaskReference(model, task);
  SimulationOptions options;
  const SimulationResult ideal = Simulate(p, ref, options);
  options.sensors.link_encoder_counts_per_rev = 8388608.0;
  options.sensors.link_scale_resolution_m = 0.5e-6;
  const SimulationResult fine = Simulate(p, ref, options);
  EXPECT_EQ(fine.q, ideal.q);
  for (int j = 0; j < kNumJoints; ++j) {
    const int c = kJointCoordinate[static_cast<std::size_t>(j)];
    EXPECT_EQ(ideal.link_encoder.col(j), ideal.q.col(c)) << j;
    const bool prismatic = c == kX1 || c == kZ3 || c == kZ4;
    const double step = prismatic ? 0.5e-6 : 2 * M_PI / 8388608.0;
    const Eigen::VectorXd e = fine.link_encoder.col(j) - fine.q.col(c);
    EXPECT_LE(e.cwiseAbs().maxCoeff(), 0.5 * step * (1 + 1e-9)) << j;
    const Eigen::ArrayXd counts = fine.link_encoder.col(j).array() / step;
    EXPECT_LT((counts - counts.round()).abs().maxCoeff(), 1e-6) << j;
    if (j == 5) {
      EXPECT_GT(e.cwiseAbs().maxCoeff(), 0.1 * step);  // Joint 6 moves
    }
  }
  SensorOptions bad;
  bad.link_scale_resolution_m = -1.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("sensors.link_scale_resolution_m"), std::string::npos) << why;
}

TEST(RobotTask, TorsionalResonanceWithJointSixExtendedBetweenThreeAndFourHz) {
  const RobotModel model(Shipped(), true);
  TaskOptions task;
  const Reference ref = BuildTaskReference(model, task);
  const Eigen::Index far = static_cast<Eigen::Index>((task.still_s + task.move_s + 0.5) * 1000);
  const double f = TorsionalModeHz(model, ref.q.row(far).transpose());
  EXPECT_GT(f, 3.0);
  EXPECT_LT(f, 4.0);
}

TEST(RobotTask, VibrationGrowsWithHeight) {
  double previous = 0.0;
  for (double h : {1.6, 2.5, 3.5, 4.5, 5.5, 6.1}) {
    const double rms = Rms(RunTask(h, 10, 0.0).tip_x_error);
    EXPECT_GT(rms, previous) << "height " << h;
    previous = rms;
  }
}

TEST(RobotTask, HalvingTheIntegrationStepChangesTipErrorByLessThanOnePercent) {
  const Eigen::VectorXd a = RunTask(6.1, 10, 0.0).tip_x_error;
  const Eigen::VectorXd b = RunTask(6.1, 20, 0.0).tip_x_error;
  EXPECT_LT((a - b).norm() / b.norm(), 0.01);
}

TEST(RobotVibration, TriangulationRecoversAKnownRotationCentre) {
  // A point moving along Y while rotating by a small known angle about c.
  const Eigen::Vector2d c(0.25, -0.1);
  const int n = 2000;
  Eigen::MatrixXd ref(n, 2), act(n, 2);
  Eigen::VectorXd phi(n);
  for (int k = 0; k < n; ++k) {
    const double t = k * 1e-3;
    ref.row(k) << -0.35, 1.0 + 1.5 * t;
    phi(k) = 2e-3 * std::sin(2 * M_PI * 0.7 * t) + 1e-3 * std::cos(2 * M_PI * 3.2 * t);
    act.row(k) = (c + Eigen::Rotation2Dd(phi(k)) * (ref.row(k).transpose() - c)).transpose();
  }
  const TriangulationResult t = TriangulateRotationCentre(ref, act, 100);
  EXPECT_NEAR(t.centre.x(), c.x(), 1e-6);
  EXPECT_NEAR(t.centre.y(), c.y(), 1e-6);
  EXPECT_LT((t.phi_e - phi).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(RobotVibration, OffsetErrorOfEquationFourteenUndoesTheRotation) {
  // A tip rotated about O_J2 by phi only: delta' = 0; shifted by dx: delta' = dx.
  Eigen::MatrixXd ref(1, 2), act(1, 2), o(1, 2);
  ref << -0.35, 4.1;
  o << 0.2, 0.0;
  const double phi = 3e-3;
  act.row(0) = (o.row(0).transpose() + Eigen::Rotation2Dd(phi) * (ref.row(0) - o.row(0)).transpose())
                   .transpose();
  Eigen::VectorXd p(1);
  p << phi;
  EXPECT_NEAR(OffsetError(act, ref, p, o)(0), 0.0, 1e-15);
  act(0, 0) += 1e-3;
  EXPECT_NEAR(OffsetError(act, ref, p, o)(0), 1e-3 * std::cos(phi), 1e-12);
  EXPECT_NEAR(SignedAngle({0, 1}, {-std::sin(phi), std::cos(phi)}), phi, 1e-15);
}

}  // namespace
}  // namespace ilc::robot
