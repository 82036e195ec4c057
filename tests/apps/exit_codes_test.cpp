// Exit codes of the `ilc` command (apps/exit_codes.h, docs/exit-codes.md):
// each code on a case that produces it, with what the run left behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "ilc/io/atomic_file.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;

namespace {

const fs::path kExamples = fs::path(ILC_SOURCE_DIR) / "examples" / "lti";

// The shipped non-minimum-phase example with `law` in place of its own.
fs::path SandboxConfig(const fs::path& dir, const std::string& law) {
  std::string text = ilc::ReadTextFile(kExamples / "nmp_norm_optimal.yaml");
  text = text.substr(0, text.find("law:")) + law;
  const std::string reference = (kExamples / "nmp_reference.csv").string();
  text.replace(text.find("nmp_reference.csv"), std::string("nmp_reference.csv").size(), reference);
  const fs::path path = dir / "sandbox.yaml";
  ilc::WriteFileAtomically(path, text);
  return path;
}

TEST(ExitCodes, SuccessIsZero) {
  const fs::path dir = FreshTempDir("exit_ok");
  const auto r = RunIlc({"lti", (kExamples / "nmp_norm_optimal.yaml").string(), "--out",
                         (dir / "out").string(), "--quiet"},
                        dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(ExitCodes, BadOptionOrUsageIsOne) {
  const fs::path dir = FreshTempDir("exit_usage");
  EXPECT_EQ(RunIlc({"lti", "--bogus"}, dir).exit_code, 1);
  EXPECT_EQ(RunIlc({"no-such-command"}, dir).exit_code, 1);
  EXPECT_EQ(RunIlc({}, dir).exit_code, 1);
  // A configuration that is invalid: bad input, also 1.
  const fs::path bad = SandboxConfig(dir, "law:\n  type: norm-optimal\n  Q: -1\n  R: 0\n  S: 0\n");
  const auto r = RunIlc({"lti", bad.string(), "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(ExitCodes, InfeasibleConstrainedLawIsTwoAndItsSummarySaysSo) {
  // An output bound of 100 with inputs within +-0.001: no input meets it,
  // Ipopt reports the problem infeasible and the law fails in trial 1.
  const fs::path dir = FreshTempDir("exit_infeasible");
  const fs::path config = SandboxConfig(
      dir,
      "law:\n  type: constrained-norm-optimal\n  Q: 1\n  R: 0\n  S: 0.001\n"
      "  u_min: -0.001\n  u_max: 0.001\n  y_min: [100]\n");
  const fs::path out = dir / "out";
  const auto r = RunIlc({"lti", config.string(), "--out", out.string(), "--quiet"}, dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("ilc lti: error: "));
  EXPECT_THAT(r.err, HasSubstr("law failed"));
  ASSERT_TRUE(fs::exists(out / "summary.json")) << r.err;
  const auto summary = nlohmann::json::parse(ilc::ReadTextFile(out / "summary.json"));
  EXPECT_EQ(summary["termination"], "law failed");
  EXPECT_LT(summary["trials_run"].get<int>(), 20);
}

TEST(ExitCodes, FailedEstimationIsTwoAndWritesOnlyTheFailedSummary) {
  // A rigid drive started at J = 1e-12 kg m^2 (the smallest starting
  // inertia the config accepts; 1e-300 is refused at its key): the
  // simulated output is not finite at the first evaluation and Ceres ends
  // with FAILURE.
  const fs::path dir = FreshTempDir("exit_identify");
  const std::string log =
      std::string(ILC_SOURCE_DIR) + "/tests/identification/data/rigid_drive.csv";
  ilc::WriteFileAtomically(dir / "identify.yaml",
                           "logs:\n  estimation: " + log +
                               "\ncolumns:\n  input: u\n  outputs: [{name: q, unit: rad}]\n"
                               "model: {kind: rigid, friction_velocity_scale: 0.01}\n"
                               "parameters:\n  J: {value: 1e-12, lower: 0.0}\n  d: 0.1\n"
                               "  f_c: 0.2\n  tau_0: {value: 0.0, scale: 1.0}\n"
                               "estimator: {method: output_error, shooting_interval: 100}\n");
  const fs::path out = dir / "out";
  const auto r = RunIlc({"identify", (dir / "identify.yaml").string(), "--out", out.string(),
                         "--quiet"},
                        dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("ilc identify: error: "));
  EXPECT_THAT(r.err, HasSubstr("non-finite model residuals at the starting values"));
  ASSERT_TRUE(fs::exists(out / "parameters.json")) << r.err;
  const auto j = nlohmann::json::parse(ilc::ReadTextFile(out / "parameters.json"));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["failed"], true);
  EXPECT_EQ(j["solver"]["output_error"]["termination"], "failure");
  EXPECT_FALSE(fs::exists(out / "fit_rigid_drive.csv"));  // no predictions from a failed fit
}

TEST(ExitCodes, UnwritableOutIsThree) {
  // --out below a regular file: the folder cannot be created.
  const fs::path dir = FreshTempDir("exit_unwritable");
  ilc::WriteFileAtomically(dir / "plain", "not a folder\n");
  const auto lti = RunIlc({"lti", (kExamples / "nmp_norm_optimal.yaml").string(), "--out",
                           (dir / "plain" / "out").string(), "--quiet"},
                          dir);
  EXPECT_EQ(lti.exit_code, 3) << lti.err;
  EXPECT_THAT(lti.err, HasSubstr((dir / "plain").string()));
  // --out naming the file itself.
  const auto file = RunIlc({"lti", (kExamples / "nmp_norm_optimal.yaml").string(), "--out",
                            (dir / "plain").string(), "--quiet"},
                           dir);
  EXPECT_EQ(file.exit_code, 3) << file.err;
  EXPECT_EQ(ilc::ReadTextFile(dir / "plain"), "not a folder\n");
}

}  // namespace
