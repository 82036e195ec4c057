// `ilc simulate` end to end: the Joint 6 task at the top position against
// the calibration ranges of docs/robot.md, Calibration, the log read
// back and its numbers recomputed, the options recorded, an excitation run,
// the seed, and every refusal (height, joint, parameter file, overwriting
// an input, options that need --excite).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ilc/io/atomic_file.h"
#include "ilc/io/log.h"
#include "ilc/plot/plot.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/vibration.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;

namespace {

const std::string kParams = ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml";

nlohmann::json ReadJson(const fs::path& path) {
  return nlohmann::json::parse(ilc::ReadTextFile(path));
}

double Rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / v.size()); }

TEST(Simulate, JointSixTaskAtTheTopMatchesTheCalibration) {
  const fs::path dir = FreshTempDir("simulate_top");
  const auto r = RunIlc({"simulate", "--out", (dir / "out").string()}, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Progress on stderr, the summary on stdout.
  EXPECT_THAT(r.err, HasSubstr("simulate: "));
  EXPECT_THAT(r.err, HasSubstr("samples"));
  EXPECT_THAT(r.out, HasSubstr("Joint 6 task at 6.1 m"));
  EXPECT_THAT(r.out, HasSubstr("tip X error"));
  EXPECT_THAT(r.out, HasSubstr("log.csv"));

  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  for (const char* key : {"tip_x_rms_mm", "tip_x_min_mm", "tip_x_max_mm", "dominant_frequency_hz",
                          "torsional_mode_hz", "phi_e_twist_correlation", "base_x_rms_mm",
                          "real_time_factor", "samples", "options"})
    ASSERT_TRUE(s.contains(key)) << key << " missing in\n" << s.dump(2);
  const double lo = s["tip_x_min_mm"], hi = s["tip_x_max_mm"], rms = s["tip_x_rms_mm"];
  EXPECT_GE(lo, -8.0);
  EXPECT_LE(lo, -6.0);
  EXPECT_GE(hi, 1.0);
  EXPECT_LE(hi, 3.0);
  EXPECT_GE(rms, 1.5);
  EXPECT_LE(rms, 2.5);
  EXPECT_LT(s["dominant_frequency_hz"].get<double>(), 2.0);
  EXPECT_GT(s["dominant_frequency_hz"].get<double>(), 0.0);
  EXPECT_GE(s["torsional_mode_hz"].get<double>(), 3.0);
  EXPECT_LE(s["torsional_mode_hz"].get<double>(), 4.0);
  EXPECT_GE(s["phi_e_twist_correlation"].get<double>(), 0.98);
  EXPECT_GT(s["real_time_factor"].get<double>(), 0.0);
  const nlohmann::json& o = s["options"];
  EXPECT_EQ(o["mode"], "task");
  EXPECT_EQ(o["task"], "j6");
  EXPECT_EQ(o["height_m"].get<double>(), 6.1);
  EXPECT_EQ(o["payload"], "on");
  EXPECT_EQ(o["seed"].get<int>(), 1);
  EXPECT_EQ(o["tracker_noise_m"].get<double>(), 20e-6);
  EXPECT_EQ(fs::path(o["params"].get<std::string>()), fs::path(kParams).lexically_normal());

  // The log: the documented columns, and the summary recomputed from it.
  const ilc::Log log = ilc::ReadLog(dir / "out" / "log.csv");
  EXPECT_EQ(log.names(), ilc::robot::SimulationLogColumns());
  EXPECT_EQ(log.NumSamples(), s["samples"].get<Eigen::Index>());
  EXPECT_NEAR(log.SampleTime(), 1e-3, 1e-12);
  const Eigen::VectorXd e_mm = (log.Column("tip_ref_x") - log.Column("tip_x")) * 1e3;
  EXPECT_NEAR(Rms(e_mm), rms, 1e-9);
  EXPECT_NEAR(e_mm.minCoeff(), lo, 1e-9);
  EXPECT_NEAR(e_mm.maxCoeff(), hi, 1e-9);
  const Eigen::VectorXd b_mm = (log.Column("base_ref_x") - log.Column("base_x")) * 1e3;
  EXPECT_NEAR(Rms(b_mm), s["base_x_rms_mm"].get<double>(), 1e-9);
  // The wrist extends from -1.0 to 1.8 m: b6 = acos(e / 2) (a = 1 m).
  EXPECT_NEAR(log.Column("q_l6").minCoeff(), std::acos(0.9), 2e-3);
  EXPECT_NEAR(log.Column("q_l6")(0), std::acos(-0.5), 2e-3);
  EXPECT_EQ(log.Unit("q_l1"), "m");
  EXPECT_EQ(log.Unit("tau_3"), "N m");

  if (!ilc::FindGnuplot().empty()) {
    EXPECT_GT(fs::file_size(dir / "out" / "figure4.png"), 1000u);
    EXPECT_GT(fs::file_size(dir / "out" / "figure4.svg"), 1000u);
    EXPECT_EQ(s["plots"]["figure4_png"], "written");
  }
  fs::remove_all(dir);
}

TEST(Simulate, LowerHeightWithoutPayloadVibratesLessAndRecordsTheOptions) {
  const fs::path dir = FreshTempDir("simulate_low");
  const auto r = RunIlc(
      {"simulate", "--height", "1.6", "--payload", "off", "--task", "j5", "--seed", "7",
       "--tracker-noise", "0", "--params", kParams, "--quiet", "--out", (dir / "out").string()},
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");  // --quiet: no progress
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  const nlohmann::json& o = s["options"];
  EXPECT_EQ(o["task"], "j5");
  EXPECT_EQ(o["height_m"].get<double>(), 1.6);
  EXPECT_EQ(o["payload"], "off");
  EXPECT_EQ(o["seed"].get<int>(), 7);
  EXPECT_EQ(o["tracker_noise_m"].get<double>(), 0.0);
  // At 1.6 m the tip error is well below the top position's 1.5 mm RMS.
  EXPECT_LT(s["tip_x_rms_mm"].get<double>(), 1.0);
  // The Joint 5 arm moves, the Joint 6 arm stays retracted.
  const ilc::Log log = ilc::ReadLog(dir / "out" / "log.csv");
  EXPECT_NEAR(log.Column("q_l5").minCoeff(), std::acos(0.9), 2e-3);
  EXPECT_NEAR(log.Column("q_l6").maxCoeff() - log.Column("q_l6").minCoeff(), 0.0, 1e-3);
  fs::remove_all(dir);
}

TEST(Simulate, ExcitationRunFollowsTheMultisineOnItsJoint) {
  const fs::path dir = FreshTempDir("simulate_excite");
  const double amplitude = 2e-3;
  const auto r =
      RunIlc({"simulate",    "--excite",     "2",       "--signal",   "multisine",
              "--amplitude", "0.002",        "--f-min", "0.5",        "--f-max",
              "2",           "--components", "3",       "--duration", "4",
              "--ramp",      "0.5",          "--quiet", "--out",      (dir / "out").string()},
             dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("multisine excitation of joint 2"));
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  EXPECT_EQ(s["options"]["mode"], "excitation");
  const nlohmann::json& e = s["options"]["excitation"];
  EXPECT_EQ(e["joint"].get<int>(), 2);
  EXPECT_EQ(e["signal"], "multisine");
  EXPECT_EQ(e["multisine_components"].get<int>(), 3);
  EXPECT_EQ(e["duration_s"].get<double>(), 4.0);
  const ilc::Log log = ilc::ReadLog(dir / "out" / "log.csv");
  EXPECT_EQ(log.NumSamples(), 4001);
  EXPECT_EQ(log.names(), ilc::robot::SimulationLogColumns());
  // Below 2 Hz the servo tracks: Joint 2's load angle follows the
  // multisine the library builds for the same options, with its RMS within
  // a few per cent.
  const ilc::robot::RobotParameters p =
      ilc::robot::ReadRobotParameters(ilc::ConfigNode::LoadFile(kParams));
  ilc::robot::ExcitationOptions x;
  x.joint = 2;
  x.signal = ilc::robot::ExcitationOptions::Signal::kMultisine;
  x.amplitude = amplitude;
  x.f_min_hz = 0.5;
  x.f_max_hz = 2.0;
  x.multisine_components = 3;
  x.duration_s = 4.0;
  x.ramp_s = 0.5;
  const ilc::robot::Reference ref =
      ilc::robot::BuildExcitationReference(ilc::robot::RobotModel(p, true), x);
  ASSERT_EQ(ref.samples(), log.NumSamples());
  const Eigen::VectorXd wanted = ref.q.col(ilc::robot::kTh2);
  const Eigen::VectorXd got = log.Column("q_l2");
  const double rms_wanted = Rms(wanted.array() - wanted(0));
  EXPECT_GT(rms_wanted, 0.5 * amplitude / std::sqrt(2.0));
  EXPECT_NEAR(Rms(got.array() - got(0)) / rms_wanted, 1.0, 0.05);
  EXPECT_GT(ilc::robot::Correlation(got, wanted), 0.97);
  // What remains is mostly the servo's phase lag (about 0.17 of the RMS).
  EXPECT_LT(Rms(got - wanted), 0.3 * rms_wanted);
  // The other drives hold their posture.
  const Eigen::VectorXd q1 = log.Column("q_l1");
  EXPECT_LT(q1.maxCoeff() - q1.minCoeff(), 0.05 * amplitude);
  fs::remove_all(dir);
}

// --link-counts / --link-resolution quantise the log's q_l columns.
TEST(Simulate, LinkEncodersQuantiseTheLoadColumns) {
  const fs::path dir = FreshTempDir("simulate_link");
  const auto r = RunIlc({"simulate", "--excite", "2", "--duration", "1", "--link-counts",
                         "8388608", "--link-resolution", "5e-7", "--quiet", "--out",
                         (dir / "out").string()},
                        dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = ReadJson(dir / "out" / "summary.json");
  EXPECT_EQ(s["options"]["link_encoder_counts_per_rev"].get<double>(), 8388608.0);
  EXPECT_EQ(s["options"]["link_scale_resolution_m"].get<double>(), 5e-7);
  const ilc::Log log = ilc::ReadLog(dir / "out" / "log.csv");
  for (const char* c : {"q_l1", "q_l2", "q_l6"}) {
    const double step = std::string(c) == "q_l1" ? 5e-7 : 2 * M_PI / 8388608.0;
    const Eigen::ArrayXd counts = log.Column(c).array() / step;
    EXPECT_LT((counts - counts.round()).abs().maxCoeff(), 1e-4) << c;
  }
  const auto bad = RunIlc({"simulate", "--excite", "2", "--link-counts", "-1", "--out",
                           (dir / "bad").string()},
                          dir);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.err, HasSubstr("--link-counts"));
  fs::remove_all(dir);
}

TEST(Simulate, TheOutputFolderIsReplacedWholeOrNotAtAll) {
  // A successful run replaces the folder's whole contents (a file of an
  // earlier run disappears); a failed one leaves them exactly as they were.
  const fs::path dir = FreshTempDir("simulate_replace");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  ilc::WriteFileAtomically(out / "stale.txt", "an earlier run\n");
  const std::vector<std::string> run = {"simulate", "--excite", "2",     "--duration",
                                        "1",        "--quiet",  "--out", out.string()};
  const auto ok = RunIlc(run, dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_FALSE(fs::exists(out / "stale.txt"));
  const std::string log = ilc::ReadTextFile(out / "log.csv");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(out)) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"figure4.png", "figure4.svg", "log.csv",
                                             "summary.json"}));
  // Bad corrections: refused after the folder was named, nothing changes.
  ilc::WriteFileAtomically(dir / "bad.csv", "t,r_q1,r_q2\n0,0,0\n");
  const auto bad =
      RunIlc({"simulate", "--quiet", "--out", out.string(), "--corrections",
              (dir / "bad.csv").string()},
             dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(ilc::ReadTextFile(out / "log.csv"), log);
  // No staging folder is left beside it.
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".out.staging"), std::string::npos)
        << e.path();
  }
  fs::remove_all(dir);
}

TEST(Simulate, TheSeedSelectsTheTrackerNoise) {
  const fs::path dir = FreshTempDir("simulate_seed");
  const std::vector<std::string> base = {"simulate", "--excite", "1",       "--duration", "0.5",
                                         "--ramp",   "0.1",      "--quiet", "--out"};
  auto run = [&](const std::string& seed, const std::string& out) {
    std::vector<std::string> args = base;
    args.push_back((dir / out).string());
    args.push_back("--seed");
    args.push_back(seed);
    const auto r = RunIlc(args, dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return ilc::ReadLog(dir / out / "log.csv");
  };
  const ilc::Log a = run("3", "a"), b = run("3", "b"), c = run("4", "c");
  EXPECT_EQ(a.data(), b.data());
  const Eigen::VectorXd d = a.Column("tip_x") - c.Column("tip_x");
  // Two independent noise draws of sigma 20 um differ by sigma sqrt(2).
  EXPECT_NEAR(Rms(d), 20e-6 * std::sqrt(2.0), 3e-6);
  fs::remove_all(dir);
}

TEST(Simulate, BadOptionsAreRefusedWithClearMessages) {
  const fs::path dir = FreshTempDir("simulate_bad");
  const std::string out = (dir / "out").string();
  {
    const auto r = RunIlc({"simulate", "--height", "7", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--height 7 m is outside [1.6, 6.1] m"));
  }
  {
    const auto r = RunIlc({"simulate", "--height", "1.5", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--height 1.5 m is outside [1.6, 6.1] m"));
  }
  {
    const auto r = RunIlc({"simulate", "--excite", "7", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("expected a joint number in 1..6, got '7'"));
  }
  {
    const auto r = RunIlc({"simulate", "--excite", "0", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("1..6"));
  }
  {
    const auto r = RunIlc({"simulate", "--signal", "chirp", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--excite"));
  }
  {
    const auto r = RunIlc({"simulate", "--excite", "1", "--task", "j5", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("excludes"));
  }
  {
    const auto r = RunIlc({"simulate", "--payload", "maybe", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--payload"));
  }
  {
    const auto r =
        RunIlc({"simulate", "--excite", "1", "--f-min", "5", "--f-max", "2", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--f-min 5 Hz must be below --f-max 2 Hz"));
  }
  {
    const auto r = RunIlc({"simulate", "--excite", "6", "--extension", "2.5", "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--extension 2.5 m is out of the arm's reach, |e| <= 2 m"));
  }
  {
    const fs::path missing = dir / "missing.yaml";
    const auto r = RunIlc({"simulate", "--params", missing.string(), "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr(missing.string()));
    EXPECT_THAT(r.err, HasSubstr("cannot read"));
  }
  {
    // A bad value: the message names the file, the line and the field.
    std::string text = ilc::ReadTextFile(kParams);
    const std::string key = "kr2: ";
    const std::size_t joint2 = text.find("joint2:");
    ASSERT_NE(joint2, std::string::npos);
    const std::size_t at = text.find(key, joint2);
    ASSERT_NE(at, std::string::npos);
    const std::size_t end = text.find_first_of(",}\n", at);
    text.replace(at + key.size(), end - at - key.size(), "-1");
    const fs::path bad = dir / "bad.yaml";
    ilc::WriteFileAtomically(bad, text);
    const std::size_t line = 1 + std::count(text.begin(), text.begin() + at, '\n');
    const auto r = RunIlc({"simulate", "--params", bad.string(), "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr(bad.string() + ":" + std::to_string(line) +
                                 ": field 'drives.joint2.kr2'"));
  }
  {
    // A misspelt top-level key.
    const fs::path bad = dir / "extra.yaml";
    ilc::WriteFileAtomically(bad, ilc::ReadTextFile(kParams) + "\ntorsoin: {}\n");
    const auto r = RunIlc({"simulate", "--params", bad.string(), "--out", out}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("torsoin"));
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  {
    // The parameter file where the log would go is never overwritten.
    fs::create_directories(dir / "in");
    const fs::path params = dir / "in" / "log.csv";
    fs::copy_file(kParams, params);
    const std::string before = ilc::ReadTextFile(params);
    const auto r =
        RunIlc({"simulate", "--params", params.string(), "--out", (dir / "in").string()}, dir);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, HasSubstr("--out " + (dir / "in").string() + " holds the input " +
                                 params.string()));
    EXPECT_EQ(ilc::ReadTextFile(params), before);
    EXPECT_FALSE(fs::exists(dir / "in" / "summary.json"));
  }
  fs::remove_all(dir);
}

}  // namespace
