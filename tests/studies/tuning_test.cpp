// NLopt tuning: closed-form minima of scaled and logarithmic parameters, and
// the sandbox tuning of a Q-filtered plant inverse on a plant with a delay
// the model does not know, against a grid search of the same objective.
#include "ilc/studies/tuning.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 0.01;

TEST(Tuning, FindsClosedFormMinimumOnScaledParameters) {
  const std::vector<TuningParameter> parameters = {{"weight", 0.05, 1e-2, 1e2, true},
                                                   {"gain", 0.9, 0.0, 1.0, false}};
  const auto objective = [](const Eigen::VectorXd& v) {
    return std::pow(std::log10(v(0)) - std::log10(3.0), 2) + std::pow(v(1) - 0.25, 2);
  };
  TuningOptions options;
  options.parameter_tolerance = 1e-7;
  const TuningSummary s = Tune(parameters, objective, options);
  ASSERT_NE(s.termination, TuningSummary::Termination::kFailed) << s.BriefReport();
  EXPECT_NEAR(s.parameters(0) / 3.0, 1.0, 1e-4) << s.BriefReport();
  EXPECT_NEAR(s.parameters(1), 0.25, 1e-5);
  EXPECT_LT(s.objective, 1e-9);
  EXPECT_EQ(static_cast<int>(s.history.size()), s.evaluations);
  EXPECT_NEAR(s.initial_objective, objective(Eigen::Vector2d(0.05, 0.9)), 1e-12);

  // One parameter, on a bound: the minimum of (x - 2)^2 on [0, 1] is x = 1.
  const TuningSummary one = Tune({{"x", 0.5, 0.0, 1.0, false}}, [](const Eigen::VectorXd& v) {
    return (v(0) - 2.0) * (v(0) - 2.0);
  });
  EXPECT_NEAR(one.parameters(0), 1.0, 1e-4) << one.BriefReport();
}

TEST(Tuning, RefusesInconsistentBounds) {
  const auto f = [](const Eigen::VectorXd& v) { return v.squaredNorm(); };
  EXPECT_THROW(Tune({}, f), std::invalid_argument);
  EXPECT_THROW(Tune({{"x", 2.0, 0.0, 1.0, false}}, f), std::invalid_argument);
  EXPECT_THROW(Tune({{"x", 0.5, 0.0, 1.0, true}}, f), std::invalid_argument);
  TuningOptions bad;
  bad.max_evaluations = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("max_evaluations"), std::string::npos);
}

StateSpace Servo() {
  const double wb = 2 * kPi * 5.0;
  return Discretize(
      ToStateSpace(TransferFunction{Eigen::VectorXd::Constant(1, wb * wb),
                                    Eigen::Vector3d(1.0, 2 * 0.7 * wb, wb * wb), 0.0}),
      kTs);
}

StateSpace WithDelay(const StateSpace& g, int d) {
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(d, d);
  for (int i = 1; i < d; ++i) s.A(i, i - 1) = 1.0;
  s.B = Eigen::MatrixXd::Zero(d, 1);
  s.B(0, 0) = 1.0;
  s.C = Eigen::MatrixXd::Zero(1, d);
  s.C(0, d - 1) = 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  s.sample_time = kTs;
  return Series(g, s);
}

LtiSandboxConfig Config() {
  LtiSandboxConfig config;
  config.model = Servo();
  config.plant = config.model;
  const Eigen::Index n = 300;
  config.reference = Eigen::MatrixXd::Zero(n, 1);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(n);
    if (t > 0.1 && t < 0.8) config.reference(k, 0) = std::pow(std::sin(kPi * (t - 0.1) / 0.7), 2);
  }
  config.reference_inputs = {0};
  config.correction_inputs = {0};
  config.law.kind = SandboxLawKind::kPlantInverse;
  config.law.inversion.method = InversionMethod::kExact;
  config.law.q_filter.kind = QFilterKind::kButterworth;
  config.law.q_filter.order = 4;
  config.law.q_filter.cutoff_hz = 1.0;
  config.law.gain = 0.5;
  return config;
}

TEST(Tuning, SandboxQFilterTuningBeatsTheStartAndMatchesAGrid) {
  const LtiSandboxConfig config = Config();
  const std::vector<StateSpace> plants = {WithDelay(Servo(), 1), WithDelay(Servo(), 2)};
  SandboxTuningOptions options;
  options.prediction_trials = 12;
  options.cutoff_min_hz = 0.5;
  options.cutoff_max_hz = 20.0;
  options.gain_min = 0.2;
  options.gain_max = 1.0;
  options.optimizer.max_evaluations = 40;
  options.optimizer.algorithm = TuningAlgorithm::kSubplex;
  const SandboxTuningResult result = TuneSandboxLaw(config, plants, options);
  ASSERT_NE(result.summary.termination, TuningSummary::Termination::kFailed)
      << result.summary.BriefReport();
  // The tuned law converges on both plants (frequency criterion) and
  // predicts a smaller error than the start.
  EXPECT_LT(result.worst_factor, 1.0);
  EXPECT_LT(result.predicted_ratio, result.summary.initial_objective);
  EXPECT_NEAR(result.predicted_ratio, result.summary.objective, 1e-12);
  EXPECT_EQ(result.tuned.law.q_filter.cutoff_hz, result.summary.parameters(0));

  // Independent check: no point of a grid over the same box is better by
  // more than the grid's resolution allows.
  double grid_best = 1e300;
  for (int i = 0; i < 10; ++i) {
    for (int k = 0; k < 3; ++k) {
      LtiSandboxConfig c = config;
      c.law.q_filter.cutoff_hz = 0.5 * std::pow(40.0, i / 9.0);
      c.law.gain = 0.4 + 0.3 * k;
      grid_best = std::min(grid_best, PredictedErrorRatio(c, plants, options.prediction_trials));
    }
  }
  EXPECT_LT(result.predicted_ratio, 1.05 * grid_best) << result.summary.BriefReport();
  EXPECT_LT(result.predicted_ratio, 1.0);
}

TEST(Tuning, NormOptimalWeightsOnANominalModelPreferSmallWeights) {
  // On the nominal model norm-optimal ILC converges for any weights, and
  // the error after K trials falls as R and S shrink: the optimum is at
  // the lower bounds.
  LtiSandboxConfig config = Config();
  config.law.kind = SandboxLawKind::kNormOptimal;
  config.law.Q = Eigen::MatrixXd::Identity(1, 1);
  config.law.R = 0.1 * Eigen::MatrixXd::Identity(1, 1);
  config.law.S = 0.1 * Eigen::MatrixXd::Identity(1, 1);
  SandboxTuningOptions options;
  options.target = SandboxTuningTarget::kNormOptimalWeights;
  options.prediction_trials = 4;
  options.weight_min = 1e-4;
  options.weight_max = 1.0;
  options.optimizer.max_evaluations = 40;
  const SandboxTuningResult result = TuneSandboxLaw(config, {}, options);
  EXPECT_LT(result.summary.parameters(0), 2e-4) << result.summary.BriefReport();
  EXPECT_LT(result.predicted_ratio, result.summary.initial_objective);
}

}  // namespace
}  // namespace ilc::studies
