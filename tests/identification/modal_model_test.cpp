// The modal model and its separable least-squares estimator
// (ilc/identification/modal_model.h): data generated here with the
// zero-order-hold discretizations in closed form (not the toolkit's matrix
// exponential), a known mode and known gains recovered without and with
// noise, and the messages for bad input.

#include "ilc/identification/modal_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace ilc::identification {
namespace {

using ::testing::HasSubstr;

constexpr double kTs = 1e-3;

// ZOH of a / (s + a): s_{k+1} = e^{-aT} s_k + (1 - e^{-aT}) x_k, output s_k.
Eigen::VectorXd LowpassClosedForm(const Eigen::VectorXd& x, double corner_hz) {
  const double e = std::exp(-2.0 * std::numbers::pi * corner_hz * kTs);
  Eigen::VectorXd y(x.size());
  double s = 0.0;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    y(k) = s;
    s = e * s + (1.0 - e) * x(k);
  }
  return y;
}

// ZOH of v'' + 2 zeta w v' + w^2 v = x with the underdamped closed form
// e^{AT} = e^{-sigma T} [cos(w_d T) I + sin(w_d T) / w_d (A + sigma I)],
// B_d = A^{-1} (e^{AT} - I) B; outputs F1 = w v', F2 = v'' (N x 2).
Eigen::MatrixXd ModeClosedForm(const Eigen::VectorXd& x, double f_hz, double zeta) {
  const double w = 2.0 * std::numbers::pi * f_hz, sigma = zeta * w;
  const double wd = w * std::sqrt(1.0 - zeta * zeta);
  Eigen::Matrix2d a;
  a << 0.0, 1.0, -w * w, -2.0 * sigma;
  const Eigen::Matrix2d ad = std::exp(-sigma * kTs) *
                             (std::cos(wd * kTs) * Eigen::Matrix2d::Identity() +
                              std::sin(wd * kTs) / wd * (a + sigma * Eigen::Matrix2d::Identity()));
  Eigen::Matrix2d a_inv;
  a_inv << -2.0 * sigma, -1.0, w * w, 0.0;
  a_inv /= w * w;
  const Eigen::Vector2d bd = a_inv * (ad - Eigen::Matrix2d::Identity()) * Eigen::Vector2d(0.0, 1.0);
  Eigen::MatrixXd y(x.size(), 2);
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    y(k, 0) = w * s(1);
    y(k, 1) = -w * w * s(0) - 2.0 * sigma * s(1) + x(k);
    s = ad * s + bd * x(k);
  }
  return y;
}

// Two inputs: sums of sines from rest (different lines per input).
Eigen::MatrixXd Inputs(Eigen::Index n, int variant) {
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * kTs;
    for (int line = 1; line <= 12; ++line) {
      const double f = 0.25 * line + 0.05 * variant;
      x(k, 0) += std::sin(2.0 * std::numbers::pi * f * t + 0.7 * line + variant) / line;
      x(k, 1) += std::sin(2.0 * std::numbers::pi * (f + 0.125) * t + 1.3 * line) / line;
    }
  }
  return x;
}

ModalModel Truth(double f_hz, double zeta) {
  ModalModel m;
  m.sample_time = kTs;
  m.mode_hz = f_hz;
  m.damping = zeta;
  m.g = (Eigen::Matrix2d() << 1.0, 0.2, -0.3, 0.8).finished();
  m.b1 = (Eigen::Matrix2d() << 0.4, -0.1, 0.25, -0.5).finished();
  m.b2 = (Eigen::Matrix2d() << -0.2, 0.15, 0.3, -0.6).finished();
  m.lowpass_hz = {0.5, 2.0};
  m.lowpass.resize(2, 4);
  m.lowpass << 0.3, -0.2, 0.1, 0.05, -0.15, 0.25, -0.1, 0.2;
  return m;
}

// y of the model, from the closed forms.
Eigen::MatrixXd Outputs(const ModalModel& m, const Eigen::MatrixXd& x) {
  Eigen::MatrixXd y = x * m.g.transpose();
  const auto nk = static_cast<Eigen::Index>(m.lowpass_hz.size());
  for (Eigen::Index i = 0; i < 2; ++i) {
    const Eigen::MatrixXd f = ModeClosedForm(x.col(i), m.mode_hz, m.damping);
    y += f.col(0) * m.b1.col(i).transpose() + f.col(1) * m.b2.col(i).transpose();
    for (Eigen::Index q = 0; q < nk; ++q) {
      y += LowpassClosedForm(x.col(i), m.lowpass_hz[static_cast<std::size_t>(q)]) *
           m.lowpass.col(nk * i + q).transpose();
    }
  }
  return y;
}

double MaxRelative(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

// A grid on which the true mode (4 Hz, 0.05) is a coarse and a fine point:
// coarse 2, 4, 8 Hz x 0.025, 0.05, 0.1; fine 2 * 4^(i/20) x 0.025 * 4^(j/20),
// i = j = 10 the truth.
ModalModelOptions AlignedGrid() {
  ModalModelOptions o;
  o.mode_min_hz = 2.0;
  o.mode_max_hz = 8.0;
  o.damping_min = 0.025;
  o.damping_max = 0.1;
  o.coarse_frequencies = 3;
  o.coarse_dampings = 3;
  o.ridge = 0.0;
  o.lowpass_hz = {0.5, 2.0};
  return o;
}

TEST(ModalModel, RecoversAKnownModeAndGainsNoiseFree) {
  const ModalModel truth = Truth(4.0, 0.05);
  const Eigen::MatrixXd x = Inputs(6000, 0), y = Outputs(truth, x);
  const Eigen::MatrixXd xv = Inputs(4000, 1), yv = Outputs(truth, xv);
  const ModalModelSummary s = EstimateModalModel(x, y, kTs, AlignedGrid(), xv, yv);
  EXPECT_DOUBLE_EQ(s.model.mode_hz, 4.0);
  EXPECT_DOUBLE_EQ(s.model.damping, 0.05);
  EXPECT_DOUBLE_EQ(s.coarse_mode_hz, 4.0);
  EXPECT_DOUBLE_EQ(s.coarse_damping, 0.05);
  EXPECT_FALSE(s.at_range_limit);
  EXPECT_EQ(s.evaluations, 3 * 3 + 21 * 21 + 1);
  // Gains to the closed-form data's agreement with the toolkit's ZOH.
  EXPECT_LT(MaxRelative(s.model.g, truth.g), 1e-8);
  EXPECT_LT(MaxRelative(s.model.b1, truth.b1), 1e-8);
  EXPECT_LT(MaxRelative(s.model.b2, truth.b2), 1e-8);
  EXPECT_LT(MaxRelative(s.model.lowpass, truth.lowpass), 1e-8);
  EXPECT_LT(s.cost, 1e-16);
  ASSERT_EQ(s.fit_nrmse.size(), 2);
  ASSERT_EQ(s.validation_nrmse.size(), 2);
  EXPECT_LT(s.fit_nrmse.maxCoeff(), 1e-8);
  EXPECT_LT(s.validation_nrmse.maxCoeff(), 1e-8);
  // The state-space form: 2 inputs x (2 + K) states, the same response.
  const StateSpace ss = ModalModelStateSpace(s.model);
  EXPECT_EQ(ss.states(), 2 * (2 + 2));
  EXPECT_LT(MaxRelative(Simulate(ss, xv), yv), 1e-8);
  EXPECT_LT(MaxRelative(PredictModalModel(s.model, xv), yv), 1e-8);
}

// Off the grid (3.3 Hz, 0.04) with the default grid and white noise of 2 %
// of each output's RMS: the mode to within a fraction of the fine spacing
// (0.24 % in f, 2.2 % in zeta) plus the noise's effect, the gains to a few
// per cent.
TEST(ModalModel, RecoversAnOffGridModeWithNoise) {
  const ModalModel truth = Truth(3.3, 0.04);
  const Eigen::MatrixXd x = Inputs(8000, 2);
  const Eigen::MatrixXd clean = Outputs(truth, x);
  Eigen::MatrixXd y = clean;
  std::mt19937 rng(7);
  for (Eigen::Index p = 0; p < 2; ++p) {
    const double sigma = 0.02 * clean.col(p).norm() / std::sqrt(static_cast<double>(x.rows()));
    for (Eigen::Index k = 0; k < y.rows(); ++k) {
      y(k, p) += sigma * std::sqrt(12.0) * (static_cast<double>(rng()) / 4294967296.0 - 0.5);
    }
  }
  ModalModelOptions o;
  o.lowpass_hz = truth.lowpass_hz;
  const ModalModelSummary s = EstimateModalModel(x, y, kTs, o);
  RecordProperty("mode_hz", std::to_string(s.model.mode_hz));
  RecordProperty("damping", std::to_string(s.model.damping));
  EXPECT_NEAR(s.model.mode_hz, 3.3, 0.005 * 3.3);
  EXPECT_NEAR(s.model.damping, 0.04, 0.05 * 0.04);
  EXPECT_LT(MaxRelative(s.model.g, truth.g), 0.02);
  EXPECT_LT(MaxRelative(s.model.b1, truth.b1), 0.05);
  EXPECT_LT(MaxRelative(s.model.b2, truth.b2), 0.05);
  // The fit leaves the noise: NRMSE ~0.02 per output; the prediction of the
  // clean response is much better than that.
  EXPECT_NEAR(s.fit_nrmse(0), 0.02, 0.002);
  EXPECT_NEAR(s.fit_nrmse(1), 0.02, 0.002);
  EXPECT_LT(NormalizedRmsError(clean, PredictModalModel(s.model, x)).maxCoeff(), 0.005);
  EXPECT_TRUE(s.validation_nrmse.size() == 0);
}

// A mode above the search range: the estimate sits on the range's upper
// frequency limit and says so.
TEST(ModalModel, FlagsAnEstimateOnTheRangeLimit) {
  const ModalModel truth = Truth(4.0, 0.05);
  const Eigen::MatrixXd x = Inputs(4000, 0), y = Outputs(truth, x);
  ModalModelOptions o = AlignedGrid();
  o.mode_max_hz = 3.0;
  const ModalModelSummary s = EstimateModalModel(x, y, kTs, o);
  EXPECT_DOUBLE_EQ(s.model.mode_hz, 3.0);
  EXPECT_TRUE(s.at_range_limit);
  EXPECT_GT(s.cost, 1e-6);
  EXPECT_THAT(s.BriefReport(), HasSubstr("at a limit of the search range"));
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(ModalModel, RefusesBadInputWithTheFieldInTheMessage) {
  const Eigen::MatrixXd x = Inputs(500, 0), y = Outputs(Truth(4.0, 0.05), x);
  auto with = [&](auto change) {
    ModalModelOptions o = AlignedGrid();
    change(o);
    return Message([&] { EstimateModalModel(x, y, kTs, o); });
  };
  EXPECT_THAT(with([](ModalModelOptions& o) { o.mode_min_hz = 9.0; }),
              HasSubstr("0 < mode_min_hz < mode_max_hz"));
  EXPECT_THAT(with([](ModalModelOptions& o) { o.damping_max = 1.0; }),
              HasSubstr("damping_max < 1"));
  EXPECT_THAT(with([](ModalModelOptions& o) { o.fine_dampings = 1; }),
              HasSubstr("fine_dampings = 1"));
  EXPECT_THAT(with([](ModalModelOptions& o) { o.coarse_frequencies = 0; }),
              HasSubstr("coarse_frequencies = 0"));
  EXPECT_THAT(with([](ModalModelOptions& o) { o.ridge = -1.0; }), HasSubstr("ridge = -1"));
  EXPECT_THAT(with([](ModalModelOptions& o) {
                o.lowpass_hz = {1.0, 0.0};
              }),
              HasSubstr("lowpass_hz[1] = 0"));
  EXPECT_THAT(with([](ModalModelOptions& o) { o.mode_max_hz = 600.0; }),
              HasSubstr("below the Nyquist frequency 500 Hz"));
  EXPECT_THAT(Message([&] { EstimateModalModel(x, y.topRows(400), kTs, AlignedGrid()); }),
              HasSubstr("x has 500 samples (rows), y 400"));
  EXPECT_THAT(Message([&] { EstimateModalModel(x.topRows(8), y.topRows(8), kTs, AlignedGrid()); }),
              HasSubstr("8 samples, expected more than the 10 gains per output"));
  EXPECT_THAT(Message([&] { EstimateModalModel(x, y, 0.0, AlignedGrid()); }),
              HasSubstr("sample_time = 0 s"));
  Eigen::MatrixXd zero = y;
  zero.col(1).setZero();
  EXPECT_THAT(Message([&] { EstimateModalModel(x, zero, kTs, AlignedGrid()); }),
              HasSubstr("output column 1 of y is zero"));
  Eigen::MatrixXd nan = y;
  nan(3, 0) = std::nan("");
  EXPECT_THAT(Message([&] { EstimateModalModel(x, nan, kTs, AlignedGrid()); }),
              HasSubstr("NaN or infinite"));
  EXPECT_THAT(Message([&] { EstimateModalModel(x, y, kTs, AlignedGrid(), x, y.leftCols(1)); }),
              HasSubstr("y_validation 500 x 1, expected N' x 2 and N' x 2"));
  ModalModel bad = Truth(4.0, 0.05);
  bad.lowpass.resize(2, 3);
  EXPECT_THAT(Message([&] { ModalModelStateSpace(bad); }),
              HasSubstr("lowpass is 2 x 3, expected 2 x 4"));
  EXPECT_THAT(Message([&] { PredictModalModel(Truth(4.0, 0.05), x.leftCols(1)); }),
              HasSubstr("x has 1 columns, the model 2 inputs"));
}

}  // namespace
}  // namespace ilc::identification
