#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "ilc/core/trajectory.h"

namespace {

using ilc::JerkLimits;
using ilc::Motion;

TEST(TrajectoryQuintic, PeakVelocityAndAccelerationMatchClosedForm) {
  const double D = 2.8, T = 1.4;
  Motion m(-1.0);
  m.Quintic(-1.0 + D, T);
  const ilc::SampledMotion s = m.Sample(10000.0);
  EXPECT_NEAR(s.velocity.maxCoeff(), 15.0 / 8.0 * D / T, 1e-9);
  EXPECT_NEAR(s.acceleration.maxCoeff(), 10.0 / std::sqrt(3.0) * D / (T * T), 1e-6);
  EXPECT_NEAR(s.acceleration.minCoeff(), -10.0 / std::sqrt(3.0) * D / (T * T), 1e-6);
  EXPECT_NEAR(m.Evaluate(1e-12).jerk, 60.0 * D / (T * T * T), 1e-9);
  // Exact peaks at s = 1/2 and s = 1/2 - sqrt(3)/6.
  EXPECT_NEAR(m.Evaluate(T / 2).velocity, 15.0 / 8.0 * D / T, 1e-12);
  EXPECT_NEAR(m.Evaluate(T * (0.5 - std::sqrt(3.0) / 6.0)).acceleration,
              10.0 / std::sqrt(3.0) * D / (T * T), 1e-12);
  EXPECT_NEAR(m.Evaluate(T / 2).position, -1.0 + D / 2, 1e-12);
  EXPECT_DOUBLE_EQ(m.end_position(), -1.0 + D);
}

TEST(TrajectoryQuintic, DerivativesAreConsistentWithFiniteDifferences) {
  Motion m(0.3);
  m.Quintic(1.1, 0.9);
  const double h = 1e-5;
  for (double t : {0.1, 0.37, 0.5, 0.8}) {
    const auto p = m.Evaluate(t), pp = m.Evaluate(t + h), pm = m.Evaluate(t - h);
    EXPECT_NEAR((pp.position - pm.position) / (2 * h), p.velocity, 1e-8);
    EXPECT_NEAR((pp.velocity - pm.velocity) / (2 * h), p.acceleration, 1e-7);
    EXPECT_NEAR((pp.acceleration - pm.acceleration) / (2 * h), p.jerk, 1e-5);
  }
}

TEST(TrajectoryJerkLimited, LimitsRespectedAndReachedForLongMove) {
  const JerkLimits l{2.0, 6.0, 40.0};
  Motion m(0.0);
  m.JerkLimited(5.0, l);
  const ilc::SampledMotion s = m.Sample(20000.0);
  EXPECT_LE(s.velocity.cwiseAbs().maxCoeff(), l.max_velocity * (1 + 1e-12));
  EXPECT_LE(s.acceleration.cwiseAbs().maxCoeff(), l.max_acceleration * (1 + 1e-12));
  EXPECT_LE(s.jerk.cwiseAbs().maxCoeff(), l.max_jerk * (1 + 1e-9));
  EXPECT_NEAR(s.velocity.maxCoeff(), l.max_velocity, 1e-9);
  EXPECT_NEAR(s.acceleration.maxCoeff(), l.max_acceleration, 1e-9);
  // Closed-form duration: 2 Ta + Tv with Ta = v/a + a/j, Tv = D/v - Ta.
  const double ta = 2.0 / 6.0 + 6.0 / 40.0;
  EXPECT_NEAR(m.duration(), 5.0 / 2.0 + ta, 1e-12);
  EXPECT_NEAR(m.end_position(), 5.0, 1e-12);
}

TEST(TrajectoryJerkLimited, ShortMoveNeverReachesLimitsButEndsOnTarget) {
  // Jerk-only profile: D = 2 vp^{3/2} / sqrt(j), duration 4 sqrt(vp / j).
  const JerkLimits l{10.0, 10.0, 5.0};
  Motion m(1.0);
  m.JerkLimited(0.9, l);
  const double d = 0.1, vp = std::pow(0.5 * d * std::sqrt(5.0), 2.0 / 3.0);
  EXPECT_NEAR(m.duration(), 4.0 * std::sqrt(vp / 5.0), 1e-12);
  const ilc::SampledMotion s = m.Sample(20000.0);
  EXPECT_NEAR(s.velocity.minCoeff(), -vp, 1e-6);
  EXPECT_LT(s.acceleration.cwiseAbs().maxCoeff(), l.max_acceleration);
  EXPECT_NEAR(m.end_position(), 0.9, 1e-14);
  EXPECT_NEAR(ilc::JerkLimitedDuration(-0.1, l), m.duration(), 1e-15);
}

TEST(TrajectoryMotion, IntegralOfSampledVelocityIsTheDisplacement) {
  Motion m(-1.0);
  m.Hold(0.5).Quintic(1.8, 1.4).Hold(1.0).JerkLimited(-1.0, {3.0, 8.0, 60.0}).Hold(0.5);
  const ilc::SampledMotion s = m.Sample(1000.0);
  const double h = 1e-3;
  double integral = 0.0;  // trapezoid rule
  for (Eigen::Index k = 1; k < s.velocity.size(); ++k) {
    integral += 0.5 * h * (s.velocity(k) + s.velocity(k - 1));
    if (std::abs(s.time(k) - 2.9) < 1e-9) {
      EXPECT_NEAR(integral, 2.8, 1e-6);
    }
  }
  EXPECT_NEAR(integral, m.end_position() - m.start_position(), 1e-6);
  EXPECT_NEAR(s.position(s.position.size() - 1), -1.0, 1e-12);
}

TEST(TrajectoryMotion, ContinuousAtSegmentJoins) {
  Motion m(0.0);
  m.Hold(0.2).Quintic(1.0, 0.8).Hold(0.3).JerkLimited(0.2, {2.0, 5.0, 50.0}).Quintic(0.5, 0.4);
  ASSERT_EQ(m.size(), 5u);
  for (std::size_t i = 1; i < m.size(); ++i) {
    const double t = m.SegmentStart(i);
    const auto before = m.Evaluate(t - 1e-9), after = m.Evaluate(t + 1e-9);
    EXPECT_NEAR(before.position, after.position, 1e-8) << "join " << i;
    EXPECT_NEAR(before.velocity, after.velocity, 1e-6) << "join " << i;
    EXPECT_NEAR(before.acceleration, after.acceleration, 1e-6) << "join " << i;
  }
  EXPECT_NEAR(m.Evaluate(100.0).position, 0.5, 1e-14);
  EXPECT_EQ(m.Evaluate(100.0).velocity, 0.0);
}

TEST(TrajectoryMotion, SampleCountAndRestAfterEnd) {
  Motion m(2.0);
  m.Hold(0.5).Quintic(3.0, 1.0).Hold(0.5);
  const ilc::SampledMotion s = m.Sample(1000.0, 10);
  EXPECT_EQ(s.time.size(), 2001 + 10);
  EXPECT_DOUBLE_EQ(s.time(2000), 2.0);
  EXPECT_EQ(s.position(2005), 3.0);
}

TEST(TrajectoryMotion, RejectsBadArguments) {
  Motion m;
  EXPECT_THROW(m.Hold(-1.0), std::invalid_argument);
  EXPECT_THROW(m.Quintic(1.0, 0.0), std::invalid_argument);
  try {
    m.JerkLimited(1.0, {1.0, -2.0, 1.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "Motion::JerkLimited: JerkLimits.max_acceleration must be finite and > 0, got -2");
  }
  EXPECT_THROW(m.Sample(0.0), std::invalid_argument);
}

}  // namespace
