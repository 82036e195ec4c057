// The pieces of the simulate workflow that need no simulation: the hand
// height range against the parameter file's geometry keys, and the
// corrections file of `ilc update` read back as simulator inputs (the
// values of CorrectionsLog to the last bit, every mismatch refused naming
// the file).
#include "ilc/studies/simulate_study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>

#include "ilc/core/errors.h"
#include "ilc/io/log.h"
#include "ilc/robot/model.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"
#include "ilc/studies/hand_height.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

const std::string kParams = ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml";

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(HandHeight, RangeIsTheBaseHeightPlusBothLifts) {
  const ilc::robot::RobotParameters p = ilc::robot::LoadRobotParameters(kParams);
  // data/robots/lcd_robot.yaml: base_height 1.6 m, lift_max 2.25 m per lift.
  const ilc::studies::HandHeightRange r = ilc::studies::HandHeights(p);
  EXPECT_DOUBLE_EQ(r.low_m, 1.6);
  EXPECT_DOUBLE_EQ(r.high_m, 1.6 + 2 * 2.25);
  EXPECT_NO_THROW(ilc::studies::CheckHandHeight(p, 1.6, "--height", kParams));
  EXPECT_NO_THROW(ilc::studies::CheckHandHeight(p, 6.1, "--height", kParams));
  EXPECT_EQ(ErrorOf([&] { ilc::studies::CheckHandHeight(p, 9.0, "--height", "robot.yaml"); }),
            "--height 9 m is outside [1.6, 6.1] m, the hand height range of robot.yaml");
  EXPECT_EQ(ErrorOf([&] { ilc::studies::CheckHandHeight(p, 1.5, "--heights:", "r.yaml"); }),
            "--heights: 1.5 m is outside [1.6, 6.1] m, the hand height range of r.yaml");
  EXPECT_THAT(ErrorOf([&] {
                ilc::studies::CheckHandHeight(p, std::numeric_limits<double>::quiet_NaN(),
                                              "--height", "r.yaml");
              }),
              HasSubstr("is outside"));
}

class Corrections : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ilc_simulate_study_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const ilc::robot::RobotParameters p = ilc::robot::LoadRobotParameters(kParams);
    reference_ = ilc::robot::BuildTaskReference(ilc::robot::RobotModel(p, true), {});
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A corrections file as `ilc update` writes it (CorrectionsLog: uniform
  // time k Ts), with smooth non-trivial values.
  std::string Write(const std::string& name, Eigen::Index samples, double ts, bool with_r_q2 = true,
                    ilc::Log* written = nullptr) {
    ilc::Log log = ilc::Log::WithUniformTime(samples, ts, 0.0, "t");
    const Eigen::VectorXd t = log.Time();
    log.AddColumn("r_q1", "rad", (0.7 * t.array()).sin().matrix() * 1e-3 / 3.0);
    if (with_r_q2) log.AddColumn("r_q2", "rad", (1.3 * t.array()).cos().matrix() * 2e-3 / 7.0);
    const fs::path path = dir_ / name;
    ilc::WriteLog(path, log);
    if (written) *written = log;
    return path.string();
  }

  fs::path dir_;
  ilc::robot::Reference reference_;
};

TEST_F(Corrections, ReadBackExactlyAsTheSimulatorsInputs) {
  const Eigen::Index n = reference_.samples();
  ASSERT_EQ(n, 5201);  // 5.2 s at 1 kHz (docs/robot.md, Task)
  ilc::Log written;
  const std::string file = Write("c.csv", n, reference_.sample_time, true, &written);
  const ilc::robot::SimulationInputs in = ilc::studies::ReadSimulationCorrections(file, reference_);
  ASSERT_EQ(in.joint1_correction.size(), n);
  ASSERT_EQ(in.joint2_correction.size(), n);
  // The values in memory before writing, to the last bit (the CSV holds
  // the shortest round-trip text of each double).
  EXPECT_EQ(in.joint1_correction, Eigen::VectorXd(written.Column("r_q1")));
  EXPECT_EQ(in.joint2_correction, Eigen::VectorXd(written.Column("r_q2")));
  // And they are the functions written: sin(0.7 t) / 3 mrad at t = 2.5 s.
  EXPECT_NEAR(in.joint1_correction(2500), std::sin(0.7 * 2.5) * 1e-3 / 3.0, 1e-15);
}

TEST_F(Corrections, MismatchesAreRefusedNamingTheFile) {
  const Eigen::Index n = reference_.samples();
  const std::string shorter = Write("short.csv", n - 1, reference_.sample_time);
  EXPECT_THAT(ErrorOf([&] { ilc::studies::ReadSimulationCorrections(shorter, reference_); }),
              HasSubstr("short.csv: 5200 samples; expected the reference corrections that "
                        "`ilc update` writes for this task: 5201 samples at 0.001 s"));
  const std::string slow = Write("slow.csv", n, 2 * reference_.sample_time);
  EXPECT_THAT(ErrorOf([&] { ilc::studies::ReadSimulationCorrections(slow, reference_); }),
              HasSubstr("field 't': sample time 0.002 s"));
  const std::string one = Write("one.csv", n, reference_.sample_time, false);
  EXPECT_THAT(ErrorOf([&] { ilc::studies::ReadSimulationCorrections(one, reference_); }),
              HasSubstr("one.csv: field 'r_q2': no such column"));
  EXPECT_THAT(ErrorOf([&] {
                ilc::studies::ReadSimulationCorrections((dir_ / "missing.csv").string(),
                                                        reference_);
              }),
              HasSubstr("missing.csv"));
}

TEST(SimulateStudyOptions, CorrectionsApplyToTheTaskOnly) {
  ilc::studies::SimulateStudyOptions o;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("parameter file"));
  o.parameter_file = kParams;
  o.corrections_file = "u1/corrections.csv";
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.excite_joint = 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("--corrections u1/corrections.csv"));
  EXPECT_THAT(why, HasSubstr("--excite 2"));
}

}  // namespace
