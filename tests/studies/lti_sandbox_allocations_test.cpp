// The LTI sandbox's trials allocate nothing after the first: the learning
// loop reuses its signals' storage (TrialLoopOptions::keep_signals), the
// plant simulates into it (LtiTrialPlant), the laws update into it
// (learning_law.h) and the history of every trial is allocated before the
// first trial. Counted by replacing malloc in this executable
// (benchmarks/memory.h): every heap block between the callbacks of two
// trials, i.e. one update and one trial. The history that the reuse must
// not corrupt is checked against e_j = r - P u_j simulated here.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "../../benchmarks/memory.h"
#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/studies/lti_sandbox.h"

namespace ilc::studies {
namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;

// The benchmark point's plant (benchmarks/sweep_benchmark.py,
// examples/lti/nmp_norm_optimal.yaml): non-minimum phase, 3 states.
StateSpace NonMinimumPhase() {
  StateSpace sys;
  sys.A.resize(3, 3);
  sys.A << 1.8, -1.14, 0.272, 1, 0, 0, 0, 1, 0;
  sys.B = Eigen::Vector3d(1, 0, 0);
  sys.C = Eigen::RowVector3d(0.5, -0.9, 0.225);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  sys.sample_time = 0.01;
  return sys;
}

// A 2 x 2 plant with relative degree 1; the reference also drives the inputs.
StateSpace Mimo() {
  StateSpace sys;
  sys.A.resize(3, 3);
  sys.A << 0.9, 0.1, 0.0, -0.1, 0.8, 0.05, 0.0, 0.0, 0.7;
  sys.B.resize(3, 2);
  sys.B << 1.0, 0.0, 0.2, 0.5, 0.0, 1.0;
  sys.C.resize(2, 3);
  sys.C << 1.0, 0.0, 0.5, 0.0, 1.0, -0.3;
  sys.D = Eigen::MatrixXd::Zero(2, 2);
  sys.sample_time = 0.01;
  return sys;
}

// A smooth 0 -> 1 step per output (the benchmark's reference shape).
Eigen::MatrixXd Reference(Eigen::Index n, Eigen::Index outputs) {
  Eigen::MatrixXd r(n, outputs);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double s = std::clamp((static_cast<double>(k) - 0.1 * n) / (0.6 * n), 0.0, 1.0);
    for (Eigen::Index i = 0; i < outputs; ++i) {
      r(k, i) = (1.0 - 0.5 * i) * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    }
  }
  return r;
}

LtiSandboxConfig NormOptimal(const StateSpace& plant, Eigen::Index n, int trials) {
  LtiSandboxConfig config;
  config.plant = plant;
  config.model = plant;
  config.reference = Reference(n, plant.outputs());
  for (Eigen::Index i = 0; i < plant.inputs(); ++i) config.correction_inputs.push_back(i);
  config.trials = trials;
  config.law.kind = SandboxLawKind::kNormOptimal;
  config.law.Q = Eigen::MatrixXd::Identity(plant.outputs(), plant.outputs());
  config.law.R = Eigen::MatrixXd::Zero(plant.inputs(), plant.inputs());
  config.law.S = 1e-3 * Eigen::MatrixXd::Identity(plant.inputs(), plant.inputs());
  config.law.solver.backend = design::NormOptimalBackend::kRiccati;
  return config;
}

// Heap blocks allocated and the peak of live heap bytes (above the
// level at its start) between the callbacks of trials k and k + 1, k = 0..
struct PerTrial {
  std::vector<double> allocations, peak_bytes;
};

PerTrial Count(const LtiSandboxConfig& config, LtiSandboxResult* result) {
  PerTrial counts;
  counts.allocations.reserve(static_cast<std::size_t>(config.trials));
  counts.peak_bytes.reserve(static_cast<std::size_t>(config.trials));
  std::optional<bench::HeapScope> scope;
  const SandboxTrialCallback on_trial = [&](int, const LtiSandboxResult&) {
    if (scope) {
      counts.allocations.push_back(scope->allocations());
      counts.peak_bytes.push_back(scope->peak_bytes());
    }
    scope.emplace();
  };
  *result = RunLtiSandbox(config, on_trial);
  return counts;
}

// e_j = r - P (w_r + u_j) for every trial kept, simulated here.
void ExpectHistoryIsTheTrials(const LtiSandboxConfig& config, const LtiSandboxResult& result) {
  ASSERT_EQ(result.errors.size(), static_cast<std::size_t>(config.trials));
  ASSERT_EQ(result.corrections.size(), static_cast<std::size_t>(config.trials));
  EXPECT_EQ(result.corrections.front().cwiseAbs().maxCoeff(), 0.0);  // u_0 = 0
  const Eigen::Index n = config.samples();
  for (std::size_t j = 0; j < result.errors.size(); ++j) {
    Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, config.plant.inputs());
    for (std::size_t i = 0; i < config.reference_inputs.size(); ++i) {
      w.col(config.reference_inputs[i]) += config.reference.col(static_cast<Eigen::Index>(i));
    }
    for (std::size_t l = 0; l < config.correction_inputs.size(); ++l) {
      w.col(config.correction_inputs[l]) += result.corrections[j].col(static_cast<Eigen::Index>(l));
    }
    const Eigen::MatrixXd e = config.reference - Simulate(config.plant, w);
    EXPECT_TRUE(CompareMatrices(result.errors[j], e, 1e-12, Tolerance::kRelative)) << "trial " << j;
    EXPECT_NEAR(result.summary.error_norms(static_cast<Eigen::Index>(j)), e.norm(),
                1e-12 * e.norm());
  }
  // The corrections differ from trial to trial: no two share storage.
  for (std::size_t j = 1; j < result.corrections.size(); ++j) {
    EXPECT_GT((result.corrections[j] - result.corrections[j - 1]).cwiseAbs().maxCoeff(), 0.0);
  }
}

// Runs config and expects no heap block between trials after the first
// (the first update sizes the laws' work vectors, trial 1 the loop's).
void ExpectNoAllocationAfterTheFirstTrial(const LtiSandboxConfig& config) {
  LtiSandboxResult result;
  const PerTrial counts = Count(config, &result);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  ASSERT_EQ(counts.allocations.size(), static_cast<std::size_t>(config.trials - 1));
  EXPECT_GT(counts.allocations[0], 0.0);
  for (std::size_t k = 1; k < counts.allocations.size(); ++k) {
    EXPECT_EQ(counts.allocations[k], 0.0) << "update " << k << " and trial " << k + 1;
    EXPECT_EQ(counts.peak_bytes[k], 0.0) << "update " << k << " and trial " << k + 1;
  }
  ExpectHistoryIsTheTrials(config, result);
}

TEST(LtiSandboxAllocations, NormOptimalRiccatiTrialsAfterTheFirstAllocateNothing) {
  if (!bench::HeapCounting()) GTEST_SKIP() << "heap not counted under AddressSanitizer";
  ExpectNoAllocationAfterTheFirstTrial(NormOptimal(NonMinimumPhase(), 4000, 8));
}

TEST(LtiSandboxAllocations, MimoWithReferenceInputsTrialsAfterTheFirstAllocateNothing) {
  if (!bench::HeapCounting()) GTEST_SKIP() << "heap not counted under AddressSanitizer";
  LtiSandboxConfig config = NormOptimal(Mimo(), 1500, 6);
  config.reference_inputs = {0, 1};
  ExpectNoAllocationAfterTheFirstTrial(config);
}

TEST(LtiSandboxAllocations, PdTrialsAfterTheFirstAllocateNothing) {
  if (!bench::HeapCounting()) GTEST_SKIP() << "heap not counted under AddressSanitizer";
  LtiSandboxConfig config = NormOptimal(Mimo(), 500, 6);
  config.law.kind = SandboxLawKind::kPd;
  config.law.kp = 0.5 * Eigen::MatrixXd::Identity(2, 2);
  config.law.kd = 0.1 * Eigen::MatrixXd::Identity(2, 2);
  config.law.preview = 1;
  ExpectNoAllocationAfterTheFirstTrial(config);
}

TEST(LtiSandboxAllocations, GradientTrialsAfterTheFirstAllocateNoSignal) {
  if (!bench::HeapCounting()) GTEST_SKIP() << "heap not counted under AddressSanitizer";
  const Eigen::Index n = 4000;
  LtiSandboxConfig config = NormOptimal(NonMinimumPhase(), n, 6);
  config.law.kind = SandboxLawKind::kGradient;
  config.law.step = 0.05;
  LtiSandboxResult result;
  const PerTrial counts = Count(config, &result);
  ASSERT_TRUE(result.summary.IsCompleted()) << result.summary.BriefReport();
  ASSERT_EQ(counts.allocations.size(), 5u);
  // The adjoint simulation (LiftedSystem::ApplyTranspose) allocates its two
  // state vectors (3 entries) per update; no block of a signal's size.
  for (std::size_t k = 1; k < counts.allocations.size(); ++k) {
    EXPECT_LT(counts.peak_bytes[k], static_cast<double>(n) * sizeof(double))
        << "update " << k << " and trial " << k + 1;
  }
  ExpectHistoryIsTheTrials(config, result);
}

}  // namespace
}  // namespace ilc::studies
