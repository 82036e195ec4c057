// The robot parameter file as a whole: the shipped file is found and reads
// back to the documented values, and a top-level key outside the plant
// sections is an error naming the file and line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "ilc/core/errors.h"
#include "ilc/robot/parameters_io.h"

namespace ilc::robot {
namespace {

namespace fs = std::filesystem;

TEST(RobotParametersFile, ShippedFileIsTheSourceTreeCopy) {
  const fs::path shipped = ShippedRobotParametersFile();
  EXPECT_TRUE(fs::equivalent(shipped, fs::path(ILC_SOURCE_DIR) / "data/robots/lcd_robot.yaml"));
  const RobotParameters p = LoadRobotParameters(shipped);
  std::string why;
  EXPECT_TRUE(p.IsValid(&why)) << why;
  // Same values as reading the document's sections directly.
  const RobotParameters direct = ReadRobotParameters(ConfigNode::LoadFile(shipped));
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(p.drives[j].kr2, direct.drives[j].kr2);
    EXPECT_EQ(p.drives[j].n1 * p.drives[j].n2, direct.drives[j].n1 * direct.drives[j].n2);
  }
}

TEST(RobotParametersFile, UnknownTopLevelKeyNamesFileAndLine) {
  const fs::path dir = fs::temp_directory_path() / ("ilc_params_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ifstream in(ShippedRobotParametersFile());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path bad = dir / "bad.yaml";
  std::ofstream(bad) << text << "controller_gain: 3\n";
  try {
    LoadRobotParameters(bad);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("bad.yaml:"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("unknown key 'controller_gain'"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ilc::robot
