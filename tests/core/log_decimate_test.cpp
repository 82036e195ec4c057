// DecimateLog against scipy (sosfiltfilt of a Butterworth design, then
// slicing: data/make_log_decimate_reference.py), and its analytic
// properties: time sliced exactly, DC passed, tones beyond the new Nyquist
// frequency removed, misuse messages.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "eigen_compare.h"
#include "ilc/io/log.h"
#include "log_test_files.h"

using ilc::testing::CompareMatrices;
using ilc::testing::ThrowsInvalidArgument;
using ilc::testing::Tolerance;

namespace {

ilc::Log Reference(const std::string& name) {
  return ilc::ReadLog(std::string(ILC_TEST_DATA_DIR) + "/" + name);
}

}  // namespace

TEST(LogDecimate, MatchesScipySosfiltfiltAndSlicing) {
  const ilc::Log input = Reference("log_decimate_input.csv");
  ASSERT_EQ(input.NumSamples(), 1003);
  const ilc::Log expected = Reference("log_decimate_k4.csv");
  const ilc::Log actual = ilc::DecimateLog(input, 4);
  ASSERT_EQ(actual.NumSamples(), 251);  // ceil(1003 / 4)
  EXPECT_EQ(actual.names(), input.names());
  EXPECT_EQ(actual.units(), input.units());
  EXPECT_EQ(actual.source(), input.source());
  EXPECT_TRUE(CompareMatrices(actual.Time(), expected.Time(), 0.0));  // sliced, not filtered
  EXPECT_NEAR(actual.SampleTime(), 0.016, 1e-15);
  // Signals of magnitude ~5: agreement to rounding.
  EXPECT_TRUE(CompareMatrices(actual.data(), expected.data(), 1e-12));
}

TEST(LogDecimate, OptionsAndUnfilteredColumnsMatchScipy) {
  const ilc::Log input = Reference("log_decimate_input.csv");
  const ilc::Log expected = Reference("log_decimate_k5.csv");
  ilc::LogDecimationOptions options;
  options.filter_order = 4;
  options.cutoff_fraction = 0.5;
  options.unfiltered_columns = {"mode"};
  const ilc::Log actual = ilc::DecimateLog(input, 5, options);
  ASSERT_EQ(actual.NumSamples(), 201);  // ceil(1003 / 5)
  EXPECT_TRUE(CompareMatrices(actual.data(), expected.data(), 1e-12));
  // The mode column is pure slicing: exact integers.
  EXPECT_TRUE(CompareMatrices(actual.Column("mode"), expected.Column("mode"), 0.0));
  EXPECT_EQ(actual.Column("mode")(200), std::floor(1000 * 0.004 / 1.5));
}

TEST(LogDecimate, PassesDcAndSlowSignalsAndRemovesFastOnes) {
  // 1 kHz, factor 10: new Nyquist 50 Hz, cutoff 40 Hz.
  const Eigen::Index n = 4000;
  const double h = 1e-3;
  ilc::Log log = ilc::Log::WithUniformTime(n, h);
  const Eigen::ArrayXd t = log.Time().array();
  const double two_pi = 2.0 * std::numbers::pi;
  log.AddColumn("dc", "N", Eigen::VectorXd::Constant(n, 2.5));
  log.AddColumn("slow", "rad", (two_pi * 2.0 * t).sin().matrix());
  log.AddColumn("fast", "rad", (two_pi * 160.0 * t).sin().matrix());  // aliases to 40 Hz
  const ilc::Log out = ilc::DecimateLog(log, 10);
  ASSERT_EQ(out.NumSamples(), 400);
  // A constant is a fixed point of the odd-padded filter (unit DC gain).
  EXPECT_TRUE(CompareMatrices(out.Column("dc"), Eigen::VectorXd::Constant(400, 2.5), 1e-12));
  // |H(2 Hz)|^2 = 1 / (1 + (2/40)^16) of an 8th-order Butterworth at 40 Hz
  // is 1 to rounding; zero phase, so the samples are those of the sine.
  // The ends (where the padding's transient decays with the slowest pole,
  // time constant 1 / (sin(pi/16) 2 pi 40 Hz) = 20 ms) are left out: 1 s
  // = 50 time constants at each end.
  const Eigen::ArrayXd td = out.Time().array();
  const Eigen::VectorXd slow = (two_pi * 2.0 * td).sin().matrix();
  EXPECT_TRUE(CompareMatrices(out.Column("slow").segment(100, 200), slow.segment(100, 200), 1e-12));
  // 160 Hz: the bilinear Butterworth has |H(f)|^2 = 1 / (1 + r^16) with
  // r = tan(pi f / fs) / tan(pi fc / fs), so the tone keeps the amplitude
  // 1 / (1 + r^16) = 6.0e-11; its samples every 10 ms are sin(2 pi 0.6 m),
  // largest in magnitude sin(0.4 pi).
  const double fast = out.Column("fast").segment(100, 200).cwiseAbs().maxCoeff();
  const double r = std::tan(std::numbers::pi * 0.16) / std::tan(std::numbers::pi * 0.04);
  const double amplitude = 1.0 / (1.0 + std::pow(r, 16));
  EXPECT_NEAR(fast, amplitude * std::sin(0.4 * std::numbers::pi),
              1e-13);  // rounding on a unit input
}

TEST(LogDecimate, FactorOneIsTheIdentity) {
  const ilc::Log input = Reference("log_decimate_input.csv");
  const ilc::Log same = ilc::DecimateLog(input, 1);
  EXPECT_TRUE(CompareMatrices(same.data(), input.data(), 0.0));
}

TEST(LogDecimate, MisuseMessages) {
  ilc::Log log = ilc::Log::WithUniformTime(20, 0.004);
  log.AddColumn("q_1", "rad", Eigen::VectorXd::Zero(20));
  EXPECT_TRUE(ThrowsInvalidArgument([&] { ilc::DecimateLog(log, 0); },
                                    "DecimateLog: factor = 0 must be >= 1"));
  EXPECT_TRUE(ThrowsInvalidArgument(
      [&] { ilc::DecimateLog(log, 4); },
      "DecimateLog: log (in memory) has 20 samples; the order-8 anti-alias filter pads 27 "
      "samples at each end and needs more (use a lower filter_order)"));
  ilc::LogDecimationOptions options;
  options.unfiltered_columns = {"mode"};
  EXPECT_TRUE(ThrowsInvalidArgument(
      [&] { ilc::DecimateLog(log, 4, options); },
      "DecimateLog: unfiltered column 'mode' is not in log (in memory); available: t, q_1"));
  options = {};
  options.cutoff_fraction = 1.0;
  EXPECT_TRUE(ThrowsInvalidArgument([&] { ilc::DecimateLog(log, 4, options); },
                                    "DecimateLog: cutoff_fraction = 1.000000 must be in (0, 1)"));
  options = {};
  options.filter_order = 2;  // pad 3 * 3 = 9 < 20 samples: fine
  EXPECT_EQ(ilc::DecimateLog(log, 4, options).NumSamples(), 5);
}
