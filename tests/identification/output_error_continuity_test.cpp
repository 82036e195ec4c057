// Output error with the continuity enforced (Continuity::kEnforced): the
// estimate is that of the simulation error of the whole log, so it must not
// depend on the numerical device, the shooting interval K and the starting
// weight w, and it must equal a single-shooting fit (one interval per log).
// The prediction-error method (Continuity::kPenalty) is the K-step
// predictor and does depend on them. Reference data: data/make_drive_data.py
// (scipy's adaptive integrator under a sampled PD loop).

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "ilc/io/log.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

DriveData LoadRigid(double sigma, unsigned seed) {
  const Log log = ReadLog(ILC_TEST_DATA_DIR "/rigid_drive.csv");
  DriveData d;
  d.name = "rigid_drive.csv";
  d.sample_time = log.SampleTime();
  d.input = log.Column("u");
  d.outputs = log.Gather({"q"});
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (Eigen::Index k = 0; k < d.outputs.rows(); ++k) d.outputs(k, 0) += noise(rng);
  return d;
}

DriveModelOptions RigidModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kRigid;
  m.friction_velocity_scale = 0.01;
  return m;
}

ParameterSet RigidStart() {
  ParameterSet p = DefaultParameters(RigidModel());
  p.at("J").initial = 0.08;
  p.at("d").initial = 0.1;
  p.at("f_c").initial = 0.2;
  p.at("tau_0").scale = 1.0;
  return p;
}

// The first n samples of the noisy log (seed 7), for the quick tests.
DriveData RigidHead(Eigen::Index n) {
  DriveData data = LoadRigid(2e-4, 7u);
  data.input.conservativeResize(n);
  data.outputs.conservativeResize(n, Eigen::NoChange);
  return data;
}

// Largest |a_i - b_i| / std_i over the free parameters.
double MaxShiftInStd(const EstimatedParameters& a, const EstimatedParameters& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.parameters.size(); ++i) {
    if (a.parameters[i].fixed) continue;
    worst = std::max(worst, std::abs(a.parameters[i].estimate - b.parameters[i].estimate) /
                                a.parameters[i].std);
  }
  return worst;
}

// An integrating plant (a rigid drive driven by its measured closed-loop
// torque), 4000 samples: K = 10 and 500 at w = 1e2, w = 1e4 and 1e6 at
// K = 100 move no estimate by more than 0.01 of its standard deviation
// from K = 100, w = 1e2 (the required bound is 0.5), and the standard
// deviations agree within 1 % (the whole 3 x 3 sweep is
// benchmarks/identification_sweep.py's, on the simulated robot).
TEST(EnforcedContinuity, RigidDriveEstimateIndependentOfIntervalAndWeight) {
  const DriveData data = LoadRigid(2e-4, 7u);
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 100;
  o.continuity_weight = 1e2;
  const OutputErrorSummary ref = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  ASSERT_EQ(ref.termination, Termination::kConverged) << ref.FullReport();
  ASSERT_TRUE(ref.continuity_met);
  ASSERT_TRUE(ref.result.covariance_ok);
  for (const auto& [K, w] : std::vector<std::pair<int, double>>{{10, 1e2}, {500, 1e2}, {100, 1e4}, {100, 1e6}}) {
    {
      o.shooting_interval = K;
      o.continuity_weight = w;
      const OutputErrorSummary s = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
      ASSERT_EQ(s.termination, Termination::kConverged) << "K " << K << " w " << w << "\n"
                                                        << s.FullReport();
      EXPECT_LT(MaxShiftInStd(ref.result, s.result), 0.01) << "K " << K << " w " << w;
      for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(s.result.std[i], ref.result.std[i], 0.01 * ref.result.std[i]);
      }
      std::cout << "rigid K " << K << " w " << w << ":";
      for (int i = 0; i < 4; ++i) {
        std::cout << " " << s.result.parameters[static_cast<std::size_t>(i)].name << " "
                  << s.result.estimates[i] << " +- " << s.result.std[i];
      }
      std::cout << "\n";
    }
  }
}

// A parameter on its bound: Ceres keeps a bound by projecting its steps,
// which stall along the other parameters' valleys while the bound is
// active, so the estimator holds a parameter that ends on its bound and
// solves again. The upper bound of the viscous friction d is put at 3/4 of
// its true value: the estimate ends on it, is reported there, and the other
// estimates and their standard deviations are those of an independent fit
// with d fixed at that value (no bound active), at K = 10 and 500 alike.
TEST(EnforcedContinuity, ParameterOnItsBoundIsHeldAndTheOthersMinimiseOnTheFace) {
  const DriveData data = RigidHead(1000);
  OutputErrorOptions o;
  o.substeps = 4;
  ParameterSet held = RigidStart();
  held.at("d").initial = 0.15;  // 3/4 of the plant's 0.2 N m s/rad
  held.at("d").fixed = true;
  o.shooting_interval = 100;
  const OutputErrorSummary ref = EstimateOutputError(RigidModel(), held, {data}, o);
  ASSERT_EQ(ref.termination, Termination::kConverged) << ref.FullReport();
  ASSERT_TRUE(ref.result.covariance_ok);
  ParameterSet bounded = RigidStart();
  bounded.at("d").initial = 0.1;
  bounded.at("d").upper = 0.15;
  for (int K : {10, 500}) {
    o.shooting_interval = K;
    const OutputErrorSummary s = EstimateOutputError(RigidModel(), bounded, {data}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
    const int d = bounded.IndexOf("d");
    EXPECT_TRUE(s.result.parameters[static_cast<std::size_t>(d)].at_bound);
    EXPECT_NEAR(s.result.estimates[d], 0.15, 1e-12);
    ASSERT_EQ(s.held_at_bound, std::vector<std::string>{"d"});
    for (const char* n : {"J", "f_c", "tau_0"}) {
      const int i = bounded.IndexOf(n);
      EXPECT_NEAR(s.result.estimates[i], ref.result.estimates[i], 0.01 * ref.result.std[i])
          << "K " << K << " " << n << "\n" << s.FullReport();
      EXPECT_NEAR(s.result.std[i], ref.result.std[i], 0.01 * ref.result.std[i]) << n;
    }
  }
}

// Starts around the estimate (OutputErrorOptions::starts): on a model that
// contains the system every start ends at the same minimum, the estimate
// is the one without starts, and every end point is listed, lowest first.
TEST(EnforcedContinuity, StartsAroundTheEstimateFindTheSameMinimum) {
  const DriveData data = RigidHead(1000);
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 100;
  const OutputErrorSummary ref = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  ASSERT_EQ(ref.termination, Termination::kConverged) << ref.FullReport();
  EXPECT_TRUE(ref.local_minima.empty());
  o.starts = 3;
  const OutputErrorSummary s = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  ASSERT_EQ(s.local_minima.size(), 4u) << s.FullReport();
  EXPECT_LT(MaxShiftInStd(ref.result, s.result), 0.01) << s.FullReport();
  for (std::size_t i = 0; i < s.local_minima.size(); ++i) {
    const auto& m = s.local_minima[i];
    if (i > 0) {
      EXPECT_GE(m.cost, s.local_minima[i - 1].cost);
    }
    EXPECT_NEAR(m.cost, ref.ceres.final_cost, 1e-6 * ref.ceres.final_cost) << m.start;
  }
  EXPECT_EQ(s.local_minima.front().estimates, s.result.estimates);
}

// The same log with the soft penalty (the K-step prediction-error method):
// its estimate moves with K by more than the half standard deviation that
// bounds the output error (about 1 here), which is why it is not called
// output error.
TEST(PenalisedContinuity, PredictionErrorEstimateDependsOnTheHorizon) {
  const DriveData data = LoadRigid(2e-4, 7u);
  OutputErrorOptions o;
  o.substeps = 4;
  o.continuity = Continuity::kPenalty;
  o.continuity_weight = 1.0;
  o.shooting_interval = 10;
  const OutputErrorSummary a = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  o.shooting_interval = 500;
  const OutputErrorSummary b = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  ASSERT_NE(a.termination, Termination::kFailure);
  ASSERT_NE(b.termination, Termination::kFailure);
  EXPECT_TRUE(a.continuation.empty());
  EXPECT_GT(a.max_defect, 1e-2);
  EXPECT_GT(MaxShiftInStd(a.result, b.result), 0.5);
}

// Single shooting, independently of the estimator: Gauss-Newton on the
// residuals of one interval covering the log (OutputErrorResiduals with
// K = n: no node after the first, no continuity row), started from the
// estimate `s`, over its free parameters and the initial state. Returns
// the parameters after `steps` steps.
Eigen::VectorXd SingleShootingFrom(const DriveModelOptions& m, const OutputErrorSummary& s,
                                   const DriveData& d, OutputErrorOptions o, int steps) {
  o.shooting_interval = static_cast<int>(d.samples());
  Eigen::VectorXd p = s.result.estimates;
  Eigen::MatrixXd node = s.nodes.front().topRows(1);
  std::vector<int> free;
  for (std::size_t i = 0; i < s.result.parameters.size(); ++i) {
    if (!s.result.parameters[i].fixed) free.push_back(static_cast<int>(i));
  }
  const auto S = node.cols();
  for (int step = 0; step < steps; ++step) {
    Eigen::MatrixXd J;
    const std::vector<double> sigma(
        s.noise_std_used.begin(),
        s.noise_std_used.begin() + static_cast<std::ptrdiff_t>(s.fit.front().predicted.cols()));
    const Eigen::VectorXd r = OutputErrorResiduals(m, p, node, d, sigma, o, &J);
    Eigen::MatrixXd A(J.rows(), static_cast<Eigen::Index>(free.size()) + S);
    for (std::size_t i = 0; i < free.size(); ++i) A.col(static_cast<Eigen::Index>(i)) = J.col(free[i]);
    A.rightCols(S) = J.rightCols(S);
    const Eigen::VectorXd dx = -A.colPivHouseholderQr().solve(r);
    for (std::size_t i = 0; i < free.size(); ++i) p[free[i]] += dx[static_cast<Eigen::Index>(i)];
    node.row(0) += dx.tail(S).transpose();
  }
  return p;
}

double MaxShiftInStd(const EstimatedParameters& a, const Eigen::VectorXd& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.parameters.size(); ++i) {
    if (a.parameters[i].fixed) continue;
    worst = std::max(worst, std::abs(a.parameters[i].estimate - b[static_cast<Eigen::Index>(i)]) /
                                a.parameters[i].std);
  }
  return worst;
}

// The scipy two-mass drive's log with noisy encoders (2e-5 rad on the
// motor, 2e-7 rad on the load: the motor equation's input).
DriveData NoisyTwoMassLog(unsigned seed) {
  const Log log = ReadLog(ILC_TEST_DATA_DIR "/two_mass_drive.csv");
  DriveData d;
  d.name = "two_mass_drive.csv";
  d.sample_time = log.SampleTime();
  d.input = log.Column("u");
  d.outputs = log.Gather({"theta_m", "theta_l"});
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (Eigen::Index k = 0; k < d.outputs.rows(); ++k) {
    d.outputs(k, 0) += 2e-5 * noise(rng);
    d.outputs(k, 1) += 2e-7 * noise(rng);
  }
  return d;
}

DriveModelOptions TwoMassModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.friction_velocity_scale = 0.01;
  return m;
}

// make_drive_data.py's drive (J_m 4e-3, d_m 1e-3, f_mc 0.02, k_r 5000,
// d_r 10, N 10), starting 20-100 % off; the load's parameters held.
ParameterSet TwoMassMotorStart() {
  ParameterSet p = DefaultParameters(TwoMassModel());
  p.at("N").initial = 10.0;
  p.at("J_m").initial = 5e-3;
  p.at("d_m").initial = 2e-3;
  p.at("d_m").scale = 1e-3;
  p.at("f_mc").initial = 0.01;
  p.at("tau_m").scale = 0.01;
  p.at("k_r").initial = 4000.0;
  p.at("d_r").initial = 5.0;
  return p;
}

// A stable model: the motor equation alone (the load encoder its input) of
// the scipy two-mass drive, noisy encoders. The multiple-shooting estimate
// with the continuity enforced is the single-shooting optimum: Gauss-Newton
// on the single-shooting residuals moves it by less than 0.01 standard
// deviations (the required bound is 0.5).
TEST(EnforcedContinuity, StableModelEqualsSingleShooting) {
  const DriveData d = NoisyTwoMassLog(3u);
  const DriveModelOptions m = TwoMassModel();
  const ParameterSet p = TwoMassMotorStart();
  OutputErrorOptions o;
  o.motor_equation_only = true;
  o.substeps = 2;
  for (int K : {10, 100, 500}) {
    o.shooting_interval = K;
    const OutputErrorSummary s = EstimateOutputError(m, p, {d}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    ASSERT_TRUE(s.result.covariance_ok);
    const Eigen::VectorXd single = SingleShootingFrom(m, s, d, o, 3);
    EXPECT_LT(MaxShiftInStd(s.result, single), 0.01) << s.FullReport();
    EXPECT_NEAR(s.result.estimates[TwoMassDrive::kKr], 5000.0,
                3.0 * s.result.std[TwoMassDrive::kKr]);
    std::cout << "motor equation K " << K << ": k_r " << s.result.estimates[TwoMassDrive::kKr]
              << " +- " << s.result.std[TwoMassDrive::kKr] << ", single shooting "
              << single[TwoMassDrive::kKr] << "\n";
  }
}

// The estimator's Jacobian carries derivatives along the free parameters
// and the node states only (13 parameters, 6 free, here); the covariance
// it gives equals s^2 (A^T A)^-1 with A the free and initial-state columns
// of OutputErrorResiduals' Jacobian, in which every parameter is free (the
// full automatic differentiation): standard deviations within 1e-6.
TEST(EnforcedContinuity, CovarianceFromFreeColumnsEqualsFullJacobian) {
  const DriveData d = NoisyTwoMassLog(5u);
  const DriveModelOptions m = TwoMassModel();
  const ParameterSet p = TwoMassMotorStart();
  OutputErrorOptions o;
  o.motor_equation_only = true;
  o.substeps = 2;
  o.shooting_interval = 100;
  const OutputErrorSummary s = EstimateOutputError(m, p, {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  ASSERT_TRUE(s.result.covariance_ok);
  std::vector<int> free;
  for (std::size_t i = 0; i < s.result.parameters.size(); ++i) {
    if (!s.result.parameters[i].fixed) free.push_back(static_cast<int>(i));
  }
  ASSERT_EQ(free.size(), 6u);
  OutputErrorOptions single = o;
  single.shooting_interval = static_cast<int>(d.samples());
  Eigen::MatrixXd J;
  OutputErrorResiduals(m, s.result.estimates, s.nodes.front().topRows(1), d,
                       {s.noise_std_used.front()}, single, &J);
  const auto S = s.nodes.front().cols();
  const auto F = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd A(J.rows(), F + S);
  for (Eigen::Index i = 0; i < F; ++i) A.col(i) = J.col(free[static_cast<std::size_t>(i)]);
  A.rightCols(S) = J.rightCols(S);
  // Columns scaled to unit norm before the inverse (units span 1e-3 to 1e4).
  const Eigen::VectorXd c = A.colwise().norm().cwiseInverse().transpose();
  const Eigen::MatrixXd As = A * c.asDiagonal();
  const Eigen::MatrixXd inv = c.asDiagonal() * (As.transpose() * As).inverse() * c.asDiagonal();
  const Eigen::MatrixXd cov = s.variance_factor * inv.topLeftCorner(F, F);
  for (Eigen::Index i = 0; i < F; ++i) {
    const int j = free[static_cast<std::size_t>(i)];
    EXPECT_NEAR(s.result.std[j] / std::sqrt(cov(i, i)), 1.0, 1e-6) << s.result.parameters[j].name;
  }
}

// The integrating rigid drive: the same certificate.
TEST(EnforcedContinuity, RigidDriveEqualsSingleShooting) {
  const DriveData data = LoadRigid(2e-4, 11u);
  OutputErrorOptions o;
  o.substeps = 4;
  o.shooting_interval = 50;
  const OutputErrorSummary s = EstimateOutputError(RigidModel(), RigidStart(), {data}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd single = SingleShootingFrom(RigidModel(), s, data, o, 3);
  EXPECT_LT(MaxShiftInStd(s.result, single), 0.01);
}

}  // namespace
}  // namespace ilc::identification
