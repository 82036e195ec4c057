// Closed-loop output error (DIDIM: Gautier, Janot, Vandanjon, IEEE TCST
// 21(2), 2013): a log taken in the loop of a known sampled PID is fitted by
// simulating the loop from its reference and comparing the measured
// positions (DriveModelOptions::controller, ClosedLoop in drive_models.h).
// Reference data: data/make_closed_loop_data.py (scipy's adaptive
// integrator, the same sampled controller), noise added here.
// Monte Carlo (10 noise seeds each, on the first 2000 samples of each log so
// that the suite stays quick; benchmarks/identification_sweep.py is the
// place for long sweeps): the 3-sigma intervals of the output-error
// covariance must cover the true value in at least 90 % of the runs, on the
// closed-loop rigs and on the drives of data/make_drive_data.py.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "ilc/io/log.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

// make_closed_loop_data.py.
constexpr double kJ = 0.05, kD = 0.2, kFc = 0.5, kTau0 = 0.3;
constexpr double kJm = 4e-3, kDm = 1e-3, kFmc = 0.02, kJl = 2.0, kDl = 0.5, kFlc = 1.0,
                 kTaul = 0.5, kKr = 5000.0, kDr = 10.0, kN = 10.0;

DriveData Load(const char* file, std::vector<std::string> outputs, const char* input) {
  const Log log = ReadLog(std::string(ILC_TEST_DATA_DIR "/") + file);
  DriveData d;
  d.name = file;
  d.sample_time = log.SampleTime();
  d.input = log.Column(input);
  d.outputs = log.Gather(outputs);
  return d;
}

// The first n samples of a log.
DriveData Head(DriveData d, Eigen::Index n) {
  d.input.conservativeResize(n);
  d.outputs.conservativeResize(n, Eigen::NoChange);
  return d;
}

DriveData WithNoise(DriveData d, const std::vector<double>& sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> w(0.0, 1.0);
  for (Eigen::Index k = 0; k < d.outputs.rows(); ++k) {
    for (Eigen::Index c = 0; c < d.outputs.cols(); ++c) d.outputs(k, c) += sigma[static_cast<std::size_t>(c)] * w(rng);
  }
  return d;
}

DriveModelOptions RigidLoop() {
  DriveModelOptions m;
  m.kind = DriveKind::kRigid;
  m.friction_velocity_scale = 0.01;
  m.controller = {20.0, 20.0, 1.4, true};
  return m;
}

ParameterSet RigidStart(const DriveModelOptions& m) {
  ParameterSet p = DefaultParameters(m);
  p.at("J").initial = 0.08;
  p.at("d").initial = 0.1;
  p.at("f_c").initial = 0.2;
  p.at("tau_0").scale = 1.0;
  return p;
}

DriveModelOptions TwoMassLoop() {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.friction_velocity_scale = 0.01;
  m.motor_output_on_load_side = true;
  m.controller = {24.0, 48.0, 3.4, true};
  return m;
}

ParameterSet TwoMassStart(const DriveModelOptions& m) {
  ParameterSet p = DefaultParameters(m);
  p.at("N").initial = kN;
  p.at("J_m").initial = 5e-3;
  p.at("d_m").initial = 2e-3;
  p.at("d_m").scale = 1e-3;
  p.at("f_mc").initial = 0.01;
  p.at("tau_m").fixed = true;
  p.at("J_l").initial = 1.5;
  p.at("d_l").initial = 0.3;
  p.at("f_lc").initial = 0.5;
  p.at("tau_l").scale = 0.5;
  p.at("k_r").initial = 4000.0;
  p.at("d_r").initial = 5.0;
  return p;
}

TEST(ClosedLoopOutputError, RigidAxisNoiseFree) {
  const DriveData d = Load("closed_loop_rigid.csv", {"q"}, "r");
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 100;
  const OutputErrorSummary s = EstimateOutputError(RigidLoop(), RigidStart(RigidLoop()), {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const double truth[] = {kJ, kD, kFc, kTau0};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.result.estimates[i], truth[i], 2e-3 * truth[i]) << s.FullReport();
  }
  EXPECT_LT(s.fit.front().prediction.front().nrmse, 1e-3);
}

TEST(ClosedLoopOutputError, TwoMassDriveNoiseFree) {
  // The first 2000 of its 4000 samples keep the test quick.
  const DriveData d = Head(Load("closed_loop_two_mass.csv", {"theta_m", "theta_l"}, "r"), 2000);
  // The log's motor angle is th_m; the model reports th_m / N.
  DriveData dl = d;
  dl.outputs.col(0) /= kN;
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 100;
  const OutputErrorSummary s =
      EstimateOutputError(TwoMassLoop(), TwoMassStart(TwoMassLoop()), {dl}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kKr], kKr, 1e-2 * kKr) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kDr], kDr, 3e-2 * kDr) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kJl], kJl, 1e-2 * kJl) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kJm], kJm, 1e-2 * kJm) << s.FullReport();
}

// Fraction of runs whose 3-sigma interval covers the truth, per parameter.
struct Coverage {
  std::vector<int> hits;
  int runs = 0;
};

// Each run starts 10 % off the truth (what is tested is the error bar, not
// the basin of attraction).
Coverage MonteCarlo(const DriveModelOptions& m, ParameterSet start, const DriveData& clean,
                    const std::vector<double>& sigma, const std::vector<int>& checked,
                    const std::vector<double>& truth, OutputErrorOptions o, int runs) {
  for (std::size_t i = 0; i < checked.size(); ++i) start.at(checked[i]).initial = 1.1 * truth[i];
  Coverage c;
  c.hits.assign(checked.size(), 0);
  for (int run = 0; run < runs; ++run) {
    const DriveData d = WithNoise(clean, sigma, 500u + static_cast<unsigned>(run));
    const OutputErrorSummary s = EstimateOutputError(m, start, {d}, o);
    if (s.termination == Termination::kFailure || !s.result.covariance_ok) continue;
    ++c.runs;
    for (std::size_t i = 0; i < checked.size(); ++i) {
      const int j = checked[i];
      if (std::abs(s.result.estimates[j] - truth[i]) <= 3.0 * s.result.std[j]) ++c.hits[i];
    }
  }
  return c;
}

void ExpectCoverage(const Coverage& c, int runs, const char* what) {
  EXPECT_EQ(c.runs, runs) << what;
  for (std::size_t i = 0; i < c.hits.size(); ++i) {
    std::cout << what << " parameter " << i << ": 3-sigma coverage " << c.hits[i] << " / " << runs
              << "\n";
    EXPECT_GE(c.hits[i], static_cast<int>(std::ceil(0.9 * runs))) << what << " parameter " << i;
  }
}

TEST(Coverage, ClosedLoopRigidAxis) {
  const DriveData d = Head(Load("closed_loop_rigid.csv", {"q"}, "r"), 2000);
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 100;
  constexpr int runs = 10;
  const Coverage c = MonteCarlo(RigidLoop(), RigidStart(RigidLoop()), d, {2e-4}, {0, 1, 2, 3},
                                {kJ, kD, kFc, kTau0}, o, runs);
  ExpectCoverage(c, runs, "closed-loop rigid");
}

TEST(Coverage, ClosedLoopTwoMassDrive) {
  DriveData d = Head(Load("closed_loop_two_mass.csv", {"theta_m", "theta_l"}, "r"), 2000);
  d.outputs.col(0) /= kN;
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 100;
  constexpr int runs = 10;
  const Coverage c = MonteCarlo(TwoMassLoop(), TwoMassStart(TwoMassLoop()), d, {2e-6, 2e-5},
                                {TwoMassDrive::kJm, TwoMassDrive::kJl, TwoMassDrive::kKr,
                                 TwoMassDrive::kDr},
                                {kJm, kJl, kKr, kDr}, o, runs);
  ExpectCoverage(c, runs, "closed-loop two-mass");
}

// The open-loop drive of make_drive_data.py (torque measured, PD loop in
// the simulation): the output error of the rigid drive.
TEST(Coverage, TorqueDrivenRigidDrive) {
  const DriveData d = Head(Load("rigid_drive.csv", {"q"}, "u"), 2000);
  DriveModelOptions m = RigidLoop();
  m.controller = PidGains{};
  OutputErrorOptions o;
  o.substeps = 16;  // the free run's RK4 error at the friction reversals
  o.shooting_interval = 100;
  constexpr int runs = 10;
  const Coverage c = MonteCarlo(m, RigidStart(m), d, {2e-4}, {0, 1, 2, 3},
                                {kJ, kD, kFc, kTau0}, o, runs);
  ExpectCoverage(c, runs, "torque-driven rigid");
}

}  // namespace
}  // namespace ilc::identification
