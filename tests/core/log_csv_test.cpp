// CSV logs: the format's conventions, exact round trips, and one test per
// kind of bad input with its exact message.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>

#include "eigen_compare.h"
#include "ilc/io/atomic_file.h"
#include "ilc/io/log.h"
#include "log_test_files.h"

namespace fs = std::filesystem;
using ilc::testing::CompareMatrices;
using ilc::testing::TemporaryDirectory;
using ilc::testing::ThrowsInputError;

namespace {

// The message ReadLog gives for `text` written to a file named `name`.
::testing::AssertionResult ReadFails(const TemporaryDirectory& dir, const std::string& name,
                                     const std::string& text, const std::string& message,
                                     const ilc::LogReadOptions& options = {}) {
  const fs::path p = dir.Write(name, text);
  return ThrowsInputError([&] { ilc::ReadLog(p, options); }, p.string() + message);
}

}  // namespace

TEST(LogCsv, ReadsCommentsUnitsLineBracketUnitsAndWhitespace) {
  const ilc::Log log = ilc::ReadLog(fs::path(ILC_TEST_DATA_DIR) / "log_good.csv");
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "q_1", "tau_1"}));
  EXPECT_EQ(log.units(), (std::vector<std::string>{"s", "rad", "N m"}));
  EXPECT_EQ(log.time_column(), "t");
  Eigen::MatrixXd expected(4, 3);
  expected << 0, 0.5, -1, 0.01, 0.25, 0.25, 0.02, 1e-3, 0, 0.03, 7, 8;
  EXPECT_TRUE(CompareMatrices(log.data(), expected, 0.0));
  EXPECT_NEAR(log.SampleTime(), 0.01, 1e-17);
  EXPECT_EQ(log.source(), (fs::path(ILC_TEST_DATA_DIR) / "log_good.csv").string());
}

TEST(LogCsv, AcceptsCrLfLineEndsAndByteOrderMark) {
  TemporaryDirectory dir("crlf");
  const ilc::Log log = ilc::ReadLog(dir.Write("a.csv", "\xEF\xBB\xBFt[s],x\r\n0,1\r\n0.5,2\r\n"));
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "x"}));
  EXPECT_EQ(log.Unit("t"), "s");
  EXPECT_EQ(log.Column("x")(1), 2.0);
  EXPECT_EQ(log.SampleTime(), 0.5);
}

TEST(LogCsv, RoundTripIsExact) {
  TemporaryDirectory dir("roundtrip");
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  const Eigen::Index n = 200;
  ilc::Log log = ilc::Log::WithUniformTime(n, 1e-3, 0.25);
  Eigen::VectorXd wide(n), unit(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    wide(k) = std::ldexp(mantissa(rng), exponent(rng));
    unit(k) = mantissa(rng);
  }
  wide(0) = std::numeric_limits<double>::denorm_min();
  wide(1) = -0.0;
  wide(2) = 1.0 / 3.0;
  wide(3) = std::numeric_limits<double>::max();
  wide(4) = -std::numeric_limits<double>::min();
  log.AddColumn("wide", "", wide);
  log.AddColumn("q_1", "rad", unit);
  const fs::path p = dir.path() / "sub" / "log.csv";
  ilc::WriteLog(p, log);
  const ilc::Log back = ilc::ReadLog(p);
  EXPECT_EQ(back.names(), log.names());
  EXPECT_EQ(back.units(), log.units());
  EXPECT_TRUE(CompareMatrices(back.data(), log.data(), 0.0));
  EXPECT_TRUE(std::signbit(back.Column("wide")(1)));
  // Writing what was read gives the same bytes.
  ilc::WriteLog(dir.path() / "again.csv", back);
  EXPECT_EQ(ilc::ReadTextFile(dir.path() / "again.csv"), ilc::ReadTextFile(p));
  EXPECT_EQ(ilc::ReadTextFile(p).substr(0, 22), "t[s],wide,q_1[rad]\n0.2");
}

TEST(LogCsv, SelectsRenamesScalesAndSetsUnits) {
  ilc::LogReadOptions options;
  options.columns = {"tau_1", "q_1"};
  options.rename = {{"q_1", "q"}, {"t", "time"}};
  options.scale = {{"q_1", 180.0 / std::numbers::pi}, {"t", 1000.0}};
  options.units = {{"q_1", "deg"}, {"t", "ms"}};
  const ilc::Log log = ilc::ReadLog(fs::path(ILC_TEST_DATA_DIR) / "log_good.csv", options);
  EXPECT_EQ(log.names(), (std::vector<std::string>{"time", "tau_1", "q"}));
  EXPECT_EQ(log.units(), (std::vector<std::string>{"ms", "N m", "deg"}));
  EXPECT_EQ(log.time_column(), "time");
  Eigen::MatrixXd expected(4, 3);
  expected << 0, -1, 0.5 * 180 / std::numbers::pi, 10, 0.25, 0.25 * 180 / std::numbers::pi, 20, 0,
      1e-3 * 180 / std::numbers::pi, 30, 8, 7 * 180 / std::numbers::pi;
  EXPECT_TRUE(CompareMatrices(log.data(), expected, 1e-15, ilc::testing::Tolerance::kRelative));
}

TEST(LogCsv, MakesTimeFromSampleTimeWhenThereIsNoTimeColumn) {
  TemporaryDirectory dir("maketime");
  ilc::LogReadOptions options;
  options.sample_time = 0.004;
  const ilc::Log log = ilc::ReadLog(dir.Write("a.csv", "x,y\n1,2\n3,4\n5,6\n"), options);
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "x", "y"}));
  EXPECT_EQ(log.Unit("t"), "s");
  EXPECT_EQ(log.Time()(2), 0.008);
  EXPECT_EQ(log.Column("y")(2), 6.0);
}

TEST(LogCsv, AcceptsNonUniformTimeWithInfiniteTolerance) {
  TemporaryDirectory dir("nonuniform");
  ilc::LogReadOptions options;
  options.sampling_tolerance = std::numeric_limits<double>::infinity();
  const ilc::Log log = ilc::ReadLog(dir.Write("a.csv", "t,x\n0,1\n1,2\n3,3\n"), options);
  EXPECT_EQ(log.SampleTime(), 1.5);
}

TEST(LogCsvErrors, TruncatedRowNamesLineAndFieldCounts) {
  TemporaryDirectory dir("truncated");
  // 43 columns as in the robot logs; line 17 (the 16th data row) cut after 12 fields.
  std::string text = "t";
  for (int j = 1; j < 43; ++j) text += ",c" + std::to_string(j);
  text += "\n";
  for (int k = 0; k < 20; ++k) {
    text += std::to_string(k);
    const int fields = k == 15 ? 12 : 43;
    for (int j = 1; j < fields; ++j) text += ",0.5";
    text += "\n";
  }
  EXPECT_TRUE(ReadFails(dir, "a.csv", text, ":17: expected 43 fields, found 12"));
  EXPECT_TRUE(ReadFails(dir, "b.csv", "t,x\n0,1\n1,2,3\n", ":3: expected 2 fields, found 3"));
}

TEST(LogCsvErrors, NonNumericEmptyAndNonFiniteFields) {
  TemporaryDirectory dir("fields");
  EXPECT_TRUE(ReadFails(dir, "a.csv", "t,x\n0,1\n1,abc\n", ":3: field 'x': not a number: 'abc'"));
  EXPECT_TRUE(
      ReadFails(dir, "b.csv", "t,x\n0,1\n1,1.5.2\n", ":3: field 'x': not a number: '1.5.2'"));
  EXPECT_TRUE(ReadFails(dir, "c.csv", "t,x\n0,1,\n", ":2: expected 2 fields, found 3"));
  EXPECT_TRUE(ReadFails(dir, "d.csv", "t,x\n0, \n", ":2: field 'x': empty field"));
  EXPECT_TRUE(ReadFails(dir, "e.csv", "t,x\n0,nan\n", ":2: field 'x': not a finite number: 'nan'"));
  EXPECT_TRUE(
      ReadFails(dir, "f.csv", "t,x\n0,1\n1,-inf\n", ":3: field 'x': not a finite number: '-inf'"));
  EXPECT_TRUE(
      ReadFails(dir, "g.csv", "t,x\n0,1e999\n", ":2: field 'x': number out of range: '1e999'"));
  EXPECT_TRUE(ReadFails(dir, "h.csv", "t,x\n0,+-1\n", ":2: field 'x': not a number: '+-1'"));
  EXPECT_TRUE(ReadFails(dir, "i.csv", "t,x\n0,1\n# late,comment\n",
                        ":3: field 't': not a number: '# late'"));
}

TEST(LogCsvErrors, EmptyFilesAndHeaders) {
  TemporaryDirectory dir("empty");
  EXPECT_TRUE(ReadFails(dir, "a.csv", "", ": empty file: no header line with column names"));
  EXPECT_TRUE(ReadFails(dir, "b.csv", "# only\n\n# comments\n",
                        ": empty file: no header line with column names"));
  EXPECT_TRUE(ReadFails(dir, "c.csv", "# c\nt,x\n\n", ": no data rows after the header (line 2)"));
  EXPECT_TRUE(ReadFails(dir, "d.csv", "t,x\n0,1\n", ": need at least 2 samples, found 1"));
  EXPECT_TRUE(ReadFails(dir, "e.csv", "t,,x\n0,1,2\n", ":1: empty column name in column 2"));
  EXPECT_TRUE(ReadFails(dir, "f.csv", "t,x,y,x\n0,1,2,3\n",
                        ":1: field 'x': duplicate column name (columns 2 and 4)"));
  EXPECT_TRUE(ReadFails(dir, "g.csv", "t,x[rad\n0,1\n",
                        ":1: field 'x[rad': malformed unit: expected 'name[unit]'"));
  const fs::path missing = dir.path() / "missing.csv";
  EXPECT_TRUE(
      ThrowsInputError([&] { ilc::ReadLog(missing); }, missing.string() + ": no such file"));
}

TEST(LogCsvErrors, UnitsLine) {
  TemporaryDirectory dir("units");
  EXPECT_TRUE(
      ReadFails(dir, "a.csv", "t,x\n# s\n0,1\n", ":2: units line has 1 fields, expected 2"));
  EXPECT_TRUE(ReadFails(dir, "b.csv", "t,x[rad]\n# s,deg\n0,1\n",
                        ":2: field 'x': unit 'deg' differs from 'rad' in the header"));
  const ilc::Log agree = ilc::ReadLog(dir.Write("c.csv", "t,x[rad]\n# s,rad\n0,1\n1,1\n"));
  EXPECT_EQ(agree.units(), (std::vector<std::string>{"s", "rad"}));
}

TEST(LogCsvErrors, TimeNotStrictlyIncreasing) {
  TemporaryDirectory dir("time");
  EXPECT_TRUE(ReadFails(dir, "a.csv", "t,x\n0,1\n0.01,1\n0.01,1\n",
                        ":4: field 't': time not strictly increasing: 0.01 at line 4 after 0.01 at "
                        "line 3"));
  EXPECT_TRUE(ReadFails(dir, "b.csv", "# c\nt,x\n\n0,1\n0.01,1\n0.005,1\n",
                        ":6: field 't': time not strictly increasing: 0.005 at line 6 after 0.01 "
                        "at line 5"));
}

TEST(LogCsvErrors, NonUniformSampling) {
  TemporaryDirectory dir("sampling");
  // A dropped sample between 0.2 and 0.4: the step 0.2 is twice the median 0.1.
  EXPECT_TRUE(ReadFails(dir, "a.csv", "t,x\n0,1\n0.1,1\n0.2,1\n0.4,1\n0.5,1\n0.6,1\n",
                        ":5: field 't': non-uniform sampling: step 0.2 from line 4 to line 5, "
                        "expected 0.1 (relative tolerance 0.001)"));
  // Within the tolerance: jitter of 1e-4 relative passes by default, fails at 1e-5.
  const std::string jitter = "t,x\n0,1\n1,1\n2.0001,1\n3,1\n4,1\n";
  EXPECT_NO_THROW(ilc::ReadLog(dir.Write("b.csv", jitter)));
  ilc::LogReadOptions strict;
  strict.sampling_tolerance = 1e-5;
  EXPECT_TRUE(ReadFails(dir, "c.csv", jitter,
                        ":4: field 't': non-uniform sampling: step 1.0001 from line 3 to line 4, "
                        "expected 1 (relative tolerance 1e-05)",
                        strict));
}

TEST(LogCsvErrors, UnknownColumnsRequestedByOptions) {
  TemporaryDirectory dir("unknown");
  const std::string text = "t,x\n0,1\n1,2\n";
  ilc::LogReadOptions keep;
  keep.columns = {"x", "q"};
  EXPECT_TRUE(ReadFails(dir, "a.csv", text,
                        ": field 'q': no such column to read; "
                        "available: t, x",
                        keep));
  ilc::LogReadOptions scale;
  scale.scale = {{"y", 2.0}};
  EXPECT_TRUE(ReadFails(dir, "b.csv", text,
                        ": field 'y': no such column to scale; "
                        "available: t, x",
                        scale));
  ilc::LogReadOptions time;
  time.time_column = "time";
  EXPECT_TRUE(ReadFails(dir, "c.csv", text,
                        ": field 'time': no such column to read the time from (name the "
                        "log's time column, or give its sample time if it has none); "
                        "available: t, x",
                        time));
  ilc::LogReadOptions clash;
  clash.rename = {{"x", "t"}};
  EXPECT_TRUE(ReadFails(dir, "d.csv", text,
                        ": field 't': two columns named 't' after renaming ('t' and 'x')", clash));
}

TEST(LogCsvErrors, InvalidOptionsAreMisuse) {
  ilc::LogReadOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why));
  options.sampling_tolerance = -1.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_EQ(why, "sampling_tolerance: must be >= 0 (infinity accepts any step), got -1.000000");
  EXPECT_TRUE(ilc::testing::ThrowsInvalidArgument(
      [&] { ilc::ReadLog("x.csv", options); },
      "ReadLog: invalid LogReadOptions: sampling_tolerance: must be >= 0 (infinity accepts any "
      "step), got -1.000000"));
  options = {};
  options.columns = {"x", "x"};
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_EQ(why, "columns: 'x' is listed twice");
}

TEST(LogCsvWrite, FailedWriteLeavesThePreviousFile) {
  TemporaryDirectory dir("atomic");
  ilc::Log log = ilc::Log::WithUniformTime(100, 0.01);
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(100, 0.0, 1.0);
  log.AddColumn("x", "m", x);
  const fs::path p = dir.path() / "trial.csv";
  ilc::WriteLog(p, log);
  const std::string before = ilc::ReadTextFile(p);
  // A NaN in the last sample: the writer fails after most rows were streamed.
  x(99) = std::nan("");
  log.SetColumn("x", x);
  EXPECT_TRUE(ilc::testing::ThrowsInvalidArgument(
      [&] { ilc::WriteLog(p, log); },
      "WriteLog(" + p.string() + "): column 'x' sample 100 is nan; logs hold finite values only"));
  EXPECT_EQ(ilc::ReadTextFile(p), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
  // A destination whose directory cannot be made (a file is in the way).
  const fs::path blocked = dir.Write("block", "x") / "trial.csv";
  log.SetColumn("x", Eigen::VectorXd::Zero(100));
  EXPECT_THROW(ilc::WriteLog(blocked, log), std::runtime_error);
  EXPECT_EQ(ilc::ReadTextFile(dir.path() / "block"), "x");
}

TEST(LogCsvWrite, RejectsNamesAndUnitsCsvCannotHold) {
  ilc::Log log = ilc::Log::WithUniformTime(3, 0.1);
  log.AddColumn("a,b", "", Eigen::VectorXd::Zero(3));
  EXPECT_TRUE(ilc::testing::ThrowsInvalidArgument(
      [&] { ilc::WriteLog("/nonexistent/x.csv", log); },
      "WriteLog: column name 'a,b' contains one of , [ ] or a line break, which CSV cannot hold"));
  ilc::Log units = ilc::Log::WithUniformTime(3, 0.1);
  units.AddColumn("q", " rad", Eigen::VectorXd::Zero(3));
  EXPECT_TRUE(ilc::testing::ThrowsInvalidArgument(
      [&] { ilc::WriteLog("/nonexistent/x.csv", units); },
      "WriteLog: unit ' rad' has leading or trailing spaces, which CSV drops"));
}
