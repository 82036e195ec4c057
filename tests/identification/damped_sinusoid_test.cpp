// The damped-sinusoid fit (ilc/identification/damped_sinusoid.h) on
// signals written in closed form: a grid point recovered exactly with its
// coefficients, an off-grid mode with noise to within the grid's spacing,
// and the messages for bad input.

#include "ilc/identification/damped_sinusoid.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace ilc::identification {
namespace {

using ::testing::HasSubstr;

// e^{-zeta w t} (c1 cos w_d t + c2 sin w_d t) + c3 + c4 t at 1 kHz over 1.5 s.
void Signal(double f, double zeta, const Eigen::Vector4d& c, Eigen::VectorXd* t,
            Eigen::VectorXd* y) {
  const Eigen::Index n = 1500;
  *t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * 1e-3);
  y->resize(n);
  const double w = 2.0 * std::numbers::pi * f, wd = w * std::sqrt(1.0 - zeta * zeta);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double s = (*t)(k);
    (*y)(k) = std::exp(-zeta * w * s) * (c(0) * std::cos(wd * s) + c(1) * std::sin(wd * s)) + c(2) +
              c(3) * s;
  }
}

TEST(DampedSinusoid, RecoversAGridPointAndItsCoefficientsExactly) {
  const DampedSinusoidOptions o;  // 2.5 .. 6 Hz by 0.01 Hz, 0.005 .. 0.2 (30 points)
  const double f = o.f_min_hz + (o.f_max_hz - o.f_min_hz) / (o.frequencies - 1) * 73;  // 3.23 Hz
  const double zeta = o.damping_min * std::pow(o.damping_max / o.damping_min, 12.0 / 29.0);
  const Eigen::Vector4d c(1.5e-3, -0.8e-3, 2e-4, -3e-5);
  Eigen::VectorXd t, y;
  Signal(f, zeta, c, &t, &y);
  const DampedSinusoidFit fit = FitDampedSinusoid(t, y, o);
  EXPECT_NEAR(fit.frequency_hz, 3.23, 1e-12);
  EXPECT_DOUBLE_EQ(fit.damping, zeta);
  EXPECT_LT((fit.coefficients - c).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(fit.cost, 1e-20);
  EXPECT_EQ(fit.evaluations, 351 * 30);
  EXPECT_FALSE(fit.at_range_limit);
}

// 4.117 Hz, zeta 0.031 (between grid points), with uniform noise of 5 % of
// the initial amplitude: f to the 0.005 Hz half-spacing plus 0.005 Hz, zeta
// to the 6 % half-spacing (ratio 40^(1/29) = 1.136) plus 5 %.
TEST(DampedSinusoid, RecoversAnOffGridModeWithNoise) {
  Eigen::VectorXd t, y;
  Signal(4.117, 0.031, Eigen::Vector4d(2e-3, 0.5e-3, -1e-4, 4e-5), &t, &y);
  std::mt19937 rng(3);
  for (Eigen::Index k = 0; k < y.size(); ++k) {
    y(k) += 1e-4 * std::sqrt(12.0) * (static_cast<double>(rng()) / 4294967296.0 - 0.5);
  }
  const DampedSinusoidFit fit = FitDampedSinusoid(t, y);
  RecordProperty("frequency_hz", std::to_string(fit.frequency_hz));
  RecordProperty("damping", std::to_string(fit.damping));
  EXPECT_NEAR(fit.frequency_hz, 4.117, 0.01);
  EXPECT_NEAR(fit.damping, 0.031, 0.11 * 0.031);
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(DampedSinusoid, RefusesBadInputWithTheFieldInTheMessage) {
  Eigen::VectorXd t, y;
  Signal(3.0, 0.05, Eigen::Vector4d(1.0, 0.0, 0.0, 0.0), &t, &y);
  auto with = [&](auto change) {
    DampedSinusoidOptions o;
    change(o);
    return Message([&] { FitDampedSinusoid(t, y, o); });
  };
  EXPECT_THAT(with([](DampedSinusoidOptions& o) { o.f_max_hz = 2.0; }),
              HasSubstr("0 < f_min_hz < f_max_hz, got 2.5, 2"));
  EXPECT_THAT(with([](DampedSinusoidOptions& o) { o.damping_min = 0.0; }),
              HasSubstr("0 < damping_min < damping_max < 1"));
  EXPECT_THAT(with([](DampedSinusoidOptions& o) { o.dampings = 1; }), HasSubstr("dampings = 1"));
  EXPECT_THAT(with([](DampedSinusoidOptions& o) { o.frequencies = 1; }),
              HasSubstr("frequencies = 1"));
  EXPECT_THAT(Message([&] { FitDampedSinusoid(t, y.head(10)); }),
              HasSubstr("t has 1500 samples, y 10"));
  EXPECT_THAT(Message([&] { FitDampedSinusoid(t.head(4), y.head(4)); }),
              HasSubstr("4 samples, expected at least 5"));
  Eigen::VectorXd bad = y;
  bad(7) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(Message([&] { FitDampedSinusoid(t, bad); }), HasSubstr("NaN or infinite"));
}

}  // namespace
}  // namespace ilc::identification
