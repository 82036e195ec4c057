// `ilc update` end to end on a SISO design: a synthetic trial log from a
// simulated plant, the first trial without a state, the second with it,
// and each refusal (length, sampling, columns, foreign state, overwriting
// an input, missing options).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "eigen_compare.h"
#include "ilc/io/atomic_file.h"
#include "ilc/io/learning_state.h"
#include "ilc/io/log.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;

namespace {

constexpr double kTs = 1e-3;
constexpr int kSamples = 1500;

// The plant P(s) = w^2 / (s^2 + 1.4 w s + w^2), w = 2 pi 5, is also the
// design's model: L is its exact (ZPETC) inverse.
const char* kDesign = R"(name: siso
sample_time_s: 0.001
samples: 1500
channels:
  - name: x
    error_column: e_x
    error_sign: -1
    corrects: r_x
    unit: rad
    learning_filter:
      type: inverse
      domain: continuous
      numerator: [986.9604401089358]
      denominator: [1, 43.982297150257104, 986.9604401089358]
    q_filter: {type: butterworth, order: 5, cutoff_hz: 10}
)";

ilc::StateSpace Plant() {
  const double w = 2 * std::numbers::pi * 5.0;
  return ilc::Discretize(
      ilc::ToStateSpace(ilc::TransferFunction{Eigen::VectorXd::Constant(1, w * w),
                                              Eigen::Vector3d(1.0, 1.4 * w, w * w), 0.0}),
      kTs);
}

// Log of a trial run with correction c: e_x = y - r.
ilc::Log TrialLog(const Eigen::VectorXd& c, int samples = kSamples, double ts = kTs) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(samples);
  for (int k = 200; k < 1200 && k < samples; ++k) {
    r(k) = 0.2 * std::pow(std::sin(std::numbers::pi * (k - 200) / 1000.0), 2);
  }
  ilc::Log log = ilc::Log::WithUniformTime(samples, ts);
  log.AddColumn("e_x", "rad", ilc::Simulate(Plant(), r + c).col(0) - r);
  return log;
}

double Rms(const Eigen::VectorXd& x) { return std::sqrt(x.squaredNorm() / x.size()); }

class UpdateCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshTempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    design_ = (dir_ / "design.yaml").string();
    std::ofstream(design_) << kDesign;
    trial0_ = (dir_ / "trial_0.csv").string();
    ilc::WriteLog(trial0_, TrialLog(Eigen::VectorXd::Zero(kSamples)));
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  std::string design_, trial0_;
};

TEST_F(UpdateCommand, TwoTrialsThroughTheCommand) {
  const auto first = RunIlc({"update", "--design", design_, "--log", trial0_, "--out",
                             Path("next1")}, dir_);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_THAT(first.out, HasSubstr("trial 0 x: error rms"));
  const ilc::Log corrections = ilc::ReadLog(Path("next1/corrections.csv"));
  ASSERT_EQ(corrections.names(), (std::vector<std::string>{"t", "r_x"}));
  EXPECT_EQ(corrections.NumSamples(), kSamples);
  const ilc::LearningState s1 = ilc::ReadLearningState(Path("next1/state.json"));
  EXPECT_EQ(s1.iteration, 1);
  EXPECT_TRUE(ilc::testing::CompareMatrices(corrections.Column("r_x"), s1.corrections.col(0), 0.0));

  // Trial 1 with the corrections, as a MATLAB log this time.
  const ilc::Log trial1 = TrialLog(corrections.Column("r_x"));
  ilc::WriteLog(Path("trial_1.mat"), trial1);
  const auto second = RunIlc({"update", "--design", design_, "--log", Path("trial_1.mat"),
                              "--state", Path("next1/state.json"), "--out", Path("next2")},
                             dir_);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_EQ(ilc::ReadLearningState(Path("next2/state.json")).iteration, 2);
  // L is the plant's inverse and the error lies in Q's pass band: one trial
  // removes almost all of it.
  const double e0 = Rms(TrialLog(Eigen::VectorXd::Zero(kSamples)).Column("e_x"));
  const double e1 = Rms(trial1.Column("e_x"));
  EXPECT_GT(e0, 1e-3);
  EXPECT_LT(e1, 0.01 * e0);
}

TEST_F(UpdateCommand, RefusesMismatchedLogs) {
  ilc::WriteLog(Path("short.csv"), TrialLog(Eigen::VectorXd::Zero(kSamples - 10), kSamples - 10));
  auto r = RunIlc({"update", "--design", design_, "--log", Path("short.csv"), "--out",
                   Path("next")}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("short.csv"));
  EXPECT_THAT(r.err, HasSubstr("1490 samples, expected 1500"));
  EXPECT_FALSE(fs::exists(Path("next/state.json")));

  ilc::WriteLog(Path("slow.csv"), TrialLog(Eigen::VectorXd::Zero(kSamples), kSamples, 2e-3));
  r = RunIlc({"update", "--design", design_, "--log", Path("slow.csv"), "--out", Path("next")},
             dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("sample time 0.002 s, expected 0.001 s"));

  ilc::Log renamed = ilc::Log::WithUniformTime(kSamples, kTs);
  renamed.AddColumn("e_y", "rad", Eigen::VectorXd::Zero(kSamples));
  ilc::WriteLog(Path("renamed.csv"), renamed);
  r = RunIlc({"update", "--design", design_, "--log", Path("renamed.csv"), "--out",
              Path("next")}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("missing column 'e_x'"));
}

TEST_F(UpdateCommand, RefusesForeignStateAndOverwritingInputs) {
  ASSERT_EQ(RunIlc({"update", "--design", design_, "--log", trial0_, "--out", Path("next1")},
                   dir_).exit_code, 0);
  // Another design (a different cutoff) refuses this state.
  std::string other = kDesign;
  other.replace(other.find("cutoff_hz: 10"), 13, "cutoff_hz: 12");
  std::ofstream(Path("other.yaml")) << other;
  auto r = RunIlc({"update", "--design", Path("other.yaml"), "--log", trial0_, "--state",
                   Path("next1/state.json"), "--out", Path("next2")}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("state.json: field 'design': belongs to another design"));
  EXPECT_THAT(r.err, HasSubstr("(the design file changed)"));

  const std::string before = ilc::ReadTextFile(Path("next1/state.json"));
  r = RunIlc({"update", "--design", design_, "--log", trial0_, "--state",
              Path("next1/state.json"), "--out", Path("next1")}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("holds the input"));
  EXPECT_EQ(ilc::ReadTextFile(Path("next1/state.json")), before);

  r = RunIlc({"update", "--design", design_, "--log", trial0_}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("--out is required"));
}

// Valid but most likely not meant: said on stderr with the design's line
// and key, and recorded in the state's history; a design without such a
// setting writes no warnings at all.
TEST_F(UpdateCommand, SuspiciousDesignsAreWarnedAbout) {
  const auto plain = RunIlc({"update", "--design", design_, "--log", trial0_, "--out",
                             Path("plain")}, dir_);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_THAT(plain.err, ::testing::Not(HasSubstr("warning")));
  EXPECT_THAT(ilc::ReadTextFile(Path("plain/state.json")), ::testing::Not(HasSubstr("warnings")));

  std::string gain = kDesign;
  gain.insert(gain.find("    learning_filter:"), "    learning_gain: 2.5\n");  // line 10
  std::ofstream(Path("gain.yaml")) << gain;
  const auto run = RunIlc({"update", "--design", Path("gain.yaml"), "--log", trial0_, "--out",
                           Path("gain")}, dir_);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string expected = Path("gain.yaml") + ":10: channel 'x': learning_gain = 2.5 >= 2: "
                               "|1 - g| >= 1, so the error does not shrink even with an exact model";
  EXPECT_THAT(run.err, HasSubstr("ilc update: warning: " + expected));
  const ilc::LearningState state = ilc::ReadLearningState(Path("gain/state.json"));
  ASSERT_EQ(state.history.size(), 1u);
  ASSERT_EQ(state.history[0].warnings.size(), 1u);
  EXPECT_THAT(state.history[0].warnings[0], HasSubstr(expected));
  // From r_0 = 0 the update is linear in g: r_1 is 2.5 times that of g = 1.
  const Eigen::VectorXd r1 = ilc::ReadLearningState(Path("plain/state.json")).corrections.col(0);
  EXPECT_TRUE(ilc::testing::CompareMatrices(state.corrections.col(0), 2.5 * r1,
                                            1e-12 * r1.cwiseAbs().maxCoeff()));

  // ZPETC of P(z) = (z - 1.5) / (z^2 - 0.9 z + 0.2) without a Q filter:
  // L P = |e^jw - 1.5|^2 / |1 - 1.5|^2, 25 at Nyquist (500 Hz), so
  // |1 - L P| = 24 there even on the exact model.
  std::string nmp = kDesign;
  nmp.replace(nmp.find("domain: continuous"), 18, "domain: discrete");
  nmp.replace(nmp.find("numerator: [986.9604401089358]"), 30, "numerator: [1, -1.5]");
  nmp.replace(nmp.find("denominator: [1, 43.982297150257104, 986.9604401089358]"), 55,
              "denominator: [1, -0.9, 0.2]");
  nmp.replace(nmp.find("q_filter: {type: butterworth, order: 5, cutoff_hz: 10}"), 54,
              "q_filter: {type: none}");
  std::ofstream(Path("nmp.yaml")) << nmp;
  const auto zpetc = RunIlc({"update", "--design", Path("nmp.yaml"), "--log", trial0_, "--out",
                             Path("nmp")}, dir_);
  ASSERT_EQ(zpetc.exit_code, 0) << zpetc.err;
  EXPECT_THAT(zpetc.err, HasSubstr("ilc update: warning: " + Path("nmp.yaml") +
                                   ":5: channel 'x': |Q (1 - g L P)| = 24 > 1 at 500 Hz on the "
                                   "learning filter's own model P"));
}

// Found by tests/hostile/run_hostile.py: a continuous learning-filter model
// with a numerator of 1e300 crashed (SIGSEGV in an SVD of NaN); now it is
// refused at its key.
TEST_F(UpdateCommand, HugeModelCoefficientsAreRefusedNotACrash) {
  std::string huge = kDesign;
  huge.replace(huge.find("numerator: [986.9604401089358]"), 30, "numerator: [1e300]");
  std::ofstream(Path("huge.yaml")) << huge;
  const auto r = RunIlc({"update", "--design", Path("huge.yaml"), "--log", trial0_, "--out",
                         Path("next")}, dir_);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("huge.yaml:11: field 'channels[0].learning_filter': "));
  EXPECT_THAT(r.err, HasSubstr("too large"));
  EXPECT_FALSE(fs::exists(Path("next")));
}

}  // namespace
