// The offline learning loop run by hand with the CLI: `ilc reproduce-paper`
// writes the design; `ilc simulate` runs trial 0, `ilc update` turns its log
// into the corrections of trial 1, `ilc simulate --corrections` runs trial
// 1 with them, and so on. Each trial's tip X RMS must be the one that
// `ilc reproduce-paper` reports for the same iteration: the study runs the
// same steps in memory (robot_study.h: Simulate -> SimulationLog ->
// UpdateLearningState -> CorrectionsLog -> the next trial's inputs), with
// tracker-noise seed seed + j for trial j, and the logs, corrections and
// states the commands exchange are written with round-trip precision.
// Also the refusals of --corrections: a file of another length or sampling,
// one without r_q1 / r_q2, and --corrections with --excite.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "ilc/io/atomic_file.h"
#include "ilc/io/log.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;

namespace {

nlohmann::json ReadJson(const fs::path& path) {
  return nlohmann::json::parse(ilc::ReadTextFile(path));
}

// Runs `ilc args...` in `dir` and expects success.
void RunOk(const std::vector<std::string>& args, const fs::path& dir) {
  const auto r = RunIlc(args, dir);
  ASSERT_EQ(r.exit_code, 0) << args[0] << ": " << r.err;
}

TEST(OfflineLoop, ThreeTrialsByHandMatchReproducePaper) {
  const fs::path dir = FreshTempDir("offline_loop");
  const std::string a = (dir / "A").string();
  RunOk({"reproduce-paper", "--iterations", "2", "--heights", "6.1", "--quiet", "--out", a}, dir);
  const nlohmann::json study = ReadJson(dir / "A" / "summary.json");
  ASSERT_EQ(study["iterations"].size(), 3u);
  const std::string design = (dir / "A" / "design.yaml").string();

  // DIR/<stem><j>, appended piece by piece: GCC 12 warns (-Wrestrict,
  // falsely) about "literal" + std::string&&.
  auto folder = [&](const char* stem, int j) {
    std::string name = stem;
    name += std::to_string(j);
    return dir / name;
  };
  // Trial j: seed 1 + j (RunRobotStudy), the corrections of update j.
  nlohmann::json trials[3];
  for (int j = 0; j < 3; ++j) {
    const fs::path trial = folder("trial", j);
    std::vector<std::string> simulate = {"simulate", "--quiet",     "--seed", std::to_string(1 + j),
                                         "--out",    trial.string()};
    const fs::path corrections = folder("u", j) / "corrections.csv";
    if (j > 0) {
      simulate.push_back("--corrections");
      simulate.push_back(corrections.string());
    }
    ASSERT_NO_FATAL_FAILURE(RunOk(simulate, dir));
    const nlohmann::json s = ReadJson(trial / "summary.json");
    trials[j] = s;
    if (j > 0) {
      EXPECT_EQ(s["options"]["corrections"].get<std::string>(),
                fs::absolute(corrections).lexically_normal().string());
    } else {
      EXPECT_FALSE(s["options"].contains("corrections"));
    }
    if (j == 2) break;
    std::vector<std::string> update = {"update",   "--quiet",
                                       "--design", design,
                                       "--log",    (trial / "log.csv").string(),
                                       "--out",    folder("u", j + 1).string()};
    if (j > 0) {
      update.push_back("--state");
      update.push_back((folder("u", j) / "state.json").string());
    }
    ASSERT_NO_FATAL_FAILURE(RunOk(update, dir));
  }
  // The same binary computes the same run from the same inputs: equal to
  // the last bit.
  for (int j = 0; j < 3; ++j) {
    for (const char* key : {"tip_x_rms_mm", "tip_x_min_mm", "tip_x_max_mm", "base_x_rms_mm"}) {
      EXPECT_EQ(trials[j][key].get<double>(), study["iterations"][j][key].get<double>())
          << "trial " << j << ", " << key;
    }
  }
  // The corrections act: the first update removes most of the error (2.19
  // -> 0.78 mm at 6.1 m, README.md).
  EXPECT_LT(trials[1]["tip_x_rms_mm"].get<double>(), 0.5 * trials[0]["tip_x_rms_mm"].get<double>());
  fs::remove_all(dir);
}

TEST(OfflineLoop, CorrectionsThatDoNotFitTheTaskAreRefused) {
  const fs::path dir = FreshTempDir("offline_loop_bad");
  const std::string out = (dir / "out").string();
  auto write = [&](const std::string& name, int samples, double ts, bool both) {
    const ilc::Log log = [&] {
      ilc::Log l = ilc::Log::WithUniformTime(samples, ts, 0.0, "t");
      l.AddColumn("r_q1", "rad", Eigen::VectorXd::Zero(samples));
      if (both) l.AddColumn("r_q2", "rad", Eigen::VectorXd::Zero(samples));
      return l;
    }();
    const fs::path path = dir / name;
    ilc::WriteLog(path, log);
    return path.string();
  };
  // The shipped task: 5.2 s at 1 kHz (docs/robot.md, Task).
  {
    const auto r = RunIlc({"simulate", "--quiet", "--out", out, "--corrections",
                           write("short.csv", 1000, 1e-3, true)},
                          dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("short.csv"));
    EXPECT_THAT(r.err, HasSubstr("1000 samples; expected the reference corrections"));
    EXPECT_THAT(r.err, HasSubstr("5201 samples at 0.001 s"));
  }
  {
    const auto r = RunIlc(
        {"simulate", "--quiet", "--out", out, "--corrections", write("slow.csv", 5201, 2e-3, true)},
        dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("slow.csv"));
    EXPECT_THAT(r.err, HasSubstr("sample time 0.002 s"));
  }
  {
    const auto r = RunIlc(
        {"simulate", "--quiet", "--out", out, "--corrections", write("one.csv", 5201, 1e-3, false)},
        dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("one.csv"));
    EXPECT_THAT(r.err, HasSubstr("field 'r_q2': no such column"));
  }
  {
    const auto r = RunIlc({"simulate", "--quiet", "--out", out, "--excite", "1", "--corrections",
                           write("ok.csv", 5201, 1e-3, true)},
                          dir);
    EXPECT_EQ(r.exit_code, 1);  // a usage error
    EXPECT_THAT(r.err, HasSubstr("--excite excludes --corrections"));
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
