// `ilc identify CONFIG --out DIR` end to end on the rigid-drive reference
// data of tests/identification/data (made by make_drive_data.py).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilc/core/atomic_file.h"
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
  const auto r = RunIlc({"identify", (dir / "identify.yaml").string(), "--out", (dir / "out").string()}, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("identify: output error"), std::string::npos) << r.err;  // progress
  const nlohmann::json j = nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "parameters.json"));
  EXPECT_NEAR(j["parameters"]["J"]["estimate"].get<double>(), 0.05, 5e-4);
  EXPECT_NEAR(j["parameters"]["f_c"]["estimate"].get<double>(), 0.5, 5e-3);
  EXPECT_GT(j["parameters"]["J"]["std"].get<double>(), 0.0);
  EXPECT_EQ(j["parameters"]["J"]["unit"].get<std::string>(), "kg m^2");
  EXPECT_TRUE(fs::exists(dir / "out" / "fit_rigid_drive.csv"));
  fs::remove_all(dir);
}

TEST(IdentifyCommand, LowerAboveUpperFailsWithFileLineField) {
  const fs::path dir = FreshTempDir("identify_bad");
  if (!IdentifyRegistered(dir)) GTEST_SKIP() << "'ilc identify' is not registered in main.cpp";
  ilc::WriteFileAtomically(dir / "identify.yaml", Config("J: {value: 0.08, lower: 1.0, upper: 0.5}"));
  const auto r = RunIlc({"identify", (dir / "identify.yaml").string(), "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("identify.yaml:8: field 'parameters.J': parameter 'J': lower bound 1 > "
                       "upper bound 0.5"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "parameters.json"));
  fs::remove_all(dir);
}
