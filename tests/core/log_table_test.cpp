// The Log table (accessors, invariants) and the checks that two logs, or a
// log and a design's layout, belong to the same experiment.

#include <gtest/gtest.h>

#include "eigen_compare.h"
#include "ilc/io/log.h"
#include "log_test_files.h"

using ilc::testing::CompareMatrices;
using ilc::testing::ThrowsInputError;
using ilc::testing::ThrowsInvalidArgument;

namespace {
ilc::Log Trial(Eigen::Index samples = 5, double h = 0.004) {
  ilc::Log log = ilc::Log::WithUniformTime(samples, h);
  log.AddColumn("q_1", "rad", Eigen::VectorXd::LinSpaced(samples, 0.0, 1.0));
  log.AddColumn("tau_1", "N m", Eigen::VectorXd::Constant(samples, 2.0));
  return log;
}
}  // namespace

TEST(LogTable, AccessorsByName) {
  const ilc::Log log = Trial();
  EXPECT_EQ(log.NumSamples(), 5);
  EXPECT_EQ(log.NumColumns(), 3);
  EXPECT_TRUE(log.Has("q_1"));
  EXPECT_FALSE(log.Has("q_2"));
  EXPECT_EQ(log.ColumnIndex("tau_1"), 2);
  EXPECT_EQ(log.Unit("q_1"), "rad");
  EXPECT_EQ(log.Column("q_1")(4), 1.0);
  EXPECT_EQ(log.Time()(4), 0.016);
  EXPECT_DOUBLE_EQ(log.SampleTime(), 0.004);
  Eigen::MatrixXd expected(5, 2);
  expected << 2, 0, 2, 0.25, 2, 0.5, 2, 0.75, 2, 1;
  EXPECT_TRUE(CompareMatrices(log.Gather({"tau_1", "q_1"}), expected, 0.0));
}

TEST(LogTable, UnknownColumnListsTheAvailableOnes) {
  ilc::Log log = Trial();
  EXPECT_TRUE(ThrowsInvalidArgument([&] { log.Column("q_2"); },
                                    "no column 'q_2' in log; available: t, q_1, tau_1"));
  log.set_source("trial_3.csv");
  EXPECT_TRUE(ThrowsInvalidArgument(
      [&] {
        log.Gather({"q_1", "x"});
      },
      "no column 'x' in log trial_3.csv; available: t, q_1, tau_1"));
}

TEST(LogTable, ConstructorAndMutatorsKeepTheInvariants) {
  EXPECT_TRUE(ThrowsInvalidArgument(
      [] {
        ilc::Log({"t", "x"}, {"s"}, Eigen::MatrixXd::Zero(3, 2));
      },
      "Log: 2 names but 1 units"));
  EXPECT_TRUE(ThrowsInvalidArgument(
      [] {
        ilc::Log({"t", "x"}, {"s", ""}, Eigen::MatrixXd::Zero(3, 3));
      },
      "Log: 2 names but data has 3 columns"));
  EXPECT_TRUE(ThrowsInvalidArgument(
      [] {
        ilc::Log({"t", "t"}, {"s", ""}, Eigen::MatrixXd::Zero(3, 2));
      },
      "Log: duplicate column name 't'"));
  EXPECT_TRUE(ThrowsInvalidArgument(
      [] {
        ilc::Log({"a", "b"}, {"s", ""}, Eigen::MatrixXd::Zero(3, 2));
      },
      "Log: time column 't' is not among the columns (a, b)"));
  ilc::Log log = Trial();
  EXPECT_TRUE(ThrowsInvalidArgument([&] { log.AddColumn("q_1", "", Eigen::VectorXd::Zero(5)); },
                                    "Log::AddColumn: column 'q_1' exists already"));
  EXPECT_TRUE(ThrowsInvalidArgument([&] { log.AddColumn("q_2", "", Eigen::VectorXd::Zero(4)); },
                                    "Log::AddColumn: column 'q_2' has 4 samples, the log has 5"));
  EXPECT_TRUE(ThrowsInvalidArgument([&] { log.SetColumn("q_1", Eigen::VectorXd::Zero(6)); },
                                    "Log::SetColumn: column 'q_1' needs 5 samples, got 6"));
  EXPECT_TRUE(ThrowsInvalidArgument([] { ilc::Log::WithUniformTime(1, 0.01).SampleTime(); },
                                    "Log::SampleTime: need at least 2 samples, the log has 1"));
  EXPECT_TRUE(
      ThrowsInvalidArgument([] { ilc::Log::WithUniformTime(3, 0.0); },
                            "Log::WithUniformTime: sample_time must be finite and > 0, got 0"));
}

TEST(LogLayout, SameExperimentPasses) {
  const ilc::LogLayout layout = ilc::LayoutOf(Trial());
  EXPECT_EQ(layout.samples, 5);
  EXPECT_DOUBLE_EQ(layout.sample_time, 0.004);
  EXPECT_EQ(layout.columns, (std::vector<std::string>{"t", "q_1", "tau_1"}));
  EXPECT_EQ(ilc::DescribeMismatch(layout, ilc::LayoutOf(Trial())), "");
  EXPECT_NO_THROW(ilc::CheckCompatible(Trial(), Trial()));
}

TEST(LogLayout, MessagesSayWhatDiffers) {
  const ilc::LogLayout expected = ilc::LayoutOf(Trial());
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(Trial(4))), "4 samples, expected 5");
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(Trial(5, 0.002))),
            "sample time 0.002 s, expected 0.004 s");
  ilc::Log extra = Trial();
  extra.AddColumn("q_2", "rad", Eigen::VectorXd::Zero(5));
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(extra)), "unexpected column 'q_2'");
  ilc::LogCompatibilityOptions subset;
  subset.exact_columns = false;
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(extra), subset), "");
  const ilc::Log fewer({"t", "q_1"}, {"s", "rad"}, Trial().Gather({"t", "q_1"}));
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(fewer), subset),
            "missing column 'tau_1'");
  const ilc::Log reordered({"t", "tau_1", "q_1"}, {"s", "N m", "rad"},
                           Trial().Gather({"t", "tau_1", "q_1"}));
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(reordered)),
            "columns in order t, tau_1, q_1, expected t, q_1, tau_1");
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(reordered), subset), "");
  const ilc::Log degrees({"t", "q_1", "tau_1"}, {"s", "deg", "N m"}, Trial().data());
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(degrees)),
            "column 'q_1' in deg, expected rad");
  ilc::LogCompatibilityOptions no_units;
  no_units.check_units = false;
  EXPECT_EQ(ilc::DescribeMismatch(expected, ilc::LayoutOf(degrees), no_units), "");
  // A design's layout without units matches any units.
  ilc::LogLayout design{5, 0.004, {"t", "q_1", "tau_1"}, {}};
  EXPECT_EQ(ilc::DescribeMismatch(design, ilc::LayoutOf(degrees)), "");
}

TEST(LogLayout, SampleTimeTolerance) {
  const ilc::LogLayout expected = ilc::LayoutOf(Trial(5, 0.004));
  ilc::LogLayout actual = expected;
  actual.sample_time = 0.004 * (1 + 5e-7);
  EXPECT_EQ(ilc::DescribeMismatch(expected, actual), "");
  actual.sample_time = 0.004 * (1 + 2e-6);
  EXPECT_EQ(ilc::DescribeMismatch(expected, actual), "sample time 0.004000008 s, expected 0.004 s");
}

TEST(LogLayout, CheckCompatibleNamesTheTrialFileAndColumn) {
  ilc::Log trial({"t", "q_1", "tau_1"}, {"s", "deg", "N m"}, Trial().data());
  trial.set_source("trial_4.csv");
  EXPECT_TRUE(ThrowsInputError([&] { ilc::CheckCompatible(Trial(), trial); },
                               "trial_4.csv: field 'q_1': log does not match: column 'q_1' in "
                               "deg, expected rad"));
  ilc::Log short_trial = Trial(4);
  short_trial.set_source("trial_5.csv");
  EXPECT_TRUE(ThrowsInputError([&] { ilc::CheckCompatible(Trial(), short_trial); },
                               "trial_5.csv: log does not match: 4 samples, expected 5"));
}
