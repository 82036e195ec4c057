// The robot parameter file as a whole: the shipped file is found and reads
// back to the documented values, and a top-level key outside the plant
// sections is an error naming the file and line. A value of an absurd
// magnitude (1e-300 kg m^2, 1e300 N m/rad) is refused where it is read, with
// the file, its line, its key and the expected range; one inside the range
// that the simulation cannot integrate is a ComputationError naming the
// drive and the step's limit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "ilc/core/errors.h"
#include "ilc/core/run_errors.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"

namespace ilc::robot {
namespace {

namespace fs = std::filesystem;

std::string ShippedText() {
  std::ifstream in(ShippedRobotParametersFile());
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// `text` with the first occurrence of `from` (after `after`, if given)
// replaced by `to`; *line is the 1-based line of the replacement, counted
// in the text itself.
std::string ReplaceOnce(const std::string& text, const std::string& after, const std::string& from,
                        const std::string& to, int* line) {
  const std::size_t start = after.empty() ? 0 : text.find(after);
  EXPECT_NE(start, std::string::npos) << after;
  const std::size_t at = text.find(from, start);
  EXPECT_NE(at, std::string::npos) << from;
  *line =
      1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  std::string out = text;
  out.replace(at, from.size(), to);
  return out;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("ilc_params_range_" + std::to_string(getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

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

struct Extreme {
  std::string section;  // a line before the key: the joint's or the body's map
  std::string from, to;
  std::string field;     // as the message names it
  std::string expected;  // the range as the message states it
};

TEST(RobotParametersFile, AbsurdMagnitudesAreRefusedWithFileLineKeyAndRange) {
  TempDir dir;
  const std::string text = ShippedText();
  const std::vector<Extreme> cases = {
      {"joint1:", "jm_kgm2: 4.0e-3", "jm_kgm2: 1e-300", "drives.joint1.jm_kgm2",
       "must be in [1e-12, 1e+12] kg m^2, got 1e-300"},
      {"joint2:", "kr2: 3.953e6", "kr2: 1e300", "drives.joint2.kr2",
       "must be in [1e-12, 1e+12] N m/rad, got 1e300"},
      {"joint1:", "kr2: 1.583e7", "kr2: 1e13", "drives.joint1.kr2",
       "must be in [1e-12, 1e+12] N/m, got 1e13"},
      {"joint2:", "dl: 18", "dl: 1e-300", "drives.joint2.dl",
       "must be 0 or in [1e-12, 1e+12] N m s/rad, got 1e-300"},
      {"joint3:", "dr2: 1.405e4", "dr2: -1", "drives.joint3.dr2",
       "must be in [1e-12, 1e+12] N s/m, got -1"},
      {"joint2:", "n1: 5", "n1: 1e-300", "drives.joint2.n1",
       "must be in [1e-06, 1e+06], got 1e-300"},
      {"link2:", "izz_kgm2: 60", "izz_kgm2: 1e-13", "inertia.link2.izz_kgm2",
       "must be in [1e-12, 1e+12] kg m^2, got 1e-13"},
      {"inertia:", "carriage_mass_kg: 1500", "carriage_mass_kg: .inf", "inertia.carriage_mass_kg",
       "must be in [1e-12, 1e+12] kg, got .inf"},
      {"torsion:", "k3_nm_per_rad: 4.347e6", "k3_nm_per_rad: 1e-300", "torsion.k3_nm_per_rad",
       "must be in [1e-12, 1e+12] N m/rad, got 1e-300"},
      {"torsion:", "d4_nms_per_rad: 5555.08", "d4_nms_per_rad: 1e20", "torsion.d4_nms_per_rad",
       "must be 0 or in [1e-12, 1e+12] N m s/rad, got 1e20"},
      {"geometry:", "arm_link_length_m: 1.0", "arm_link_length_m: 1e-300",
       "geometry.arm_link_length_m", "must be in [1e-06, 1000] m, got 1e-300"},
      {"geometry:", "base_height_m: 1.6", "base_height_m: -1e9", "geometry.base_height_m",
       "must be in [-1000, 1000] m, got -1e9"},
      {"geometry:", "c3_m: [0.20, 0.0]", "c3_m: [1e300, 0.0]", "geometry.c3_m[0]",
       "must be in [-1000, 1000] m, got 1e300"},
      {"inertia:", "gravity_mps2: 9.81", "gravity_mps2: 1e300", "inertia.gravity_mps2",
       "must be in [0, 1000] m/s^2, got 1e300"},
      {"payload:", "mass_kg: 22", "mass_kg: 1e-300", "inertia.payload.mass_kg",
       "must be 0 or in [1e-12, 1e+12] kg, got 1e-300"},
      {"friction:", "coulomb_velocity_scale_rad_per_s: 0.5",
       "coulomb_velocity_scale_rad_per_s: 1e-300", "friction.coulomb_velocity_scale_rad_per_s",
       "must be in [1e-06, 1e+06] rad/s, got 1e-300"},
  };
  for (const Extreme& c : cases) {
    int line = 0;
    const fs::path bad = dir.path / "bad.yaml";
    std::ofstream(bad) << ReplaceOnce(text, c.section, c.from, c.to, &line);
    try {
      LoadRobotParameters(bad);
      ADD_FAILURE() << c.to << ": no throw";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), bad.string() + ":" + std::to_string(line) + ": field '" +
                                           c.field + "': " + c.expected);
    }
  }
}

TEST(RobotParametersFile, ZeroWhereZeroIsMeaningfulAndTheRangeEndsAreAccepted) {
  TempDir dir;
  std::string text = ShippedText();
  int line = 0;
  text = ReplaceOnce(text, "joint2:", "dl: 18", "dl: 0", &line);
  text = ReplaceOnce(text, "joint2:", "fmc_nm: 0.06", "fmc_nm: 0", &line);
  text = ReplaceOnce(text, "payload:", "mass_kg: 22", "mass_kg: 0", &line);
  text = ReplaceOnce(text, "joint3:", "dm_nms_per_rad: 5.0e-4", "dm_nms_per_rad: 1e-12", &line);
  text = ReplaceOnce(text, "joint4:", "kr2: 9.451e6", "kr2: 1e12", &line);
  const fs::path edge = dir.path / "edge.yaml";
  std::ofstream(edge) << text;
  const RobotParameters p = LoadRobotParameters(edge);
  EXPECT_EQ(p.drives[1].dl, 0.0);
  EXPECT_EQ(p.drives[1].fmc, 0.0);
  EXPECT_EQ(p.inertia.payload.mass, 0.0);
  EXPECT_EQ(p.drives[2].dm, 1e-12);
  EXPECT_EQ(p.drives[3].kr2, 1e12);
  // Both shipped plants read.
  EXPECT_NO_THROW(
      LoadRobotParameters(fs::path(ILC_SOURCE_DIR) / "data/robots/lcd_robot_spec.yaml"));
}

TEST(RobotParametersFile, AMotorInertiaTheStepCannotIntegrateNamesTheDrive) {
  // J_m = 1e-12 kg m^2 is inside the range but puts Joint 1's motor mode at
  // sqrt(k_r1 / (N1^2 J_m)) / 2 pi ~ 2.5 MHz; RK4 with h = 0.1 ms resolves up to
  // 2.8 / (2 pi h) = 4456 Hz.
  RobotParameters p = LoadRobotParameters(ShippedRobotParametersFile());
  p.drives[0].jm = 1e-12;
  const RobotModel model(p, true);
  const Reference reference = BuildTaskReference(model, TaskOptions{});
  SimulationOptions options;
  const double limit_hz = 2.8 / (2.0 * std::numbers::pi * 1e-4);
  try {
    Simulate(p, reference, options);
    FAIL() << "no throw";
  } catch (const ComputationError& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, ::testing::HasSubstr("the simulation diverged at t = "));
    EXPECT_THAT(m, ::testing::HasSubstr("the fastest mode of drives.joint1, "));
    EXPECT_THAT(m, ::testing::HasSubstr("'jm_kgm2'"));
    EXPECT_LT(m.size(), 300u);
    std::ostringstream limit;
    limit.precision(3);
    limit << "is above the " << limit_hz << " Hz the 0.1 ms integration step resolves";
    EXPECT_THAT(m, ::testing::HasSubstr(limit.str()));
    EXPECT_THAT(m, ::testing::Not(::testing::HasSubstr("Cholesky")));
    // The mode it names: the motor on the first stage's spring, k_r1 / N1^2
    // on the motor side against J_m (the intermediate, 1e9 times heavier,
    // stands still), to the 3 digits printed.
    const double n1 = p.drives[0].n1;
    const double motor_mode_hz =
        std::sqrt(p.drives[0].kr1 / (n1 * n1 * p.drives[0].jm)) / (2 * std::numbers::pi);
    const std::size_t at = m.find("drives.joint1, ");
    ASSERT_NE(at, std::string::npos);
    const double named = std::stod(m.substr(at + 15));
    EXPECT_NEAR(named, motor_mode_hz, 0.01 * motor_mode_hz);
  }
}

}  // namespace
}  // namespace ilc::robot
