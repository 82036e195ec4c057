// The gear's output-side friction (DriveModelOptions::gear_output_friction):
// with the motor equation alone (the link encoder an input), the load
// side's viscous and Coulomb friction d_l th_l' + f_lc S(th_l') enters the
// motor equation through the gear, as 1/N of it (GearMotorEquation).

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

DriveModelOptions GearModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMassGear;
  m.motor_output_on_load_side = true;
  m.friction_velocity_scale = 0.005;
  m.gear_output_friction = true;
  return m;
}

// 400 samples at 1 ms: the link turning at a constant v = 0.02 rad/s (a
// ramp, which the cubic interpolation of the load position reproduces
// exactly, slope v), a two-tone motor torque, and a motor encoder that
// follows the link with a small wobble (the residuals only need data).
DriveData ConstantSpeedLog(double v) {
  constexpr Eigen::Index n = 400;
  DriveData d;
  d.name = "constant speed";
  d.sample_time = 1e-3;
  d.input.resize(n);
  d.outputs.resize(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    d.input[k] = 2.0 + 0.5 * std::sin(2 * std::numbers::pi * 3.0 * t) + 0.2 * std::sin(2 * std::numbers::pi * 11.0 * t);
    d.outputs(k, 1) = v * t;
    d.outputs(k, 0) = v * t + 1e-4 * std::sin(2 * std::numbers::pi * 5.0 * t);
  }
  return d;
}

// At a constant link speed v the friction through the gear is a constant
// motor torque: the residuals at (d_l, f_lc) = (3e3 N m s/rad, 40 N m),
// tau_m = 0 equal those at d_l = f_lc = 0 and tau_m = (d_l v + f_lc
// tanh(v / v_s)) / N (0.72 N m here), to 1e-9 of the largest; and they
// differ from the residuals without the friction by far more.
TEST(GearOutputFriction, ConstantLinkSpeedIsAConstantMotorTorque) {
  const double v = 0.02;
  const DriveModelOptions m = GearModel();
  const DriveData d = ConstantSpeedLog(v);
  Eigen::VectorXd p = DefaultParameters(m).InitialValues();
  p[TwoMassGearDrive::kJm] = 0.01;
  p[TwoMassGearDrive::kFmc] = 0.5;
  p[TwoMassGearDrive::kKr] = 1e5;
  p[TwoMassGearDrive::kDr] = 300.0;
  p[TwoMassGearDrive::kN] = 100.0;
  OutputErrorOptions o;
  o.motor_equation_only = true;
  o.shooting_interval = 100;
  o.substeps = 2;
  const Eigen::MatrixXd nodes = InitialNodeStates(m, p, d, o);
  const std::vector<double> sigma{1e-6};

  Eigen::VectorXd with_friction = p;
  with_friction[TwoMassGearDrive::kDl] = 3e3;
  with_friction[TwoMassGearDrive::kFlc] = 40.0;
  Eigen::VectorXd as_offset = p;
  as_offset[TwoMassGearDrive::kTaum] = (3e3 * v + 40.0 * std::tanh(v / 0.005)) / 100.0;
  const Eigen::VectorXd a = OutputErrorResiduals(m, with_friction, nodes, d, sigma, o);
  const Eigen::VectorXd b = OutputErrorResiduals(m, as_offset, nodes, d, sigma, o);
  const Eigen::VectorXd none = OutputErrorResiduals(m, p, nodes, d, sigma, o);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9 * a.cwiseAbs().maxCoeff());
  EXPECT_GT((a - none).cwiseAbs().maxCoeff(), 1e-2 * a.cwiseAbs().maxCoeff());

  // Off, d_l and f_lc do not enter the motor equation.
  DriveModelOptions off = m;
  off.gear_output_friction = false;
  const Eigen::VectorXd c = OutputErrorResiduals(off, with_friction, nodes, d, sigma, o);
  EXPECT_EQ((c - OutputErrorResiduals(off, p, nodes, d, sigma, o)).cwiseAbs().maxCoeff(), 0.0);
}

// Only the two_mass_gear model, and only its motor equation (the full
// model has the load's friction in its load equation).
TEST(GearOutputFriction, OnlyForTheMotorEquationOfTheGearModel) {
  const DriveData d = ConstantSpeedLog(0.02);
  OutputErrorOptions o;
  o.shooting_interval = 100;
  DriveModelOptions m = GearModel();
  auto message = [&](const DriveModelOptions& model, const OutputErrorOptions& options) {
    try {
      (void)EstimateOutputError(model, DefaultParameters(model), {d}, options);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(m, o).find("gear_output_friction applies with motor_equation_only"),
            std::string::npos)
      << message(m, o);
  m.kind = DriveKind::kTwoMass;
  o.motor_equation_only = true;
  EXPECT_NE(message(m, o).find("gear_output_friction applies to the two_mass_gear model"),
            std::string::npos)
      << message(m, o);
}

}  // namespace
}  // namespace ilc::identification
