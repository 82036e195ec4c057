// `ilc calibrate-robot` end to end: a short calibration writes a parameter
// file that the toolkit reads as the calibrated plant of its summary, the
// evaluations and the figures, prints the report and its warnings; a bad
// config is refused at its line and key with exit 1, an --out that holds an
// input before any study runs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "ilc/io/atomic_file.h"
#include "ilc/robot/parameters_io.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

void Write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(CalibrateRobot, ShortRunWritesTheCalibratedParameterFile) {
  const fs::path dir = FreshTempDir("calibrate_robot_short");
  Write(dir / "cal.yaml",
        "fit: {coulomb_friction_percent: [0.5, 4]}\n"
        "sensitivity: {points: 2, values: {move_s: [1.5, 1.6]}}\n"
        "study: {iterations: 1}\noptimizer: {max_evaluations: 3}\n");
  const auto r = RunIlc({"calibrate-robot", "--config", (dir / "cal.yaml").string(), "--params",
                         ILC_SOURCE_DIR "/data/robots/lcd_robot_spec.yaml", "--out",
                         (dir / "out").string()},
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("coulomb_friction_percent [0.5, 4]: 2 -> "));
  EXPECT_THAT(r.err, HasSubstr("studies"));  // progress
  EXPECT_THAT(r.err, HasSubstr("warning: target rms_last_mm <= 0.22 not reached"));
  for (const char* f : {"robot.yaml", "summary.json", "evaluations.csv", "sensitivity.csv"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  const nlohmann::json s = nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "summary.json"));
  const double friction = s["values"]["coulomb_friction_percent"]["calibrated"].get<double>();
  EXPECT_GE(friction, 0.5);
  EXPECT_LE(friction, 4.0);
  // The written file is the plant of that friction level (6 digits).
  const ilc::robot::RobotParameters back = ilc::robot::LoadRobotParameters(dir / "out" / "robot.yaml");
  EXPECT_NEAR(back.drives[1].fmc, friction / 100.0 * 12.0, 1e-6 * 12.0);
  EXPECT_EQ(s["sensitivity"].size(), 4u);  // 2 values x 2 points
  // start + at most 3 fit studies + calibrated + 4 sensitivity rows, a header.
  const std::string csv = ilc::ReadTextFile(dir / "out" / "evaluations.csv");
  const auto lines = std::count(csv.begin(), csv.end(), '\n');
  EXPECT_GE(lines, 1 + 2 + 1 + 4);
  EXPECT_LE(lines, 1 + 2 + 3 + 4);
}

TEST(CalibrateRobot, BadConfigAndOutAreRefusedBeforeAnyStudy) {
  const fs::path dir = FreshTempDir("calibrate_robot_bad");
  Write(dir / "cal.yaml", "fit:\n  coulomb_friction_percent: [0.5, 4]\n  move_s: [1.2, 1.6]\n");
  const auto bad = RunIlc({"calibrate-robot", "--config", (dir / "cal.yaml").string(), "--out",
                           (dir / "out").string()},
                          dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("cal.yaml:3: field 'fit.move_s': not a value of the parameter file"));
  EXPECT_FALSE(fs::exists(dir / "out"));

  Write(dir / "cal.yaml", "fit: {coulomb_friction_percent: [0.5, 4]}\n");
  const auto holds = RunIlc({"calibrate-robot", "--config", (dir / "cal.yaml").string(), "--out",
                             dir.string()},
                            dir);
  EXPECT_EQ(holds.exit_code, 1);
  EXPECT_THAT(holds.err, HasSubstr("--out"));
  EXPECT_THAT(holds.err, Not(HasSubstr("studies")));  // refused before the first study
  EXPECT_TRUE(fs::exists(dir / "cal.yaml"));
}

}  // namespace
