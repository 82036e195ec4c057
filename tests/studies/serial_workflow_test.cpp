// The offline learning workflow: design files, one update against the law
// applied directly, simulated iterations through the same code path, and
// refusals of mismatched logs, states and outputs.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <unistd.h>

#include "eigen_compare.h"
#include "ilc/io/atomic_file.h"
#include "ilc/io/config.h"
#include "ilc/core/errors.h"
#include "ilc/io/learning_state.h"
#include "ilc/io/log.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/studies/learning_workflow.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;
using ilc::testing::CompareMatrices;

constexpr double kTs = 1e-3;
constexpr int kSamples = 2000;

// P(s) = w^2 / (s^2 + 2 0.7 w s + w^2), w = 2 pi 5 rad/s, written out.
const char* kDesign = R"(name: siso
sample_time_s: 0.001
samples: 2000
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

StateSpace Plant() {
  const double w = 2 * std::numbers::pi * 5.0;
  return Discretize(ToStateSpace(TransferFunction{Eigen::VectorXd::Constant(1, w * w),
                                                  Eigen::Vector3d(1.0, 1.4 * w, w * w), 0.0}),
                    kTs);
}

Eigen::VectorXd Reference() {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(kSamples);
  for (int k = 300; k < 1500; ++k) {
    r(k) = 0.2 * std::pow(std::sin(std::numbers::pi * (k - 300) / 1200.0), 2);
  }
  return r;
}

// The trial log of a run with correction c: e_x = y - r (the design flips it).
Log TrialLog(const Eigen::VectorXd& c, const std::string& source = "trial.csv") {
  const Eigen::VectorXd r = Reference();
  Log log = Log::WithUniformTime(kSamples, kTs);
  log.AddColumn("e_x", "rad", Simulate(Plant(), r + c).col(0) - r);
  log.set_source(source);
  return log;
}

template <class F>
std::string InputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

TEST(SerialWorkflow, OneUpdateIsTheLawAppliedToTheSignedError) {
  const LearningDesign design = ParseLearningDesign(ConfigNode::Parse(kDesign, "siso.yaml"));
  ASSERT_EQ(design.channels.size(), 1u);
  EXPECT_EQ(design.samples, kSamples);
  const LearningState initial = LearningState::Initial(design.Key());
  const Log log = TrialLog(Eigen::VectorXd::Zero(kSamples));
  UpdateSummary summary;
  const LearningState next = UpdateLearningState(design, initial, log, &summary);
  EXPECT_EQ(next.iteration, 1);
  ASSERT_EQ(next.history.size(), 1u);
  EXPECT_EQ(next.history[0].iteration, 0);
  EXPECT_EQ(next.history[0].log, "trial.csv");

  // The same law built directly: ZPETC of the ZOH model, zero-phase 5th
  // order Butterworth at 10 Hz, Q applied before L.
  QFilterOptions q;
  q.cutoff_hz = 10.0;
  const SerialIlcChannel direct("x", PlantInverse::FromStateSpace(Plant()), QFilter(q, kTs));
  const Eigen::VectorXd e = -log.Column("e_x");
  EXPECT_TRUE(CompareMatrices(next.corrections.col(0),
                              direct.Update(Eigen::VectorXd::Zero(kSamples), e), 1e-12,
                              testing::Tolerance::kRelative));
  EXPECT_NEAR(summary.error_rms(0), std::sqrt(e.squaredNorm() / kSamples), 1e-15);
  EXPECT_NEAR(summary.error_peak_to_peak(0), e.maxCoeff() - e.minCoeff(), 1e-15);
  EXPECT_NE(summary.BriefReport().find("trial 0 x: error rms"), std::string::npos);
}

TEST(SerialWorkflow, SimulatedIterationsConverge) {
  const LearningDesign design = ParseLearningDesign(ConfigNode::Parse(kDesign, "siso.yaml"));
  LearningState state = LearningState::Initial(design.Key());
  std::vector<double> rms;
  for (int j = 0; j < 6; ++j) {
    UpdateSummary summary;
    state = UpdateLearningState(design, state, TrialLog(state.corrections.col(0)), &summary);
    rms.push_back(summary.error_rms(0));
  }
  // Exact inverse and a 10 Hz Q: the first trial removes most of the error.
  EXPECT_LT(rms[1], 0.01 * rms[0]);
  for (std::size_t j = 2; j < rms.size(); ++j) EXPECT_LE(rms[j], rms[j - 1] * 1.05);
  EXPECT_EQ(state.iteration, 6);
  EXPECT_EQ(state.history.size(), 6u);
}

TEST(SerialWorkflow, FingerprintIgnoresFormattingButNotValues) {
  const std::string reformatted = std::string("# a comment\n") + kDesign;
  std::string changed = kDesign;
  changed.replace(changed.find("cutoff_hz: 10"), 13, "cutoff_hz: 11");
  const auto key = [](const std::string& text) {
    return ParseLearningDesign(ConfigNode::Parse(text, "d.yaml")).fingerprint;
  };
  EXPECT_EQ(key(kDesign), key(reformatted));
  EXPECT_NE(key(kDesign), key(changed));
  EXPECT_EQ(key(kDesign).size(), 16u);
}

TEST(SerialWorkflow, RefusesMismatchedLogsAndStates) {
  const LearningDesign design = ParseLearningDesign(ConfigNode::Parse(kDesign, "siso.yaml"));
  const LearningState initial = LearningState::Initial(design.Key());

  Log short_log = Log::WithUniformTime(kSamples - 1, kTs);
  short_log.AddColumn("e_x", "rad", Eigen::VectorXd::Zero(kSamples - 1));
  short_log.set_source("short.csv");
  EXPECT_THAT(InputErrorOf([&] { UpdateLearningState(design, initial, short_log); }),
              ::testing::HasSubstr("short.csv"));
  EXPECT_THAT(InputErrorOf([&] { UpdateLearningState(design, initial, short_log); }),
              ::testing::HasSubstr("1999 samples, expected 2000"));

  Log slow = Log::WithUniformTime(kSamples, 2 * kTs);
  slow.AddColumn("e_x", "rad", Eigen::VectorXd::Zero(kSamples));
  slow.set_source("slow.csv");
  EXPECT_THAT(InputErrorOf([&] { UpdateLearningState(design, initial, slow); }),
              ::testing::HasSubstr("sample time 0.002 s, expected 0.001 s"));

  Log renamed = Log::WithUniformTime(kSamples, kTs);
  renamed.AddColumn("e_y", "rad", Eigen::VectorXd::Zero(kSamples));
  renamed.set_source("renamed.csv");
  EXPECT_THAT(InputErrorOf([&] { UpdateLearningState(design, initial, renamed); }),
              ::testing::HasSubstr("missing column 'e_x'"));

  LearningDesignKey other = design.Key();
  other.fingerprint = "0000000000000000";
  const LearningState foreign = LearningState::Initial(other);
  EXPECT_THAT(InputErrorOf([&] {
              UpdateLearningState(design, foreign, TrialLog(Eigen::VectorXd::Zero(kSamples)));
            }),
              ::testing::HasSubstr("belongs to another design: fingerprint 0000000000000000"));
}

TEST(SerialWorkflow, BadDesignFilesNameTheField) {
  std::string nyquist = kDesign;
  nyquist.replace(nyquist.find("cutoff_hz: 10"), 13, "cutoff_hz: 700");
  EXPECT_THAT(InputErrorOf([&] { ParseLearningDesign(ConfigNode::Parse(nyquist, "d.yaml")); }),
              ::testing::HasSubstr("d.yaml:15: field 'channels[0].q_filter.cutoff_hz': cutoff_hz = 700 must be "
                      "below the Nyquist frequency 500 Hz"));
  std::string huge = kDesign;
  huge.replace(huge.find("samples: 2000"), 13, "samples: 1000000000");
  EXPECT_THAT(InputErrorOf([&] { ParseLearningDesign(ConfigNode::Parse(huge, "d.yaml")); }),
              ::testing::HasSubstr("field 'samples': samples = 1000000000 would need about 32 GB "
                                   "per channel (corrections, errors, state); at most 100000000"));
  std::string sign = kDesign;
  sign.replace(sign.find("error_sign: -1"), 14, "error_sign: 2");
  EXPECT_THAT(InputErrorOf([&] { ParseLearningDesign(ConfigNode::Parse(sign, "d.yaml")); }),
              ::testing::HasSubstr("d.yaml:7: field 'channels[0].error_sign': must be 1 or -1"));
  std::string nmp = kDesign;
  nmp.replace(nmp.find("domain: continuous"), 18, "domain: discrete\n      inversion: exact");
  nmp.replace(nmp.find("numerator: [986.9604401089358]"), 30, "numerator: [1, -1.5]");
  EXPECT_THAT(InputErrorOf([&] { ParseLearningDesign(ConfigNode::Parse(nmp, "d.yaml")); }),
              ::testing::HasSubstr("field 'channels[0].learning_filter': exact inverse: zero"));
  EXPECT_THAT(InputErrorOf([&] { ParseLearningDesign(ConfigNode::Parse(nmp, "d.yaml")); }),
              ::testing::Not(::testing::HasSubstr("PlantInverse")));
  std::string typo = kDesign;
  typo.replace(typo.find("unit: rad"), 9, "units: rad");
  EXPECT_THAT(InputErrorOf([&] { ParseLearningDesign(ConfigNode::Parse(typo, "d.yaml")); }),
              ::testing::HasSubstr("unknown key 'channels[0].units'"));
}

class SerialWorkflowFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ilc_serial_workflow_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "design.yaml") << kDesign;
    WriteLog(dir_ / "trial_0.csv", TrialLog(Eigen::VectorXd::Zero(kSamples)));
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SerialWorkflowFiles, FirstTrialWithoutStateAndChaining) {
  const UpdateSummary first =
      RunUpdate({dir_ / "design.yaml", dir_ / "trial_0.csv", dir_ / "none.json", dir_ / "next1"});
  EXPECT_EQ(first.trial, 0);
  const LearningState s1 = ReadLearningState(dir_ / "next1" / "state.json");
  EXPECT_EQ(s1.iteration, 1);
  const Log corrections = ReadLog(dir_ / "next1" / "corrections.csv");
  EXPECT_EQ(corrections.names(), (std::vector<std::string>{"t", "r_x"}));
  EXPECT_EQ(corrections.Unit("r_x"), "rad");
  EXPECT_TRUE(CompareMatrices(corrections.Column("r_x"), s1.corrections.col(0), 0.0));

  WriteLog(dir_ / "trial_1.mat", TrialLog(s1.corrections.col(0)));
  const UpdateSummary second = RunUpdate(
      {dir_ / "design.yaml", dir_ / "trial_1.mat", dir_ / "next1" / "state.json", dir_ / "next2"});
  EXPECT_EQ(second.trial, 1);
  EXPECT_LT(second.error_rms(0), 0.01 * first.error_rms(0));
  EXPECT_EQ(ReadLearningState(dir_ / "next2" / "state.json").iteration, 2);
}

TEST_F(SerialWorkflowFiles, NeverOverwritesItsInputs) {
  RunUpdate({dir_ / "design.yaml", dir_ / "trial_0.csv", "", dir_ / "next1"});
  const std::string before = ReadTextFile(dir_ / "next1" / "state.json");
  try {
    RunUpdate({dir_ / "design.yaml", dir_ / "trial_0.csv", dir_ / "next1" / "state.json",
               dir_ / "next1"});
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("holds the input"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(ReadTextFile(dir_ / "next1" / "state.json"), before);
  EXPECT_THROW(RunUpdate({dir_ / "design.yaml", dir_ / "trial_0.csv", "", dir_ / "trial_0.csv"}),
               std::invalid_argument);
}

}  // namespace
}  // namespace ilc::studies
