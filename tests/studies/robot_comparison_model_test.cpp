// The identified model of the full robot (robot_comparison.h): its
// structure against the nominal closed loops, and its prediction of the
// response to a correction it was not fitted on against a fresh full
// simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "ilc/io/config.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/design/learning_filter.h"
#include "ilc/studies/robot_comparison.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

robot::RobotParameters Plant() {
  return robot::ReadRobotParameters(
      ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

TEST(RobotComparisonModel, StructureHasTheJointClosedLoopsStaticGain) {
  const robot::RobotParameters plant = Plant();
  const robot::SimulationOptions sim;
  const robot::RobotModel model(plant, sim.payload);
  robot::TaskOptions task;
  const robot::Reference ref = robot::BuildTaskReference(model, task);
  const RobotJointDesign joints = BuildRobotJointDesign(plant, ref, sim);
  Eigen::Matrix2d g, b1, b2;
  g << 1.0, 0.1, -0.2, 0.9;
  b1 << 0.3, 0.0, 0.4, -0.5;
  b2 << -0.1, 0.2, 0.3, -1.0;
  const StateSpace m = RobotModelStructure(joints, 3.2, 0.05, g, b1, b2);
  EXPECT_EQ(m.states(), 16);
  // With a low-pass bank of K corners, K states more per input.
  EXPECT_EQ(RobotModelStructure(joints, 3.2, 0.05, g, b1, b2, {0.5, 1.0},
                                Eigen::MatrixXd::Constant(2, 4, 0.1))
                .states(),
            20);
  // F1(0) = F2(0) = 0 and the closed loops' static gain is 1/N_eq.
  const Eigen::Matrix2d n_inv =
      Eigen::Vector2d(1.0 / joints.joint1.drive.n_eq, 1.0 / joints.joint2.drive.n_eq).asDiagonal();
  const Eigen::MatrixXd dc = DcGain(m);
  EXPECT_LT((dc - g * n_inv).cwiseAbs().maxCoeff(), 1e-9 * (g * n_inv).cwiseAbs().maxCoeff());
}

// A damped 3.2 Hz, 4 % vibration on an offset and a drift, with 20 um of
// noise: the estimate the shapers are tuned to finds it.
TEST(RobotComparisonModel, ResidualModeOfADampedSinusoid) {
  robot::SimulationResult run;
  const Eigen::Index n = 3000;
  run.time = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * 1e-3);
  run.tip_x_error.resize(n);
  const double w = 2.0 * std::numbers::pi * 3.2, z = 0.04, wd = w * std::sqrt(1.0 - z * z);
  unsigned state = 1;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = run.time(k) - 1.0;
    state = state * 1664525u + 1013904223u;
    const double noise = 20e-6 * (static_cast<double>(state) / 4294967296.0 - 0.5) * 3.46;
    run.tip_x_error(k) = (t >= 0.0 ? 2e-3 * std::exp(-z * w * t) * std::cos(wd * t + 0.4) : 0.0) +
                         1e-4 + 2e-5 * t + noise;
  }
  const Eigen::Vector2d mode = EstimateResidualMode(run, 1.0, 2.5);
  EXPECT_NEAR(mode(0), 3.2, 0.011);
  EXPECT_NEAR(mode(1), 0.04, 0.004);
  EXPECT_THROW(EstimateResidualMode(run, 1.0, 1.05), std::invalid_argument);
}

TEST(RobotComparisonModel, PredictsTheResponseToANewCorrection) {
  const robot::RobotParameters plant = Plant();
  robot::SimulationOptions sim;  // tracker noise 20 um
  const robot::RobotModel model(plant, sim.payload);
  robot::TaskOptions task;
  task.height_m = 6.1;
  const robot::Reference ref = robot::BuildTaskReference(model, task);
  const RobotJointDesign joints = BuildRobotJointDesign(plant, ref, sim);
  const robot::SimulationResult base = robot::Simulate(plant, ref, sim);
  const IdentifiedRobotModel id = IdentifyRobotModel(plant, ref, sim, joints, base);
  // The torsional mode between 2.5 and 4 Hz (docs/robot.md, Calibration: 3-4 Hz with
  // Joint 6 extended; the task averages over the extension).
  EXPECT_GE(id.mode_hz, 1.5);
  EXPECT_LE(id.mode_hz, 6.0);
  // Validation run (fresh multisine and noise): measured 0.10 and 0.22.
  EXPECT_LT(id.validation_nrmse(0), 0.2);
  EXPECT_LT(id.validation_nrmse(1), 0.3);

  // A correction unlike the multisines: smooth bumps on both joints.
  const Eigen::Index n = ref.samples();
  robot::SimulationInputs in;
  in.joint1_correction = Eigen::VectorXd::Zero(n);
  in.joint2_correction = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * ref.sample_time;
    auto bump = [&](double c, double w) {
      const double x = (t - c) / w;
      return std::abs(x) < 1.0 ? 0.5 + 0.5 * std::cos(std::numbers::pi * x) : 0.0;
    };
    u(k, 0) = 0.3 * bump(1.4, 0.4) - 0.2 * bump(3.4, 0.3);
    u(k, 1) = -0.25 * bump(1.3, 0.35) + 0.2 * bump(3.0, 0.5);
  }
  in.joint1_correction = u.col(0);
  in.joint2_correction = u.col(1);
  robot::SimulationOptions fresh = sim;
  fresh.sensors.seed = 77;
  const robot::SimulationResult run = robot::Simulate(plant, ref, fresh, in);
  Eigen::MatrixXd measured(n, 2);
  measured.col(0) = run.delta_prime - base.delta_prime;
  measured.col(1) = run.phi_e - base.phi_e;
  const Eigen::MatrixXd predicted = Simulate(id.model, u);
  for (int p = 0; p < 2; ++p) {
    const double nrmse = (measured.col(p) - predicted.col(p)).norm() / measured.col(p).norm();
    // Measured with these bumps: 0.2 (delta') and 0.17 (phi_e) on the
    // default plant (0.1 for phi_e on lcd_robot_spec.yaml, whose 2 %
    // friction and 4.3 % twist damping the 2x2 modal model fits better).
    EXPECT_LT(nrmse, p == 0 ? 0.3 : 0.2) << "output " << p;
    RecordProperty(p == 0 ? "nrmse_delta_prime" : "nrmse_phi_e", std::to_string(nrmse));
  }
}

}  // namespace
}  // namespace ilc::studies
