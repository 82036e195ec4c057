// `ilc lti`: the shipped non-minimum-phase norm-optimal example end to end
// (summary.json against the reference it was given and the monotonicity
// theorem, errors.csv, the plot, progress on stderr), a bad
// configuration's message, and a diverged run's folder (summary.json marked
// failed with where it diverged, the finite trials in the logs, exit 2).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "ilc/io/atomic_file.h"
#include "ilc/io/log.h"
#include "ilc/plot/plot.h"
#include "run_command.h"

namespace fs = std::filesystem;
using ilc::testing::FreshTempDir;
using ilc::testing::RunIlc;
using ::testing::HasSubstr;

namespace {

const fs::path kExamples = fs::path(ILC_SOURCE_DIR) / "examples" / "lti";

TEST(LtiCommand, NormOptimalExampleWritesSummaryErrorsAndPlot) {
  const fs::path dir = FreshTempDir("lti_nmp");
  const fs::path out = dir / "out";
  const auto run =
      RunIlc({"lti", (kExamples / "nmp_norm_optimal.yaml").string(), "--out", out.string()}, dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.err.find("lti: 20/20 trials"), std::string::npos) << run.err;
  EXPECT_NE(run.out.find("norm-optimal: 20 trials"), std::string::npos) << run.out;

  const nlohmann::json summary = nlohmann::json::parse(ilc::ReadTextFile(out / "summary.json"));
  EXPECT_EQ(summary["law"]["type"], "norm-optimal");
  EXPECT_EQ(summary["termination"], "completed");
  const auto norms = summary["error_norms"].get<std::vector<double>>();
  const auto rms = summary["error_rms"].get<std::vector<double>>();
  ASSERT_EQ(norms.size(), 20u);
  ASSERT_EQ(rms.size(), 20u);
  ASSERT_EQ(summary["solver"]["updates"].size(), 19u);

  // Trial 0 is uncorrected and the reference drives no input: e_0 = r.
  const ilc::Log reference = ilc::ReadLog(kExamples / "nmp_reference.csv");
  const double r_norm = reference.Column("y").norm();
  EXPECT_NEAR(norms[0], r_norm, 1e-12 * r_norm);
  const double n = static_cast<double>(reference.NumSamples());
  for (std::size_t j = 0; j < norms.size(); ++j) {
    EXPECT_NEAR(rms[j], norms[j] / std::sqrt(n), 1e-14 * norms[0]);
    // Norm-optimal ILC with R = 0 on the nominal plant: non-increasing.
    if (j > 0) {
      EXPECT_LE(norms[j], norms[j - 1] * (1 + 1e-12)) << j;
    }
  }
  EXPECT_LT(norms.back(), 0.2 * norms.front());

  const ilc::Log errors = ilc::ReadLog(out / "errors.csv");
  EXPECT_LT((errors.Column("e_first_0") - reference.Column("y")).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(errors.Column("e_last_0").norm(), norms.back(), 1e-12 * norms[0]);
  EXPECT_TRUE(fs::exists(out / "corrections.csv"));
  if (!ilc::FindGnuplot().empty()) {
    EXPECT_EQ(summary["plot"]["status"], "written");
    EXPECT_GT(fs::file_size(out / "errors.png"), 1000u);
  }
  fs::remove_all(dir);
}

TEST(LtiCommand, PlantInverseAndPdExamplesConverge) {
  for (const char* name : {"msd_plant_inverse.yaml", "coupled_pd.yaml"}) {
    const fs::path dir = FreshTempDir(std::string("lti_") + name);
    const auto run =
        RunIlc({"lti", (kExamples / name).string(), "--out", (dir / "out").string(), "-q"}, dir);
    ASSERT_EQ(run.exit_code, 0) << name << ": " << run.err;
    EXPECT_EQ(run.err, "");  // --quiet: no progress, no plot warning
    const nlohmann::json summary =
        nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "summary.json"));
    const auto norms = summary["error_norms"].get<std::vector<double>>();
    EXPECT_LT(norms.back(), 1e-2 * norms.front()) << name;
    fs::remove_all(dir);
  }
}

TEST(LtiCommand, SuspiciousConfigurationsAreWarnedAbout) {
  // Valid but most likely not meant: on stderr and in summary.json.
  const fs::path dir = FreshTempDir("lti_warn");
  ilc::WriteFileAtomically(dir / "ref.csv", "y\n0\n1\n2\n3\n");
  const std::string plant =
      "plant:\n  A: [[0.5]]\n  B: [[1]]\n  C: [[1]]\n  Ts: 0.1\n"
      "reference: ref.csv\nreference_inputs: []\ncorrection_inputs: [0]\n";
  ilc::WriteFileAtomically(dir / "pd.yaml", plant + "trials: 1\nlaw: {type: pd, kp: 1, preview: 4}\n");
  const auto run =
      RunIlc({"lti", (dir / "pd.yaml").string(), "--out", (dir / "out").string(), "-q"}, dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("ilc lti: warning: " + (dir / "pd.yaml").string() +
                                 ": trials = 1: only the uncorrected trial runs"));
  EXPECT_THAT(run.err, HasSubstr("law.preview = 4 samples is not shorter than the trial's 4 "
                                 "samples: the PD law changes no input"));
  const nlohmann::json summary =
      nlohmann::json::parse(ilc::ReadTextFile(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["warnings"].size(), 2u);
  ilc::WriteFileAtomically(dir / "gain.yaml",
                           plant + "trials: 3\nlaw: {type: plant-inverse, learning_gain: 1e300}\n");
  const auto gain =
      RunIlc({"lti", (dir / "gain.yaml").string(), "--out", (dir / "out2").string(), "-q"}, dir);
  EXPECT_THAT(gain.err, HasSubstr("law.learning_gain = 1e+300 >= 2: |1 - g| >= 1"));
  fs::remove_all(dir);
}

TEST(LtiCommand, BadConfigurationNamesFileLineAndField) {
  const fs::path dir = FreshTempDir("lti_bad");
  ilc::WriteFileAtomically(dir / "ref.csv", "y\n0\n1\n2\n");
  ilc::WriteFileAtomically(dir / "lti.yaml",
                           "plant:\n"
                           "  A: [[0.5]]\n"
                           "  B: [[1]]\n"
                           "  C: [[1]]\n"
                           "  Ts: 0.1\n"
                           "reference: ref.csv\n"
                           "reference_inputs: []\n"
                           "correction_inputs: [0]\n"
                           "trials: 3\n"
                           "law: {type: gradient, stepp: 1}\n");
  const auto run =
      RunIlc({"lti", (dir / "lti.yaml").string(), "--out", (dir / "out").string()}, dir);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("ilc lti: error: "), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("lti.yaml:10: unknown key 'law.stepp' (did you mean 'step'?)"),
            std::string::npos)
      << run.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  fs::remove_all(dir);
}

// A law the configuration allows but the plant makes impossible is refused
// in the configuration's keys and line, not in the design layer's names.
TEST(LtiCommand, SingularPlantIsRefusedInConfigurationKeys) {
  const fs::path dir = FreshTempDir("lti_singular");
  fs::copy_file(kExamples / "nmp_reference.csv", dir / "nmp_reference.csv");
  std::string text = ilc::ReadTextFile(kExamples / "nmp_norm_optimal.yaml");
  const auto replace = [](std::string s, const std::string& from, const std::string& to) {
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? s : s.replace(at, from.size(), to);
  };
  // R = S = 0 and D = 0 on the non-minimum-phase plant: G^T Q G is
  // numerically singular (its zero at 1.5 makes the lifted G's smallest
  // singular value ~ 1.5^-300).
  const std::string singular =
      replace(replace(text, "S: 0.001", "S: 0"), "backend: riccati", "backend: dense-reference");
  ilc::WriteFileAtomically(dir / "singular.yaml", singular);
  const auto run = RunIlc(
      {"lti", (dir / "singular.yaml").string(), "--out", (dir / "out").string(), "-q"}, dir);
  EXPECT_EQ(run.exit_code, 1) << run.err;
  // The law block starts on line 18 of the example (its key on 17).
  EXPECT_THAT(run.err, HasSubstr("singular.yaml:18: field 'law.R': law.R and law.S are 0 and the "
                                 "plant has no feedthrough (D = 0): G^T Q G is singular"));
  EXPECT_THAT(run.err, HasSubstr("set law.S or law.R > 0"));
  for (const char* internal : {"NormOptimalIlc", "LiftedSystem", "::", "Weights"}) {
    EXPECT_THAT(run.err, ::testing::Not(HasSubstr(internal))) << run.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));

  // B = 0: no output depends on the input; said with the trial's length
  // (the reference's 300 samples) and the plant's keys.
  ilc::WriteFileAtomically(dir / "b0.yaml",
                           replace(text, "B: [[1], [0], [0]]", "B: [[0], [0], [0]]"));
  const auto b0 =
      RunIlc({"lti", (dir / "b0.yaml").string(), "--out", (dir / "out").string(), "-q"}, dir);
  EXPECT_EQ(b0.exit_code, 1) << b0.err;
  EXPECT_THAT(b0.err, HasSubstr("no output of the 300-sample trial depends on the correction "
                                "inputs"));
  EXPECT_THAT(b0.err, HasSubstr("check B, C, D and correction_inputs"));
  EXPECT_THAT(b0.err, ::testing::Not(HasSubstr("LiftedSystem"))) << b0.err;

  // A run that works reports its plot where it ends up, not in the staging
  // folder.
  ilc::WriteFileAtomically(dir / "ok.yaml", text);
  const auto ok =
      RunIlc({"lti", (dir / "ok.yaml").string(), "--out", (dir / "out").string(), "-q"}, dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_THAT(ok.out, HasSubstr("plot " + (dir / "out" / "errors.png").string() + ": "));
  EXPECT_THAT(ok.out, ::testing::Not(HasSubstr("staging")));
  fs::remove_all(dir);
}

// Hostile values found by tests/hostile/run_hostile.py: refused at their
// key, in the user's terms, in well under the 30 s they took before.
TEST(LtiCommand, HostileValuesAreRefusedAtTheirKey) {
  const fs::path dir = FreshTempDir("lti_hostile");
  ilc::WriteFileAtomically(dir / "ref.csv", "y\n0\n1\n2\n3\n");
  const auto run = [&](const std::string& plant, const std::string& rest) {
    ilc::WriteFileAtomically(dir / "c.yaml", "plant:\n" + plant + "reference_inputs: []\n"
                                             "correction_inputs: [0]\ntrials: 3\n" + rest);
    return RunIlc({"lti", (dir / "c.yaml").string(), "--out", (dir / "out").string(), "-q"}, dir);
  };
  const std::string law = "reference: ref.csv\nlaw: {type: gradient, step: 0.5}\n";
  // Line 2 holds A; entry (0, 0) is the one given.
  for (const char* value : {"-.inf", "1e300"}) {
    const auto r = run(std::string("  A: [[") + value + "]]\n  B: [[1]]\n  C: [[1]]\n  Ts: 0.1\n",
                       law);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("c.yaml:2: field 'plant.A': A(0, 0) = "));
    EXPECT_THAT(r.err, HasSubstr(": entries must be finite and at most 1e150 in magnitude"));
  }
  // P(z) = 1 / (z - 0.5) - 2 = -2 (z - 1) / (z - 0.5): a zero at z = 1,
  // which ZPETC cannot invert; said without the class that found it.
  const auto zero = run("  A: [[0.5]]\n  B: [[1]]\n  C: [[1]]\n  D: [[-2]]\n  Ts: 0.1\n",
                        "reference: ref.csv\nlaw: {type: plant-inverse}\n");
  EXPECT_EQ(zero.exit_code, 1) << zero.err;
  EXPECT_THAT(zero.err, HasSubstr("cannot invert the design model: ZPETC: an uncancelled zero at "
                                  "z = 1"));
  EXPECT_THAT(zero.err, ::testing::Not(HasSubstr("PlantInverse")));
  // A 500-character reference that does not exist is echoed in part.
  const auto missing = run("  A: [[0.5]]\n  B: [[1]]\n  C: [[1]]\n  Ts: 0.1\n",
                           "reference: " + std::string(500, 'r') +
                               "\nlaw: {type: gradient, step: 0.5}\n");
  EXPECT_EQ(missing.exit_code, 1) << missing.err;
  // Its first 100 characters and the length of the resolved path.
  const std::string path = (dir / std::string(500, 'r')).string();
  EXPECT_THAT(missing.err, HasSubstr(path.substr(0, 100) + "... (" +
                                     std::to_string(path.size()) + " characters) does not exist"));
  EXPECT_LT(missing.err.size(), 300u + dir.string().size());
  fs::remove_all(dir);
}

// A PD law u_{j+1}[k] = u_j[k] + kp e_j[k+1] on the one-step delay
// y[k] = u[k-1] (A = 0, B = C = 1) with the ramp r[k] = k: e_0 = r,
// u_1[k] = kp r[k+1] and e_1[k] = (1 - kp) r[k] for k >= 1.
std::string DelayPdConfig(const std::string& reference, const std::string& a, const char* kp,
                          const char* reference_inputs) {
  return std::string("name: diverging_pd\nplant:\n  A: [[") + a +
         "]]\n  B: [[1]]\n  C: [[1]]\n  Ts: 0.01\nreference: " + reference +
         "\nreference_inputs: " + reference_inputs +
         "\ncorrection_inputs: [0]\ntrials: 5\nlaw:\n  type: pd\n  kp: " + kp + "\n";
}

TEST(LtiCommand, ADivergedRunWritesItsFiniteTrialsAndSaysWhereItDiverged) {
  const fs::path dir = FreshTempDir("lti_diverged");
  const fs::path out = dir / "out";
  std::string ramp = "t[s],y\n", spike = "t[s],y\n";
  for (int k = 0; k < 10; ++k) {
    ramp += std::to_string(0.01 * k) + "," + std::to_string(k) + "\n";
    spike += std::to_string(0.01 * k) + "," + (k == 3 ? "1e300" : "0") + "\n";
  }
  ilc::WriteFileAtomically(dir / "ramp.csv", ramp);
  ilc::WriteFileAtomically(dir / "spike.csv", spike);
  const auto summary_of = [&] {
    return nlohmann::json::parse(ilc::ReadTextFile(out / "summary.json"));
  };

  // kp = 1e14: e_1 is finite but 1e14 times e_0: stopped after trial 1,
  // whose largest error is e_1[9] = (1 - 1e14) 9.
  ilc::WriteFileAtomically(dir / "grow.yaml", DelayPdConfig("ramp.csv", "0", "1e14", "[]"));
  const auto grow = RunIlc({"lti", (dir / "grow.yaml").string(), "--out", out.string(), "-q"}, dir);
  EXPECT_EQ(grow.exit_code, 2) << grow.err;
  EXPECT_THAT(grow.err, HasSubstr("largest error: e_0 = -9e+14 at sample 9 (t = 0.09 s)"));
  nlohmann::json s = summary_of();
  EXPECT_EQ(s["failed"], true);
  EXPECT_EQ(s["termination"], "diverged");
  EXPECT_EQ(s["trials_run"], 2);
  EXPECT_EQ(s["divergence"]["trial"], 1);
  EXPECT_EQ(s["divergence"]["sample"], 9);
  EXPECT_EQ(s["divergence"]["signal"], "e_0");
  EXPECT_EQ(s["divergence"]["non_finite"], false);
  EXPECT_EQ(s["last_logged_trial"], 1);
  ilc::Log errors = ilc::ReadLog(out / "errors.csv");
  for (Eigen::Index k = 1; k < 10; ++k) {
    EXPECT_EQ(errors.Column("e_first_0")(k), static_cast<double>(k));
    EXPECT_EQ(errors.Column("e_last_0")(k), (1.0 - 1e14) * static_cast<double>(k)) << k;
  }

  // kp = 1e308: u_1[k] = 1e308 (k + 1) overflows from k = 1 on; trial 1
  // is the divergence, trial 0 (e = r, u = 0) is what the logs hold.
  ilc::WriteFileAtomically(dir / "inf.yaml", DelayPdConfig("ramp.csv", "0", "1e308", "[]"));
  const auto inf = RunIlc({"lti", (dir / "inf.yaml").string(), "--out", out.string(), "-q"}, dir);
  EXPECT_EQ(inf.exit_code, 2) << inf.err;
  EXPECT_THAT(inf.err, HasSubstr("first value not finite: u_0 = inf at sample 1 (t = 0.01 s)"));
  EXPECT_THAT(inf.err, HasSubstr("the logs end at trial 0, the last finite one"));
  s = summary_of();
  EXPECT_EQ(s["failed"], true);
  EXPECT_EQ(s["divergence"]["trial"], 1);
  EXPECT_EQ(s["divergence"]["sample"], 1);
  EXPECT_DOUBLE_EQ(s["divergence"]["time_s"].get<double>(), 0.01);
  EXPECT_EQ(s["divergence"]["signal"], "u_0");
  EXPECT_EQ(s["divergence"]["value"], "inf");
  EXPECT_EQ(s["last_logged_trial"], 0);
  errors = ilc::ReadLog(out / "errors.csv");
  for (Eigen::Index k = 0; k < 10; ++k) {
    EXPECT_EQ(errors.Column("e_last_0")(k), static_cast<double>(k));
  }
  EXPECT_EQ(ilc::ReadLog(out / "corrections.csv").Column("u_0").cwiseAbs().maxCoeff(), 0.0);
  EXPECT_TRUE(fs::exists(out / "errors.png") || ilc::FindGnuplot().empty());

  // Trial 0 itself overflows: x[k+1] = 1e150 x[k] + r[k] with r[3] = 1e300
  // gives y[5] = 1e450 = inf, e_0[5] = -inf. Only summary.json, and the
  // previous run's files are gone (the folder is replaced whole).
  ilc::WriteFileAtomically(dir / "unstable.yaml",
                           DelayPdConfig("spike.csv", "1e150", "0.5", "[0]"));
  const auto unstable =
      RunIlc({"lti", (dir / "unstable.yaml").string(), "--out", out.string(), "-q"}, dir);
  EXPECT_EQ(unstable.exit_code, 2) << unstable.err;
  EXPECT_THAT(unstable.err,
              HasSubstr("first value not finite: e_0 = -inf at sample 5 (t = 0.05 s)"));
  EXPECT_THAT(unstable.err, HasSubstr("no trial is finite: no errors.csv"));
  s = summary_of();
  EXPECT_EQ(s["failed"], true);
  EXPECT_EQ(s["divergence"]["trial"], 0);
  EXPECT_EQ(s["divergence"]["sample"], 5);
  EXPECT_EQ(s["last_logged_trial"], -1);
  EXPECT_FALSE(fs::exists(out / "errors.csv"));
  EXPECT_FALSE(fs::exists(out / "corrections.csv"));
  EXPECT_FALSE(fs::exists(out / "errors.png"));
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(out)) ++files;
  EXPECT_EQ(files, 1u);

  // Every value of trial 0 finite (e_0 = r, two samples of 1e300) but its
  // norm sqrt(2) 1e300 overflows: the logs hold trial 0, no plot is drawn.
  std::string twice = "t[s],y\n";
  for (int k = 0; k < 10; ++k) {
    twice += std::to_string(0.01 * k) + "," + (k == 3 || k == 4 ? "1e300" : "0") + "\n";
  }
  ilc::WriteFileAtomically(dir / "twice.csv", twice);
  ilc::WriteFileAtomically(dir / "overflow.yaml", DelayPdConfig("twice.csv", "0", "0.5", "[]"));
  const auto overflow =
      RunIlc({"lti", (dir / "overflow.yaml").string(), "--out", out.string(), "-q"}, dir);
  EXPECT_EQ(overflow.exit_code, 2) << overflow.err;
  EXPECT_THAT(overflow.err, HasSubstr("largest error: e_0 = 1e+300 at sample 3 (t = 0.03 s)"));
  EXPECT_THAT(overflow.err, HasSubstr("the logs end at trial 0"));
  s = summary_of();
  EXPECT_EQ(s["divergence"]["trial"], 0);
  EXPECT_EQ(s["last_logged_trial"], 0);
  EXPECT_EQ(s["plot"]["file"], "");
  EXPECT_EQ(ilc::ReadLog(out / "errors.csv").Column("e_first_0")(4), 1e300);
  EXPECT_FALSE(fs::exists(out / "errors.png"));
  fs::remove_all(dir);
}

}  // namespace
