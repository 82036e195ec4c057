// Input shapers against their closed forms (Singer and Seering 1990) and a
// simulated damped oscillator left at rest by a shaped step.
#include "ilc/design/input_shaping.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "ilc/core/lti.h"

namespace ilc::design {
namespace {

double K(double zeta) { return std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta)); }

TEST(InputShaping, ZvAmplitudesAndTimesAreTheClosedForm) {
  const double f = 3.2, zeta = 0.05;
  const InputShaper s = DesignShaper(ShaperKind::kZv, f, zeta);
  const double k = K(zeta);
  ASSERT_EQ(s.times.size(), 2);
  EXPECT_NEAR(s.amplitudes(0), 1.0 / (1.0 + k), 1e-15);
  EXPECT_NEAR(s.amplitudes(1), k / (1.0 + k), 1e-15);
  EXPECT_EQ(s.times(0), 0.0);
  EXPECT_NEAR(s.times(1), 0.5 / (f * std::sqrt(1.0 - zeta * zeta)), 1e-15);
  EXPECT_NEAR(s.amplitudes.sum(), 1.0, 1e-15);
}

TEST(InputShaping, ZvdAmplitudesAndTimesAreTheClosedForm) {
  const double f = 2.5, zeta = 0.1;
  const InputShaper s = DesignShaper(ShaperKind::kZvd, f, zeta);
  const double k = K(zeta), d = (1.0 + k) * (1.0 + k);
  ASSERT_EQ(s.times.size(), 3);
  EXPECT_NEAR(s.amplitudes(0), 1.0 / d, 1e-15);
  EXPECT_NEAR(s.amplitudes(1), 2.0 * k / d, 1e-15);
  EXPECT_NEAR(s.amplitudes(2), k * k / d, 1e-15);
  const double td = 1.0 / (f * std::sqrt(1.0 - zeta * zeta));
  EXPECT_NEAR(s.times(1), td / 2.0, 1e-15);
  EXPECT_NEAR(s.times(2), td, 1e-15);
}

TEST(InputShaping, ResidualVibrationIsZeroAtTheDesignModeAndOneUnshaped) {
  for (ShaperKind kind : {ShaperKind::kZv, ShaperKind::kZvd}) {
    const InputShaper s = DesignShaper(kind, 3.2, 0.04);
    EXPECT_LT(ResidualVibration(s, 3.2, 0.04), 1e-14) << ToString(kind);
    // 20 % off in frequency: ZVD is the more robust one.
    const double v = ResidualVibration(s, 3.2 * 1.2, 0.04);
    EXPECT_GT(v, 0.0);
    if (kind == ShaperKind::kZv) {
      EXPECT_GT(v, 0.25);
    } else {
      EXPECT_LT(v, 0.12);
    }
  }
  InputShaper unshaped;
  unshaped.times = Eigen::VectorXd::Zero(1);
  unshaped.amplitudes = Eigen::VectorXd::Ones(1);
  EXPECT_NEAR(ResidualVibration(unshaped, 3.0, 0.05), 1.0, 1e-15);
  // ZV at zero damping: V = |cos(omega T / 2)| for a mode at omega.
  const InputShaper zv = DesignShaper(ShaperKind::kZv, 2.0, 0.0);
  EXPECT_NEAR(ResidualVibration(zv, 3.0, 0.0),
              std::abs(std::cos(std::numbers::pi * 3.0 / 2.0 / 2.0)), 1e-14);
}

// A 3.2 Hz, 3 % mode driven by a smooth step: the shaped command leaves it
// (nearly) at rest, the unshaped one rings.
TEST(InputShaping, ShapedCommandLeavesAnOscillatorAtRest) {
  const double f = 3.2, zeta = 0.03, ts = 1e-3, w = 2.0 * std::numbers::pi * f;
  StateSpace plant;
  plant.A = (Eigen::Matrix2d() << 0.0, 1.0, -w * w, -2.0 * zeta * w).finished();
  plant.B = Eigen::Vector2d(0.0, w * w);
  plant.C = Eigen::RowVector2d(1.0, 0.0);
  plant.D = Eigen::MatrixXd::Zero(1, 1);
  const StateSpace d = Discretize(plant, ts);
  const Eigen::Index n = 6000;
  Eigen::VectorXd step(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = std::clamp((k * ts - 0.5) / 0.2, 0.0, 1.0);  // 0.2 s quintic
    step(k) = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
  }
  auto residual = [&](const Eigen::VectorXd& u) {
    const Eigen::MatrixXd y = Simulate(d, u);
    return (y.bottomRows(2000).array() - 1.0).abs().maxCoeff();
  };
  const double unshaped = residual(step);
  EXPECT_GT(unshaped, 0.05);
  for (ShaperKind kind : {ShaperKind::kZv, ShaperKind::kZvd}) {
    const InputShaper s = DesignShaper(kind, f, zeta);
    const Eigen::VectorXd shaped = ApplyShaper(s, step, ts);
    // Still a unit move, delayed by the shaper, and the mode at rest.
    EXPECT_NEAR(shaped(n - 1), 1.0, 1e-12);
    EXPECT_LT(residual(shaped), 1e-3 * unshaped) << ToString(kind);
  }
}

TEST(InputShaping, ApplyShaperIsTheInterpolatedImpulseSum) {
  InputShaper s;
  s.times = Eigen::Vector2d(0.0, 2.5e-3);
  s.amplitudes = Eigen::Vector2d(0.6, 0.4);
  Eigen::VectorXd x(6);
  x << 1.0, 2.0, 4.0, 8.0, 16.0, 32.0;
  const Eigen::VectorXd y = ApplyShaper(s, x, 1e-3);
  // Sample 4: 0.6 x(4) + 0.4 x(1.5) = 0.6 * 16 + 0.4 * 3.
  EXPECT_NEAR(y(4), 0.6 * 16.0 + 0.4 * 3.0, 1e-14);
  // Before the start x holds its first value.
  EXPECT_NEAR(y(1), 0.6 * 2.0 + 0.4 * 1.0, 1e-14);
  EXPECT_THROW(DesignShaper(ShaperKind::kZv, 0.0, 0.05), std::invalid_argument);
  EXPECT_THROW(DesignShaper(ShaperKind::kZv, 3.0, 1.0), std::invalid_argument);
  EXPECT_THROW(ApplyShaper(s, x, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace ilc::design
