// Norm-optimal ILC on the full robot at a low height (robot_comparison.h):
// a few iterations on the identified model lower the learned error, each
// trial's measured error agrees with the model's prediction, and the
// constrained law keeps its bounds while some of them are active.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ilc/io/config.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/robot_comparison.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

struct LowHeightRun {
  robot::RobotParameters plant;
  robot::SimulationOptions sim;
  robot::Reference ref;
  RobotJointDesign joints;
  robot::SimulationResult first;
  IdentifiedRobotModel model;
};

const LowHeightRun& LowHeight() {
  static const LowHeightRun s = [] {
    LowHeightRun x;
    x.plant = robot::ReadRobotParameters(
        ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
    const robot::RobotModel model(x.plant, x.sim.payload);
    robot::TaskOptions task;
    task.height_m = 3.1;
    x.ref = robot::BuildTaskReference(model, task);
    x.joints = BuildRobotJointDesign(x.plant, x.ref, x.sim);
    x.first = robot::Simulate(x.plant, x.ref, x.sim);
    x.model = IdentifyRobotModel(x.plant, x.ref, x.sim, x.joints, x.first);
    return x;
  }();
  return s;
}

TEST(RobotComparisonIlc, NormOptimalLowersTheErrorAsPredicted) {
  const LowHeightRun& s = LowHeight();
  NormOptimalRobotOptions o;
  o.iterations = 3;
  const ComparisonRun run = RunNormOptimalRobotIlc(s.plant, s.ref, s.sim, s.model, s.first, o);
  ASSERT_EQ(run.iterations.size(), 4u);
  for (std::size_t j = 1; j < run.iterations.size(); ++j) {
    const ComparisonIteration& it = run.iterations[j];
    EXPECT_EQ(it.solver_status, "solved");
    // Monotone within 2 %, learned norm and tip RMS.
    EXPECT_LT(it.error_norm_mm, 1.02 * run.iterations[j - 1].error_norm_mm) << j;
    EXPECT_LT(it.tip_x_rms_mm, 1.02 * run.iterations[j - 1].tip_x_rms_mm) << j;
  }
  // The first update: the measured decrease of the learned error norm
  // within 30 % of the decrease the identified model predicted (the trial
  // is the nonlinear robot with fresh noise).
  const double e0 = run.iterations[0].error_norm_mm;
  const double measured = e0 - run.iterations[1].error_norm_mm;
  const double predicted = e0 - run.iterations[1].predicted_error_norm_mm;
  EXPECT_NEAR(measured, predicted, 0.3 * predicted);
  EXPECT_LT(run.iterations.back().tip_x_rms_mm, 0.15 * run.iterations[0].tip_x_rms_mm);
}

TEST(RobotComparisonIlc, ConstrainedLawKeepsItsActiveBounds) {
  const LowHeightRun& s = LowHeight();
  // Bounds at half the unconstrained law's first correction and its rate.
  NormOptimalRobotOptions free;
  free.iterations = 1;
  const ComparisonRun one = RunNormOptimalRobotIlc(s.plant, s.ref, s.sim, s.model, s.first, free);
  Eigen::Vector2d rate = Eigen::Vector2d::Zero();
  for (Eigen::Index k = 0; k + 1 < s.ref.samples(); ++k) {
    for (int i = 0; i < 2; ++i) {
      const double r1 = one.last.motor_reference(k + 1, i) - one.last.motor_reference(k, i);
      const double r0 = s.first.motor_reference(k + 1, i) - s.first.motor_reference(k, i);
      rate(i) = std::max(rate(i), std::abs(r1 - r0));
    }
  }
  NormOptimalRobotOptions o;
  o.iterations = 1;
  o.solver.backend = NormOptimalBackend::kIpopt;
  o.solver.ipopt_options.emplace("bound_relax_factor", "0");
  o.constraints.u_max = 0.5 * Eigen::Vector2d(one.iterations[1].correction1_max_abs,
                                              one.iterations[1].correction2_max_abs);
  o.constraints.u_min = -o.constraints.u_max;
  o.constraints.rate_max = 0.5 * rate;
  o.constraints.rate_min = -o.constraints.rate_max;
  // The interior-point method solves the same update as a second method.
  o.cross_check = o.solver;
  o.cross_check->backend = NormOptimalBackend::kInteriorPoint;
  const ComparisonRun run = RunNormOptimalRobotIlc(s.plant, s.ref, s.sim, s.model, s.first, o);
  ASSERT_EQ(run.iterations.size(), 2u);
  {
    const ComparisonIteration& it = run.iterations[1];
    EXPECT_EQ(it.solver_backend, "ipopt");
    EXPECT_EQ(it.cross_check_backend, "ipm");
    EXPECT_EQ(it.cross_check_status, "solved");
    EXPECT_GT(it.cross_check_time_s, 0.0);
    EXPECT_GT(it.cross_check_iterations, 0);
    // The objective J of both corrections, evaluated from the lifted
    // model: the interior-point method's is never above Ipopt's, which at
    // its 1e-9 tolerance stops about 2e-4 (relative) short on this badly
    // conditioned QP (1.8e-4 measured; 1e-5 at tolerance 1e-12).
    EXPECT_LT(it.cross_check_objective_difference, 1e-9);
    EXPECT_GT(it.cross_check_objective_difference, -1e-3);
    EXPECT_LT(it.cross_check_max_difference, 0.3 * o.constraints.u_max.maxCoeff())
        << it.cross_check_max_difference;
  }
  for (std::size_t j = 1; j < run.iterations.size(); ++j) {
    const ComparisonIteration& it = run.iterations[j];
    EXPECT_EQ(it.solver_status, "solved") << j;
    EXPECT_LE(it.constraint_violation, o.solver.ipopt_tolerance) << j;
    EXPECT_GT(it.active_bounds, 0) << j;
    EXPECT_LT(it.error_norm_mm, 1.02 * run.iterations[j - 1].error_norm_mm) << j;
  }
  EXPECT_LT(run.iterations.back().error_norm_mm, 0.8 * run.iterations[0].error_norm_mm);
  // Held back by its bounds: more error left than the unconstrained law's.
  EXPECT_GT(run.iterations.back().error_norm_mm, one.iterations.back().error_norm_mm);
}

// The constrained law against its bounds with the identified model's
// errors: without the trust region its noise-free error creeps up once the
// bounds bind (it exploits the model where it is wrong); with it, what it
// reaches is kept, every rejected trial is followed by a trial with S
// trust_factor times larger, and accepted trials never rise by 2 %.
TEST(RobotComparisonIlc, TrustRegionStopsTheConstrainedLawsCreep) {
  const LowHeightRun& s = LowHeight();
  NormOptimalRobotOptions o;
  o.iterations = 8;
  o.solver.backend = NormOptimalBackend::kIpopt;
  o.solver.ipopt_options.emplace("bound_relax_factor", "0");
  // 0.7 of what the unconstrained law reaches at this height (ilc compare).
  o.constraints.u_max = Eigen::Vector2d(0.00551, 0.1163);
  o.constraints.u_min = -o.constraints.u_max;
  o.constraints.rate_max = Eigen::Vector2d(0.00031, 0.0014);
  o.constraints.rate_min = -o.constraints.rate_max;
  auto best_and_last = [](const ComparisonRun& r) {
    double best = r.iterations.front().true_tip_x_rms_mm;
    for (const ComparisonIteration& it : r.iterations) best = std::min(best, it.true_tip_x_rms_mm);
    return std::pair(best, r.iterations.back().true_tip_x_rms_mm);
  };
  const ComparisonRun plain = RunNormOptimalRobotIlc(s.plant, s.ref, s.sim, s.model, s.first, o);
  const auto [plain_best, plain_last] = best_and_last(plain);
  EXPECT_GT(plain_last, 1.04 * plain_best);

  o.trust_factor = ComparisonOptions{}.constrained_trust_factor;
  const ComparisonRun guarded = RunNormOptimalRobotIlc(s.plant, s.ref, s.sim, s.model, s.first, o);
  const auto [best, last] = best_and_last(guarded);
  EXPECT_LT(last, 1.025 * best);
  EXPECT_LT(last, plain_last);
  double accepted = guarded.iterations.front().true_tip_x_rms_mm;
  for (std::size_t j = 1; j < guarded.iterations.size(); ++j) {
    const ComparisonIteration& it = guarded.iterations[j];
    EXPECT_LE(it.constraint_violation, o.solver.ipopt_tolerance) << j;
    EXPECT_EQ(it.rejected, !(it.trust_ratio >= o.trust_reject_below)) << j;
    if (j + 1 < guarded.iterations.size() && it.rejected) {
      EXPECT_DOUBLE_EQ(guarded.iterations[j + 1].s_weight, o.trust_factor * it.s_weight) << j;
    }
    if (!it.rejected) {
      EXPECT_LT(it.true_tip_x_rms_mm, 1.02 * accepted) << j;
      accepted = it.true_tip_x_rms_mm;
    }
  }
  EXPECT_DOUBLE_EQ(guarded.iterations[1].s_weight, o.s_weight);
}

}  // namespace
}  // namespace ilc::studies
