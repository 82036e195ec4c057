// `ilc reproduce-paper` end to end: two learning iterations at the paper's
// height write the summary (checked against the trial logs it also
// writes), the design that `ilc update` accepts, the figures; several
// heights give one directory each and a table; bad input is refused.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "ilc/io/atomic_file.h"
#include "ilc/io/learning_state.h"
#include "ilc/io/log.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

nlohmann::json ReadJson(const fs::path& path) {
  return nlohmann::json::parse(ilc::ReadTextFile(path));
}

TEST(ReproducePaper, TwoIterationsAtTheTop) {
  const fs::path dir = FreshTempDir("reproduce_paper_two");
  const auto result =
      RunIlc({"reproduce-paper", "--iterations", "2", "--out", (dir / "out").string()}, dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  // The printed table beside the paper's numbers, progress on stderr.
  EXPECT_THAT(result.out, HasSubstr("paper RMS mm"));
  EXPECT_THAT(result.out, HasSubstr("85.6 %"));
  EXPECT_THAT(result.err, HasSubstr("3/3 trials"));

  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  ASSERT_EQ(s["iterations"].size(), 3u);
  for (int j = 0; j < 3; ++j) {
    const nlohmann::json& it = s["iterations"][static_cast<std::size_t>(j)];
    EXPECT_EQ(it["iteration"].get<int>(), j);
    for (const char* key : {"tip_x_rms_mm", "tip_x_min_mm", "tip_x_max_mm", "base_x_rms_mm"}) {
      EXPECT_TRUE(it.contains(key)) << key;
    }
  }
  const auto rms = [&](int j) {
    return s["iterations"][static_cast<std::size_t>(j)]["tip_x_rms_mm"].get<double>();
  };
  // At 6.1 m (docs/robot.md, Calibration): RMS about 2 mm; learning halves it at once.
  EXPECT_GT(rms(0), 1.5);
  EXPECT_LT(rms(0), 2.5);
  EXPECT_LT(rms(1), 0.5 * rms(0));
  EXPECT_LT(rms(2), rms(1));

  // The summary against the logs of trials 0 and 2.
  const ilc::Log first = ilc::ReadLog(dir / "out" / "log_first.csv");
  const ilc::Log last = ilc::ReadLog(dir / "out" / "log_last.csv");
  const Eigen::VectorXd e0 = first.Column("tip_x_error") * 1e3;
  const Eigen::VectorXd e2 = last.Column("tip_x_error") * 1e3;
  EXPECT_NEAR(rms(0), std::sqrt(e0.squaredNorm() / static_cast<double>(e0.size())), 1e-9);
  EXPECT_NEAR(s["iterations"][2]["tip_x_min_mm"].get<double>(), e2.minCoeff(), 1e-9);
  EXPECT_NEAR(s["iterations"][2]["tip_x_max_mm"].get<double>(), e2.maxCoeff(), 1e-9);
  const double reduction =
      100.0 * (1.0 - (e2.maxCoeff() - e2.minCoeff()) / (e0.maxCoeff() - e0.minCoeff()));
  EXPECT_NEAR(s["peak_to_peak_reduction_percent"].get<double>(), reduction, 1e-6);
  EXPECT_GT(reduction, 30.0);
  // Trial 2 ran with the corrections of eq. (13) added to the motor
  // references of Joints 1 and 2 only.
  const Eigen::VectorXd dq2 = last.Column("q_mr2") - first.Column("q_mr2");
  const Eigen::VectorXd dq6 = last.Column("q_mr6") - first.Column("q_mr6");
  EXPECT_GT(dq2.cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ(dq6.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(s["paper"]["peak_to_peak_reduction_percent"].get<double>(), 85.6);
  EXPECT_TRUE(s["targets"].contains("tip_x_rms_mm_after_iteration_1"));

  // The learning state after the last update and the design it names.
  const ilc::LearningState state = ilc::ReadLearningState(dir / "out" / "state.json");
  EXPECT_EQ(state.iteration, 3);
  EXPECT_EQ(state.design.fingerprint, s["design"]["fingerprint"].get<std::string>());
  // The written design drives `ilc update` on trial 0's log.
  const auto update =
      RunIlc({"update", "--design", (dir / "out" / "design.yaml").string(), "--log",
              (dir / "out" / "log_first.csv").string(), "--out", (dir / "next").string()},
             dir);
  ASSERT_EQ(update.exit_code, 0) << update.err;
  const ilc::LearningState next = ilc::ReadLearningState(dir / "next" / "state.json");
  EXPECT_EQ(next.design.fingerprint, state.design.fingerprint);
  // Its record of trial 0 (from the CSV log) equals the in-process one.
  EXPECT_NEAR(next.history[0].error_rms.at("joint2"), state.history[0].error_rms.at("joint2"),
              1e-15);
  for (const char* figure : {"figure8.png", "figure9.png", "figure10.png"}) {
    const std::string status = s["plots"][figure].get<std::string>();
    EXPECT_TRUE(status == "written" || status == "gnuplot missing") << figure << ": " << status;
  }
  fs::remove_all(dir);
}

TEST(ReproducePaper, SeveralHeightsGiveATable) {
  const fs::path dir = FreshTempDir("reproduce_paper_heights");
  const auto result = RunIlc({"reproduce-paper", "--iterations", "1", "--heights", "1.6,6.1",
                              "--quiet", "--out", (dir / "out").string()},
                             dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  ASSERT_EQ(s["heights"].size(), 2u);
  const double low = s["heights"][0]["tip_x_rms_mm_first"].get<double>();
  const double high = s["heights"][1]["tip_x_rms_mm_first"].get<double>();
  // The vibration grows with height (docs/robot.md, Calibration).
  EXPECT_LT(low, high);
  for (const char* sub : {"height_1.6m", "height_6.1m"}) {
    const nlohmann::json h = ReadJson(dir / "out" / sub / "summary.json");
    EXPECT_EQ(h["iterations"].size(), 2u) << sub;
  }
  EXPECT_DOUBLE_EQ(
      ReadJson(dir / "out" / "height_6.1m" / "summary.json")["iterations"][0]["tip_x_rms_mm"]
          .get<double>(),
      high);
  fs::remove_all(dir);
}

TEST(ReproducePaper, RefusesBadInput) {
  const fs::path dir = FreshTempDir("reproduce_paper_bad");
  const auto high =
      RunIlc({"reproduce-paper", "--heights", "7.5", "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(high.exit_code, 1);
  EXPECT_THAT(high.err, HasSubstr("--heights: 7.5 m is outside [1.6, 6.1] m"));
  const auto missing = RunIlc({"reproduce-paper", "--params", (dir / "none.yaml").string(), "--out",
                               (dir / "out").string()},
                              dir);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("none.yaml"));
  // A misspelt key in a parameter file is named with its line.
  ilc::WriteFileAtomically(dir / "bad.yaml", "geometry: {}\nbogus: 1\n");
  const auto bad = RunIlc(
      {"reproduce-paper", "--params", (dir / "bad.yaml").string(), "--out", (dir / "out").string()},
      dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("bad.yaml:2"));
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

TEST(ReproducePaper, TapersThatDoNotFitTheTrialAreRefusedInTheOptionsTerms) {
  const fs::path dir = FreshTempDir("reproduce_paper_tapers");
  // The task's trial: 0.5 s still, a 1.6 s move, 1 s dwell, a 1.6 s move,
  // 0.5 s still (robot/simulator.h, TaskOptions) at 1 kHz, both ends
  // included: 5201 samples, 5.201 s.
  const double trial_s = 0.5 + 1.6 + 1.0 + 1.6 + 0.5 + 1e-3;
  std::ostringstream limit;
  limit << "expected --taper-start + --taper-end <= " << trial_s << " s";
  const auto long_tapers = RunIlc({"reproduce-paper", "--taper-start", "9", "--taper-end", "9",
                                   "--out", (dir / "out").string(), "--quiet"},
                                  dir);
  EXPECT_EQ(long_tapers.exit_code, 1);
  EXPECT_THAT(long_tapers.err,
              HasSubstr("--taper-start 9 s and --taper-end 9 s together (18 s) do not fit in the "
                        "trial of 5.201 s at the hand height 6.1 m"));
  EXPECT_THAT(long_tapers.err, HasSubstr(limit.str()));
  EXPECT_THAT(long_tapers.err, Not(HasSubstr("SerialIlcChannel")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  // Each alone shorter than the trial, together 1 ms longer: refused too.
  const auto sum = RunIlc({"reproduce-paper", "--taper-start", "2.6", "--taper-end", "2.602",
                           "--out", (dir / "out").string(), "--quiet"},
                          dir);
  EXPECT_EQ(sum.exit_code, 1);
  EXPECT_THAT(sum.err, HasSubstr(limit.str()));
  // Exactly the trial: accepted.
  const auto fits = RunIlc({"reproduce-paper", "--iterations", "0", "--taper-start", "2.6",
                            "--taper-end", "2.601", "--out", (dir / "out").string(), "--quiet"},
                           dir);
  EXPECT_EQ(fits.exit_code, 0) << fits.err;
  fs::remove_all(dir);
}

TEST(ReproducePaper, AnUnstableDesignIsSaidInTheRobotFilesKeys) {
  const fs::path dir = FreshTempDir("reproduce_paper_unstable");
  // J_m = 1e-9 kg m^2 on Joint 1 (inside the file's range): the cascade
  // gains the study derives from the nominal joint model give a discrete
  // closed loop with a pole outside the unit circle (radius 4.6).
  std::string text = ilc::ReadTextFile(fs::path(ILC_SOURCE_DIR) / "data/robots/lcd_robot.yaml");
  const std::size_t at = text.find("jm_kgm2: 4.0e-3", text.find("joint1:"));
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("jm_kgm2: 4.0e-3").size(), "jm_kgm2: 1e-9");
  ilc::WriteFileAtomically(dir / "robot.yaml", text);
  const auto r = RunIlc({"reproduce-paper", "--params", (dir / "robot.yaml").string(),
                         "--iterations", "0", "--out", (dir / "out").string(), "--quiet"},
                        dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("the Joint 1 feedback loop designed from the robot parameters is "
                               "unstable"));
  EXPECT_THAT(r.err, HasSubstr("check drives.joint1 ('jm_kgm2'"));
  EXPECT_THAT(r.err, Not(HasSubstr("BuildJointLearningModel")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
