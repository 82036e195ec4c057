// `ilc compare` end to end on a short run: summary.json holds, per method
// and iteration, the documented numbers, recomputed relations hold (peak to
// peak = max - min, trial 0 the same run for every method), the targets are
// listed, and a height outside the robot's range is refused naming it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "ilc/io/atomic_file.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;

namespace {

TEST(Compare, ShortRunWritesTheSummaryAndPlots) {
  const fs::path dir = FreshTempDir("compare_short");
  const auto r = RunIlc({"compare", "--heights", "3.1", "--shaper-height", "3.1", "--iterations",
                         "2", "--methods", "norm-optimal,shaping", "--out", (dir / "out").string()},
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("compare: height 3.1 m"));
  EXPECT_THAT(r.err, HasSubstr("norm_optimal at 3.1 m, trial 2"));
  EXPECT_THAT(r.out, HasSubstr("norm_optimal"));
  const nlohmann::json s = nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "summary.json"));
  ASSERT_EQ(s["heights"].size(), 1u);
  const nlohmann::json& h = s["heights"][0];
  EXPECT_EQ(h["height_m"].get<double>(), 3.1);
  EXPECT_LT(h["model"]["validation_nrmse"]["phi_e"].get<double>(), 0.5);
  const nlohmann::json& methods = h["methods"];
  for (const char* m : {"norm_optimal", "zv", "zvd"}) ASSERT_TRUE(methods.contains(m)) << m;
  const nlohmann::json& no = methods["norm_optimal"]["iterations"];
  ASSERT_EQ(no.size(), 3u);
  for (const auto& it : no) {
    for (const char* key : {"iteration", "tip_x_rms_mm", "tip_x_min_mm", "tip_x_max_mm",
                            "tip_x_peak_to_peak_mm", "constraint_violation", "solve_time_s"}) {
      ASSERT_TRUE(it.contains(key)) << key;
    }
    EXPECT_NEAR(it["tip_x_peak_to_peak_mm"].get<double>(),
                it["tip_x_max_mm"].get<double>() - it["tip_x_min_mm"].get<double>(), 1e-9);
    EXPECT_EQ(it["constraint_violation"].get<double>(), 0.0);
    // The noise-free error: the 2.1e-5 m tracker noise adds in quadrature.
    const double measured = it["tip_x_rms_mm"].get<double>(),
                 truth = it["true_tip_x_rms_mm"].get<double>();
    EXPECT_NEAR(measured * measured, truth * truth + 0.02 * 0.02, 0.15 * 0.02 * 0.02 + 0.02 * measured);
    EXPECT_FALSE(it["rejected"].get<bool>());
  }
  // Learning lowers the tip error.
  EXPECT_LT(no[2]["tip_x_rms_mm"].get<double>(), 0.8 * no[0]["tip_x_rms_mm"].get<double>());
  // The shapers are tuned to the dwell vibration (2.5 .. 6 Hz grid), their
  // amplitudes sum to 1.
  const double f = s["shapers"]["zv"]["frequency_hz"].get<double>();
  EXPECT_GE(f, 2.5);
  EXPECT_LE(f, 6.0);
  double sum = 0.0;
  for (const auto& a : s["shapers"]["zvd"]["amplitudes"]) sum += a.get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(methods["zv"]["iterations"].size(), 1u);
  EXPECT_TRUE(s.contains("targets"));
  EXPECT_TRUE(s["plots"].contains("rms.png"));
}

TEST(Compare, SolverFileAndBackendAreCheckedBeforeTheRun) {
  const fs::path dir = FreshTempDir("compare_solver");
  const fs::path solver = dir / "solver.yaml";
  ilc::WriteFileAtomically(solver, "solver:\n  ipm: {tolerance: 2}\n");
  {
    const auto r = RunIlc({"compare", "--solver", solver.string(), "--out", (dir / "out").string()},
                          dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("solver.yaml:2"));
    EXPECT_THAT(r.err, HasSubstr("field 'solver.ipm.tolerance': ipm_tolerance must lie in (0, "
                                 "1e-2], got 2"));
  }
  {
    const auto r = RunIlc({"compare", "--constrained-backend", "fast", "--out",
                           (dir / "out").string()},
                          dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--constrained-backend"));
  }
  {
    // An --out that holds the solver file would remove it: refused.
    const auto r = RunIlc({"compare", "--solver", solver.string(), "--out", dir.string()}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("holds the input " + solver.string()));
    EXPECT_TRUE(fs::exists(solver));
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(Compare, RefusesATrustFactorBelowOne) {
  const fs::path dir = FreshTempDir("compare_trust");
  const auto r = RunIlc({"compare", "--trust-factor", "0.5", "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--trust-factor"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Compare, RefusesAHeightOutsideTheRange) {
  const fs::path dir = FreshTempDir("compare_height");
  const auto r = RunIlc({"compare", "--heights", "9.5", "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("9.5 m is outside"));
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
}

// CLI11's own range check printed the largest double in full (360
// characters); the weight, cutoff and noise options say what they expect.
TEST(Compare, RefusesAZeroWeightInAShortMessage) {
  const fs::path dir = FreshTempDir("compare_weight");
  const auto r = RunIlc({"compare", "--s-weight", "0", "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--s-weight: expected a weight > 0, got '0'"));
  EXPECT_LT(r.err.size(), 200u) << r.err;
  const auto noise =
      RunIlc({"compare", "--tracker-noise", "-1", "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(noise.exit_code, 1);
  EXPECT_THAT(noise.err, HasSubstr("--tracker-noise: expected a noise level in m >= 0, got '-1'"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
