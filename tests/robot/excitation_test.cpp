// Identification excitations (BuildExcitationReference): the chirp's
// instantaneous frequency from its zero crossings, the multisine's lines
// in the amplitude spectrum, the analytic derivatives against finite
// differences, and a closed-loop chirp on Joint 1 whose load-to-motor
// response peaks at the eq. (4) locked-motor mode.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ilc/robot/drives.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulator.h"
#include "ilc/robot/vibration.h"

namespace ilc::robot {
namespace {

RobotParameters Shipped() {
  return ReadRobotParameters(ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

// The excited coordinate minus its (constant) posture value.
Eigen::VectorXd Excitation(const Reference& ref, int joint) {
  const int c = kJointCoordinate[joint - 1];
  return ref.q.col(c).array() - ref.q(0, c);
}

TEST(RobotExcitation, ChirpSweepsLogarithmicallyFromFMinToFMax) {
  const RobotModel model(Shipped(), true);
  ExcitationOptions o;
  o.joint = 2;
  o.f_min_hz = 0.5;
  o.f_max_hz = 20.0;
  o.duration_s = 10.0;
  o.amplitude = 2e-3;
  const Reference ref = BuildExcitationReference(model, o);
  ASSERT_EQ(ref.samples(), 10001);
  const Eigen::VectorXd x = Excitation(ref, 2);
  // Zero crossings by linear interpolation; two successive crossings are
  // half a period apart, so the local frequency at their midpoint is
  // 1 / (2 dt). The last sample is left out: the envelope, not the
  // phase, takes the signal to zero there.
  std::vector<double> crossings;
  for (Eigen::Index k = 0; k + 2 < x.size(); ++k) {
    if (x(k) == 0.0 || (x(k) < 0) != (x(k + 1) < 0)) {
      if (x(k) == x(k + 1)) continue;
      crossings.push_back((k + x(k) / (x(k) - x(k + 1))) * 1e-3);
    }
  }
  ASSERT_GT(crossings.size(), 100u);
  int checked = 0;
  double first_f = 0.0, last_f = 0.0;
  for (std::size_t i = 1; i < crossings.size(); ++i) {
    const double t = 0.5 * (crossings[i] + crossings[i - 1]);
    const double f = 0.5 / (crossings[i] - crossings[i - 1]);
    const double expected = o.f_min_hz * std::pow(o.f_max_hz / o.f_min_hz, t / o.duration_s);
    if (first_f == 0.0) first_f = f;
    last_f = f;
    EXPECT_NEAR(f / expected, 1.0, 0.02) << "at t = " << t << " s";
    ++checked;
  }
  EXPECT_GT(checked, 100);
  // The sweep starts at f_min and ends at f_max (the first half period
  // averages over 0.85 s of the sweep).
  EXPECT_GT(first_f, o.f_min_hz);
  EXPECT_LT(first_f, 1.2 * o.f_min_hz);
  EXPECT_NEAR(last_f, o.f_max_hz, 0.02 * o.f_max_hz);
  // Amplitude outside the ramps.
  const Eigen::Index a = 1000, b = 9000;
  EXPECT_NEAR(x.segment(a, b - a).cwiseAbs().maxCoeff(), o.amplitude, 1e-3 * o.amplitude);
  EXPECT_EQ(x(0), 0.0);
  EXPECT_NEAR(x(x.size() - 1), 0.0, 1e-12);
}

TEST(RobotExcitation, MultisineLinesAtTheLogSpacedFrequencies) {
  const RobotModel model(Shipped(), true);
  ExcitationOptions o;
  o.joint = 1;
  o.signal = ExcitationOptions::Signal::kMultisine;
  o.multisine_components = 5;
  o.f_min_hz = 0.5;
  o.f_max_hz = 8.0;
  o.duration_s = 20.0;
  o.ramp_s = 0.5;
  o.amplitude = 1e-3;
  const Reference ref = BuildExcitationReference(model, o);
  const Eigen::VectorXd x = Excitation(ref, 1);
  const double df = 0.01;
  const Spectrum s = AmplitudeSpectrum(x, 1e-3, df, 10.0);
  // 0.5 * 16^(i/4): 0.5, 1, 2, 4, 8 Hz, each a line of amplitude
  // amplitude / sqrt(components) (RMS of the sum amplitude / sqrt(2)),
  // times 0.975, the mean of the envelope (two 0.5 s ramps in 20 s).
  const std::vector<double> lines = {0.5, 1.0, 2.0, 4.0, 8.0};
  const double line_amplitude = o.amplitude / std::sqrt(5.0);
  auto at = [&](double f) {
    return s.amplitude(static_cast<Eigen::Index>(std::lround(f / df)) - 1);
  };
  for (double f : lines) {
    EXPECT_NEAR(at(f), 0.975 * line_amplitude, 0.03 * line_amplitude) << f << " Hz";
    // A local maximum of the spectrum.
    EXPECT_GT(at(f), at(f - 5 * df)) << f << " Hz";
    EXPECT_GT(at(f), at(f + 5 * df)) << f << " Hz";
  }
  // Between the lines (geometric means) there is nearly nothing.
  for (std::size_t i = 1; i < lines.size(); ++i) {
    EXPECT_LT(at(std::sqrt(lines[i] * lines[i - 1])), 0.1 * line_amplitude);
  }
  // The largest line is one of the components.
  const double peak = s.PeakHz();
  double nearest = 1e9;
  for (double f : lines) nearest = std::min(nearest, std::abs(peak - f));
  EXPECT_LE(nearest, df + 1e-12);
  const Eigen::Index a = 1000, b = 19000;
  const double rms = std::sqrt(x.segment(a, b - a).squaredNorm() / (b - a));
  EXPECT_NEAR(rms, o.amplitude / std::sqrt(2.0), 0.02 * o.amplitude);
}

TEST(RobotExcitation, DerivativesMatchFiniteDifferences) {
  const RobotModel model(Shipped(), true);
  for (auto signal : {ExcitationOptions::Signal::kChirp, ExcitationOptions::Signal::kMultisine}) {
    ExcitationOptions o;
    o.joint = 6;
    o.signal = signal;
    o.duration_s = 4.0;
    o.f_max_hz = 10.0;
    o.amplitude = 1e-2;
    const Reference ref = BuildExcitationReference(model, o);
    const int c = kB6;
    const double h = 1e-3;
    double worst_v = 0, worst_a = 0, peak_v = 0, peak_a = 0;
    for (Eigen::Index k = 1; k + 1 < ref.samples(); ++k) {
      // The raised-cosine envelope is C1: its second derivative jumps where
      // the ramps meet the flat part, so the difference quotient of qd
      // straddling those instants is no estimate of qdd.
      const double t = static_cast<double>(k) * h;
      if (std::abs(t - o.ramp_s) < 1.5 * h || std::abs(t - (o.duration_s - o.ramp_s)) < 1.5 * h)
        continue;
      const double v = (ref.q(k + 1, c) - ref.q(k - 1, c)) / (2 * h);
      const double a = (ref.qd(k + 1, c) - ref.qd(k - 1, c)) / (2 * h);
      worst_v = std::max(worst_v, std::abs(v - ref.qd(k, c)));
      worst_a = std::max(worst_a, std::abs(a - ref.qdd(k, c)));
      peak_v = std::max(peak_v, std::abs(ref.qd(k, c)));
      peak_a = std::max(peak_a, std::abs(ref.qdd(k, c)));
    }
    // Central differences err by (2 pi f h)^2 / 6 ~ 7e-4 at 10 Hz.
    EXPECT_LT(worst_v, 2e-3 * peak_v);
    EXPECT_LT(worst_a, 2e-3 * peak_a);
    // Other coordinates stay at the posture.
    EXPECT_EQ(ref.qd.col(kX1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_NEAR(ExtensionForArmAngle(model, ref.q(0, kB6)), o.extension_m, 1e-12);
  }
}

TEST(RobotExcitation, JointOneLoadResponsePeaksAtTheLockedMotorMode) {
  // Chirp on Joint 1 in closed loop. The load follows the motor through the
  // transmission, q_l / (q_m / N_eq) = k_req / (J_l s^2 + d s + k_req), so
  // the ratio of their spectra peaks at the eq. (4) locked-motor mode
  // sqrt(k_req / J_l) / 2 pi with J_l the mass Joint 1 moves.
  const RobotParameters p = Shipped();
  const RobotModel model(p, true);
  ExcitationOptions o;
  o.joint = 1;
  o.f_min_hz = 2.0;
  o.f_max_hz = 20.0;
  o.duration_s = 5.0;
  o.ramp_s = 0.25;
  o.amplitude = 2e-4;
  o.height_m = 3.5;
  const Reference ref = BuildExcitationReference(model, o);
  SimulationOptions sim;
  sim.sensors.tracker_noise_m = 0.0;
  const SimulationResult r = Simulate(p, ref, sim);

  RobotData data;
  ComputeMassMatrix(model, ref.q.row(0).transpose(), data);
  const double f_locked = EquivalentLockedMotorModeHz(p.drives[0], data.M(kX1, kX1));
  ASSERT_GT(f_locked, o.f_min_hz + 1.0);
  ASSERT_LT(f_locked, o.f_max_hz - 2.0);

  const double n_eq = MakeEquivalentDrive(p.drives[0]).n_eq;
  const Eigen::VectorXd load = r.q.col(kX1);
  const Eigen::VectorXd motor = r.motor_position.col(0) / n_eq;
  const double df = 0.02;
  const Spectrum sl = AmplitudeSpectrum(load, 1e-3, df, o.f_max_hz);
  const Spectrum sm = AmplitudeSpectrum(motor, 1e-3, df, o.f_max_hz);
  double best = 0.0, f_peak = 0.0;
  for (Eigen::Index i = 0; i < sl.amplitude.size(); ++i) {
    const double f = sl.frequency_hz(i);
    if (f < o.f_min_hz + 0.5 || f > o.f_max_hz - 1.0) continue;  // the sweep's ends
    const double ratio = sl.amplitude(i) / sm.amplitude(i);
    if (ratio > best) {
      best = ratio;
      f_peak = f;
    }
  }
  RecordProperty("peak_hz", std::to_string(f_peak));
  RecordProperty("locked_motor_mode_hz", std::to_string(f_locked));
  EXPECT_NEAR(f_peak / f_locked, 1.0, 0.04)
      << "peak " << f_peak << " Hz, eq. (4) " << f_locked << " Hz";
  EXPECT_GT(best, 2.0);  // a resonance, not a flat ratio
}

}  // namespace
}  // namespace ilc::robot
