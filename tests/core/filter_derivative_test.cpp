// Differentiation of zero-phase filtered signals: exactness of the
// difference stencils on polynomials, analytic derivatives of a smoothed
// noisy sine, and numpy.gradient on scipy's sosfiltfilt as reference.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>

#include "eigen_compare.h"
#include "filter_reference.h"
#include "ilc/core/filter.h"

namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::FilterReference;
using ilc::testing::Tolerance;

TEST(Derivatives, StencilsAreExactOnLowOrderPolynomials) {
  // First derivative exact for quadratics, second for cubics, ends included.
  const double dt = 0.01;
  const Eigen::Index n = 50;
  Eigen::MatrixXd y(n, 2), dy(n, 2), ddy(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = 0.3 + dt * static_cast<double>(i);
    y(i, 0) = 2.0 - 3.0 * t + 4.0 * t * t;
    dy(i, 0) = -3.0 + 8.0 * t;
    ddy(i, 0) = 8.0;
    y(i, 1) = 1.0 + t - 2.0 * t * t + 0.5 * t * t * t;
    ddy(i, 1) = -4.0 + 3.0 * t;
  }
  const Eigen::MatrixXd d1 = ilc::FirstDerivative(y, dt);
  EXPECT_TRUE(CompareMatrices(d1.col(0), dy.col(0), 1e-11));
  EXPECT_TRUE(CompareMatrices(ilc::SecondDerivative(y, dt), ddy, 1e-8));
}

TEST(Derivatives, FirstDerivativeMatchesNumpyGradientOnScipyFiltfilt) {
  const FilterReference& ref = FilterReference::Get();
  const ilc::SosFilter f = ilc::ButterworthLowPass(4, 20.0, 1000.0);
  const ilc::FilteredDerivatives d = ilc::FilterAndDifferentiate(f, ref["signal"]);
  EXPECT_TRUE(CompareMatrices(d.value, ref["derivatives/value"], 1e-10, Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(d.first, ref["derivatives/first"], 1e-9, Tolerance::kRelative));
  EXPECT_TRUE(CompareMatrices(d.second, ref["derivatives/second"], 1e-8, Tolerance::kRelative));
}

TEST(Derivatives, RecoverPositionVelocityAccelerationOfANoisySine) {
  // q = A sin(w t) + white noise (sd 1e-4), 1 Hz at 1 kHz, smoothed by a
  // 4th-order 10 Hz low-pass run forward and backward. The filter bias
  // (1 - |H(1 Hz)|^2 ~ 1e-16) and the stencil bias ((w dt)^2 / 6 ~ 7e-6
  // relative) are negligible; what remains is filtered noise: sd about
  // 1e-4 sqrt(2 * 10 / 1000) = 1.4e-5 in q, amplified by roughly 2 pi 10 per
  // derivative. Bounds are ~5 sd of that, and far below the raw noise
  // differentiated without filtering (checked last).
  const double fs = 1000.0, f0 = 1.0, amplitude = 0.5;
  const double w = 2.0 * std::numbers::pi * f0;
  const Eigen::Index n = 4000;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-4);
  Eigen::VectorXd q(n), q0(n), q1(n), q2(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    q0(i) = amplitude * std::sin(w * t);
    q1(i) = amplitude * w * std::cos(w * t);
    q2(i) = -amplitude * w * w * std::sin(w * t);
    q(i) = q0(i) + noise(rng);
  }
  const ilc::SosFilter f = ilc::ButterworthLowPass(4, 10.0, fs);
  const ilc::FilteredDerivatives d = ilc::FilterAndDifferentiate(f, q);
  const Eigen::Index m = 300, len = n - 2 * m;  // away from the ends
  auto worst = [&](const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
    return (a.col(0) - b).segment(m, len).cwiseAbs().maxCoeff();
  };
  EXPECT_LT(worst(d.value, q0), 1e-4);
  EXPECT_LT(worst(d.first, q1), 5e-3);                              // of 3.1 rad/s amplitude
  EXPECT_LT(worst(d.second, q2), 0.3);                              // of 19.7 amplitude
  EXPECT_GT(worst(ilc::SecondDerivative(q, 1.0 / fs), q2), 100.0);  // unfiltered
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(Derivatives, ShortSignalsAndBadStepsAreRejected) {
  EXPECT_EQ(Message([] { ilc::FirstDerivative(Eigen::VectorXd::Zero(2), 0.1); }),
            "FirstDerivative: the signal needs at least 3 samples, got 2");
  EXPECT_EQ(Message([] { ilc::SecondDerivative(Eigen::VectorXd::Zero(3), 0.1); }),
            "SecondDerivative: the signal needs at least 4 samples, got 3");
  EXPECT_EQ(Message([] { ilc::FirstDerivative(Eigen::VectorXd::Zero(5), 0.0); }),
            "FirstDerivative: dt must be finite and > 0, got 0");
  const ilc::SosFilter f = ilc::ButterworthLowPass(2, 10.0, 1000.0);
  EXPECT_EQ(Message([&] { ilc::FilterAndDifferentiate(f, Eigen::VectorXd::Zero(3)); }),
            "FilterAndDifferentiate: the signal needs at least 4 samples, got 3");
  EXPECT_EQ(Message([&] { ilc::FilterAndDifferentiate(f, Eigen::VectorXd::Zero(9)); }),
            "SosFilter::FiltFilt: the signal has 9 samples but must have more than the pad "
            "length 9 (use a longer signal or a smaller FiltFiltOptions::pad_length)");
}

}  // namespace
