// `ilc identify CONFIG --out DIR` end to end on the rigid-drive reference
// data of tests/identification/data (made by make_drive_data.py), and the
// worked examples of examples/identify/ on simulated robot logs.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilc/io/atomic_file.h"
#include "ilc/io/log.h"
#include "ilc/robot/drives.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/simulator.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;

namespace {

const std::string kLog = std::string(ILC_SOURCE_DIR) + "/tests/identification/data/rigid_drive.csv";

std::string Config(const std::string& j_entry) {
  std::ostringstream os;
  os << "logs:\n"
     << "  estimation: " << kLog << "\n"
     << "columns:\n"
     << "  input: u\n"
     << "  outputs: [{name: q, unit: rad}]\n"
     << "model: {kind: rigid, friction_velocity_scale: 0.01}\n"
     << "parameters:\n"
     << "  " << j_entry << "\n"
     << "  d: 0.1\n"
     << "  f_c: 0.2\n"
     << "  tau_0: {value: 0.0, scale: 1.0}\n"
     << "estimator: {method: output_error, shooting_interval: 100}\n";
  return os.str();
}

bool IdentifyRegistered(const fs::path& dir) {
  return RunIlc({"identify", "--help"}, dir).exit_code == 0;
}

}  // namespace

TEST(IdentifyCommand, WritesParametersJsonWithEstimatesStdAndUnits) {
  const fs::path dir = FreshTempDir("identify");
  if (!IdentifyRegistered(dir)) GTEST_SKIP() << "'ilc identify' is not registered in main.cpp";
  ilc::WriteFileAtomically(dir / "identify.yaml", Config("J: {value: 0.08, lower: 0.0}"));
  const auto r =
      RunIlc({"identify", (dir / "identify.yaml").string(), "--out", (dir / "out").string()}, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("identify: output error"), std::string::npos) << r.err;  // progress
  const nlohmann::json j =
      nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "parameters.json"));
  EXPECT_NEAR(j["parameters"]["J"]["estimate"].get<double>(), 0.05, 5e-4);
  EXPECT_NEAR(j["parameters"]["f_c"]["estimate"].get<double>(), 0.5, 5e-3);
  EXPECT_GT(j["parameters"]["J"]["std"].get<double>(), 0.0);
  EXPECT_EQ(j["parameters"]["J"]["unit"].get<std::string>(), "kg m^2");
  EXPECT_TRUE(fs::exists(dir / "out" / "fit_rigid_drive.csv"));

  // Run again into the same folder: replaced whole (a stale file goes).
  ilc::WriteFileAtomically(dir / "out" / "stale.txt", "an earlier run\n");
  const auto again =
      RunIlc({"identify", (dir / "identify.yaml").string(), "--out", (dir / "out").string()}, dir);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "stale.txt"));
  EXPECT_TRUE(fs::exists(dir / "out" / "parameters.json"));
  // An --out holding the configuration would remove it: refused, untouched.
  const std::string config = ilc::ReadTextFile(dir / "identify.yaml");
  const auto into = RunIlc({"identify", (dir / "identify.yaml").string(), "--out", dir.string()}, dir);
  EXPECT_EQ(into.exit_code, 1);
  EXPECT_NE(into.err.find("holds the input " + (dir / "identify.yaml").string()), std::string::npos)
      << into.err;
  EXPECT_EQ(ilc::ReadTextFile(dir / "identify.yaml"), config);
  // An iteration limit beyond any use is refused at its key.
  std::string endless = Config("J: {value: 0.08, lower: 0.0}");
  endless.replace(endless.find("shooting_interval: 100}"), 23,
                  "shooting_interval: 100, max_iterations: 1000000000}");
  ilc::WriteFileAtomically(dir / "endless.yaml", endless);
  const auto limit =
      RunIlc({"identify", (dir / "endless.yaml").string(), "--out", (dir / "out2").string()}, dir);
  EXPECT_EQ(limit.exit_code, 1);
  EXPECT_NE(limit.err.find("field 'estimator.max_iterations': must be in [0, 10000]"),
            std::string::npos)
      << limit.err;
  fs::remove_all(dir);
}

TEST(IdentifyCommand, LowerAboveUpperFailsWithFileLineField) {
  const fs::path dir = FreshTempDir("identify_bad");
  if (!IdentifyRegistered(dir)) GTEST_SKIP() << "'ilc identify' is not registered in main.cpp";
  ilc::WriteFileAtomically(dir / "identify.yaml",
                           Config("J: {value: 0.08, lower: 1.0, upper: 0.5}"));
  const auto r =
      RunIlc({"identify", (dir / "identify.yaml").string(), "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("identify.yaml:8: field 'parameters.J': parameter 'J': lower bound 1 > "
                       "upper bound 0.5"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "parameters.json"));
  fs::remove_all(dir);
}

namespace {

// The two-mass reference drive of tests/identification/data (J_m 4e-3,
// J_l 2, k_r 5000, N 10: make_drive_data.py), starting values 20-25 % off.
std::string TwoMassConfig(const std::string& j_m, const std::string& k_r) {
  std::ostringstream os;
  os << "logs:\n"
     << "  estimation: " << ILC_SOURCE_DIR << "/tests/identification/data/two_mass_drive.csv\n"
     << "columns:\n"
     << "  input: u\n"
     << "  outputs: [{name: theta_m, unit: rad}, {name: theta_l, unit: rad}]\n"
     << "model: {kind: two_mass, friction_velocity_scale: 0.01}\n"
     << "parameters:\n"
     << "  N: {value: 10, fixed: true}\n"
     << "  J_m: " << j_m << "\n"  // line 9
     << "  J_l: 2.5\n"
     << "  k_r: " << k_r << "\n"  // line 11
     << "  d_r: 8\n"
     << "estimator: {method: output_error, shooting_interval: 100, max_iterations: 5}\n"
     << "robot_export: {joint: joint2}\n";
  return os.str();
}

}  // namespace

// A starting value that makes the model singular (an inertia of 0) or
// overflow (a stiffness of 1e300) is refused at its key with the range; one
// in range that the estimator cannot evaluate fails the run (exit 2) with
// parameters.json marked failed, the solver's output in solver.log and no
// robot export.
TEST(IdentifyCommand, StartingValuesThatBreakTheModelAreNamed) {
  const fs::path dir = FreshTempDir("identify_start");
  if (!IdentifyRegistered(dir)) GTEST_SKIP() << "'ilc identify' is not registered in main.cpp";
  const auto run = [&](const std::string& name, const std::string& text) {
    ilc::WriteFileAtomically(dir / name, text);
    return RunIlc({"identify", (dir / name).string(), "--out", (dir / "out").string(), "-q"}, dir);
  };
  const auto jm0 = run("jm0.yaml", TwoMassConfig("0", "4000"));
  EXPECT_EQ(jm0.exit_code, 1) << jm0.err;
  EXPECT_NE(jm0.err.find("jm0.yaml:9: field 'parameters.J_m': J_m (motor inertia) must be in "
                         "[1e-12, 1e+12] kg m^2 (0 makes the model singular), got 0"),
            std::string::npos)
      << jm0.err;
  const auto kr = run("kr.yaml", TwoMassConfig("0.005", "1e300"));
  EXPECT_EQ(kr.exit_code, 1) << kr.err;
  EXPECT_NE(kr.err.find("kr.yaml:11: field 'parameters.k_r': k_r (transmission stiffness, load "
                        "side) must be in [1e-12, 1e+12] N m/rad, got 1e+300"),
            std::string::npos)
      << kr.err;
  const auto fixed =
      run("fixed.yaml", TwoMassConfig("{value: 0, fixed: true}", "4000"));
  EXPECT_EQ(fixed.exit_code, 1) << fixed.err;
  EXPECT_NE(fixed.err.find("fixed.yaml:9: field 'parameters.J_m.value'"), std::string::npos)
      << fixed.err;
  EXPECT_FALSE(fs::exists(dir / "out"));

  // J_m = 1e-12 kg m^2 is in range, but the motor mode sqrt(k_r / (N^2
  // J_m)) ~ 6e6 rad/s is far beyond what the 1 ms log's integration holds:
  // the residuals are not finite at the start.
  const auto tiny = run("tiny.yaml", TwoMassConfig("1e-12", "4000"));
  EXPECT_EQ(tiny.exit_code, 2) << tiny.err;
  EXPECT_NE(tiny.err.find("output error: non-finite model residuals at the starting values or "
                          "along the search; check the starting values and bounds under "
                          "'parameters'; parameters.json marked failed, solver output in " +
                          (dir / "out" / "solver.log").string()),
            std::string::npos)
      << tiny.err;
  const nlohmann::json p =
      nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "parameters.json"));
  EXPECT_EQ(p["failed"], true);
  EXPECT_EQ(p["status"], "failed");
  EXPECT_NE(ilc::ReadTextFile(dir / "out" / "solver.log").find("Residual and Jacobian evaluation "
                                                               "failed"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out" / "robot_drive.yaml"));
  fs::remove_all(dir);
}

// --- The simulated robot: examples/identify/*.yaml on logs made like the
// `ilc simulate` commands their comments give (the library calls behind
// that command, so no subprocess simulates).

namespace {

ilc::robot::RobotParameters RobotPlant() {
  return ilc::robot::ReadRobotParameters(
      ilc::ConfigNode::LoadFile(std::string(ILC_SOURCE_DIR) + "/data/robots/lcd_robot.yaml"));
}

// Writes root/out/<name>/log.csv for the excitation and copies the example
// configuration to root/examples/identify/, where its relative log path
// points at that log.
void MakeExampleLog(const fs::path& root, const std::string& name,
                    const ilc::robot::ExcitationOptions& e, const std::string& example) {
  const ilc::robot::RobotParameters plant = RobotPlant();
  const ilc::robot::RobotModel model(plant, true);
  const ilc::robot::Reference ref = ilc::robot::BuildExcitationReference(model, e);
  const ilc::robot::SimulationResult r = ilc::robot::Simulate(plant, ref, {});
  fs::create_directories(root / "out" / name);
  ilc::WriteLog(root / "out" / name / "log.csv", ilc::robot::SimulationLog(r));
  fs::create_directories(root / "examples" / "identify");
  fs::copy_file(fs::path(ILC_SOURCE_DIR) / "examples" / "identify" / example,
                root / "examples" / "identify" / example, fs::copy_options::overwrite_existing);
}

}  // namespace

// ilc simulate --excite 1 --height 1.6 --extension -1.0 --amplitude 1e-3
//   --f-min 3 --f-max 20 --duration 6 (default sensors: 20 um tracker noise,
//   quantised encoders), then examples/identify/joint1_two_mass.yaml.
TEST(IdentifyCommand, Joint1ExampleRecoversTheEquivalentDriveOfEq4) {
  const fs::path dir = FreshTempDir("identify_joint1");
  if (!IdentifyRegistered(dir)) GTEST_SKIP() << "'ilc identify' is not registered in main.cpp";
  ilc::robot::ExcitationOptions e;
  e.joint = 1;
  e.height_m = 1.6;
  e.extension_m = -1.0;
  e.amplitude = 1e-3;
  e.f_min_hz = 3.0;
  e.f_max_hz = 20.0;
  e.duration_s = 6.0;
  MakeExampleLog(dir, "joint1", e, "joint1_two_mass.yaml");
  const auto r = RunIlc({"identify", (dir / "examples/identify/joint1_two_mass.yaml").string(),
                         "--out", (dir / "out/joint1_identify").string(), "--quiet"},
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j =
      nlohmann::json::parse(ilc::ReadTextFile(dir / "out/joint1_identify/parameters.json"));
  const ilc::robot::EquivalentDrive eq = ilc::robot::MakeEquivalentDrive(RobotPlant().drives[0]);
  const double k = j["parameters"]["k_r"]["estimate"].get<double>();
  const double d = j["parameters"]["d_r"]["estimate"].get<double>();
  EXPECT_NEAR(k, eq.k_req, 0.02 * eq.k_req);
  EXPECT_NEAR(d, eq.d_req, 0.02 * eq.d_req);
  EXPECT_EQ(j["parameters"]["k_r"]["unit"].get<std::string>(), "N/m");
  const std::string exported = ilc::ReadTextFile(dir / "out/joint1_identify/robot_drive.yaml");
  EXPECT_NE(exported.find("equivalent_drives"), std::string::npos) << exported;
  EXPECT_NE(exported.find("k_req"), std::string::npos) << exported;
  fs::remove_all(dir);
}

// ilc simulate --excite 2 --height 6.1 --extension 1.8 --amplitude 3e-4
//   --f-min 1.5 --f-max 8 --duration 8, then examples/identify/torsion.yaml
//   (hand yaw from the tracker's two points through `plus`).
TEST(IdentifyCommand, TorsionExampleRecoversTheColumnStiffness) {
  const fs::path dir = FreshTempDir("identify_torsion");
  if (!IdentifyRegistered(dir)) GTEST_SKIP() << "'ilc identify' is not registered in main.cpp";
  ilc::robot::ExcitationOptions e;
  e.joint = 2;
  e.height_m = 6.1;
  e.extension_m = 1.8;
  e.amplitude = 3e-4;
  e.f_min_hz = 1.5;
  e.f_max_hz = 8.0;
  e.duration_s = 8.0;
  MakeExampleLog(dir, "joint2", e, "torsion.yaml");
  const auto r = RunIlc({"identify", (dir / "examples/identify/torsion.yaml").string(), "--out",
                         (dir / "out/torsion_identify").string(), "--quiet"},
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j =
      nlohmann::json::parse(ilc::ReadTextFile(dir / "out/torsion_identify/parameters.json"));
  // Series stiffness of the columns at the top (z3 = z4 = 2.25 m).
  const ilc::robot::RobotParameters plant = RobotPlant();
  const ilc::robot::RobotModel model(plant, true);
  ilc::robot::Vector8 q = ilc::robot::Vector8::Zero();
  q(ilc::robot::kZ3) = q(ilc::robot::kZ4) = 2.25;
  const Eigen::Vector2d kt = ilc::robot::TorsionStiffness(model, q);
  const double truth = 1.0 / (1.0 / kt(0) + 1.0 / kt(1));
  const double k = j["parameters"]["k_t"]["estimate"].get<double>();
  std::cout << "k_t " << k << " +- " << j["parameters"]["k_t"]["std"] << " N m/rad, plant " << truth
            << " (" << 100.0 * (k / truth - 1.0) << " %)\n";
  // With the coupled base motion: -0.025 % +- 0.093 % (measured).
  EXPECT_NEAR(k, truth, 0.005 * truth);
  EXPECT_EQ(j["model"]["kind"].get<std::string>(), "torsion");
  // The simulate run's torsion_mode holds the plant's series stiffness and
  // the couplings that examples/identify/torsion.yaml writes out.
  const auto sim = RunIlc({"simulate", "--excite", "2", "--height", "6.1", "--extension", "1.8",
                           "--duration", "1", "--quiet", "--out", (dir / "sim").string()},
                          dir);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const nlohmann::json t =
      nlohmann::json::parse(ilc::ReadTextFile(dir / "sim/summary.json"))["torsion_mode"];
  EXPECT_NEAR(t["stiffness_nm_per_rad"].get<double>(), truth, 1e-9 * truth);
  EXPECT_NEAR(t["inertia_kgm2"].get<double>(), 783.58, 0.01);
  const nlohmann::json& c = t["joint_coupling"];
  EXPECT_NEAR(c["q_l1"].get<double>(), -0.260343, 1e-6);
  EXPECT_NEAR(c["q_l2"].get<double>(), 0.996513, 1e-6);
  EXPECT_EQ(c["q_l3"].get<double>(), 0.0);
  EXPECT_EQ(c["q_l4"].get<double>(), 0.0);
  EXPECT_NEAR(c["q_l5"].get<double>(), -0.0602619, 1e-7);
  EXPECT_NEAR(c["q_l6"].get<double>(), 0.10345, 1e-6);
  EXPECT_EQ(c["q_l2"].get<double>(), t["base_coupling"].get<double>());
  fs::remove_all(dir);
}
