// The reference correction r_q of Joints 1 and 2 with and without the
// linear model feedforward of paper eq. (20) (ControllerOptions::
// correction_feedforward): with it the motor follows q_md + r_q almost
// without feedback, and the load moves by r_q / N_eq where the correction
// is slow against the drive's mode.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "ilc/robot/drives.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"

namespace ilc::robot {
namespace {

// The shipped plant without Coulomb friction: at rest, Joints 1 and 2 of the
// task start moving with the correction, and the breakaway friction, which
// no linear feedforward cancels, would dominate the motor's lag (about
// 0.2 N m of the 0.27 N m a 0.1 rad bump on Joint 1 needs).
RobotParameters FrictionlessPlant() {
  RobotParameters p =
      ReadRobotParameters(ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
  for (DriveParameters& d : p.drives) d.fmc = d.flc = 0.0;
  return p;
}

double Rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / v.size()); }

// A raised-cosine bump of `amplitude` motor rad between t0 and t1 (s).
Eigen::VectorXd Bump(Eigen::Index n, double t0, double t1, double amplitude) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    if (t > t0 && t < t1)
      r(k) = amplitude * 0.5 * (1.0 - std::cos(2.0 * M_PI * (t - t0) / (t1 - t0)));
  }
  return r;
}

struct Responses {
  Eigen::MatrixXd motor_error;  // N x 2: change of q_mr - q_m caused by the correction
  Eigen::MatrixXd load;         // N x 2: change of the load position caused by it
};

Responses RunWithAndWithoutCorrection(bool feedforward, const SimulationInputs& inputs) {
  const RobotParameters p = FrictionlessPlant();
  const RobotModel model(p, true);
  TaskOptions task;
  task.height_m = 1.6;
  const Reference ref = BuildTaskReference(model, task);
  SimulationOptions options;
  options.sensors.tracker_noise_m = 0.0;
  options.sensors.encoder_counts_per_rev = 0.0;
  options.controller.correction_feedforward = feedforward;
  const SimulationResult base = Simulate(p, ref, options);
  const SimulationResult corrected = Simulate(p, ref, options, inputs);
  Responses out;
  out.motor_error = (corrected.motor_reference - corrected.motor_position -
                     (base.motor_reference - base.motor_position))
                        .leftCols(2);
  out.load.resize(ref.samples(), 2);
  out.load.col(0) = corrected.q.col(kX1) - base.q.col(kX1);
  out.load.col(1) = corrected.q.col(kTh2) - base.q.col(kTh2);
  return out;
}

TEST(RobotCorrectionFeedforward, MotorFollowsTheCorrectionAndTheLoadMovesByItOverNeq) {
  const RobotParameters p = FrictionlessPlant();
  const Eigen::Index n = 5201;
  SimulationInputs inputs;
  inputs.joint1_correction = Bump(n, 1.0, 3.0, 0.2);  // motor rad, 2 s wide
  inputs.joint2_correction = Bump(n, 1.5, 3.5, 0.1);
  const Responses with = RunWithAndWithoutCorrection(true, inputs);
  const Responses without = RunWithAndWithoutCorrection(false, inputs);
  for (int j = 0; j < 2; ++j) {
    const double n_eq = MakeEquivalentDrive(NominalParameters(p, {}).drives[j]).n_eq;
    const Eigen::VectorXd& r = j == 0 ? inputs.joint1_correction : inputs.joint2_correction;
    // The feedback has far less to do with the feedforward (what remains is
    // the nominal model's 7 % inertia and stiffness error).
    const double ratio = Rms(with.motor_error.col(j)) / Rms(without.motor_error.col(j));
    std::printf("joint %d: motor error with / without feedforward %.3f\n", j + 1, ratio);
    EXPECT_LT(ratio, 0.3) << "joint " << j + 1;
    // Quasi-static: the load follows r / N_eq (a 2 s bump against modes above
    // 5 Hz); what is left is the nominal model's 7 % error and the plant's
    // friction, a few % of the bump.
    const Eigen::VectorXd expected = r / n_eq;
    EXPECT_LT(Rms(with.load.col(j) - expected), 0.1 * Rms(expected)) << "joint " << j + 1;
    EXPECT_LT(Rms(with.load.col(j) - expected), Rms(without.load.col(j) - expected))
        << "joint " << j + 1;
  }
}

}  // namespace
}  // namespace ilc::robot
