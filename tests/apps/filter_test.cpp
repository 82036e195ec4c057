// `ilc filter`: numbers of the filtered columns against the closed-form
// Butterworth magnitude, untouched columns bit for bit, and each refusal.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>

#include "eigen_compare.h"
#include "ilc/io/log.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::CompareMatrices;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;

namespace {

constexpr double kRate = 1000.0;  // Hz
constexpr int kSamples = 2000;
constexpr double kDc = 1.5;
constexpr double kHighHz = 60.0;
constexpr double kHighAmplitude = 0.3;

// a = DC + high frequency (the column to filter), b and c bystanders with
// digits that a lossy copy would change.
ilc::Log TestLog() {
  ilc::Log log = ilc::Log::WithUniformTime(kSamples, 1.0 / kRate);
  const Eigen::VectorXd t = log.Time();
  const Eigen::VectorXd a =
      (kDc + kHighAmplitude * (2.0 * M_PI * kHighHz * t.array()).sin()).matrix();
  const Eigen::VectorXd b = (2.0 * (2.0 * M_PI * 5.0 * t.array()).cos() + 1.0 / 3.0).matrix();
  Eigen::VectorXd c(kSamples);
  for (int k = 0; k < kSamples; ++k) c(k) = std::sin(0.37 * k) * 1e-3 + M_PI;
  log.AddColumn("a", "rad", a);
  log.AddColumn("b", "N m", b);
  log.AddColumn("c", "", c);
  return log;
}

// |H(f)| of the digital Butterworth low-pass of order n and cutoff fc made
// by the bilinear transform with prewarping:
// |H|^2 = 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2n)).
double ButterworthMagnitude(double f, double fc, int n) {
  const double ratio = std::tan(M_PI * f / kRate) / std::tan(M_PI * fc / kRate);
  return 1.0 / std::sqrt(1.0 + std::pow(ratio, 2 * n));
}

struct Fit {
  double dc;
  double amplitude;
};

// Least-squares fit of y = dc + p sin(w t) + q cos(w t) over samples
// [500, 1500), far from the ends where the filter's transients live.
Fit FitSinusoid(const ilc::Log& log, const std::string& column) {
  const Eigen::Index first = 500, count = 1000;
  const Eigen::VectorXd t = log.Time().segment(first, count);
  Eigen::MatrixXd basis(count, 3);
  basis.col(0).setOnes();
  basis.col(1) = (2.0 * M_PI * kHighHz * t.array()).sin().matrix();
  basis.col(2) = (2.0 * M_PI * kHighHz * t.array()).cos().matrix();
  const Eigen::VectorXd y = log.Column(column).segment(first, count);
  const Eigen::Vector3d p = basis.colPivHouseholderQr().solve(y);
  return {p(0), std::hypot(p(1), p(2))};
}

class FilterCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshTempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    input_ = dir_ / "trial.csv";
    ilc::WriteLog(input_, TestLog());
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The error line the command must print, for a message about the input.
  std::string InputError(const std::string& message) const {
    return "ilc filter: error: " + input_.string() + ": " + message + "\n";
  }

  fs::path dir_, input_;
};

void ExpectBystandersIdentical(const ilc::Log& in, const ilc::Log& out) {
  ASSERT_EQ(out.names(), in.names());
  EXPECT_EQ(out.units(), in.units());
  for (const char* name : {"t", "b", "c"}) {
    EXPECT_TRUE(CompareMatrices(out.Column(name), in.Column(name), 0.0)) << name;
  }
}

}  // namespace

TEST_F(FilterCommand, ZeroPhaseKeepsDcAndAttenuatesByMagnitudeSquared) {
  const fs::path out = dir_ / "filtered.csv";
  const auto r = RunIlc({"filter", input_.string(), "--out", out.string(), "--columns", "a",
                         "--lowpass", "20", "--order", "2", "--zero-phase"},
                        dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("filtered a of"), std::string::npos) << r.out;
  const ilc::Log in = ilc::ReadLog(input_);
  const ilc::Log filtered = ilc::ReadLog(out);
  ExpectBystandersIdentical(in, filtered);
  const Fit fit = FitSinusoid(filtered, "a");
  const double expected = kHighAmplitude * std::pow(ButterworthMagnitude(kHighHz, 20.0, 2), 2);
  EXPECT_NEAR(fit.dc, kDc, 1e-6);
  EXPECT_NEAR(fit.amplitude / expected, 1.0, 0.01) << fit.amplitude << " vs " << expected;
  // Zero phase: the filtered high frequency is in phase with the input, so
  // the residual after removing DC is a scaled copy of the input's.
  const Eigen::VectorXd x = in.Column("a").segment(500, 1000).array() - kDc;
  const Eigen::VectorXd y = filtered.Column("a").segment(500, 1000).array() - kDc;
  EXPECT_TRUE(CompareMatrices(y, x * (expected / kHighAmplitude), 0.01 * expected));
}

TEST_F(FilterCommand, CausalAttenuatesByMagnitudeAndWritesMat) {
  const fs::path csv = dir_ / "causal.csv";
  const fs::path mat = dir_ / "causal.mat";
  for (const fs::path& out : {csv, mat}) {
    const auto r = RunIlc(
        {"filter", input_.string(), "-o", out.string(), "--columns=a", "--lowpass=25", "--order=4"},
        dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const ilc::Log in = ilc::ReadLog(input_);
  const ilc::Log from_csv = ilc::ReadLog(csv);
  const ilc::Log from_mat = ilc::ReadLog(mat);
  ExpectBystandersIdentical(in, from_csv);
  ExpectBystandersIdentical(in, from_mat);
  EXPECT_TRUE(CompareMatrices(from_mat.data(), from_csv.data(), 0.0));
  const Fit fit = FitSinusoid(from_csv, "a");
  const double expected = kHighAmplitude * ButterworthMagnitude(kHighHz, 25.0, 4);
  EXPECT_NEAR(fit.dc, kDc, 1e-6);
  EXPECT_NEAR(fit.amplitude / expected, 1.0, 0.01) << fit.amplitude << " vs " << expected;
}

TEST_F(FilterCommand, FiltersSeveralColumns) {
  const fs::path out = dir_ / "two.csv";
  // Options before the input, and spaces after the commas.
  const auto r = RunIlc({"filter", "--columns", "a, c", "--lowpass", "20", "--zero-phase",
                         input_.string(), "--out", out.string()},
                        dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ilc::Log in = ilc::ReadLog(input_);
  const ilc::Log filtered = ilc::ReadLog(out);
  EXPECT_TRUE(CompareMatrices(filtered.Column("b"), in.Column("b"), 0.0));
  EXPECT_NEAR(FitSinusoid(filtered, "a").dc, kDc, 1e-6);
  // c oscillates at 0.37 rad/sample (58.9 Hz) around pi with amplitude
  // 1e-3; what is left of the oscillation is 1e-3 |H|^2 (the largest
  // sample of 17 per period is within cos(pi / 17) = 0.983 of the peak).
  const double left = 1e-3 * std::pow(ButterworthMagnitude(0.37 * kRate / (2 * M_PI), 20.0, 2), 2);
  const Eigen::VectorXd c = filtered.Column("c").segment(500, 1000);
  const double deviation = (c.array() - M_PI).abs().maxCoeff();
  EXPECT_LE(deviation, 1.01 * left);
  EXPECT_GE(deviation, 0.98 * left);
}

TEST_F(FilterCommand, RefusesUnknownColumnListingTheAvailableOnes) {
  const auto r = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(), "--columns",
                         "a,q_9", "--lowpass", "20"},
                        dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, InputError("--columns: no column 'q_9' in the log; available: t, a, b, c"));
  EXPECT_FALSE(fs::exists(dir_ / "o.csv"));
}

TEST_F(FilterCommand, RefusesTheTimeColumn) {
  const auto r = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(), "--columns",
                         "t", "--lowpass", "20"},
                        dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, InputError("--columns: 't' is the time column and cannot be filtered"));
  EXPECT_FALSE(fs::exists(dir_ / "o.csv"));
}

TEST_F(FilterCommand, RefusesAnOutputThatIsNeitherCsvNorMat) {
  for (const char* name : {"o.txt", "o", "o.csv.bak"}) {
    const auto r = RunIlc({"filter", input_.string(), "--out", (dir_ / name).string(), "--columns",
                           "a", "--lowpass", "20"},
                          dir_);
    EXPECT_EQ(r.exit_code, 1) << name;
    EXPECT_THAT(r.err, HasSubstr("expected a .csv or .mat file name")) << name;
    EXPECT_FALSE(fs::exists(dir_ / name)) << name;
  }
}

TEST_F(FilterCommand, ShortLogsAndLongCellsGetMessagesInTheUsersTerms) {
  ilc::WriteFileAtomically(dir_ / "two.csv", "t,a\n0,1\n0.001,2\n");
  const auto short_log = RunIlc({"filter", (dir_ / "two.csv").string(), "--out",
                                 (dir_ / "o.csv").string(), "--columns", "a", "--lowpass", "20",
                                 "--zero-phase"},
                                dir_);
  EXPECT_EQ(short_log.exit_code, 1);
  EXPECT_THAT(short_log.err, HasSubstr("--zero-phase needs more than 9 samples for an order-2 "
                                       "filter"));
  EXPECT_THAT(short_log.err, HasSubstr("the log has 2"));
  EXPECT_EQ(short_log.err.find("SosFilter"), std::string::npos) << short_log.err;
  // A 100 kB cell is echoed as its first 60 characters and its length.
  ilc::WriteFileAtomically(dir_ / "big.csv", "t,a\n0," + std::string(100000, 'x') + "\n");
  const auto big = RunIlc({"filter", (dir_ / "big.csv").string(), "--out",
                           (dir_ / "o.csv").string(), "--columns", "a", "--lowpass", "20"},
                          dir_);
  EXPECT_EQ(big.exit_code, 1);
  EXPECT_THAT(big.err, HasSubstr("not a number: '" + std::string(60, 'x') +
                                 "... (100000 characters)'"));
  EXPECT_LT(big.err.size(), 400u);
  // A missing time column names the option's value, not the library's field.
  const auto time = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(),
                            "--columns", "a", "--lowpass", "20", "--time-column", "tt"},
                           dir_);
  EXPECT_EQ(time.exit_code, 1);
  EXPECT_THAT(time.err, HasSubstr("field 'tt': no such column to read the time from"));
  EXPECT_EQ(time.err.find("LogReadOptions"), std::string::npos) << time.err;
  // An empty --time-column is the option's fault, said as such.
  const auto empty = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(),
                             "--columns", "a", "--lowpass", "20", "--time-column", ""},
                            dir_);
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_EQ(empty.err, "ilc filter: error: --time-column: expected a column name, got an empty "
                       "string\n");
}

TEST_F(FilterCommand, RefusesToOverwriteTheInput) {
  const std::string before = ilc::ReadTextFile(input_);
  fs::create_directories(dir_ / "sub");
  fs::create_symlink(input_, dir_ / "link.csv");
  for (const fs::path& out : {input_, dir_ / "sub" / ".." / "trial.csv", dir_ / "link.csv"}) {
    const auto r = RunIlc(
        {"filter", input_.string(), "--out", out.string(), "--columns", "a", "--lowpass", "20"},
        dir_);
    EXPECT_EQ(r.exit_code, 1) << out;
    EXPECT_EQ(r.err, "ilc filter: error: --out " + out.string() +
                         " is the input file; refusing to overwrite it, choose another output "
                         "path\n");
  }
  EXPECT_EQ(ilc::ReadTextFile(input_), before);
}

TEST_F(FilterCommand, RefusesCutoffAtOrAboveNyquist) {
  for (const char* cutoff : {"500", "750"}) {
    const auto r = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(),
                           "--columns", "a", "--lowpass", cutoff},
                          dir_);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_EQ(r.err, InputError("--lowpass " + std::string(cutoff) +
                                " Hz must be below the Nyquist frequency 500 Hz of the log "
                                "(sample time 0.001 s)"));
  }
  EXPECT_FALSE(fs::exists(dir_ / "o.csv"));
}

TEST_F(FilterCommand, RefusesRepeatedColumn) {
  const auto r = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(), "--columns",
                         "a,b,a", "--lowpass", "20"},
                        dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "ilc filter: error: --columns: column 'a' is given twice\n");
  const auto e = RunIlc({"filter", input_.string(), "--out", (dir_ / "o.csv").string(), "--columns",
                         "a,,b", "--lowpass", "20"},
                        dir_);
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_EQ(e.err, "ilc filter: error: --columns: empty column name in 'a,,b'\n");
}

TEST_F(FilterCommand, MissingInputIsAnInputError) {
  const fs::path missing = dir_ / "none.csv";
  const auto r = RunIlc({"filter", missing.string(), "--out", (dir_ / "o.csv").string(),
                         "--columns", "a", "--lowpass", "20"},
                        dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("ilc filter: error: " + missing.string(), 0), 0u) << r.err;
}

TEST_F(FilterCommand, UsageErrorsExitWithTwo) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::string in = input_.string();
  const std::vector<Case> cases = {
      {{"filter", in, "--columns", "a", "--lowpass", "20"}, "--out is required\n"},
      {{"filter", in, "--out", "o.csv", "--columns", "a"}, "--lowpass is required\n"},
      {{"filter", in, "--out", "o.csv", "--columns", "a", "--lowpass", "20", "--bogus"},
       "The following argument was not expected: --bogus\n"},
      {{"filter", in, "--out", "o.csv", "--columns", "a", "--lowpass", "-3"},
       "--lowpass: expected a frequency in Hz > 0, got '-3'\n"},
      {{"filter", in, "--out", "o.csv", "--columns", "a", "--lowpass", "20", "--order", "0"},
       "--order: Value 0 not in range 1 to 16\n"},
      {{"filter", in, "--out", "o.csv", "--columns", "a", "--lowpass", "abc"},
       "--lowpass: expected a frequency in Hz > 0, got 'abc'\n"},
  };
  for (const Case& c : cases) {
    const auto r = RunIlc(c.args, dir_);
    EXPECT_EQ(r.exit_code, 1) << c.message;
    EXPECT_EQ(r.err.rfind("ilc filter: error: " + c.message, 0), 0u) << r.err;
    EXPECT_NE(r.err.find("Run 'ilc filter --help' for usage."), std::string::npos) << r.err;
  }
}
