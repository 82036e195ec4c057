// Parsing of `ilc lti` configurations: a valid file gives the plant, the
// ZOH-discretized continuous plant and the default model; every fault is an
// ilc::InputError naming the file, the line and the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "eigen_compare.h"
#include "ilc/io/atomic_file.h"
#include "ilc/core/errors.h"
#include "ilc/core/lti.h"
#include "ilc/studies/lti_sandbox.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;
using ilc::testing::CompareMatrices;
using ::testing::HasSubstr;

class LtiSandboxConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ilc_lti_config_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::string csv = "t,y\n";
    for (int k = 0; k < 20; ++k) csv += std::to_string(0.01 * k) + "," + std::to_string(k) + "\n";
    WriteFileAtomically(dir_ / "ref.csv", csv);
    std::string two = "y1,y2\n";
    for (int k = 0; k < 20; ++k) two += std::to_string(k) + ",0\n";
    WriteFileAtomically(dir_ / "two.csv", two);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes `text` to a config file and parses it.
  LtiSandboxConfig Load(const std::string& text) {
    const fs::path path = dir_ / "lti.yaml";
    WriteFileAtomically(path, text);
    return LoadLtiSandboxConfig(path);
  }
  // The message of the InputError that loading `text` throws.
  std::string ErrorOf(const std::string& text) {
    try {
      Load(text);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError for\n" << text;
    return "";
  }

  fs::path dir_;
};

// A valid two-state SISO configuration; lines are numbered in the comments.
const char* kValid =
    "name: msd\n"                       // 1
    "plant:\n"                          // 2
    "  A: [[1, 0.01], [-0.1, 0.98]]\n"  // 3
    "  B: [[0], [0.01]]\n"              // 4
    "  C: [[1, 0]]\n"                   // 5
    "  Ts: 0.01\n"                      // 6
    "reference: ref.csv\n"              // 7
    "reference_inputs: []\n"            // 8
    "correction_inputs: [0]\n"          // 9
    "trials: 4\n"                       // 10
    "law:\n"                            // 11
    "  type: gradient\n"                // 12
    "  step: 0.5\n";                    // 13

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST_F(LtiSandboxConfigTest, ValidConfigurationGivesPlantModelAndReference) {
  const LtiSandboxConfig config = Load(kValid);
  EXPECT_EQ(config.name, "msd");
  EXPECT_EQ(config.samples(), 20);
  EXPECT_EQ(config.trials, 4);
  EXPECT_DOUBLE_EQ(config.sample_time(), 0.01);
  EXPECT_EQ(config.plant.D.rows(), 1);
  EXPECT_EQ(config.plant.D(0, 0), 0.0);                               // D defaults to zero
  EXPECT_TRUE(CompareMatrices(config.model.A, config.plant.A, 0.0));  // model defaults to plant
  EXPECT_EQ(config.reference(7, 0), 7.0);
  EXPECT_EQ(config.law.kind, SandboxLawKind::kGradient);
  EXPECT_EQ(config.law.step, 0.5);
  std::string why;
  EXPECT_TRUE(config.IsValid(&why)) << why;
}

TEST_F(LtiSandboxConfigTest, ContinuousPlantIsDiscretizedByZeroOrderHold) {
  const LtiSandboxConfig config =
      Load(Replace(Replace(kValid, "A: [[1, 0.01], [-0.1, 0.98]]", "A: [[0, 1], [-10, -2]]"),
                   "B: [[0], [0.01]]", "B: [[0], [1]]\n  continuous: true"));
  StateSpace continuous;
  continuous.A = (Eigen::Matrix2d() << 0, 1, -10, -2).finished();
  continuous.B = Eigen::Vector2d(0, 1);
  continuous.C = Eigen::RowVector2d(1, 0);
  continuous.D = Eigen::MatrixXd::Zero(1, 1);
  // Independent: the series exp(A Ts) = sum (A Ts)^k / k! and
  // Bd = sum A^k Ts^(k+1) / (k+1)! B, 25 terms (|A Ts| ~ 0.1).
  Eigen::Matrix2d ad = Eigen::Matrix2d::Identity(), term = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d bd_factor = Eigen::Matrix2d::Identity() * 0.01;
  for (int k = 1; k < 25; ++k) {
    term = term * continuous.A * 0.01 / k;
    ad += term;
    bd_factor += term * 0.01 / (k + 1);
  }
  EXPECT_TRUE(CompareMatrices(config.plant.A, ad, 1e-14));
  EXPECT_TRUE(CompareMatrices(config.plant.B, bd_factor * continuous.B, 1e-14));
  EXPECT_TRUE(CompareMatrices(config.plant.C, continuous.C, 0.0));
}

TEST_F(LtiSandboxConfigTest, NormOptimalWeightsAndBoundsAreRead) {
  const LtiSandboxConfig config =
      Load(Replace(kValid, "  type: gradient\n  step: 0.5\n",
                   "  type: constrained-norm-optimal\n  Q: [[2]]\n  S: [0.01]\n"
                   "  u_min: -2\n  u_max: [3]\n  y_max: .inf\n"));
  EXPECT_EQ(config.law.kind, SandboxLawKind::kConstrainedNormOptimal);
  EXPECT_EQ(config.law.solver.backend, NormOptimalBackend::kInteriorPoint);  // the default
  EXPECT_EQ(config.law.Q(0, 0), 2.0);
  EXPECT_EQ(config.law.S(0, 0), 0.01);
  EXPECT_EQ(config.law.R(0, 0), 0.0);
  EXPECT_EQ(config.law.constraints.u_min(0), -2.0);
  EXPECT_EQ(config.law.constraints.u_max(0), 3.0);
  EXPECT_TRUE(std::isinf(config.law.constraints.y_max(0)));
  const std::string none = ErrorOf(Replace(kValid, "  type: gradient\n  step: 0.5\n",
                                           "  type: constrained-norm-optimal\n  Q: 1\n"));
  EXPECT_THAT(none, HasSubstr("field 'law': no bounds given"));
  const std::string psd = ErrorOf(
      Replace(kValid, "  type: gradient\n  step: 0.5\n", "  type: norm-optimal\n  Q: -1\n"));
  EXPECT_THAT(psd, HasSubstr("field 'law.Q'"));
  const std::string mimo =
      ErrorOf(Replace(Replace(Replace(kValid, "B: [[0], [0.01]]", "B: [[0, 1], [0.01, 0]]"),
                              "correction_inputs: [0]", "correction_inputs: [0, 1]"),
                      "  type: gradient\n  step: 0.5\n", "  type: plant-inverse\n"));
  EXPECT_THAT(mimo, HasSubstr("field 'law.type': plant-inverse needs one correction input and "
                              "one output (SISO), got 2 correction inputs"));
}

TEST_F(LtiSandboxConfigTest, SolverBlockIsReadIntoTheOptions) {
  const std::string law =
      "  type: constrained-norm-optimal\n  Q: [[2]]\n  u_max: 1\n  backend: ipopt\n"
      "  solver:\n    ipm: {tolerance: 1e-8, max_iterations: 7, warm_start: false}\n"
      "    riccati: {pack_min_bytes: -1}\n"
      "    ipopt: {tolerance: 1e-7, max_iterations: 33, mehrotra: false, linear_solver: mumps,\n"
      "            options: {bound_relax_factor: 0, mu_strategy: monotone, "
      "max_soc: 2}}\n";
  const LtiSandboxConfig config = Load(Replace(kValid, "  type: gradient\n  step: 0.5\n", law));
  const NormOptimalOptions& o = config.law.solver;
  const NormOptimalOptions defaults;
  EXPECT_EQ(o.backend, NormOptimalBackend::kIpopt);
  EXPECT_EQ(o.ipm_tolerance, 1e-8);
  EXPECT_EQ(o.ipm_max_iterations, 7);
  EXPECT_FALSE(o.ipm_warm_start);
  EXPECT_EQ(o.riccati_pack_min_bytes, -1);
  EXPECT_NE(defaults.riccati_pack_min_bytes, -1);
  EXPECT_EQ(o.ipopt_tolerance, 1e-7);
  EXPECT_EQ(o.ipopt_max_iterations, 33);
  EXPECT_FALSE(o.ipopt_mehrotra);
  EXPECT_TRUE(o.ipopt_warm_start);  // absent keys keep the defaults
  EXPECT_EQ(o.cholmod_penalty, defaults.cholmod_penalty);
  EXPECT_EQ(o.ipopt_options.at("bound_relax_factor"), "0");
  EXPECT_EQ(o.ipopt_options.at("mu_strategy"), "monotone");
  EXPECT_EQ(o.ipopt_options.at("max_soc"), "2");

  // Each bad value is reported at its key, with the condition of
  // NormOptimalOptions::IsValid or Ipopt's registry.
  const auto error = [&](const std::string& solver) {
    return ErrorOf(Replace(kValid, "  type: gradient\n  step: 0.5\n",
                           "  type: constrained-norm-optimal\n  Q: [[2]]\n  u_max: 1\n"
                           "  solver:\n" + solver));
  };
  EXPECT_THAT(error("    ipm: {tolerance: 0.5}\n"),
              HasSubstr("field 'law.solver.ipm.tolerance': ipm_tolerance must lie in (0, 1e-2], "
                        "got 0.5"));
  EXPECT_THAT(error("    ipm: {max_iterations: 0}\n"),
              HasSubstr("field 'law.solver.ipm.max_iterations': ipm_max_iterations must be >= 1"));
  EXPECT_THAT(error("    riccati: {pack_min_bytes: -2}\n"),
              HasSubstr("field 'law.solver.riccati.pack_min_bytes': riccati_pack_min_bytes must "
                        "be >= -1, got -2"));
  EXPECT_THAT(error("    ipm: {tolerence: 1e-8}\n"),
              HasSubstr("unknown key 'law.solver.ipm.tolerence' (did you mean 'tolerance'?)"));
  EXPECT_THAT(error("    ipopt: {options: {mu_strategy: fast}}\n"),
              HasSubstr("field 'law.solver.ipopt.options.mu_strategy': ipopt_options: Ipopt "
                        "option 'mu_strategy' does not take the value 'fast'"));
  EXPECT_THAT(error("    ipopt: {options: {bound_relax_factr: 0}}\n"),
              HasSubstr("Ipopt has no option 'bound_relax_factr'"));
  EXPECT_THAT(error("    ipopt: {options: {max_soc: 1.5}}\n"),
              HasSubstr("Ipopt option 'max_soc' expects an integer >= 0, got '1.5'"));
  EXPECT_THAT(error("    ipopt: {options: {mu_init: -1}}\n"),
              HasSubstr("Ipopt option 'mu_init' expects a number > 0, got '-1'"));
  // Only the two constrained backends solve the constrained law.
  EXPECT_THAT(ErrorOf(Replace(kValid, "  type: gradient\n  step: 0.5\n",
                              "  type: constrained-norm-optimal\n  Q: [[2]]\n  u_max: 1\n"
                              "  backend: riccati\n")),
              HasSubstr("field 'law.backend': expected one of: ipm, ipopt; got 'riccati'"));
}

TEST_F(LtiSandboxConfigTest, UnknownKeyNamesItsLine) {
  const std::string message = ErrorOf(Replace(kValid, "step: 0.5", "stepp: 0.5"));
  EXPECT_THAT(message, HasSubstr("lti.yaml:13:"));
  EXPECT_THAT(message, HasSubstr("unknown key 'law.stepp'"));
  EXPECT_THAT(message, HasSubstr("did you mean 'step'"));
  const std::string top = ErrorOf(Replace(kValid, "trials: 4", "trails: 4"));
  EXPECT_THAT(top, HasSubstr("lti.yaml:10:"));
  EXPECT_THAT(top, HasSubstr("unknown key 'trails'"));
}

TEST_F(LtiSandboxConfigTest, MismatchedMatrixSizesNameTheMatrix) {
  const std::string b = ErrorOf(Replace(kValid, "B: [[0], [0.01]]", "B: [[0], [0.01], [1]]"));
  EXPECT_THAT(b, HasSubstr("lti.yaml:4: field 'plant.B': B is 3x1 but A is 2x2"));
  EXPECT_THAT(b, HasSubstr("expected B with 2 rows"));
  const std::string c = ErrorOf(Replace(kValid, "C: [[1, 0]]", "C: [[1, 0, 0]]"));
  EXPECT_THAT(c, HasSubstr("lti.yaml:5: field 'plant.C': C is 1x3 but A is 2x2"));
  const std::string d = ErrorOf(Replace(kValid, "  Ts: 0.01\n", "  D: [[0, 1]]\n  Ts: 0.01\n"));
  EXPECT_THAT(d, HasSubstr("field 'plant.D': D is 1x2, expected 1x1"));
  const std::string a = ErrorOf(Replace(kValid, "A: [[1, 0.01], [-0.1, 0.98]]", "A: [[1, 0.01]]"));
  EXPECT_THAT(a, HasSubstr("lti.yaml:3: field 'plant.A': A is 1x2, expected a square matrix"));
  const std::string q = ErrorOf(Replace(kValid, "  type: gradient\n  step: 0.5\n",
                                        "  type: norm-optimal\n  Q: [[1, 0], [0, 1]]\n"));
  EXPECT_THAT(q, HasSubstr("field 'law.Q': is 2x2, expected 1x1"));
}

TEST_F(LtiSandboxConfigTest, ReferenceColumnsMustMatchTheOutputs) {
  const std::string message = ErrorOf(Replace(kValid, "reference: ref.csv", "reference: two.csv"));
  EXPECT_THAT(message, HasSubstr("lti.yaml:7: field 'reference'"));
  EXPECT_THAT(message, HasSubstr("has 2 columns besides the time column (y1, y2), expected 1: "
                                 "one per plant output"));
  const std::string ts = ErrorOf(Replace(kValid, "  Ts: 0.01", "  Ts: 0.02"));
  EXPECT_THAT(ts, HasSubstr("field 'reference'"));
  EXPECT_THAT(ts, HasSubstr("is sampled every 0.01 s, expected the plant's Ts = 0.02 s"));
}

TEST_F(LtiSandboxConfigTest, InputIndexOutOfRangeIsNamed) {
  const std::string message =
      ErrorOf(Replace(kValid, "correction_inputs: [0]", "correction_inputs: [1]"));
  EXPECT_THAT(message, HasSubstr("lti.yaml:9: field 'correction_inputs[0]'"));
  EXPECT_THAT(message,
              HasSubstr("input index 1 is out of range: the plant has 1 inputs, expected 0..0"));
  const std::string twice =
      ErrorOf(Replace(kValid, "correction_inputs: [0]", "correction_inputs: [0, 0]"));
  EXPECT_THAT(twice, HasSubstr("field 'correction_inputs[1]': input index 0 is given twice"));
  const std::string count =
      ErrorOf(Replace(kValid, "reference_inputs: []", "reference_inputs: [0, 0]"));
  EXPECT_THAT(count, HasSubstr("field 'reference_inputs[1]'"));
}

TEST_F(LtiSandboxConfigTest, LawParametersAreChecked) {
  const std::string law = ErrorOf(Replace(kValid, "type: gradient", "type: newton"));
  EXPECT_THAT(law, HasSubstr("lti.yaml:12: field 'law.type'"));
  EXPECT_THAT(law, HasSubstr("norm-optimal"));
  const std::string step = ErrorOf(Replace(kValid, "step: 0.5", "step: -1"));
  EXPECT_THAT(step, HasSubstr("field 'law.step': must be > 0"));
  const std::string q = ErrorOf(Replace(kValid, "  type: gradient\n  step: 0.5\n",
                                        "  type: plant-inverse\n  q_filter: {type: butterworth, "
                                        "cutoff_hz: 80}\n"));
  EXPECT_THAT(
      q, HasSubstr("field 'law.q_filter.cutoff_hz': cutoff_hz = 80 must be below the Nyquist frequency 50 Hz"));
  EXPECT_THAT(ErrorOf(Replace(kValid, "reference: ref.csv", "reference: nothere.csv")),
              HasSubstr("field 'reference': the reference "));
  EXPECT_THAT(ErrorOf(Replace(kValid, "reference: ref.csv", "reference: nothere.csv")),
              HasSubstr("nothere.csv does not exist; expected a CSV or .mat log"));
  const std::string missing = ErrorOf(Replace(kValid, "reference: ref.csv\n", ""));
  EXPECT_THAT(missing, HasSubstr("missing required key 'reference'"));
}

}  // namespace
}  // namespace ilc::studies
