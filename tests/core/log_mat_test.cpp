// MATLAB logs: files written by scipy (data/log_make_mat.py) in the three
// layouts, exact round trips through matio, and bad files.

#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "eigen_compare.h"
#include "ilc/io/atomic_file.h"
#include "ilc/io/log.h"
#include "log_test_files.h"

namespace fs = std::filesystem;
using ilc::testing::CompareMatrices;
using ilc::testing::TemporaryDirectory;
using ilc::testing::ThrowsInputError;
using ilc::testing::ThrowsInvalidArgument;

namespace {
fs::path Data(const std::string& name) { return fs::path(ILC_TEST_DATA_DIR) / name; }
}  // namespace

TEST(LogMat, ReadsStructFieldsAsColumns) {
  // rec.t (50x1), rec.q_deg (50x3), rec.tau (1x50 single); the scalar Ts and
  // the string label are not columns.
  const ilc::Log log = ilc::ReadLog(Data("log_struct.mat"));
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "q_deg_1", "q_deg_2", "q_deg_3", "tau"}));
  ASSERT_EQ(log.NumSamples(), 50);
  Eigen::MatrixXd expected(50, 5);
  for (int k = 0; k < 50; ++k) {
    const double t = 0.004 * k;
    expected.row(k) << t, 10 * std::sin(2 * std::numbers::pi * t),
        10 * std::sin(4 * std::numbers::pi * t), 10 * std::sin(6 * std::numbers::pi * t),
        static_cast<float>(std::cos(t));
  }
  EXPECT_TRUE(CompareMatrices(log.data().leftCols(4), expected.leftCols(4), 1e-13));
  // Single precision converts exactly to double.
  EXPECT_TRUE(CompareMatrices(log.data().col(4), expected.col(4), 1e-7));
  EXPECT_NEAR(log.SampleTime(), 0.004, 1e-15);
}

TEST(LogMat, ReadsMatrixWithNamesAndUnits) {
  const ilc::Log log = ilc::ReadLog(Data("log_matrix.mat"));
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "x", "y"}));
  EXPECT_EQ(log.units(), (std::vector<std::string>{"s", "m", "N"}));
  Eigen::MatrixXd expected(20, 3);
  for (int k = 0; k < 20; ++k) expected.row(k) << 0.01 * k, k * k, -k;
  EXPECT_TRUE(CompareMatrices(log.data(), expected, 1e-17));
}

TEST(LogMat, ReadsOneVariablePerColumnOfAnyNumericClass) {
  // t and x (int32) saved as row vectors, y as a column.
  const ilc::Log log = ilc::ReadLog(Data("log_vectors.mat"));
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "x", "y"}));
  Eigen::MatrixXd expected(10, 3);
  for (int k = 0; k < 10; ++k) expected.row(k) << 0.5 * k, 3 * k, std::exp(-double(k));
  EXPECT_TRUE(CompareMatrices(log.data(), expected, 1e-15, ilc::testing::Tolerance::kRelative));
}

TEST(LogMat, OptionsApplyAsForCsv) {
  ilc::LogReadOptions options;
  options.columns = {"q_deg_2"};
  options.rename = {{"q_deg_2", "q_2"}};
  options.scale = {{"q_deg_2", std::numbers::pi / 180}};
  options.units = {{"q_deg_2", "rad"}};
  const ilc::Log log = ilc::ReadLog(Data("log_struct.mat"), options);
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "q_2"}));
  EXPECT_EQ(log.Unit("q_2"), "rad");
  EXPECT_NEAR(log.Column("q_2")(3),
              10 * std::sin(4 * std::numbers::pi * 0.012) * std::numbers::pi / 180, 1e-15);
}

TEST(LogMat, RoundTripIsExact) {
  TemporaryDirectory dir("mat_roundtrip");
  ilc::Log log = ilc::Log::WithUniformTime(301, 0.004, 1.0);
  Eigen::VectorXd a(301), b(301);
  for (int k = 0; k < 301; ++k) {
    a(k) = std::sin(0.1 * k) * std::pow(10.0, (k % 21) - 10);
    b(k) = 1.0 / (k + 1.0);
  }
  a(0) = 4.9e-324;
  log.AddColumn("q_mot_1", "rad", a);
  log.AddColumn("tau_1", "", b);
  const fs::path p = dir.path() / "trial.mat";
  ilc::WriteLog(p, log);
  const ilc::Log back = ilc::ReadLog(p);
  EXPECT_EQ(back.names(), log.names());
  EXPECT_EQ(back.units(), log.units());
  EXPECT_TRUE(CompareMatrices(back.data(), log.data(), 0.0));
  // And to CSV and back to .mat: still the same numbers.
  ilc::WriteLog(dir.path() / "trial.csv", back);
  ilc::WriteLog(dir.path() / "again.MAT", ilc::ReadLog(dir.path() / "trial.csv"));
  EXPECT_TRUE(CompareMatrices(ilc::ReadLog(dir.path() / "again.MAT").data(), log.data(), 0.0));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 3);
}

TEST(LogMat, FailedWriteLeavesThePreviousFile) {
  TemporaryDirectory dir("mat_atomic");
  ilc::Log log = ilc::Log::WithUniformTime(10, 0.1);
  log.AddColumn("x", "", Eigen::VectorXd::Ones(10));
  const fs::path p = dir.path() / "trial.mat";
  ilc::WriteLog(p, log);
  const std::string before = ilc::ReadTextFile(p);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(10);
  x(4) = INFINITY;
  log.SetColumn("x", x);
  EXPECT_TRUE(ThrowsInvalidArgument(
      [&] { ilc::WriteLog(p, log); },
      "WriteLog(" + p.string() + "): column 'x' sample 5 is inf; logs hold finite values only"));
  EXPECT_EQ(ilc::ReadTextFile(p), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(LogMat, RejectsNamesMatlabCannotHold) {
  ilc::Log log = ilc::Log::WithUniformTime(3, 0.1);
  log.AddColumn("1x", "", Eigen::VectorXd::Zero(3));
  EXPECT_TRUE(ThrowsInvalidArgument(
      [&] { ilc::WriteLog("out.mat", log); },
      "WriteLog(out.mat): column name '1x' is not a MATLAB identifier (a letter, then letters, "
      "digits or '_', at most 63 characters)"));
}

TEST(LogMatErrors, VariablesOfDifferentLengthsAreNamed) {
  const std::string p = Data("log_mismatch.mat").string();
  EXPECT_TRUE(
      ThrowsInputError([&] { ilc::ReadLog(p); },
                       p + ": field 'y': variable 'y' has 9 samples (rows) but 't' has 10"));
}

TEST(LogMatErrors, NonFiniteValueNamesColumnAndSample) {
  const std::string p = Data("log_nan.mat").string();
  EXPECT_TRUE(ThrowsInputError([&] { ilc::ReadLog(p); },
                               p + ": field 'y': not a finite number at sample 4: nan"));
}

TEST(LogMatErrors, SeveralStructsNeedAChoice) {
  const std::string p = Data("log_two_structs.mat").string();
  EXPECT_TRUE(ThrowsInputError(
      [&] { ilc::ReadLog(p); },
      p + ": several structs (a, b); choose one with LogReadOptions::mat_variable"));
  ilc::LogReadOptions options;
  options.mat_variable = "b";
  const ilc::Log b = ilc::ReadLog(p, options);
  EXPECT_EQ(b.names(), (std::vector<std::string>{"t", "y"}));
  EXPECT_EQ(b.NumSamples(), 4);
  EXPECT_NEAR(b.SampleTime(), 0.2, 1e-16);
  options.mat_variable = "c";
  EXPECT_TRUE(ThrowsInputError([&] { ilc::ReadLog(p, options); },
                               p + ": field 'c': no such variable; available: a, b"));
}

TEST(LogMatErrors, NotAMatFileAndUnknownColumns) {
  TemporaryDirectory dir("mat_bad");
  const fs::path p = dir.Write("text.mat", "t,x\n0,1\n");
  EXPECT_TRUE(ThrowsInputError([&] { ilc::ReadLog(p); },
                               p.string() + ": not a MATLAB file (matio cannot open it)"));
  ilc::LogReadOptions options;
  options.columns = {"z"};
  const std::string v = Data("log_vectors.mat").string();
  EXPECT_TRUE(ThrowsInputError([&] { ilc::ReadLog(v, options); },
                               v + ": field 'z': no such column to read; available: t, x, y"));
}

TEST(LogMat, ReadsVersion73Files) {
  // matio writes a v7.3 (HDF5) file with a time vector and a 3x2 matrix
  // whose rows are samples.
  TemporaryDirectory dir("mat73");
  const fs::path p = dir.path() / "v73.mat";
  mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT73);
  ASSERT_NE(mat, nullptr);
  double t[3] = {0.0, 0.25, 0.5};
  double q[6] = {1, 2, 3, 4, 5, 6};  // column-major: q(:,1) = 1 2 3, q(:,2) = 4 5 6
  std::size_t tdims[2] = {1, 3}, qdims[2] = {3, 2};
  matvar_t* tv = Mat_VarCreate("t", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, tdims, t, MAT_F_DONT_COPY_DATA);
  matvar_t* qv = Mat_VarCreate("q", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, qdims, q, MAT_F_DONT_COPY_DATA);
  EXPECT_EQ(Mat_VarWrite(mat, tv, MAT_COMPRESSION_NONE), 0);
  EXPECT_EQ(Mat_VarWrite(mat, qv, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(tv);
  Mat_VarFree(qv);
  Mat_Close(mat);
  // HDF5 lists the variables alphabetically.
  const ilc::Log log = ilc::ReadLog(p);
  EXPECT_EQ(log.names(), (std::vector<std::string>{"q_1", "q_2", "t"}));
  Eigen::MatrixXd expected(3, 3);
  expected << 1, 4, 0, 2, 5, 0.25, 3, 6, 0.5;
  EXPECT_TRUE(CompareMatrices(log.data(), expected, 0.0));
  // Selecting columns gives the order back.
  ilc::LogReadOptions options;
  options.columns = {"q_1", "q_2"};
  EXPECT_EQ(ilc::ReadLog(p, options).names(), (std::vector<std::string>{"t", "q_1", "q_2"}));
}

TEST(LogMat, ColumnOrderAndUnitsFromIlcColumns) {
  const ilc::Log log = ilc::ReadLog(Data("log_ordered.mat"));
  EXPECT_EQ(log.names(), (std::vector<std::string>{"t", "x"}));
  EXPECT_EQ(log.units(), (std::vector<std::string>{"s", "m"}));
  EXPECT_EQ(log.Column("x")(3), 6.0);
  EXPECT_EQ(log.Time()(3), 0.1 * 3);
}
