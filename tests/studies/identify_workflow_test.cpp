// The `ilc identify` workflow as a library: configuration, logs, outputs,
// error messages, and the export in the robot parameter file's format.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ilc/io/atomic_file.h"
#include "ilc/io/config.h"
#include "ilc/io/log.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/identify.h"

namespace ilc::studies {
using namespace ::ilc::identification;
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ilc_identify_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const std::string kRigidLog = std::string(ILC_SOURCE_DIR "/tests/identification/data") + "/rigid_drive.csv";

// A rigid-drive configuration on the reference data; `extra` is appended.
std::string RigidConfig(const std::string& parameters = "", const std::string& extra = "") {
  return "logs:\n"
         "  estimation: [" +
         kRigidLog +
         "]\n"
         "  validation: " +
         kRigidLog +
         "\n"
         "columns:\n"
         "  input: {name: u, unit: N m}\n"
         "  outputs:\n"
         "    - {name: q, scale: 1.0, unit: rad}\n"
         "model:\n"
         "  kind: rigid\n"
         "  friction_velocity_scale: 0.01\n"
         "parameters:\n"
         "  J: {value: 0.08, lower: 0.0}\n"
         "  d: 0.1\n"
         "  f_c: {value: 0.2}\n"
         "  tau_0: {value: 0.0, scale: 1.0}\n" +
         parameters +
         "estimator:\n"
         "  method: both\n"
         "  shooting_interval: 100\n"
         "  substeps: 4\n" +
         extra;
}

ConfigNode Parse(const std::string& text) { return ConfigNode::Parse(text, "identify.yaml"); }

std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(IdentifyWorkflow, RigidDriveWritesParametersWithStdAndUnits) {
  const fs::path out = TempDir("rigid");
  const IdentifyConfig c = ReadIdentifyConfig(Parse(RigidConfig()));
  std::vector<std::string> lines;
  const IdentifyResult r = RunIdentify(c, out, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(r.ran_equation_error);
  ASSERT_TRUE(r.ran_output_error);
  EXPECT_FALSE(lines.empty());

  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "parameters.json"));
  const double truth[] = {0.05, 0.2, 0.5, 0.3};
  const char* names[] = {"J", "d", "f_c", "tau_0"};
  const char* units[] = {"kg m^2", "N m s/rad", "N m", "N m"};
  for (int i = 0; i < 4; ++i) {
    const auto& p = j["parameters"][names[i]];
    EXPECT_NEAR(p["estimate"].get<double>(), truth[i], 0.01 * truth[i]) << names[i];
    EXPECT_GT(p["std"].get<double>(), 0.0) << names[i];
    EXPECT_EQ(p["unit"].get<std::string>(), units[i]);
  }
  EXPECT_TRUE(j["parameters"]["gain"]["fixed"].get<bool>());
  EXPECT_LT(j["fit"]["estimation"][0]["prediction"][0]["nrmse"].get<double>(), 1e-4);
  EXPECT_LT(j["fit"]["validation"][0]["prediction"][0]["nrmse"].get<double>(), 1e-4);
  EXPECT_EQ(j["solver"]["output_error"]["termination"].get<std::string>(), "converged");
  EXPECT_EQ(j["correlation"].size(), 5u);
  // The per-log fit table: measured and predicted columns.
  const Log fit = ReadLog(out / "fit_rigid_drive.csv");
  EXPECT_TRUE(fit.Has("measured_position"));
  EXPECT_TRUE(fit.Has("predicted_position"));
  EXPECT_EQ(fit.NumSamples(), 4000);
}

// covariance: colored (noise-free reference data: residuals are the
// integrator's, correlated over the whole log) reports its window, and the
// standard deviations it writes are the coloured ones, not the white ones.
TEST(IdentifyWorkflow, ColoredCovarianceIsReportedAndBadChoicesNamed) {
  const fs::path out = TempDir("rigid_colored");
  const IdentifyConfig c = ReadIdentifyConfig(
      Parse(RigidConfig("", "  covariance: colored\n  covariance_window: 25\n")));
  EXPECT_EQ(c.output_error.covariance_model, CovarianceModel::kColoredNoise);
  EXPECT_EQ(c.output_error.covariance_bandwidth, 25);
  const IdentifyResult r = RunIdentify(c, out);
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "parameters.json"));
  EXPECT_EQ(j["solver"]["output_error"]["covariance"].get<std::string>(), "colored");
  EXPECT_EQ(j["solver"]["output_error"]["covariance_window_samples"].get<int>(), 25);
  const OutputErrorSummary& s = r.output_error;
  ASSERT_EQ(s.white_noise_std.size(), 5);
  EXPECT_DOUBLE_EQ(j["parameters"]["J"]["std"].get<double>(), s.result.std[0]);
  EXPECT_NE(s.result.std[0], s.white_noise_std[0]);

  EXPECT_THAT(InputErrorOf([&] {
                ReadIdentifyConfig(Parse(RigidConfig("", "  covariance: pink\n")));
              }),
              HasSubstr("field 'estimator.covariance'"));
  EXPECT_THAT(InputErrorOf([&] {
                ReadIdentifyConfig(Parse(RigidConfig("", "  covariance_window: -3\n")));
              }),
              HasSubstr("field 'estimator.covariance_window': expected a window >= 0 samples (0: "
                        "chosen from the data), got -3"));
  EXPECT_THAT(InputErrorOf([&] {
                ReadIdentifyConfig(Parse(RigidConfig(
                    "", "  equation_error: {motor_equation_only: true}\n")));
              }),
              HasSubstr("field 'estimator.equation_error.motor_equation_only': applies to the "
                        "two_mass model only"));
  {
    std::string text = RigidConfig();
    const std::string key = "  friction_velocity_scale: 0.01\n";
    text.replace(text.find(key), key.size(), key + "  friction_law: coulomb\n");
    EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(text)); }),
                HasSubstr("model.friction_law"));
    text.replace(text.find("coulomb"), 7, "algebraic");
    EXPECT_EQ(ReadIdentifyConfig(Parse(text)).model.friction_law, FrictionLaw::kAlgebraic);
  }
  EXPECT_THAT(InputErrorOf([&] {
                ReadIdentifyConfig(Parse(RigidConfig("", "  motor_equation_only: true\n")));
              }),
              HasSubstr("field 'estimator.motor_equation_only': applies to the two_mass and "
                        "two_mass_gear models only"));
}

// estimator: {motor_equation_only: true} on the two-mass reference log:
// equation error and output error on the motor equation alone, one fitted
// channel (the motor position) in parameters.json and the fit table, the
// load's parameters held at their configured values.
TEST(IdentifyWorkflow, MotorEquationOnlyFitsTheMotorPosition) {
  const fs::path out = TempDir("motor_equation");
  const std::string config =
      "logs:\n"
      "  estimation: " + std::string(ILC_SOURCE_DIR "/tests/identification/data") + "/two_mass_drive.csv\n"
      "columns:\n"
      "  input: {name: u, unit: N m}\n"
      "  outputs:\n"
      "    - {name: theta_m, unit: rad}\n"
      "    - {name: theta_l, unit: rad}\n"
      "model:\n"
      "  kind: two_mass\n"
      "  friction_velocity_scale: 0.01\n"
      "parameters:\n"
      "  N: {value: 10, fixed: true}\n"
      "  J_m: 5.0e-3\n"
      "  d_m: {value: 2.0e-3, scale: 1.0e-3}\n"
      "  f_mc: 0.01\n"
      "  tau_m: {value: 0.0, scale: 0.01}\n"
      "  J_l: 1.0\n"
      "  k_r: 4000\n"
      "  d_r: 5\n"
      "estimator:\n"
      "  method: both\n"
      "  shooting_interval: 100\n"
      "  motor_equation_only: true\n";
  const IdentifyConfig c = ReadIdentifyConfig(Parse(config));
  EXPECT_TRUE(c.output_error.motor_equation_only);
  EXPECT_TRUE(c.equation_error.motor_equation_only);
  const IdentifyResult r = RunIdentify(c, out, [](const std::string&) {});
  ASSERT_TRUE(r.ran_equation_error);
  ASSERT_TRUE(r.ran_output_error);
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "parameters.json"));
  EXPECT_TRUE(j["model"]["motor_equation_only"].get<bool>());
  EXPECT_EQ(j["model"]["friction_law"].get<std::string>(), "tanh");
  EXPECT_NEAR(j["parameters"]["k_r"]["estimate"].get<double>(), 5000.0, 5.0);
  EXPECT_NEAR(j["parameters"]["d_r"]["estimate"].get<double>(), 10.0, 0.1);
  EXPECT_NEAR(j["parameters"]["J_m"]["estimate"].get<double>(), 4e-3, 4e-6);
  EXPECT_EQ(j["parameters"]["J_l"]["estimate"].get<double>(), 1.0);
  EXPECT_TRUE(j["parameters"]["J_l"]["fixed"].get<bool>());
  // The motor position, and the deflection against the measured load.
  ASSERT_EQ(j["fit"]["estimation"][0]["prediction"].size(), 2u);
  EXPECT_EQ(j["fit"]["estimation"][0]["prediction"][0]["channel"].get<std::string>(),
            "motor_position");
  EXPECT_EQ(j["fit"]["estimation"][0]["prediction"][1]["channel"].get<std::string>(),
            "deflection");
  const Log fit = ReadLog(out / "fit_two_mass_drive.csv");
  EXPECT_TRUE(fit.Has("predicted_motor_position"));
  EXPECT_FALSE(fit.Has("predicted_load_position"));
  fs::remove_all(out);
}

TEST(IdentifyWorkflow, LowerAboveUpperNamesFileLineAndField) {
  const std::string text = RigidConfig();
  const std::string bad = std::string(text).replace(text.find("J: {value: 0.08, lower: 0.0}"), 28,
                                                    "J: {value: 0.08, lower: 1.0, upper: 0.5}");
  EXPECT_EQ(
      InputErrorOf([&] { ReadIdentifyConfig(Parse(bad)); }),
      "identify.yaml:12: field 'parameters.J': parameter 'J': lower bound 1 > upper bound 0.5");
}

TEST(IdentifyWorkflow, UnknownParameterAndWrongOutputCount) {
  EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(RigidConfig("  k_r: 5\n"))); }),
              HasSubstr("field 'parameters.k_r': the model has no parameter 'k_r'; it has: J, d, "
                        "f_c, tau_0, gain"));
  std::string text = RigidConfig();
  text.replace(text.find("kind: rigid"), 11, "kind: two_mass");
  EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(text)); }),
              HasSubstr("field 'columns.outputs': the two_mass model has 2 outputs "
                        "(motor_position, load_position), got 1 columns"));
}

TEST(IdentifyWorkflow, ColumnSumsAndTheirErrors) {
  // q + 2 u - 2 u is q again.
  std::string text = RigidConfig();
  text.replace(text.find("{name: q, scale: 1.0, unit: rad}"), 32,
               "{name: q, unit: rad, plus: [{name: u, scale: 2.0}, {name: u, scale: -2.0}]}");
  const IdentifyConfig c = ReadIdentifyConfig(Parse(text));
  ASSERT_EQ(c.outputs.front().plus.size(), 2u);
  const DriveData d = LoadDriveData(c, kRigidLog);
  const Log log = ReadLog(kRigidLog);
  EXPECT_LT((d.outputs.col(0) - log.Column("q")).cwiseAbs().maxCoeff(),
            1e-12 * log.Column("u").cwiseAbs().maxCoeff());
  std::string zero = RigidConfig();
  zero.replace(zero.find("{name: q, scale: 1.0, unit: rad}"), 32,
               "{name: q, plus: [{name: u, scale: 0.0}]}");
  EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(zero)); }),
              HasSubstr("identify.yaml:7: field 'columns.outputs[0].plus[0].scale': must be finite "
                        "and non-zero, got 0"));
  std::string unknown = RigidConfig();
  unknown.replace(unknown.find("{name: q, scale: 1.0, unit: rad}"), 32,
                  "{name: q, plus: [{name: q_offset}]}");
  const IdentifyConfig cu = ReadIdentifyConfig(Parse(unknown));
  EXPECT_THAT(InputErrorOf([&] { LoadDriveData(cu, kRigidLog); }), HasSubstr("q_offset"));
}

TEST(IdentifyWorkflow, TorsionModelsRejectEquationErrorAndRobotExport) {
  std::string text = RigidConfig();
  text.replace(text.find("kind: rigid"), 11, "kind: torsion");
  const std::string params =
      text.substr(text.find("parameters:"), text.find("estimator:") - text.find("parameters:"));
  text.replace(text.find(params), params.size(), "parameters:\n  I: 800\n  k_t: 4.0e5\n");
  std::string ee = text;
  ee.replace(ee.find("method: both"), 12, "method: equation_error");
  EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(ee)); }),
              HasSubstr("equation error is not available for the torsion model"));
  EXPECT_THAT(
      InputErrorOf([&] { ReadIdentifyConfig(Parse(text + "robot_export: {joint: joint2}\n")); }),
      HasSubstr("the torsion model has no drive parameters to export"));
  const IdentifyConfig c = ReadIdentifyConfig(Parse(text));
  EXPECT_EQ(c.model.kind, DriveKind::kTorsion);
  EXPECT_EQ(c.parameters.at("I").initial, 800.0);
  EXPECT_TRUE(c.parameters.at("I").fixed);
}

TEST(IdentifyWorkflow, UnknownColumnNamesTheLogAndColumn) {
  std::string text = RigidConfig();
  text.replace(text.find("name: q,"), 8, "name: q_load,");
  const IdentifyConfig c = ReadIdentifyConfig(Parse(text));
  const std::string m = InputErrorOf([&] { LoadDriveData(c, kRigidLog); });
  EXPECT_THAT(m, HasSubstr("rigid_drive.csv"));
  EXPECT_THAT(m, HasSubstr("q_load"));
  EXPECT_THAT(m, HasSubstr("t, u, q"));
}

TEST(IdentifyWorkflow, TooShortAndConstantInputLogs) {
  IdentifyConfig c = ReadIdentifyConfig(Parse(RigidConfig("", "preprocess: {end_s: 0.1}\n")));
  EXPECT_THAT(InputErrorOf([&] { LoadDriveData(c, kRigidLog); }),
              HasSubstr("too short: 101 samples (after cropping and decimation); at least 200 are "
                        "needed"));

  const fs::path dir = TempDir("constant");
  Log log = ReadLog(kRigidLog);
  log.SetColumn("u", Eigen::VectorXd::Constant(log.NumSamples(), 1.5));
  WriteLog(dir / "constant.csv", log);
  c = ReadIdentifyConfig(Parse(RigidConfig()));
  EXPECT_EQ(InputErrorOf([&] { LoadDriveData(c, dir / "constant.csv"); }),
            (dir / "constant.csv").string() +
                ": field 'u': the input is constant (1.5 in all 4000 samples); the experiment must "
                "excite the drive");
}

TEST(IdentifyWorkflow, MisspeltKeyIsAnError) {
  EXPECT_THAT(InputErrorOf(
                  [&] { ReadIdentifyConfig(Parse(RigidConfig("", "  shooting_intervall: 3\n"))); }),
              HasSubstr("unknown key 'estimator.shooting_intervall'"));
}

// The export replaces the drive section of the shipped robot file and is read
// back by the robot module's reader unchanged.
TEST(RobotExport, TwoStageDriveReadsBackThroughTheRobotParameterReader) {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoStage;
  ParameterSet p = DefaultParameters(m);
  Eigen::VectorXd v(p.size());
  using S = TwoStageDrive;
  v.setZero();
  v[S::kJm] = 4.1e-3;
  v[S::kDm] = 7e-4;
  v[S::kFmc] = 0.25;
  v[S::kN1] = 5.0;
  v[S::kKr1] = 4400.0;
  v[S::kDr1] = 5.5;
  v[S::kJi] = 1.1e-3;
  v[S::kDi] = 0.011;
  v[S::kFic] = 0.61;
  v[S::kN2] = 30.0;
  v[S::kKr2] = 3.9e6;
  v[S::kDr2] = 5000.0;
  v[S::kJl] = 800.0;
  v[S::kDl] = 17.0;
  v[S::kFlc] = 35.0;
  v[S::kGain] = 1.0;
  const std::string yaml = RobotDriveParameters(m, "joint2", v, Eigen::VectorXd::Zero(p.size()));
  const ConfigNode exported = ConfigNode::Parse(yaml, "robot_drive.yaml");

  nlohmann::json robot =
      ConfigNode::LoadFile(fs::path(ILC_SOURCE_DIR) / "data" / "robots" / "lcd_robot.yaml")
          .ToJson();
  robot["drives"]["joint2"] = exported["drives"]["joint2"].ToJson();
  const fs::path dir = TempDir("export");
  WriteYaml(dir / "robot.yaml", robot);
  const robot::RobotParameters r =
      robot::ReadRobotParameters(ConfigNode::LoadFile(dir / "robot.yaml"));
  const robot::DriveParameters& d = r.drives[1];
  EXPECT_DOUBLE_EQ(d.n1, 5.0);
  EXPECT_DOUBLE_EQ(d.n2, 30.0);
  EXPECT_DOUBLE_EQ(d.jm, 4.1e-3);
  EXPECT_DOUBLE_EQ(d.ji, 1.1e-3);
  EXPECT_DOUBLE_EQ(d.kr1, 4400.0);
  EXPECT_DOUBLE_EQ(d.dr1, 5.5);
  EXPECT_DOUBLE_EQ(d.kr2, 3.9e6);
  EXPECT_DOUBLE_EQ(d.dr2, 5000.0);
  EXPECT_DOUBLE_EQ(d.dm, 7e-4);
  EXPECT_DOUBLE_EQ(d.di, 0.011);
  EXPECT_DOUBLE_EQ(d.dl, 17.0);
  // Intermediate Coulomb friction folded into the motor: 0.25 + 0.61 / 5.
  EXPECT_DOUBLE_EQ(d.fmc, 0.25 + 0.61 / 5.0);
  EXPECT_DOUBLE_EQ(d.flc, 35.0);
  EXPECT_TRUE(exported["drives"].Has("joint2_std"));
}


// A fit that fails: the stiffness bounded below its true value ends on the
// bound. parameters.json is written and marked failed with one line naming
// the parameter and its config key, the solver's report goes to
// solver.log, and no robot export is written.
TEST(IdentifyWorkflow, FailedFitIsMarkedAndNotExported) {
  const fs::path out = TempDir("failed");
  const std::string config =
      "logs:\n"
      "  estimation: " + std::string(ILC_SOURCE_DIR "/tests/identification/data") + "/two_mass_drive.csv\n"
      "columns:\n"
      "  input: {name: u, unit: N m}\n"
      "  outputs:\n"
      "    - {name: theta_m, unit: rad}\n"
      "    - {name: theta_l, unit: rad}\n"
      "model:\n"
      "  kind: two_mass\n"
      "  friction_velocity_scale: 0.01\n"
      "parameters:\n"
      "  N: {value: 10, fixed: true}\n"
      "  J_m: 5.0e-3\n"
      "  d_m: {value: 2.0e-3, scale: 1.0e-3}\n"
      "  f_mc: 0.01\n"
      "  tau_m: {value: 0.0, scale: 0.01}\n"
      "  k_r: {value: 3000, upper: 4000}\n"
      "  d_r: 5\n"
      "estimator:\n"
      "  method: output_error\n"
      "  shooting_interval: 100\n"
      "  motor_equation_only: true\n"
      "  segments: 0\n"
      "robot_export: {joint: joint2}\n";
  const IdentifyConfig c = ReadIdentifyConfig(Parse(config));
  const IdentifyResult r = RunIdentify(c, out, {});
  EXPECT_THAT(r.failure, HasSubstr("parameter 'k_r' = 4000 N m/rad is at its bound (config "
                                   "parameters.k_r)"));
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "parameters.json"));
  EXPECT_EQ(j["status"].get<std::string>(), "failed");
  EXPECT_EQ(j["failure"].get<std::string>(), r.failure);
  EXPECT_FALSE(fs::exists(out / "robot_drive.yaml"));
  ASSERT_TRUE(fs::exists(out / "solver.log"));
  EXPECT_THAT(ReadTextFile(out / "solver.log"), HasSubstr("Solver Summary"));
  EXPECT_EQ(r.failure.find('\n'), std::string::npos);
}

// method: prediction_error is the penalised K-step method, named as such in
// parameters.json; output_error enforces the continuity and reports the
// continuation and the segment spread (4 segments by default).
TEST(IdentifyWorkflow, MethodsAndSegmentSpreadAreReported) {
  const fs::path out = TempDir("methods");
  const IdentifyConfig pe =
      ReadIdentifyConfig(Parse(RigidConfig("", "  continuity_weight: 1.0\n")));
  EXPECT_EQ(pe.output_error.continuity, Continuity::kEnforced);
  EXPECT_EQ(pe.output_error.segments, 4);
  std::string text = RigidConfig();
  text.replace(text.find("method: both"), 12, "method: prediction_error");
  const IdentifyConfig c = ReadIdentifyConfig(Parse(text));
  EXPECT_EQ(c.output_error.continuity, Continuity::kPenalty);
  const IdentifyResult r = RunIdentify(c, out, {});
  EXPECT_TRUE(r.failure.empty()) << r.failure;
  const nlohmann::json j = nlohmann::json::parse(ReadTextFile(out / "parameters.json"));
  EXPECT_EQ(j["status"].get<std::string>(), "ok");
  EXPECT_EQ(j["solver"]["output_error"]["method"].get<std::string>(), "prediction_error");
  EXPECT_EQ(j["solver"]["output_error"]["segments"]["count"].get<int>(), 4);
  EXPECT_GT(j["solver"]["output_error"]["segments"]["parameters"]["J"]["std"].get<double>(), 0.0);
  EXPECT_THAT(InputErrorOf([&] {
                ReadIdentifyConfig(Parse(RigidConfig("", "  segments: 1\n")));
              }),
              HasSubstr("field 'estimator.segments': expected 0 (off) or >= 2 segments, got 1"));
}

// The gear and controller blocks of the model: wrong combinations name the
// key.
TEST(IdentifyWorkflow, GearAndControllerKeysAreChecked) {
  std::string gear = RigidConfig();
  gear.replace(gear.find("  kind: rigid\n"), 14,
               "  kind: rigid\n  gear: {stiffness: cubic, hysteresis: dahl}\n");
  EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(gear)); }),
              HasSubstr("field 'model.gear': applies to kind: two_mass_gear only"));
  std::string pid = RigidConfig();
  pid.replace(pid.find("  kind: rigid\n"), 14,
              "  kind: rigid\n  controller: {kind: p, kp: 20, ki: 3}\n");
  EXPECT_THAT(InputErrorOf([&] { ReadIdentifyConfig(Parse(pid)); }),
              HasSubstr("a p controller takes kp only"));
  std::string ok = RigidConfig();
  ok.replace(ok.find("  kind: rigid\n"), 14,
             "  kind: rigid\n  controller: {kind: pid, kp: 20, ki: 20, kd: 1.4}\n");
  ok.replace(ok.find("method: both"), 12, "method: output_error");
  const IdentifyConfig c = ReadIdentifyConfig(Parse(ok));
  EXPECT_TRUE(c.model.controller.enabled);
  EXPECT_EQ(c.model.controller.kd, 1.4);
}

}  // namespace
}  // namespace ilc::studies
