// The trial loop against loops written here: the LTI adapter's error is
// r - P w by a separate simulation; the gradient law through the loop gives
// the trials of a hand-written loop with a dense G^T e; a rejecting accept
// hook makes the next update start again from the accepted trial; the loop
// stops on divergence and on a failed update; mismatched sizes are refused.
#include "ilc/studies/trial_loop.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/design/learning_law.h"

namespace ilc::studies {
namespace {

using namespace ::ilc::design;
using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;

// y[k+1] = 0.9 y[k] + 0.5 u1[k] + 0.2 u2[k] (two inputs, one output).
StateSpace Plant() {
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Constant(1, 1, 0.9);
  sys.B = Eigen::MatrixXd(1, 2);
  sys.B << 0.5, 0.2;
  sys.C = Eigen::MatrixXd::Identity(1, 1);
  sys.D = Eigen::MatrixXd::Zero(1, 2);
  sys.sample_time = 0.01;
  return sys;
}

// The plant restricted to input 1.
StateSpace Input1() {
  StateSpace sys = Plant();
  sys.B = Eigen::MatrixXd::Constant(1, 1, 0.2);
  sys.D = Eigen::MatrixXd::Zero(1, 1);
  return sys;
}

Eigen::MatrixXd Reference(Eigen::Index n) {
  Eigen::MatrixXd r(n, 1);
  for (Eigen::Index k = 0; k < n; ++k) r(k, 0) = std::sin(0.2 * static_cast<double>(k));
  return r;
}

// y[k] for a SISO first-order system by the recursion (not Simulate).
Eigen::VectorXd Recursion(double a, double b, const Eigen::VectorXd& u) {
  Eigen::VectorXd y(u.size());
  double x = 0.0;
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    y(k) = x;
    x = a * x + b * u(k);
  }
  return y;
}

TEST(TrialLoop, LtiAdapterErrorIsReferenceMinusTheSimulatedOutput) {
  const Eigen::Index n = 40;
  const Eigen::MatrixXd r = Reference(n);
  // The reference drives input 0, the correction input 1.
  LtiTrialPlant plant(Plant(), r, {0}, {1});
  EXPECT_EQ(plant.inputs(), 1);
  EXPECT_EQ(plant.outputs(), 1);
  Eigen::MatrixXd u(n, 1), e, y;
  for (Eigen::Index k = 0; k < n; ++k) u(k, 0) = 0.1 * static_cast<double>(k % 7);
  plant.Run(0, u, &e, &y);
  const Eigen::VectorXd expected = Recursion(0.9, 1.0, 0.5 * r.col(0) + 0.2 * u.col(0));
  EXPECT_TRUE(CompareMatrices(y.col(0), expected, 1e-13));
  EXPECT_TRUE(CompareMatrices(e.col(0), r.col(0) - expected, 1e-13));
}

TEST(TrialLoop, GradientThroughTheLoopEqualsAHandLoop) {
  const Eigen::Index n = 30;
  const Eigen::MatrixXd r = Reference(n);
  LtiTrialPlant plant(Plant(), r, {}, {1});
  const double step = 2.0;
  GradientLaw law(LiftedSystem(Input1(), n), GradientLawOptions{step});
  TrialLoopOptions options;
  options.trials = 5;
  int calls = 0;
  TrialLoopHooks hooks;
  hooks.on_trial = [&](const TrialRecord& t) { EXPECT_EQ(t.trial, calls++); };
  const TrialLoopResult result = RunTrialLoop(law, plant, options, hooks);
  ASSERT_TRUE(result.IsCompleted()) << result.message;
  ASSERT_EQ(result.trials_run(), 5);
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(result.updates.size(), 4u);
  EXPECT_EQ(result.trials[0].update.status, LearningLawSummary::Status::kNotRun);
  // The hand loop: G from the impulse response h_k = 0.9^(k-1) 0.2, e = r - G u.
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index k = 1; k < n; ++k) {
    for (Eigen::Index i = 0; i < k; ++i)
      g(k, i) = 0.2 * std::pow(0.9, static_cast<double>(k - 1 - i));
  }
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < 5; ++j) {
    const Eigen::VectorXd e = r.col(0) - g * u;
    const TrialRecord& t = result.trials[static_cast<std::size_t>(j)];
    EXPECT_TRUE(CompareMatrices(t.input.col(0), u, 1e-12, Tolerance::kRelative)) << "trial " << j;
    EXPECT_TRUE(CompareMatrices(t.error.col(0), e, 1e-12, Tolerance::kRelative)) << "trial " << j;
    EXPECT_NEAR(t.error_norm, e.norm(), 1e-12 * e.norm());
    u += step * g.transpose() * e;
  }
}

TEST(TrialLoop, ARejectedTrialIsLearnedFromAgainFromTheAcceptedOne) {
  const Eigen::Index n = 20;
  LtiTrialPlant plant(Plant(), Reference(n), {}, {1});
  GradientLaw law(LiftedSystem(Input1(), n), GradientLawOptions{1.0});
  TrialLoopOptions options;
  options.trials = 4;
  TrialLoopHooks hooks;
  // Reject trial 1 only: trials 1 and 2 are made from trial 0, trial 3 from 2.
  hooks.accept = [](const TrialRecord& t, const TrialRecord& base) {
    EXPECT_EQ(base.trial, t.trial == 3 ? 2 : 0) << "trial " << t.trial;
    return t.trial != 1;
  };
  const TrialLoopResult result = RunTrialLoop(law, plant, options, hooks);
  ASSERT_EQ(result.trials_run(), 4);
  EXPECT_FALSE(result.trials[1].accepted);
  // Trial 2's input is again the update from trial 0: the same as trial 1's.
  EXPECT_TRUE(CompareMatrices(result.trials[2].input, result.trials[1].input, 0.0));
  EXPECT_TRUE(result.trials[2].accepted);
  // Trial 3 starts from trial 2 and differs.
  EXPECT_GT((result.trials[3].input - result.trials[2].input).norm(), 1e-6);
}

TEST(TrialLoop, WithoutKeptSignalsTheTrialsAreThoseOfTheLoopThatKeepsThem) {
  const Eigen::Index n = 25;
  const Eigen::MatrixXd r = Reference(n);
  TrialLoopOptions options;
  options.trials = 7;
  TrialLoopHooks hooks;
  // Reject trials 2, 3 and 5: updates restart from trials 1, 1 and 4.
  hooks.accept = [](const TrialRecord& t, const TrialRecord&) {
    return t.trial != 2 && t.trial != 3 && t.trial != 5;
  };
  std::vector<Eigen::MatrixXd> inputs, errors, outputs, bases;
  const auto run = [&](bool keep) {
    LtiTrialPlant plant(Plant(), r, {}, {1});
    GradientLaw law(LiftedSystem(Input1(), n), GradientLawOptions{1.5});
    options.keep_signals = keep;
    TrialLoopHooks h = hooks;
    h.accept = [&](const TrialRecord& t, const TrialRecord& base) {
      if (!keep) bases.push_back(base.input);  // the base's signals are still there
      return hooks.accept(t, base);
    };
    h.on_trial = [&](const TrialRecord& t) {
      if (!keep) {
        inputs.push_back(t.input);
        errors.push_back(t.error);
        outputs.push_back(t.output);
      }
    };
    return RunTrialLoop(law, plant, options, h);
  };
  const TrialLoopResult kept = run(true), reused = run(false);
  ASSERT_TRUE(kept.IsCompleted() && reused.IsCompleted());
  ASSERT_EQ(reused.trials_run(), 7);
  ASSERT_EQ(inputs.size(), 7u);
  const std::vector<int> base_of = {0, 1, 1, 1, 4, 4};  // base when trial j + 1 is judged
  for (std::size_t j = 0; j < 7; ++j) {
    const TrialRecord& a = kept.trials[j];
    const TrialRecord& b = reused.trials[j];
    EXPECT_EQ(a.accepted, b.accepted) << "trial " << j;
    EXPECT_EQ(a.error_norm, b.error_norm) << "trial " << j;
    EXPECT_TRUE(CompareMatrices(inputs[j], a.input, 0.0)) << "trial " << j;
    EXPECT_TRUE(CompareMatrices(errors[j], a.error, 0.0)) << "trial " << j;
    EXPECT_TRUE(CompareMatrices(outputs[j], a.output, 0.0)) << "trial " << j;
    if (j < 6) {
      const auto base = static_cast<std::size_t>(base_of[j]);
      EXPECT_TRUE(CompareMatrices(bases[j], kept.trials[base].input, 0.0)) << "trial " << j + 1;
    }
    // Only the last trial (6) and the one its input was learned from (4)
    // keep their signals.
    const bool holds = j == 6 || j == 4;
    EXPECT_EQ(b.input.size(), holds ? n : 0) << "trial " << j;
    EXPECT_EQ(b.error.size(), holds ? n : 0) << "trial " << j;
    EXPECT_EQ(b.output.size(), holds ? n : 0) << "trial " << j;
  }
}

TEST(TrialLoop, StopsWhenTheErrorDiverges) {
  const Eigen::Index n = 20;
  LtiTrialPlant plant(Plant(), Reference(n), {}, {1});
  // A step far beyond 2 / sigma_max^2 makes the error grow every trial.
  GradientLaw law(LiftedSystem(Input1(), n), GradientLawOptions{1e4});
  TrialLoopOptions options;
  options.trials = 50;
  options.divergence_factor = 1e6;
  const TrialLoopResult result = RunTrialLoop(law, plant, options);
  EXPECT_EQ(result.termination, TrialLoopResult::Termination::kDiverged);
  ASSERT_GE(result.trials_run(), 2);
  EXPECT_LT(result.trials_run(), 50);
  EXPECT_GT(result.trials.back().error_norm, 1e6 * result.trials.front().error_norm);
  EXPECT_NE(result.message.find("error norm"), std::string::npos);
}

TEST(TrialLoop, RefusesALawOfOtherSizes) {
  const Eigen::Index n = 20;
  LtiTrialPlant plant(Plant(), Reference(n), {}, {1});
  GradientLaw wrong_samples(LiftedSystem(Input1(), n + 1), GradientLawOptions{1.0});
  try {
    RunTrialLoop(wrong_samples, plant, TrialLoopOptions{});
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("built for 21 samples, the plant's trial has 20"),
              std::string::npos)
        << e.what();
  }
  GradientLaw two_inputs(LiftedSystem(Plant(), n), GradientLawOptions{1.0});
  EXPECT_THROW(RunTrialLoop(two_inputs, plant, TrialLoopOptions{}), std::invalid_argument);
  TrialLoopOptions none;
  none.trials = 0;
  GradientLaw law(LiftedSystem(Input1(), n), GradientLawOptions{1.0});
  EXPECT_THROW(RunTrialLoop(law, plant, none), std::invalid_argument);
}

}  // namespace
}  // namespace ilc::studies
