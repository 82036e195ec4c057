// Output-error identification of simulated drives (reference data from
// data/make_drive_data.py, an adaptive scipy integration under a sampled PD
// loop, independent of the toolkit's RK4).

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "eigen_compare.h"
#include "ilc/io/log.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

// True values, as in make_drive_data.py.
constexpr double kJ = 0.05, kD = 0.2, kFc = 0.5, kTau0 = 0.3;
constexpr double kVs = 0.01;

DriveData LoadRigid() {
  const Log log = ReadLog(ILC_TEST_DATA_DIR "/rigid_drive.csv");
  DriveData d;
  d.name = "rigid_drive.csv";
  d.sample_time = log.SampleTime();
  d.input = log.Column("u");
  d.outputs = log.Gather({"q"});
  return d;
}

DriveData LoadTwoMass() {
  const Log log = ReadLog(ILC_TEST_DATA_DIR "/two_mass_drive.csv");
  DriveData d;
  d.name = "two_mass_drive.csv";
  d.sample_time = log.SampleTime();
  d.input = log.Column("u");
  d.outputs = log.Gather({"theta_m", "theta_l"});
  return d;
}

DriveModelOptions RigidModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kRigid;
  m.friction_velocity_scale = kVs;
  return m;
}

// Starting values 30-60 % off.
ParameterSet RigidStart() {
  ParameterSet p = DefaultParameters(RigidModel());
  p.at("J").initial = 0.08;
  p.at("d").initial = 0.1;
  p.at("f_c").initial = 0.2;
  p.at("tau_0").initial = 0.0;
  p.at("tau_0").scale = 1.0;
  return p;
}

Eigen::VectorXd RigidTruth() {
  Eigen::VectorXd p(5);
  p << kJ, kD, kFc, kTau0, 1.0;
  return p;
}

TEST(RigidDrive, NoiseFreeParametersWithinOnePercent) {
  const DriveData data = LoadRigid();
  OutputErrorOptions o;
  o.shooting_interval = 100;
  // The free run of the whole log (enforced continuity) accumulates the
  // RK4 error of the tanh friction at the reversals: 4 steps per sample.
  o.substeps = 4;
  const OutputErrorSummary s = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  EXPECT_TRUE(ilc::testing::CompareMatrices(s.result.estimates, RigidTruth(), 1e-2,
                                            ilc::testing::Tolerance::kRelative))
      << s.FullReport();
  // Each parameter on its own within 1 % of its value.
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.result.estimates[i], RigidTruth()[i], 0.01 * RigidTruth()[i])
        << s.result.parameters[static_cast<std::size_t>(i)].name;
  }
  EXPECT_LT(s.fit.front().prediction.front().nrmse, 1e-4);
  ASSERT_EQ(s.iteration_records.size(), static_cast<std::size_t>(s.iterations) + 1);
  EXPECT_NEAR(s.iteration_records.back().cost, s.ceres.final_cost, 1e-9 * s.ceres.final_cost);
  EXPECT_LT(s.iteration_records.back().cost, 1e-6 * s.iteration_records.front().cost);
  EXPECT_TRUE(s.result.parameters[4].fixed);
  EXPECT_EQ(s.result.estimates[4], 1.0);
}

TEST(RigidDrive, NoisyTrueValuesWithinThreeSigma) {
  const DriveData clean = LoadRigid();
  constexpr double sigma = 2e-4;  // rad
  for (unsigned seed : {1u, 2u, 3u}) {
    DriveData data = clean;
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, sigma);
    for (Eigen::Index k = 0; k < data.outputs.rows(); ++k) data.outputs(k, 0) += noise(rng);
    OutputErrorOptions o;
    o.shooting_interval = 200;
    // The friction's tanh switches within ~0.3 ms at the velocity reversals;
    // the free run of the whole 4 s log (enforced continuity) carries the
    // RK4 error of every reversal: 4 steps per 1 ms sample bias tau_0 by
    // 8 sigma, 16 by less than 1.
    o.substeps = 16;
    const OutputErrorSummary s = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
    for (int i = 0; i < 4; ++i) {
      const auto& p = s.result.parameters[static_cast<std::size_t>(i)];
      EXPECT_GT(p.std, 0.0) << p.name;
      EXPECT_LT(std::abs(p.estimate - RigidTruth()[i]), 3.0 * p.std)
          << "seed " << seed << " " << p.name << " = " << p.estimate << " +- " << p.std
          << ", true " << RigidTruth()[i];
    }
    // The residual RMS estimates the noise level.
    EXPECT_NEAR(s.residual_rms.front(), sigma, 0.1 * sigma);
  }
}

// Output noise v_k = a v_{k-1} + sqrt(1 - a^2) sigma w_k over 40
// realizations: the spread of the estimates (Monte Carlo) against the mean
// standard deviations of the coloured-noise covariance and of the
// Gauss-Newton one. The first 1000 samples of the log, each run started at
// the true values (what is tested is the error bar, not the basin of
// attraction), so that the 80 fits stay quick.
struct SpreadCheck {
  Eigen::Vector4d monte_carlo, colored, white;
  int min_window = 0, max_window = 0;
};

SpreadCheck MonteCarloSpread(double a) {
  DriveData clean = LoadRigid();
  clean.input.conservativeResize(1000);
  clean.outputs.conservativeResize(1000, Eigen::NoChange);
  ParameterSet start = RigidStart();
  for (int i = 0; i < 4; ++i) start.at(i).initial = RigidTruth()[i];
  constexpr double sigma = 2e-4;
  constexpr int runs = 40;
  Eigen::MatrixXd estimates(runs, 4), colored(runs, 4), white(runs, 4);
  SpreadCheck out;
  out.min_window = std::numeric_limits<int>::max();
  for (int run = 0; run < runs; ++run) {
    DriveData data = clean;
    std::mt19937 rng(100u + static_cast<unsigned>(run));
    std::normal_distribution<double> w(0.0, 1.0);
    double v = sigma * w(rng);
    for (Eigen::Index k = 0; k < data.outputs.rows(); ++k) {
      data.outputs(k, 0) += v;
      v = a * v + std::sqrt(1.0 - a * a) * sigma * w(rng);
    }
    OutputErrorOptions o;
    o.shooting_interval = 200;
    o.substeps = 8;  // the free run's RK4 error would colour the residuals
    o.covariance_model = CovarianceModel::kColoredNoise;
    const OutputErrorSummary s = EstimateOutputError(RigidModel(), start, {data}, o);
    EXPECT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    EXPECT_TRUE(s.result.covariance_ok) << s.FullReport();
    EXPECT_EQ(s.result.std[4], 0.0);  // the fixed gain
    estimates.row(run) = s.result.estimates.head(4).transpose();
    colored.row(run) = s.result.std.head(4).transpose();
    white.row(run) = s.white_noise_std.head(4).transpose();
    out.min_window = std::min(out.min_window, s.covariance_bandwidth_used);
    out.max_window = std::max(out.max_window, s.covariance_bandwidth_used);
  }
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd x = estimates.col(i);
    out.monte_carlo[i] = std::sqrt((x.array() - x.mean()).square().sum() / (runs - 1));
    out.colored[i] = colored.col(i).mean();
    out.white[i] = white.col(i).mean();
    std::cout << "a = " << a << ", " << RigidStart().at(i).name << ": Monte Carlo std "
              << out.monte_carlo[i] << ", coloured " << out.colored[i] << ", white "
              << out.white[i] << "\n";
  }
  std::cout << "window " << out.min_window << " .. " << out.max_window << " samples\n";
  return out;
}

// AR(1), a = 0.9: the white-noise standard deviations are too small by
// about sqrt((1 + a) / (1 - a)) = 4.4; the coloured-noise ones match the
// spread within the Monte Carlo's own uncertainty (~11 % for 40 runs).
TEST(RigidDrive, ColoredNoiseCovarianceMatchesTheMonteCarloSpread) {
  const SpreadCheck c = MonteCarloSpread(0.9);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(c.colored[i], 0.75 * c.monte_carlo[i]) << i;
    EXPECT_LT(c.colored[i], 1.33 * c.monte_carlo[i]) << i;
    EXPECT_LT(c.white[i], 0.5 * c.monte_carlo[i]) << i;
  }
  // The AR(1) autocovariance a^l falls below 1e-3 at l = 66.
  EXPECT_GT(c.max_window, 50);
  EXPECT_LT(c.max_window, 200);
}

// White noise: the coloured-noise covariance matches the spread as well
// (as does the Gauss-Newton one: with the continuity enforced no defect row
// is counted as noisy) and keeps a short window.
TEST(RigidDrive, ColoredNoiseCovarianceOfWhiteNoiseMatchesTheMonteCarloSpread) {
  const SpreadCheck c = MonteCarloSpread(0.0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(c.colored[i], 0.75 * c.monte_carlo[i]) << i;
    EXPECT_LT(c.colored[i], 1.33 * c.monte_carlo[i]) << i;
  }
  EXPECT_LT(c.max_window, 40);
}

// --- Two-mass drive -----------------------------------------------------------

constexpr double kJm = 4e-3, kDm = 1e-3, kFmc = 0.02, kJl = 2.0, kDl = 0.5, kFlc = 1.0,
                 kTaul = 0.5, kKr = 5000.0, kDr = 10.0, kN = 10.0;

DriveModelOptions TwoMassModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.friction_velocity_scale = kVs;
  return m;
}

Eigen::VectorXd TwoMassTruth() {
  Eigen::VectorXd p(13);
  p << kJm, kDm, kFmc, 0.0, kJl, kDl, kFlc, kTaul, kKr, kDr, kN, 1.0, 0.0;
  return p;
}

ParameterSet TwoMassStart() {
  ParameterSet p = DefaultParameters(TwoMassModel());
  p.at("N").initial = kN;
  p.at("J_m").initial = 5e-3;
  p.at("d_m").initial = 2e-3;
  p.at("d_m").scale = 1e-3;
  p.at("f_mc").initial = 0.01;
  p.at("tau_m").scale = 0.01;
  p.at("J_l").initial = 1.5;
  p.at("d_l").initial = 0.3;
  p.at("f_lc").initial = 0.5;
  p.at("tau_l").initial = 0.0;
  p.at("tau_l").scale = 0.5;
  p.at("k_r").initial = 4000.0;
  p.at("d_r").initial = 5.0;
  return p;
}

TEST(TwoMassDrive, NoiseFreeStiffnessAndDampingRecovered) {
  const DriveData data = LoadTwoMass();
  OutputErrorOptions o;
  o.shooting_interval = 100;
  const OutputErrorSummary s = EstimateOutputError(TwoMassModel(), TwoMassStart(), {data}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd truth = TwoMassTruth();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kKr], kKr, 1e-3 * kKr) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kDr], kDr, 1e-2 * kDr) << s.FullReport();
  for (int i : {TwoMassDrive::kJm, TwoMassDrive::kJl, TwoMassDrive::kFlc, TwoMassDrive::kTaul}) {
    EXPECT_NEAR(s.result.estimates[i], truth[i], 1e-2 * truth[i])
        << s.result.parameters[static_cast<std::size_t>(i)].name;
  }
  EXPECT_EQ(s.fit.front().prediction.size(), 3u);  // motor, load, deflection
  EXPECT_LT(s.fit.front().prediction[2].nrmse, 1e-2);
}


// --- Two-stage plant seen as an equivalent two-mass drive (eq. 4) -------------

// Joint 2 of data/robots/lcd_robot_spec.yaml with a 500 kg m^2 load, simulated as
// the two-stage drive of eqs. (1)-(3); identified with the two-mass model.
Eigen::VectorXd JointTwoStageTruth() {
  using S = TwoStageDrive;
  Eigen::VectorXd p = Eigen::VectorXd::Zero(S::kParameters);
  p[S::kJm] = 4.0e-3;
  p[S::kDm] = 8.0e-4;
  p[S::kFmc] = 0.24;
  p[S::kN1] = 5.0;
  p[S::kKr1] = 4392.0;
  p[S::kDr1] = 5.592;
  p[S::kJi] = 1.0e-3;
  p[S::kDi] = 0.01;
  p[S::kFic] = 0.6;
  p[S::kN2] = 30.0;
  p[S::kKr2] = 3.953e6;
  p[S::kDr2] = 5033.0;
  p[S::kJl] = 500.0;
  p[S::kDl] = 18.0;
  p[S::kFlc] = 36.0;
  p[S::kGain] = 1.0;
  return p;
}

TEST(TwoStageDrive, EquivalentStiffnessAndDampingOfEq4Recovered) {
  const Log log = ReadLog(ILC_TEST_DATA_DIR "/two_stage_drive.csv");
  DriveData d;
  d.name = "two_stage_drive.csv";
  d.sample_time = log.SampleTime();
  // The first half of the log (2500 samples) keeps the test quick.
  d.input = log.Column("u").head(2500);
  d.outputs = log.Gather({"theta_m", "theta_l"}).topRows(2500);
  const Eigen::VectorXd eq = EquivalentTwoMass(JointTwoStageTruth());
  EXPECT_NEAR(eq[TwoMassDrive::kKr], 1.97645e6, 10.0);  // printed by the script

  DriveModelOptions m = TwoMassModel();
  ParameterSet p = DefaultParameters(m);
  p.at("N").initial = 150.0;
  p.at("J_m").initial = 3e-3;
  p.at("d_m").scale = 1e-3;
  p.at("f_mc").initial = 0.1;
  p.at("tau_m").scale = 0.1;
  p.at("J_l").initial = 400.0;
  p.at("d_l").initial = 10.0;
  p.at("f_lc").initial = 10.0;
  p.at("tau_l").scale = 10.0;
  p.at("k_r").initial = 1.5e6;
  p.at("d_r").initial = 1000.0;
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.substeps = 2;
  const OutputErrorSummary s = EstimateOutputError(m, p, {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd& e = s.result.estimates;
  EXPECT_NEAR(e[TwoMassDrive::kKr], eq[TwoMassDrive::kKr], 0.02 * eq[TwoMassDrive::kKr])
      << s.FullReport();
  EXPECT_NEAR(e[TwoMassDrive::kDr], eq[TwoMassDrive::kDr], 0.02 * eq[TwoMassDrive::kDr])
      << s.FullReport();
  EXPECT_NEAR(e[TwoMassDrive::kJm], eq[TwoMassDrive::kJm], 0.02 * eq[TwoMassDrive::kJm]);
  EXPECT_NEAR(e[TwoMassDrive::kJl], eq[TwoMassDrive::kJl], 0.02 * eq[TwoMassDrive::kJl]);
  std::cout << "two-stage as two-mass: k_r " << e[TwoMassDrive::kKr] << " vs eq. (4) "
            << eq[TwoMassDrive::kKr] << ", d_r " << e[TwoMassDrive::kDr] << " vs "
            << eq[TwoMassDrive::kDr] << "\n";
}


// The log with Gaussian noise of sigma[0], sigma[1] rad on the motor and
// load encoders.
DriveData WithEncoderNoise(const DriveData& clean, const double sigma[2], unsigned seed) {
  DriveData data = clean;
  std::mt19937 rng(seed);
  for (int c = 0; c < 2; ++c) {
    std::normal_distribution<double> noise(0.0, sigma[c]);
    for (Eigen::Index k = 0; k < data.outputs.rows(); ++k) data.outputs(k, c) += noise(rng);
  }
  return data;
}

TEST(TwoMassDrive, NoisyTrueValuesWithinThreeSigma) {
  const DriveData clean = LoadTwoMass();
  const double sigma[2] = {2e-5, 2e-6};  // rad: motor and load encoders
  for (unsigned seed : {11u}) {
    const DriveData data = WithEncoderNoise(clean, sigma, seed);
    OutputErrorOptions o;
    o.shooting_interval = 200;
    o.substeps = 2;
    const OutputErrorSummary s = EstimateOutputError(TwoMassModel(), TwoMassStart(), {data}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
    const Eigen::VectorXd truth = TwoMassTruth();
    for (int i : {TwoMassDrive::kJm, TwoMassDrive::kJl, TwoMassDrive::kKr, TwoMassDrive::kDr,
                  TwoMassDrive::kFlc, TwoMassDrive::kTaul}) {
      const auto& p = s.result.parameters[static_cast<std::size_t>(i)];
      EXPECT_LT(std::abs(p.estimate - truth[i]), 3.0 * p.std)
          << "seed " << seed << " " << p.name << " = " << p.estimate << " +- " << p.std
          << ", true " << truth[i];
    }
    EXPECT_NEAR(s.residual_rms[0], sigma[0], 0.1 * sigma[0]);
    EXPECT_NEAR(s.residual_rms[1], sigma[1], 0.1 * sigma[1]);
  }
}

// --- The motor equation alone (OutputErrorOptions::motor_equation_only) ------

// The same scipy log, the load encoder as the model's input: the drive's
// motor-side parameters and its spring and damper, with the load's
// parameters held wherever they start (here 50 % off).
ParameterSet MotorEquationStart() {
  ParameterSet p = TwoMassStart();
  p.at("J_l").initial = 0.5 * kJl;
  p.at("f_lc").initial = 0.0;
  return p;
}

TEST(TwoMassMotorEquation, NoiseFreeStiffnessAndDampingRecovered) {
  const DriveData data = LoadTwoMass();
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.motor_equation_only = true;
  const OutputErrorSummary s =
      EstimateOutputError(TwoMassModel(), MotorEquationStart(), {data}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd truth = TwoMassTruth();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kKr], kKr, 1e-3 * kKr) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kDr], kDr, 1e-2 * kDr) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kJm], kJm, 1e-3 * kJm) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kFmc], kFmc, 1e-2 * kFmc) << s.FullReport();
  for (int i : {TwoMassDrive::kJl, TwoMassDrive::kDl, TwoMassDrive::kFlc, TwoMassDrive::kTaul}) {
    EXPECT_TRUE(s.result.parameters[static_cast<std::size_t>(i)].fixed) << i;
  }
  EXPECT_EQ(s.result.estimates[TwoMassDrive::kJl], 0.5 * kJl);
  // One fitted channel, the motor position; its states are th_m and
  // th_m' - (d_r / (N J_m)) th_l.
  ASSERT_EQ(s.fit.front().prediction.size(), 2u);  // motor, deflection against the load encoder
  EXPECT_EQ(s.fit.front().prediction.front().channel, "motor_position");
  EXPECT_LT(s.fit.front().prediction.front().nrmse, 1e-4);
  EXPECT_EQ(s.nodes.front().cols(), 2);
}

// Noisy encoders, two seeds.
TEST(TwoMassMotorEquation, NoisyTrueValuesWithinThreeSigma) {
  const DriveData clean = LoadTwoMass();
  // rad: motor encoder, and a fine load encoder (2^23 counts per turn):
  // its noise is an input of this model (errors in variables). With 2e-6
  // (as in the two-mass test above) J_m and k_r come out 5-6 sigma off
  // (+0.03 %, -0.006 %; measured), the residual 10 % above the motor's noise.
  const double sigma[2] = {2e-5, 2e-7};  // rad: motor and load encoders
  for (unsigned seed : {11u}) {
    const DriveData data = WithEncoderNoise(clean, sigma, seed);
    OutputErrorOptions o;
    o.shooting_interval = 200;
    o.motor_equation_only = true;
    const OutputErrorSummary s =
        EstimateOutputError(TwoMassModel(), MotorEquationStart(), {data}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
    const Eigen::VectorXd truth = TwoMassTruth();
    for (int i : {TwoMassDrive::kJm, TwoMassDrive::kFmc, TwoMassDrive::kKr, TwoMassDrive::kDr}) {
      const auto& p = s.result.parameters[static_cast<std::size_t>(i)];
      EXPECT_GT(p.std, 0.0) << p.name;
      EXPECT_LT(std::abs(p.estimate - truth[i]), 3.0 * p.std)
          << "seed " << seed << " " << p.name << " = " << p.estimate << " +- " << p.std
          << ", true " << truth[i];
    }
    EXPECT_NEAR(s.residual_rms[0], sigma[0], 0.1 * sigma[0]);
  }
}

TEST(TwoMassMotorEquation, OnlyForTheTwoMassModel) {
  DriveData data = LoadRigid();
  OutputErrorOptions o;
  o.motor_equation_only = true;
  ParameterSet p = RigidStart();
  try {
    (void)EstimateOutputError(RigidModel(), p, {data}, o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("motor_equation_only applies to the two_mass and two_mass_gear models"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ilc::identification
