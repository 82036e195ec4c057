// The torsional link mode (TorsionalLinkMode, torsion_model.h): its
// frequency response against the closed form, the output-error Jacobians
// (also of TwoMassTorsionDrive) against central differences,
// identification on its own simulation, the lumped reduction of the
// robot's two twist springs, and the coupled base motion (CoupledTorsionData)
// against a direct integration of the coupled equation.
#include "ilc/identification/torsion_model.h"
#include "ilc/robot/torsion_mode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <numbers>

#include "ilc/robot/parameters_io.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

constexpr double kPi = std::numbers::pi;
// A mode near the robot's: 3.5 Hz, 5 % damping.
constexpr double kI = 850.0, kKt = 4.1e5, kDt = 1900.0, kPsi0 = 2e-4;

DriveModelOptions TorsionModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kTorsion;
  return m;
}

Eigen::VectorXd Truth() {
  Eigen::VectorXd p(TorsionalLinkMode::kParameters);
  p << kI, kKt, kDt, kPsi0;
  return p;
}

// Logarithmic chirp f0 -> f1 over the samples, amplitude a, rad.
Eigen::VectorXd Chirp(Eigen::Index n, double Ts, double f0, double f1, double a) {
  Eigen::VectorXd u(n);
  const double T = Ts * static_cast<double>(n - 1), lr = std::log(f1 / f0);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = Ts * static_cast<double>(k);
    u[k] = a * std::sin(2 * kPi * f0 * T / lr * (std::pow(f1 / f0, t / T) - 1.0));
  }
  return u;
}

TEST(TorsionalLinkMode, SinusoidalResponseMatchesTheTransferFunction) {
  // psi / th2 = (d_t s + k_t) / (I s^2 + d_t s + k_t): started on the
  // steady state of th2 = a sin(w t), psi = a (Re H sin + Im H cos); the
  // amplitude and phase by least squares on sin and cos over the last 1 s.
  // Sampled at 10 kHz: the linear hold of a sampled sine is off from the
  // sine by up to (w Ts)^2 / 8, 3e-6 at 8 Hz.
  const double Ts = 1e-4, a = 1e-3;
  const Eigen::Index n = 20001;
  for (double f : {1.0, 3.5, 3.6, 8.0}) {
    const double w = 2 * kPi * f;
    const std::complex<double> s(0.0, w);
    const std::complex<double> H = (kDt * s + kKt) / (kI * s * s + kDt * s + kKt);
    Eigen::VectorXd u(n);
    for (Eigen::Index k = 0; k < n; ++k) u[k] = a * std::sin(w * Ts * static_cast<double>(k));
    const double psi = a * H.imag(), psi_rate = a * w * H.real();
    const Eigen::Vector2d x0(psi, psi_rate + kDt / kI * psi);
    const Eigen::MatrixXd y =
        SimulateDrive(TorsionModel(), Truth(), x0, u, Ts, 1, InputHold::kLinear);
    const Eigen::Index m = 10000;
    Eigen::MatrixXd A(m, 3);
    Eigen::VectorXd b(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      const double t = Ts * static_cast<double>(n - m + i);
      A(i, 0) = std::sin(w * t);
      A(i, 1) = std::cos(w * t);
      A(i, 2) = 1.0;
      b[i] = y(n - m + i, 0);
    }
    const Eigen::Vector3d c = A.colPivHouseholderQr().solve(b);
    EXPECT_NEAR(c[0], a * H.real(), 1e-5 * a * std::abs(H)) << f << " Hz";
    EXPECT_NEAR(c[1], a * H.imag(), 1e-5 * a * std::abs(H)) << f << " Hz";
    EXPECT_NEAR(c[2], kPsi0, 1e-5 * a * std::abs(H)) << f << " Hz";
  }
}

TEST(TorsionalLinkMode, OutputErrorJacobianMatchesCentralDifferences) {
  DriveData d;
  d.name = "torsion chirp";
  d.sample_time = 1e-3;
  d.input = Chirp(400, d.sample_time, 2.0, 6.0, 1e-3);
  Eigen::MatrixXd states;
  d.outputs = SimulateDrive(TorsionModel(), Truth(), Eigen::Vector2d::Zero(), d.input,
                            d.sample_time, 2, InputHold::kLinear, &states);
  OutputErrorOptions o;
  o.shooting_interval = 80;
  o.substeps = 2;
  o.input_hold = InputHold::kLinear;
  const std::vector<double> sigma{1.3e-5};
  // Parameters and nodes off the data so that the residuals are not zero.
  Eigen::VectorXd p = Truth();
  p[TorsionalLinkMode::kKt] *= 0.9;
  p[TorsionalLinkMode::kDt] *= 1.2;
  Eigen::MatrixXd nodes = InitialNodeStates(TorsionModel(), p, d, o.shooting_interval);
  nodes.array() *= 1.01;
  Eigen::MatrixXd J;
  const Eigen::VectorXd r0 = OutputErrorResiduals(TorsionModel(), p, nodes, d, sigma, o, &J);
  ASSERT_EQ(J.rows(), r0.size());
  ASSERT_EQ(J.cols(), p.size() + nodes.size());
  ASSERT_GT(r0.norm(), 1.0);
  const double h = 1e-6;
  double worst = 0.0;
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
    const Eigen::VectorXd fd = (OutputErrorResiduals(TorsionModel(), pp, np, d, sigma, o) -
                                OutputErrorResiduals(TorsionModel(), pm, nm, d, sigma, o)) /
                               (2.0 * step);
    const double scale = std::max(fd.cwiseAbs().maxCoeff(), 1e-12);
    worst = std::max(worst, (J.col(j) - fd).cwiseAbs().maxCoeff() / scale);
  }
  EXPECT_LT(worst, std::sqrt(h)) << "worst column-relative difference " << worst;
}

// The same check for Joint 2 with the twist on its load.
TEST(TwoMassTorsionDrive, OutputErrorJacobianMatchesCentralDifferences) {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMassTorsion;
  m.friction_velocity_scale = 0.01;
  Eigen::VectorXd p(TwoMassTorsionDrive::kParameters);
  p << 4e-3, 1e-3, 0.2, 0.01, 120.0, 18.0, 30.0, 0.5, 2e6, 2500.0, 150.0, 1.0, 1e-4, kI, kKt, kDt,
      kPsi0;
  DriveData d;
  d.name = "joint 2 chirp";
  d.sample_time = 1e-3;
  d.input = Chirp(300, d.sample_time, 3.0, 15.0, 20.0);
  d.outputs = SimulateDrive(m, p, Eigen::VectorXd::Zero(6), d.input, d.sample_time, 2,
                            InputHold::kZeroOrder);
  OutputErrorOptions o;
  o.shooting_interval = 60;
  o.substeps = 2;
  const std::vector<double> sigma{1e-5, 1e-6, 1.3e-5};
  Eigen::VectorXd q = p;
  q[TwoMassTorsionDrive::kKr] *= 0.9;
  q[TwoMassTorsionDrive::kKt] *= 1.1;
  Eigen::MatrixXd nodes = InitialNodeStates(m, q, d, o.shooting_interval);
  nodes.array() *= 1.01;
  Eigen::MatrixXd J;
  const Eigen::VectorXd r0 = OutputErrorResiduals(m, q, nodes, d, sigma, o, &J);
  ASSERT_EQ(J.cols(), q.size() + nodes.size());
  ASSERT_GT(r0.norm(), 1.0);
  const double h = 1e-6;
  double worst = 0.0;
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    Eigen::VectorXd pp = q, pm = q;
    Eigen::MatrixXd np = nodes, nm = nodes;
    double step;
    if (j < q.size()) {
      step = h * std::max(std::abs(q[j]), 1e-3);
      pp[j] += step;
      pm[j] -= step;
    } else {
      const Eigen::Index i = (j - q.size()) / nodes.cols(), c = (j - q.size()) % nodes.cols();
      step = h * std::max(std::abs(nodes(i, c)), 1e-3);
      np(i, c) += step;
      nm(i, c) -= step;
    }
    const Eigen::VectorXd fd = (OutputErrorResiduals(m, pp, np, d, sigma, o) -
                                OutputErrorResiduals(m, pm, nm, d, sigma, o)) /
                               (2.0 * step);
    const double scale = std::max(fd.cwiseAbs().maxCoeff(), 1e-12);
    worst = std::max(worst, (J.col(j) - fd).cwiseAbs().maxCoeff() / scale);
  }
  EXPECT_LT(worst, std::sqrt(h)) << "worst column-relative difference " << worst;
}

TEST(TorsionalLinkMode, OwnSimulationIdentifiedWithInertiaFixed) {
  DriveData d;
  d.name = "torsion chirp";
  d.sample_time = 2e-3;
  d.input = Chirp(3000, d.sample_time, 1.0, 10.0, 1e-3);
  d.outputs = SimulateDrive(TorsionModel(), Truth(), Eigen::Vector2d::Zero(), d.input,
                            d.sample_time, 4, InputHold::kLinear);
  ParameterSet p = DefaultParameters(TorsionModel());
  p.at("I").initial = kI;
  p.at("k_t").initial = 0.8 * kKt;
  p.at("d_t").initial = 1.5 * kDt;
  p.at("psi_0").fixed = false;
  p.at("psi_0").scale = 1e-4;
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.substeps = 4;
  o.input_hold = InputHold::kLinear;
  o.output_noise_std = {1e-6};
  const OutputErrorSummary s = EstimateOutputError(TorsionModel(), p, {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TorsionalLinkMode::kKt], kKt, 1e-6 * kKt) << s.FullReport();
  EXPECT_NEAR(s.result.estimates[TorsionalLinkMode::kDt], kDt, 1e-6 * kDt);
  EXPECT_NEAR(s.result.estimates[TorsionalLinkMode::kPsi0], kPsi0, 1e-9);
  EXPECT_EQ(s.result.estimates[TorsionalLinkMode::kI], kI);
  // I together with k_t and d_t is not identifiable from base excitation.
  p.at("I").fixed = false;
  p.at("I").initial = 1.2 * kI;
  o.max_iterations = 5;
  const OutputErrorSummary free = EstimateOutputError(TorsionModel(), p, {d}, o);
  EXPECT_FALSE(free.result.covariance_ok && free.result.std[TorsionalLinkMode::kI] < 0.01 * kI)
      << free.FullReport();
}

TEST(TorsionModel, HeightLawAndRejectedInput) {
  const double k3 = 3.78e6, k4 = 2.565e6;
  const double kt = SeriesTorsionStiffness(k3, k4, 1.0, 2.25, 2.25);
  EXPECT_NEAR(kt, 1.0 / (3.25 / k3 + 3.25 / k4), 1e-9 * kt);
  const Eigen::Vector2d back = TorsionHeightLaw(kt, 2.25, 2.25, k4 / k3);
  EXPECT_NEAR(back[0], k3, 1e-9 * k3);
  EXPECT_NEAR(back[1], k4, 1e-9 * k4);
  // At the bottom (z = 0) the columns are 3.25 times stiffer.
  EXPECT_NEAR(SeriesTorsionStiffness(k3, k4, 1.0, 0.0, 0.0) / kt, 3.25, 1e-12);
  EXPECT_THROW((void)SeriesTorsionStiffness(k3, -1.0, 1.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW((void)TorsionHeightLaw(kt, 0.0, 0.0, 0.0), std::invalid_argument);
  DriveModelOptions m = TorsionModel();
  m.load_motion = LoadMotion::kLinear;
  std::string why;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("rotary"), std::string::npos) << why;
}

TEST(TorsionModel, LumpedModeOfTheRobotBoundsTheTwoSpringMode) {
  const robot::RobotParameters plant = robot::ReadRobotParameters(
      ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
  const robot::RobotModel model(plant, true);
  for (double lift : {0.0, 2.25}) {
    robot::Vector8 q = robot::Vector8::Zero();
    q(robot::kZ3) = q(robot::kZ4) = lift;
    q(robot::kB5) = robot::ArmAngleForExtension(model, -1.0);
    q(robot::kB6) = robot::ArmAngleForExtension(model, 1.8);
    const LumpedTorsion lt = robot::LumpedTorsionMode(model, q);
    const Eigen::Vector2d k = robot::TorsionStiffness(model, q);
    EXPECT_NEAR(lt.stiffness, 1.0 / (1.0 / k(0) + 1.0 / k(1)), 1e-9 * lt.stiffness);
    EXPECT_NEAR(lt.split.sum(), 1.0, 1e-12);
    EXPECT_EQ(lt.joint_coupling[1], lt.base_coupling);
    // The two-spring mode with Link 2 held: M_pp x'' + diag(k) x = 0.
    robot::RobotData data;
    robot::ComputeMassMatrix(model, q, data);
    Eigen::Matrix2d M;
    M << data.M(robot::kPh3, robot::kPh3), data.M(robot::kPh3, robot::kPh4),
        data.M(robot::kPh4, robot::kPh3), data.M(robot::kPh4, robot::kPh4);
    const Eigen::Matrix2d K = k.asDiagonal();
    const double w2 = (M.inverse() * K).eigenvalues().real().minCoeff();
    const double f_exact = std::sqrt(w2) / (2 * kPi);
    // Rayleigh's quotient bounds the lowest mode from above.
    EXPECT_GE(lt.frequency_hz, f_exact * (1.0 - 1e-12));
    EXPECT_LT(lt.frequency_hz, 1.01 * f_exact);
    EXPECT_GT(lt.damping_ratio, 0.01);
    EXPECT_LT(lt.damping_ratio, 0.08);
    std::cout << "lift " << lift << " m: k_t " << lt.stiffness << " N m/rad, I " << lt.inertia
              << " kg m^2, d_t " << lt.damping << " N m s/rad, " << lt.frequency_hz
              << " Hz (two springs " << f_exact << " Hz), zeta " << lt.damping_ratio << ", b/I "
              << lt.base_coupling << "\n";
  }
}

// The twist driven by two base coordinates through inertial couplings,
//   I phi'' + b_2 th2'' + b_1 x1'' + d phi' + k phi = 0,
// integrated directly (RK4 with the analytic accelerations of th2 and x1,
// 10 steps per sample); CoupledTorsionData turns (q_l, psi = th2 + phi)
// into TorsionalLinkMode's input and output, from which output error
// recovers k and d.
TEST(CoupledTorsionData, IdentifiesTheCoupledTwistExactly) {
  constexpr double b2 = 0.97 * kI, b1 = -180.0;  // kg m^2, kg m
  const double Ts = 1e-3;
  const Eigen::Index n = 6000;
  // th2 = A sin(w_a t) + A/2 sin(w_b t), x1 = B sin(w_c t + 0.3).
  const double A = 3e-4, B = 2e-4, wa = 2 * kPi * 2.1, wb = 2 * kPi * 4.7, wc = 2 * kPi * 3.3;
  auto th2 = [&](double t, int der) {
    const double ra = std::pow(wa, der), rb = std::pow(wb, der);
    const double pa = wa * t + der * kPi / 2, pb = wb * t + der * kPi / 2;
    return A * ra * std::sin(pa) + 0.5 * A * rb * std::sin(pb);
  };
  auto x1 = [&](double t, int der) {
    return B * std::pow(wc, der) * std::sin(wc * t + 0.3 + der * kPi / 2);
  };
  auto accel = [&](double t, double phi, double phid) {
    return -(b2 * th2(t, 2) + b1 * x1(t, 2) + kDt * phid + kKt * phi) / kI;
  };
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(n, 6);
  Eigen::VectorXd psi(n);
  double phi = 0.0, phid = 0.0;
  const int sub = 10;
  const double h = Ts / sub;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = Ts * static_cast<double>(k);
    q(k, 0) = x1(t, 0);
    q(k, 1) = th2(t, 0);
    psi[k] = q(k, 1) + phi;
    for (int s = 0; s < sub; ++s) {
      const double ts = t + s * h;
      const double k1p = phid, k1v = accel(ts, phi, phid);
      const double k2p = phid + 0.5 * h * k1v, k2v = accel(ts + 0.5 * h, phi + 0.5 * h * k1p, k2p);
      const double k3p = phid + 0.5 * h * k2v, k3v = accel(ts + 0.5 * h, phi + 0.5 * h * k2p, k3p);
      const double k4p = phid + h * k3v, k4v = accel(ts + h, phi + h * k3p, k4p);
      phi += h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
      phid += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  LumpedTorsion mode;
  mode.inertia = kI;
  mode.joint_coupling << b1 / kI, b2 / kI, 0, 0, 0, 0;
  const DriveData d = CoupledTorsionData(mode, q, psi, Ts);
  ASSERT_EQ(d.samples(), n);
  // w = phi + u exactly.
  EXPECT_NEAR(d.outputs(n - 1, 0) - d.input[n - 1], psi[n - 1] - q(n - 1, 1), 1e-18);

  ParameterSet p = DefaultParameters(TorsionModel());
  p.at("I").initial = kI;
  p.at("k_t").initial = 0.8 * kKt;
  p.at("d_t").initial = 1.5 * kDt;
  OutputErrorOptions o;
  o.shooting_interval = 200;
  o.input_hold = InputHold::kLinear;
  o.output_noise_std = {1e-7};
  const OutputErrorSummary s = EstimateOutputError(TorsionModel(), p, {d}, o);
  ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
  const Eigen::VectorXd& e = s.result.estimates;
  EXPECT_NEAR(e[TorsionalLinkMode::kKt], kKt, 1e-4 * kKt);
  EXPECT_NEAR(e[TorsionalLinkMode::kDt], kDt, 1e-3 * kDt);

  // th2 alone as the base motion (b_1 = 0, b_2 = I) misses the couplings.
  LumpedTorsion alone = mode;
  alone.joint_coupling << 0, 1, 0, 0, 0, 0;
  const OutputErrorSummary b =
      EstimateOutputError(TorsionModel(), p, {CoupledTorsionData(alone, q, psi, Ts)}, o);
  EXPECT_GT(std::abs(b.result.estimates[TorsionalLinkMode::kKt] / kKt - 1.0), 0.01);

  EXPECT_THROW((void)CoupledTorsionData(mode, q.leftCols(5), psi, Ts), std::invalid_argument);
  EXPECT_THROW((void)CoupledTorsionData(mode, q, psi.head(n - 1), Ts), std::invalid_argument);
  EXPECT_THROW((void)CoupledTorsionData(mode, q, psi, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace ilc::identification
