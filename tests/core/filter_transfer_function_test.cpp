// TransferFunctionFilter against scipy.signal (lfilter, lfilter_zi,
// filtfilt, freqz) and against the same filter as second-order sections.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "eigen_compare.h"
#include "filter_reference.h"
#include "ilc/core/filter.h"

namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::FilterReference;
using ilc::testing::Tolerance;

const FilterReference& Ref() { return FilterReference::Get(); }

constexpr int kCases = 6;  // tf0..tf5 in the reference file
constexpr double kFs = 1000.0;

ilc::TransferFunctionFilter Case(int i) {
  const std::string name = "tf" + std::to_string(i);
  return ilc::TransferFunctionFilter(Ref()[name + "/b"].row(0).transpose(),
                                     Ref()[name + "/a"].row(0).transpose(), kFs);
}

TEST(TransferFunctionFilter, CausalFilteringMatchesScipyLfilter) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  for (int i = 0; i < kCases; ++i) {
    SCOPED_TRACE("tf" + std::to_string(i));
    EXPECT_TRUE(CompareMatrices(Case(i).Filter(x), Ref()["tf" + std::to_string(i) + "/lfilter"],
                                1e-12, Tolerance::kRelative));
  }
}

TEST(TransferFunctionFilter, ForwardBackwardMatchesScipyFiltfilt) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  for (int i = 0; i < kCases; ++i) {
    SCOPED_TRACE("tf" + std::to_string(i));
    EXPECT_TRUE(CompareMatrices(Case(i).FiltFilt(x), Ref()["tf" + std::to_string(i) + "/filtfilt"],
                                1e-10, Tolerance::kRelative));
  }
}

TEST(TransferFunctionFilter, SteadyStateMatchesScipyLfilterZi) {
  for (int i = 0; i < kCases; ++i) {
    SCOPED_TRACE("tf" + std::to_string(i));
    const Eigen::VectorXd zi = Case(i).SteadyStateInitialConditions();
    EXPECT_TRUE(CompareMatrices(zi.transpose(), Ref()["tf" + std::to_string(i) + "/zi"], 1e-12,
                                Tolerance::kRelative));
  }
}

TEST(TransferFunctionFilter, FrequencyResponseMatchesScipyFreqz) {
  for (int i = 0; i < kCases; ++i) {
    SCOPED_TRACE("tf" + std::to_string(i));
    const Eigen::MatrixXd& ref = Ref()["tf" + std::to_string(i) + "/freqz"];
    const Eigen::VectorXcd h = Case(i).FrequencyResponse(ref.col(0));
    Eigen::MatrixXd ours(h.size(), 2);
    ours << h.real(), h.imag();
    EXPECT_TRUE(CompareMatrices(ours, ref.rightCols(2), 1e-12, Tolerance::kRelative));
  }
}

TEST(TransferFunctionFilter, NormalisesByA0AndKeepsLengths) {
  const ilc::TransferFunctionFilter f = Case(4);  // b = [0.2 0.3 -0.1], a = [2 -1.1 0.3 0.05]
  EXPECT_EQ(f.numerator(), Eigen::Vector3d(0.1, 0.15, -0.05));
  EXPECT_EQ(f.denominator(), Eigen::Vector4d(1.0, -0.55, 0.15, 0.025));
  EXPECT_EQ(f.state_size(), 3);
  EXPECT_EQ(f.DefaultPadLength(), 12);
  EXPECT_DOUBLE_EQ(f.DcGain(), 0.4 / 1.25);
}

TEST(TransferFunctionFilter, AgreesWithTheSameFilterAsSections) {
  // A second realisation: the 4th-order low-pass as sections and expanded.
  const Eigen::MatrixXd& x = Ref()["signal"];
  const ilc::SosFilter sos = ilc::ButterworthLowPass(4, 50.0, kFs);
  const ilc::TransferFunctionFilter tf = sos.ToTransferFunction();
  EXPECT_TRUE(CompareMatrices(tf.Filter(x), sos.Filter(x), 1e-11, Tolerance::kRelative));
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(30, 0.0, 499.0);
  EXPECT_LT((tf.FrequencyResponse(f) - sos.FrequencyResponse(f)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(tf.DcGain(), 1.0, 1e-12);
}

TEST(TransferFunctionFilter, BlocksStepsAndInPlaceAgreeExactly) {
  const Eigen::MatrixXd& x = Ref()["signal"];
  const ilc::TransferFunctionFilter f = Case(4);
  const Eigen::MatrixXd whole = f.Filter(x);
  Eigen::MatrixXd state = Eigen::MatrixXd::Zero(f.state_size(), x.cols());
  Eigen::MatrixXd blocks(x.rows(), x.cols());
  f.Filter(x.topRows(37), blocks.topRows(37), state);
  f.Filter(x.bottomRows(x.rows() - 37), blocks.bottomRows(x.rows() - 37), state);
  EXPECT_EQ(blocks, whole);
  state.setZero();
  Eigen::VectorXd out(x.cols());
  Eigen::MatrixXd steps(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    f.Step(x.row(i).transpose(), out, state);
    steps.row(i) = out.transpose();
  }
  EXPECT_EQ(steps, whole);
  Eigen::MatrixXd inplace = x;
  state.setZero();
  f.Filter(inplace, inplace, state);
  EXPECT_EQ(inplace, whole);
}

TEST(TransferFunctionFilter, PureGainHasNoState) {
  const ilc::TransferFunctionFilter f(Eigen::VectorXd::Constant(1, 3.0),
                                      Eigen::VectorXd::Constant(1, 2.0), kFs);
  EXPECT_EQ(f.state_size(), 0);
  const Eigen::MatrixXd& x = Ref()["signal"];
  EXPECT_EQ(f.Filter(x), 1.5 * x);
  EXPECT_TRUE(CompareMatrices(f.FiltFilt(x), 2.25 * x, 1e-14));
}

TEST(TransferFunctionFilter, ZeroPhaseResultOfAPassbandSineIsNotDelayed) {
  // First-order low-pass y[k] = 0.9 y[k-1] + 0.1 x[k]; |H|^2 at 2 Hz, no shift.
  const ilc::TransferFunctionFilter f(Eigen::VectorXd::Constant(1, 0.1), Eigen::Vector2d(1.0, -0.9),
                                      kFs);
  const double f0 = 2.0;
  const Eigen::Index n = 3000;
  const double w = 2.0 * std::numbers::pi * f0 / kFs;
  const double gain2 = 0.01 / (1.0 - 1.8 * std::cos(w) + 0.81);  // |0.1 / (1 - 0.9 e^-jw)|^2
  Eigen::VectorXd x(n), expected(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    x(i) = std::cos(w * static_cast<double>(i));
    expected(i) = gain2 * x(i);
  }
  const Eigen::VectorXd y = f.FiltFilt(x);
  EXPECT_TRUE(CompareMatrices(y.segment(500, n - 1000), expected.segment(500, n - 1000), 1e-12));
}

std::string Message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(TransferFunctionFilter, MisuseIsReported) {
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(1);
  EXPECT_EQ(Message([&] { ilc::TransferFunctionFilter(Eigen::VectorXd(0), one, kFs); }),
            "TransferFunctionFilter: numerator b is empty");
  EXPECT_EQ(Message([&] { ilc::TransferFunctionFilter(one, Eigen::VectorXd(0), kFs); }),
            "TransferFunctionFilter: denominator a is empty");
  EXPECT_EQ(Message([&] { ilc::TransferFunctionFilter(one, Eigen::Vector2d(0.0, 1.0), kFs); }),
            "TransferFunctionFilter: denominator a[0] must be nonzero");
  EXPECT_EQ(Message([&] { ilc::TransferFunctionFilter(Eigen::Vector2d(1.0, NAN), one, kFs); }),
            "TransferFunctionFilter: numerator b has a non-finite entry");
  EXPECT_EQ(Message([&] { ilc::TransferFunctionFilter(one, one, NAN); }),
            "TransferFunctionFilter: sample_rate_hz must be finite and > 0, got nan");
  const ilc::TransferFunctionFilter integrator(one, Eigen::Vector2d(1.0, -1.0), kFs);
  EXPECT_EQ(Message([&] { integrator.SteadyStateInitialConditions(); }),
            "TransferFunctionFilter: pole at z = 1 (sum(a) == 0): no steady state");
  const ilc::TransferFunctionFilter f = Case(4);
  EXPECT_EQ(Message([&] { f.FiltFilt(Eigen::VectorXd::Zero(12)); }),
            "TransferFunctionFilter::FiltFilt: the signal has 12 samples but must have more than "
            "the pad length 12 (use a longer signal or a smaller FiltFiltOptions::pad_length)");
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(5, 2), y(5, 2), state(2, 2);
  EXPECT_EQ(Message([&] { f.Filter(x, y, state); }),
            "TransferFunctionFilter::Filter: state is 2x2 but must be 3x2 (state_size() x "
            "channels)");
}

}  // namespace
