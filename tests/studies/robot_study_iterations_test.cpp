// Learning iterations on the simulated robot (studies/robot_study.h) with
// the default tracker noise: the error falls trial by trial towards the
// floor (1 - Q) e_0 that the law cannot learn, the study's update equals
// the `ilc update` file path (RunUpdate) on the same trial log, and the
// summary's numbers agree with the trials they summarise.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "ilc/io/config.h"
#include "ilc/io/log.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/studies/learning_workflow.h"
#include "ilc/studies/robot_study.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

robot::RobotParameters Plant() {
  return robot::ReadRobotParameters(
      ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

// Three updates at the lowest height (1.6 m: RMS about 0.9 mm), noise on.
const RobotStudyResult& LowStudy() {
  static const RobotStudyResult result = [] {
    RobotStudyOptions options;
    options.task.height_m = 1.6;
    options.iterations = 3;
    return RunRobotStudy(Plant(), options);
  }();
  return result;
}

TEST(RobotStudyIterations, ErrorFallsTowardsTheFloorAtLowHeight) {
  const RobotStudyResult& r = LowStudy();
  ASSERT_EQ(r.iterations.size(), 4u);
  const auto rms = [&](int j) {
    return r.iterations[static_cast<std::size_t>(j)].summary.tip_x_rms_mm;
  };
  // The uncompensated task (docs/robot.md, Calibration: about 0.94 mm at 1.6 m).
  EXPECT_GT(rms(0), 0.7);
  EXPECT_LT(rms(0), 1.2);
  for (int j = 1; j <= 3; ++j) EXPECT_LT(rms(j), rms(j - 1)) << "iteration " << j;
  EXPECT_LT(rms(1), 0.6 * rms(0));
  EXPECT_LT(rms(3), 0.4 * rms(0));
  // The floor: what Q removes from the error is not learned.
  const double floor = r.analysis.tip_x_floor_rms_mm;
  EXPECT_GT(floor, 0.0);
  EXPECT_LT(floor, 0.5 * rms(0));
  EXPECT_GT(rms(3), 0.8 * floor);
  // Both channels' nominal loops converge in the frequency-domain sense.
  EXPECT_LT(r.analysis.joint1.max_factor, 1.0);
  EXPECT_LT(r.analysis.joint2.max_factor, 1.0);
  // Corrections of a few mrad of motor angle, zero in trial 0.
  EXPECT_EQ(r.iterations[0].correction2_max_abs, 0.0);
  EXPECT_GT(r.iterations[1].correction2_max_abs, 1e-3);
  EXPECT_LT(r.iterations[3].correction2_max_abs, 1.0);
}

TEST(RobotStudyIterations, SummaryAgreesWithTheTrials) {
  const RobotStudyResult& r = LowStudy();
  const Eigen::VectorXd e0 = r.first.tip_x_error * 1e3, en = r.last.tip_x_error * 1e3;
  const double rms0 = std::sqrt(e0.squaredNorm() / static_cast<double>(e0.size()));
  EXPECT_NEAR(r.iterations.front().summary.tip_x_rms_mm, rms0, 1e-12 * rms0);
  EXPECT_DOUBLE_EQ(r.iterations.back().summary.tip_x_min_mm, en.minCoeff());
  EXPECT_DOUBLE_EQ(r.iterations.back().summary.tip_x_max_mm, en.maxCoeff());
  const double p2p0 = e0.maxCoeff() - e0.minCoeff(), p2pn = en.maxCoeff() - en.minCoeff();
  EXPECT_NEAR(r.peak_to_peak_reduction_percent, 100.0 * (1.0 - p2pn / p2p0), 1e-9);
  const nlohmann::json j = RobotStudySummaryJson(r, RobotStudyOptions{});
  ASSERT_EQ(j["iterations"].size(), 4u);
  EXPECT_EQ(j["iterations"][2]["iteration"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(j["iterations"][3]["tip_x_rms_mm"].get<double>(),
                   r.iterations[3].summary.tip_x_rms_mm);
  EXPECT_EQ(j["design"]["fingerprint"].get<std::string>(), r.design.fingerprint);
  EXPECT_EQ(j["targets"]["tip_x_rms_mm_last"]["met"].get<bool>(),
            r.iterations.back().summary.tip_x_rms_mm <= 0.2);
  // The learning state went through all updates (one per trial).
  EXPECT_EQ(r.state.iteration, 4);
  EXPECT_EQ(r.state.history.size(), 4u);
  // The state's record of trial 0 is the RMS of e = -delta' (eq. 17), m.
  const double d_rms = std::sqrt(r.first.delta_prime.squaredNorm() /
                                 static_cast<double>(r.first.delta_prime.size()));
  EXPECT_NEAR(r.state.history[0].error_rms.at("joint1"), d_rms, 1e-12 * d_rms);
}

TEST(RobotStudyIterations, StudyUpdateEqualsTheIlcUpdateFiles) {
  RobotStudyOptions options;
  options.task.height_m = 1.6;
  options.iterations = 0;
  const RobotStudyResult r = RunRobotStudy(Plant(), options);
  const fs::path dir =
      fs::temp_directory_path() / ("ilc_robot_study_update_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  WriteYaml(dir / "design.yaml", r.design_json);
  WriteLog(dir / "trial_0.csv", robot::SimulationLog(r.first));
  RunUpdate({dir / "design.yaml", dir / "trial_0.csv", "", dir / "next"});
  const Log corrections = ReadLog(dir / "next" / "corrections.csv");
  const LearningState state = ReadLearningState(dir / "next" / "state.json");
  EXPECT_EQ(state.design.fingerprint, r.design.fingerprint);
  ASSERT_EQ(corrections.NumSamples(), r.state.corrections.rows());
  const double scale = r.state.corrections.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.0);
  // WriteLog writes the shortest decimal that reads back to the same double:
  // the two paths give the same numbers.
  EXPECT_EQ((corrections.Column("r_q1") - r.state.corrections.col(0)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((corrections.Column("r_q2") - r.state.corrections.col(1)).cwiseAbs().maxCoeff(), 0.0);
  // And back into simulator inputs by column name.
  const robot::SimulationInputs inputs = InputsFromCorrections(r.design, corrections);
  EXPECT_EQ(inputs.joint2_correction.size(), r.state.corrections.rows());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ilc::studies
