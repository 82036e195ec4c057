// Parameter descriptions, error messages, the output-error Jacobian against
// finite differences, equation error, priors/bounds/fixed handling and the
// global stage.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "eigen_compare.h"
#include "ilc/io/log.h"
#include "ilc/identification/equation_error.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

using ::testing::HasSubstr;

constexpr double kVs = 0.01;  // as in data/make_drive_data.py

DriveData Load(const std::string& file, const std::vector<std::string>& outputs) {
  const Log log = ReadLog(std::string(ILC_TEST_DATA_DIR) + "/" + file);
  DriveData d;
  d.name = file;
  d.sample_time = log.SampleTime();
  d.input = log.Column("u");
  d.outputs = log.Gather(outputs);
  return d;
}

DriveModelOptions Model(DriveKind kind) {
  DriveModelOptions m;
  m.kind = kind;
  m.friction_velocity_scale = kVs;
  return m;
}

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

// --- Parameter set ------------------------------------------------------------

TEST(ParameterSet, LowerAboveUpperNamesTheParameter) {
  ParameterSet p = DefaultParameters(Model(DriveKind::kTwoMass));
  p.at("k_r").lower = 5.0;
  p.at("k_r").upper = 3.0;
  p.at("k_r").initial = 4.0;
  std::string why;
  EXPECT_FALSE(p.IsValid(&why));
  EXPECT_EQ(why, "parameter 'k_r': lower bound 5 > upper bound 3");
  const DriveData d = Load("two_mass_drive.csv", {"theta_m", "theta_l"});
  EXPECT_THAT(MessageOf([&] { EstimateOutputError(Model(DriveKind::kTwoMass), p, {d}, {}); }),
              HasSubstr("parameter 'k_r': lower bound 5 > upper bound 3"));
}

TEST(ParameterSet, OtherInvalidDescriptions) {
  ParameterSpec s;
  s.name = "J";
  s.initial = -1.0;
  s.lower = 0.0;
  std::string why;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "parameter 'J': initial value -1 outside the bounds [0, inf]");
  s.initial = 1.0;
  s.prior = GaussianPrior{1.0, 0.0};
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "parameter 'J': prior std must be finite and > 0, got 0");
  ParameterSpec a;
  a.name = "a";
  ParameterSet set;
  set.Add(a);
  EXPECT_THAT(MessageOf([&] { set.Add(a); }), HasSubstr("'a' is defined twice"));
  EXPECT_THAT(MessageOf([&] { (void)set.at("b"); }),
              HasSubstr("unknown parameter 'b'; the model has: a"));
}

TEST(ParameterSet, UnitsArePartOfTheDescription) {
  const ParameterSet rot = DefaultParameters(Model(DriveKind::kTwoMass));
  EXPECT_EQ(rot.at("k_r").unit, "N m/rad");
  EXPECT_EQ(rot.at("J_m").unit, "kg m^2");
  DriveModelOptions lin = Model(DriveKind::kTwoMass);
  lin.load_motion = LoadMotion::kLinear;
  const ParameterSet l = DefaultParameters(lin);
  EXPECT_EQ(l.at("k_r").unit, "N/m");
  EXPECT_EQ(l.at("J_l").unit, "kg");
  EXPECT_EQ(l.at("N").unit, "rad/m");
  EXPECT_EQ(l.at("J_m").unit, "kg m^2");  // the motor is rotary
}

// --- Bad data -----------------------------------------------------------------

TEST(DriveData, ConstantInputIsRejected) {
  DriveData d = Load("rigid_drive.csv", {"q"});
  d.input.setConstant(2.0);
  EXPECT_THAT(MessageOf([&] { ValidateDriveData(d, 1, 10); }),
              HasSubstr("data 'rigid_drive.csv': the input is constant (2 in all 4000 samples)"));
}

TEST(DriveData, TooShortLogIsRejected) {
  DriveData d = Load("rigid_drive.csv", {"q"});
  d.input = d.input.head(150).eval();
  d.outputs = d.outputs.topRows(150).eval();
  OutputErrorOptions o;
  o.shooting_interval = 100;
  EXPECT_THAT(MessageOf([&] {
                EstimateOutputError(Model(DriveKind::kRigid), DefaultParameters(Model(DriveKind::kRigid)),
                                    {d}, o);
              }),
              HasSubstr("data 'rigid_drive.csv': too short, 150 samples; at least 200 are needed"));
}

TEST(DriveData, WrongOutputCountAndNaNAreRejected) {
  DriveData d = Load("rigid_drive.csv", {"q"});
  EXPECT_THAT(MessageOf([&] { ValidateDriveData(d, 2, 10); }),
              HasSubstr("outputs must be 4000 x 2 (samples x model outputs), got 4000 x 1"));
  d.outputs(7, 0) = std::nan("");
  EXPECT_THAT(MessageOf([&] { ValidateDriveData(d, 1, 10); }),
              HasSubstr("output 0 sample 7 is not finite"));
}

TEST(Log, UnknownColumnNamesTheColumn) {
  const Log log = ReadLog(std::string(ILC_TEST_DATA_DIR) + "/rigid_drive.csv");
  EXPECT_THAT(MessageOf([&] { (void)log.Column("torque"); }), HasSubstr("no column 'torque'"));
}

// --- Output-error Jacobian --------------------------------------------------

// d residuals / d [parameters, nodes] by autodiff against central differences
// with step h relative to each variable: agreement to ~sqrt(h)-ish relative
// to the largest entry of each column (truncation O(h^2), roundoff eps/h).
void CheckJacobian(DriveKind kind, const std::string& file, const std::vector<std::string>& outs,
                   const Eigen::VectorXd& p, RobustLoss loss, bool motor_equation_only = false) {
  DriveModelOptions model = Model(kind);
  DriveData d = Load(file, outs);
  d.input = d.input.head(300).eval();
  d.outputs = d.outputs.topRows(300).eval();
  OutputErrorOptions o;
  o.shooting_interval = 60;
  o.substeps = 2;
  o.loss = loss;
  o.loss_scale = 1.0;
  o.motor_equation_only = motor_equation_only;
  const std::vector<double> sigma(motor_equation_only ? 1u : static_cast<std::size_t>(NumOutputs(kind)),
                                  1e-4);
  // Nodes off the data so that residuals (and the robust branches) are not zero.
  Eigen::MatrixXd nodes = InitialNodeStates(model, p, d, o);
  nodes.array() *= 1.01;
  Eigen::MatrixXd J;
  const Eigen::VectorXd r0 = OutputErrorResiduals(model, p, nodes, d, sigma, o, &J);
  ASSERT_EQ(J.rows(), r0.size());
  ASSERT_EQ(J.cols(), p.size() + nodes.size());
  const double h = 1e-6;
  Eigen::MatrixXd Jfd(J.rows(), J.cols());
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    Eigen::VectorXd pp = p, pm = p;
    Eigen::MatrixXd np = nodes, nm = nodes;
    double step;
    if (j < p.size()) {
      step = h * std::max(std::abs(p[j]), 1e-3);
      pp[j] += step;
      pm[j] -= step;
    } else {
      const Eigen::Index i = (j - p.size()) / nodes.cols(), c = (j - p.size()) % nodes.cols();
      step = h * std::max(std::abs(nodes(i, c)), 1e-3);
      np(i, c) += step;
      nm(i, c) -= step;
    }
    Jfd.col(j) = (OutputErrorResiduals(model, pp, np, d, sigma, o) -
                  OutputErrorResiduals(model, pm, nm, d, sigma, o)) /
                 (2.0 * step);
  }
  double worst = 0.0;
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    const double scale = std::max(Jfd.col(j).cwiseAbs().maxCoeff(), 1e-12);
    worst = std::max(worst, (J.col(j) - Jfd.col(j)).cwiseAbs().maxCoeff() / scale);
  }
  EXPECT_LT(worst, std::sqrt(h)) << "worst column-relative difference " << worst;
}

TEST(OutputErrorJacobian, RigidMatchesCentralDifferences) {
  Eigen::VectorXd p(5);
  p << 0.05, 0.2, 0.5, 0.3, 1.0;
  CheckJacobian(DriveKind::kRigid, "rigid_drive.csv", {"q"}, p, RobustLoss::kNone);
  CheckJacobian(DriveKind::kRigid, "rigid_drive.csv", {"q"}, p, RobustLoss::kHuber);
}

TEST(OutputErrorJacobian, TwoMassMatchesCentralDifferences) {
  Eigen::VectorXd p(13);
  p << 4e-3, 1e-3, 0.02, 0.01, 2.0, 0.5, 1.0, 0.5, 5000.0, 10.0, 10.0, 1.0, 1e-3;
  CheckJacobian(DriveKind::kTwoMass, "two_mass_drive.csv", {"theta_m", "theta_l"}, p,
                RobustLoss::kNone);
  CheckJacobian(DriveKind::kTwoMass, "two_mass_drive.csv", {"theta_m", "theta_l"}, p,
                RobustLoss::kCauchy);
}

// The motor equation alone (TwoMassMotorEquation), the load encoder an input.
TEST(OutputErrorJacobian, TwoMassMotorEquationMatchesCentralDifferences) {
  Eigen::VectorXd p(13);
  p << 4e-3, 1e-3, 0.02, 0.01, 2.0, 0.5, 1.0, 0.5, 5000.0, 10.0, 10.0, 1.0, 1e-3;
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber}) {
    CheckJacobian(DriveKind::kTwoMass, "two_mass_drive.csv", {"theta_m", "theta_l"}, p, loss, true);
  }
}

// --- Equation error -----------------------------------------------------------

TEST(EquationError, RigidNoiseFreeWithinOnePercent) {
  const DriveData d = Load("rigid_drive.csv", {"q"});
  const ParameterSet start = DefaultParameters(Model(DriveKind::kRigid));
  const EquationErrorSummary s = EstimateEquationError(Model(DriveKind::kRigid), start, {d}, {});
  ASSERT_EQ(s.termination, Termination::kConverged) << s.BriefReport();
  Eigen::VectorXd truth(5);
  truth << 0.05, 0.2, 0.5, 0.3, 1.0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.result.estimates[i], truth[i], 0.01 * truth[i])
        << s.result.parameters[static_cast<std::size_t>(i)].name << "\n" << s.result.Table();
  }
}

TEST(EquationError, TwoMassNoiseFreeStiffnessWithinOnePercent) {
  const DriveData d = Load("two_mass_drive.csv", {"theta_m", "theta_l"});
  ParameterSet start = DefaultParameters(Model(DriveKind::kTwoMass));
  start.at("N").initial = 10.0;
  const EquationErrorSummary s = EstimateEquationError(Model(DriveKind::kTwoMass), start, {d}, {});
  ASSERT_EQ(s.termination, Termination::kConverged) << s.BriefReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kKr], 5000.0, 50.0) << s.result.Table();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kJl], 2.0, 0.02) << s.result.Table();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kJm], 4e-3, 4e-5) << s.result.Table();
}

// With noise the positions must be low-passed before differencing, and the
// filter rounds off the velocity reversals where the friction's tanh is
// sharp: f_c and d come out biased (measured: -14 % and +6 %), J and tau_0
// stay within 1 %. Started there, the output error removes the bias.
TEST(EquationError, NoisyRigidSeedsTheOutputError) {
  DriveData d = Load("rigid_drive.csv", {"q"});
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-5);
  for (Eigen::Index k = 0; k < d.samples(); ++k) d.outputs(k, 0) += noise(rng);
  EquationErrorOptions o;
  o.lowpass_cutoff_hz = 30.0;
  o.trim_samples = 50;
  const ParameterSet start = DefaultParameters(Model(DriveKind::kRigid));
  const EquationErrorSummary s = EstimateEquationError(Model(DriveKind::kRigid), start, {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.BriefReport();
  const double truth[] = {0.05, 0.2, 0.5, 0.3};
  const double tol[] = {0.01, 0.1, 0.2, 0.02};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.result.estimates[i], truth[i], tol[i] * truth[i])
        << s.result.parameters[static_cast<std::size_t>(i)].name << "\n" << s.result.Table();
  }
  OutputErrorOptions oe;
  oe.shooting_interval = 200;
  oe.substeps = 4;
  const OutputErrorSummary r =
      EstimateOutputError(Model(DriveKind::kRigid), s.result.ToParameterSet(start), {d}, oe);
  ASSERT_EQ(r.termination, Termination::kConverged) << r.FullReport();
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.result.estimates[i], truth[i], 0.01 * truth[i])
        << r.result.parameters[static_cast<std::size_t>(i)].name << "\n" << r.result.Table();
  }
}

TEST(EquationError, FreeGearRatioIsRejected) {
  const DriveData d = Load("two_mass_drive.csv", {"theta_m", "theta_l"});
  ParameterSet start = DefaultParameters(Model(DriveKind::kTwoMass));
  start.at("N").fixed = false;
  EXPECT_THAT(MessageOf([&] { EstimateEquationError(Model(DriveKind::kTwoMass), start, {d}, {}); }),
              HasSubstr("gear ratio 'N' fixed"));
}

// --- Fixed parameters, bounds, priors -----------------------------------------

TEST(OutputError, FixedBoundedAndPriorParameters) {
  const DriveModelOptions model = Model(DriveKind::kRigid);
  const DriveData d = Load("rigid_drive.csv", {"q"});
  ParameterSet p = DefaultParameters(model);
  p.at("J").initial = 0.08;
  p.at("d").initial = 0.2;  // fixed (at the true value)
  p.at("d").fixed = true;
  p.at("f_c").initial = 0.2;
  p.at("f_c").upper = 0.4;  // the true 0.5 is outside: ends on the bound
  p.at("tau_0").scale = 1.0;
  OutputErrorOptions o;
  o.shooting_interval = 100;
  OutputErrorSummary s = EstimateOutputError(model, p, {d}, o);
  EXPECT_EQ(s.result.estimates[RigidDrive::kD], 0.2);
  EXPECT_EQ(s.result.std[RigidDrive::kD], 0.0);
  EXPECT_NEAR(s.result.estimates[RigidDrive::kFc], 0.4, 1e-9);
  EXPECT_TRUE(s.result.parameters[RigidDrive::kFc].at_bound);

  // A prior with a tiny std pins a parameter at its mean.
  ParameterSet q = DefaultParameters(model);
  q.at("J").initial = 0.08;
  q.at("tau_0").scale = 1.0;
  q.at("f_c").prior = GaussianPrior{0.45, 1e-9};
  o.output_noise_std = {1e-5};
  s = EstimateOutputError(model, q, {d}, o);
  EXPECT_NEAR(s.result.estimates[RigidDrive::kFc], 0.45, 1e-6);
  EXPECT_LE(s.result.std[RigidDrive::kFc], 1e-9 * 1.0001);
}

// --- Global stage --------------------------------------------------------------

TEST(OutputError, GlobalStageFindsTheResonanceFromAFarStart) {
  const DriveModelOptions model = Model(DriveKind::kTwoMass);
  const DriveData d = Load("two_mass_drive.csv", {"theta_m", "theta_l"});
  ParameterSet p = DefaultParameters(model);
  p.at("N").initial = 10.0;
  p.at("J_m").initial = 4e-3;
  p.at("J_l").initial = 2.0;
  p.at("d_m").scale = 1e-3;
  p.at("f_mc").scale = 0.01;
  p.at("tau_m").scale = 0.01;
  p.at("tau_l").scale = 0.5;
  p.at("d_l").scale = 0.5;
  p.at("f_lc").scale = 1.0;
  p.at("k_r").initial = 300.0;  // resonance 4x too low
  p.at("k_r").lower = 100.0;
  p.at("k_r").upper = 1e5;
  p.at("d_r").initial = 1.0;
  p.at("d_r").lower = 0.1;
  p.at("d_r").upper = 100.0;
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.global.enabled = true;
  o.global.parameters = {"k_r", "d_r"};
  o.global.max_evaluations = 200;
  const OutputErrorSummary s = EstimateOutputError(model, p, {d}, o);
  ASSERT_TRUE(s.global.run);
  EXPECT_LT(s.global.best_cost, s.global.initial_cost);
  EXPECT_NEAR(s.global.best[0], 5000.0, 0.5 * 5000.0) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kKr], 5000.0, 5.0) << s.FullReport();
}

TEST(OutputError, GlobalStageNeedsBounds) {
  const DriveModelOptions model = Model(DriveKind::kTwoMass);
  const DriveData d = Load("two_mass_drive.csv", {"theta_m", "theta_l"});
  ParameterSet p = DefaultParameters(model);
  OutputErrorOptions o;
  o.global.enabled = true;
  o.global.parameters = {"k_r"};
  EXPECT_THAT(MessageOf([&] { EstimateOutputError(model, p, {d}, o); }),
              HasSubstr("parameter 'k_r' needs finite lower and upper bounds, has [0, inf]"));
  o.global.algorithm = "GN_NOPE";
  EXPECT_THAT(MessageOf([&] { EstimateOutputError(model, p, {d}, o); }),
              HasSubstr("global.algorithm 'GN_NOPE' is not an NLopt algorithm name"));
}


// --- Scaled controller output and robust loss ---------------------------------

ParameterSet RigidStart() {
  ParameterSet p = DefaultParameters(Model(DriveKind::kRigid));
  p.at("J").initial = 0.08;
  p.at("d").initial = 0.1;
  p.at("f_c").initial = 0.2;
  p.at("tau_0").scale = 1.0;
  return p;
}

TEST(OutputError, ScaledControllerOutputIdentifiesTheGain) {
  DriveData d = Load("rigid_drive.csv", {"q"});
  d.input *= 0.4;  // a controller output of 0.4 units per N m
  ParameterSet p = RigidStart();
  p.at("J").initial = 0.05;  // one inertia known sets the scale
  p.at("J").fixed = true;
  p.at("gain").fixed = false;
  OutputErrorOptions o;
  o.shooting_interval = 100;
  const OutputErrorSummary s = EstimateOutputError(Model(DriveKind::kRigid), p, {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[RigidDrive::kGain], 2.5, 2.5e-3) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[RigidDrive::kFc], 0.5, 5e-3);
}

// 40 outliers of 200 sigma (1 % of the samples). Each loss is compared
// with the same loss on the same log without them: the simulation error of
// this model on this log has a bias of its own (the RK4 discretisation of
// the smoothed Coulomb friction against the adaptive integrator of the
// data: f_c -0.3 %, some 40 of its standard deviations), and a loss that
// weights the ordinary residuals differently moves that bias by several
// standard deviations, which is not the outliers' doing. Huber and Cauchy
// must halve the shift of f_c that the outliers cause in least squares,
// and Cauchy (redescending) keep every free estimate within 3 of its
// standard deviations of its clean-log value.
TEST(OutputError, RobustLossResistsOutliers) {
  DriveData clean = Load("rigid_drive.csv", {"q"});
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-4);
  std::uniform_int_distribution<Eigen::Index> where(0, clean.samples() - 1);
  for (Eigen::Index k = 0; k < clean.samples(); ++k) clean.outputs(k, 0) += noise(rng);
  DriveData d = clean;
  for (int i = 0; i < 40; ++i) d.outputs(where(rng), 0) += 0.02;  // 1 % of samples, 200 sigma
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.output_noise_std = {1e-4};
  o.loss_scale = 3.0;
  double shift[3] = {0.0, 0.0, 0.0};
  int row = 0;
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    o.loss = loss;
    const OutputErrorSummary ref =
        EstimateOutputError(Model(DriveKind::kRigid), RigidStart(), {clean}, o);
    const OutputErrorSummary s = EstimateOutputError(Model(DriveKind::kRigid), RigidStart(), {d}, o);
    ASSERT_EQ(ref.termination, Termination::kConverged) << ref.FullReport();
    ASSERT_NE(s.termination, Termination::kFailure) << s.FullReport();
    shift[row] = std::abs(s.result.estimates[RigidDrive::kFc] - ref.result.estimates[RigidDrive::kFc]);
    if (loss == RobustLoss::kCauchy) {
      for (int j : {RigidDrive::kJ, RigidDrive::kD, RigidDrive::kFc, RigidDrive::kTau0}) {
        EXPECT_LT(std::abs(s.result.estimates[j] - ref.result.estimates[j]), 3.0 * ref.result.std[j])
            << s.result.parameters[static_cast<std::size_t>(j)].name << "\n"
            << ref.result.Table() << s.result.Table();
      }
    }
    ++row;
  }
  EXPECT_LT(shift[1], 0.5 * shift[0]);
  EXPECT_LT(shift[2], 0.5 * shift[0]);
  std::cout << "f_c shift by the outliers: plain " << shift[0] << ", Huber " << shift[1]
            << ", Cauchy " << shift[2] << "\n";
}

}  // namespace
}  // namespace ilc::identification
