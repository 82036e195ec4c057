// Serial ILC of one elastic joint with the paper's plant-inverse learning
// filter (eq. 24) and a 5th-order, 2 Hz zero-phase Q filter (eqs. 12-13).
//
// The joint is a motor (inertia J_eq, gear ratio N_eq) driving a 1500 kg m^2
// load through an elastic gear (10 Hz locked-motor mode). A motor-side PID
// closes the loop on the motor angle th_m; the load angle th_l, which is
// what must follow the trajectory, is only measured after the trial. The
// ILC adds a learned correction c_j to the motor-side reference:
//
//   r_motor = N_eq r_load + c_j,   e_j = r_load - th_l,
//   c_{j+1} = Q c_j + L Q e_j,     L = P_lu^-1 P_mu (ZPETC for the
//                                  non-minimum-phase sampling zero).
//
// The robot the ILC learns on has a 10 % heavier load than the design model,
// so L is not exact; the frequency-domain factor max |Q| |1 - L P| < 1
// (ConvergenceFactor) says it still converges.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "ilc/core/lti.h"
#include "ilc/design/learning_filter.h"
#include "ilc/design/serial_ilc.h"

int main() {
  const double pi = std::numbers::pi, ts = 1e-3;

  // Nominal model of the joint (design/learning_filter.h, paper eqs. 4-6; docs/robot.md, Elastic drives).
  ilc::design::NominalJointModel model;
  model.drive.n_eq = 150.0;                                      // motor rad per load rad
  model.drive.j_eq = 4.04e-3;                                    // kg m^2, motor side
  model.drive.d_eq = 1e-3;                                       // N m s/rad, motor side
  model.j_l = 1500.0;                                            // kg m^2, load
  model.drive.k_req = model.j_l * std::pow(2.0 * pi * 10.0, 2);  // N m/rad, 10 Hz mode
  model.drive.d_req = 2.0 * 0.03 * std::sqrt(model.drive.k_req * model.j_l);  // 3 % damping
  model.drive.dl = 10.0;  // N m s/rad, load side

  // Motor-side PID for a ~3 Hz loop on the total motor-side inertia.
  const double j = model.drive.j_eq + model.j_l / (model.drive.n_eq * model.drive.n_eq);
  const double w = 2.0 * pi * 3.0;
  const ilc::design::FeedbackGains gains{j * w * w, 0.2 * j * w * w * w, 2.0 * 0.7 * j * w};

  // The design: ZOH plant, closed loop and L (ZPETC by default).
  const ilc::design::JointLearningModel design =
      ilc::design::BuildJointLearningModel(model, gains, ts);
  std::printf("L: preview %d samples, %ld zero(s) of P_lu outside the unit circle (ZPETC)\n",
              design.learning_filter.preview(),
              static_cast<long>(design.learning_filter.uncancelled_zeros().size()));

  // The robot: the same joint with a 10 % heavier load, same controller.
  ilc::design::NominalJointModel robot_model = model;
  robot_model.j_l *= 1.1;
  const ilc::StateSpace robot =
      ilc::design::BuildJointLearningModel(robot_model, gains, ts).closed_loop;

  // One learning channel: L, Q (defaults: 5th order, 2 Hz, zero phase), L Q e.
  const ilc::design::SerialIlcChannel channel("joint", design.learning_filter,
                                              ilc::design::QFilter({}, ts));
  const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(2001, 0.0, 500.0);
  const ilc::design::ConvergenceReport report =
      ilc::design::ConvergenceFactor(channel, ilc::design::SelectOutput(robot, 1), f);
  std::printf("convergence factor max |Q| |1 - L P| = %.3f at %.2f Hz\n", report.max_factor,
              report.max_at_hz);

  // Load trajectory: a 0.5 rad cycloidal move in 2.5 s (velocity and
  // acceleration zero at both ends), at rest before and after; 4 s trial.
  const Eigen::Index samples = 4000;
  Eigen::VectorXd r_load(samples);
  for (Eigen::Index i = 0; i < samples; ++i) {
    const double s = std::clamp((static_cast<double>(i) * ts - 0.5) / 2.5, 0.0, 1.0);
    r_load(i) = 0.5 * (s - std::sin(2.0 * pi * s) / (2.0 * pi));
  }

  // The learning loop. Simulate returns [th_m, th_l] per sample.
  Eigen::VectorXd correction = Eigen::VectorXd::Zero(samples);
  const int trials = 10;
  std::vector<Eigen::VectorXd> errors;
  for (int trial = 0; trial <= trials; ++trial) {
    const Eigen::VectorXd r_motor = model.drive.n_eq * r_load + correction;
    const Eigen::MatrixXd y = ilc::Simulate(robot, r_motor);
    errors.push_back(r_load - y.col(1));
    const Eigen::VectorXd& e = errors.back();
    std::printf("trial %2d: load error |e|_2 = %.3e rad, max|e| = %.3e rad\n", trial, e.norm(),
                e.cwiseAbs().maxCoeff());
    if (trial < trials) correction = channel.Update(correction, e);
  }

  // The error converges to e_inf = (1 - Q) / (1 - Q + Q L P) e_0 per
  // frequency: ~0 well inside Q's band, e_0 above it (the 5th-order 2 Hz
  // zero-phase Q is already 5 % below 1 at 1.5 Hz). Take the last trial as
  // e_inf; the frequency-domain factor bounds the contraction towards it:
  // |e_{j+1} - e_inf| <= factor |e_j - e_inf| (2 % slack for the finite trial).
  const Eigen::VectorXd& e_inf = errors.back();
  double worst_contraction = 0.0;
  for (int j = 0; j + 1 < 6; ++j) {
    const double contraction = (errors[j + 1] - e_inf).norm() / (errors[j] - e_inf).norm();
    worst_contraction = std::max(worst_contraction, contraction);
  }
  const double first = errors.front().norm(), last = e_inf.norm();
  const double ratio = last / first;
  const bool settled = (errors[trials] - errors[trials - 1]).norm() < 1e-3 * last;

  // Self-check: the criterion predicts convergence, the iteration contracts
  // at least as fast as it says, the error fell by more than 20 and settled.
  const bool ok = report.Converges() && worst_contraction <= 1.02 * report.max_factor &&
                  ratio < 0.05 && settled;
  std::printf(
      "check: load error norm fell from %.3e to %.3e rad (ratio %.1e < 0.05, settled %s), "
      "worst contraction %.3f <= factor %.3f: %s\n",
      first, last, ratio, settled ? "yes" : "no", worst_contraction, report.max_factor,
      ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
