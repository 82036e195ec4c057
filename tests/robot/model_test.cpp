// Multibody model and drives of the LCD substrate transfer robot: the mass
// matrix against finite differences of the body positions, the Coriolis
// terms against the Christoffel form, energy conservation, eq. (4).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "ilc/io/atomic_file.h"
#include "ilc/robot/drives.h"
#include "ilc/robot/model.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/robot/plant.h"
#include "eigen_compare.h"

namespace ilc::robot {
namespace {

RobotParameters ShippedParameters() {
  return ReadRobotParameters(ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

// Joint 6 task posture at height z_h, wrist extension e (Joint 5 retracted).
Vector8 TaskPosture(const RobotModel& model, double height, double e) {
  Vector8 q = Vector8::Zero();
  const double lift = height - model.parameters().geometry.base_height;
  q(kZ3) = q(kZ4) = 0.5 * lift;
  q(kB5) = ArmAngleForExtension(model, -1.0);
  q(kB6) = ArmAngleForExtension(model, e);
  return q;
}

TEST(RobotModel, MassMatrixSymmetricPositiveDefiniteAlongTheTask) {
  for (bool payload : {true, false}) {
    const RobotModel model(ShippedParameters(), payload);
    RobotData data;
    for (double height : {1.6, 3.5, 6.1}) {
      for (double e = -1.0; e <= 1.8001; e += 0.1) {
        Vector8 q = TaskPosture(model, height, e);
        q(kPh3) = 2e-3;
        q(kPh4) = -1e-3;
        ComputeMassMatrix(model, q, data);
        EXPECT_TRUE(testing::CompareMatrices(data.M, data.M.transpose(), 1e-12));
        Eigen::LLT<Matrix8> llt(data.M);
        ASSERT_EQ(llt.info(), Eigen::Success) << "height " << height << " e " << e;
        // Smallest pivot well away from zero: the lightest direction is a
        // hand arm with ~1e2 kg m^2.
        EXPECT_GT(llt.matrixL().toDenseMatrix().diagonal().minCoeff(), 1.0);
      }
    }
  }
}

TEST(RobotModel, KineticEnergyMatchesFiniteDifferencesOfBodyMotion) {
  const RobotModel model(ShippedParameters(), true);
  RobotData data;
  Vector8 q, qd;
  q << 0.3, 0.4, 0.01, 1.2, -0.02, 0.8, 1.9, 0.7;
  qd << 0.2, -0.5, 0.03, 0.1, 0.05, -0.2, 1.1, -0.9;
  const double eps = 1e-6;
  double expected = 0.0;
  for (std::size_t b = 0; b < model.layout().bodies.size(); ++b) {
    const RobotModel::Body& body = model.layout().bodies[b];
    const Eigen::Vector2d v =
        (BodyPosition(model, b, q + eps * qd) - BodyPosition(model, b, q - eps * qd)) / (2 * eps);
    const double yaw_rate = body.yaw.dot(qd), vz = body.vertical.dot(qd);
    expected += 0.5 * body.mass * (v.squaredNorm() + vz * vz) + 0.5 * body.izz * yaw_rate * yaw_rate;
  }
  EXPECT_NEAR(KineticEnergy(model, q, qd, data), expected, 1e-7 * expected);
  // Total mass along X.
  ComputeMassMatrix(model, q, data);
  EXPECT_NEAR(data.M(kX1, kX1), 1500 + 700 + 400 + 300 + 2 * (40 + 30 + 35) + 22, 1e-9);
}

TEST(RobotModel, CoriolisTermsMatchChristoffelFormByFiniteDifferences) {
  // c = dM/dt q' - 1/2 d/dq (q'^T M q')
  const RobotModel model(ShippedParameters(), true);
  RobotData data;
  Vector8 q, qd;
  q << -0.1, 0.2, 0.004, 2.0, -0.003, 1.5, 2.0, 0.5;
  qd << 0.1, 0.3, -0.02, 0.05, 0.04, 0.1, -0.7, 1.3;
  const double eps = 1e-6;
  Matrix8 Mp, Mm;
  ComputeMassMatrix(model, q + eps * qd, data);
  Mp = data.M;
  ComputeMassMatrix(model, q - eps * qd, data);
  Mm = data.M;
  Vector8 expected = (Mp - Mm) / (2 * eps) * qd;
  for (int i = 0; i < 8; ++i) {
    Vector8 dq = Vector8::Zero();
    dq(i) = eps;
    ComputeMassMatrix(model, q + dq, data);
    const double ep = qd.dot(data.M * qd);
    ComputeMassMatrix(model, q - dq, data);
    const double em = qd.dot(data.M * qd);
    expected(i) -= 0.5 * (ep - em) / (2 * eps);
  }
  ComputeDynamics(model, q, qd, data);
  EXPECT_TRUE(testing::CompareMatrices(data.c, expected, 1e-6, testing::Tolerance::kRelative));
}

TEST(RobotModel, KinematicsOfTheStraightLineArm) {
  const RobotModel model(ShippedParameters(), true);
  Vector8 q = Vector8::Zero();
  q(kX1) = 0.5;
  q(kB6) = ArmAngleForExtension(model, 1.8);
  EXPECT_NEAR(ExtensionForArmAngle(model, q(kB6)), 1.8, 1e-14);
  // th2 = 0: the wrist is at O_J2 + c3 + c4 + s6 + (0, e).
  const Eigen::Vector2d tip = PointPosition(model, Point::kTrackerTip6, q);
  EXPECT_NEAR(tip.x(), 0.5 + 0.2 + 0.1 - 0.65, 1e-14);
  EXPECT_NEAR(tip.y(), 1.8 + 2.3, 1e-14);
  // Rotating Link 4 by psi rotates the tip about the Joint 4 axis.
  q(kPh4) = 0.01;
  const Eigen::Vector2d o4 = PointPosition(model, Point::kJoint4Axis, q);
  const Eigen::Vector2d r = Eigen::Rotation2Dd(0.01) * (tip - o4) + o4;
  EXPECT_TRUE(testing::CompareMatrices(PointPosition(model, Point::kTrackerTip6, q), r, 1e-14));
  EXPECT_THROW(ArmAngleForExtension(model, 2.5), std::invalid_argument);
}

TEST(RobotPlant, EnergyConservedWithoutFrictionDampingAndInputs) {
  RobotParameters p = ShippedParameters();
  for (DriveParameters& d : p.drives) d.dm = d.di = d.dl = d.dr1 = d.dr2 = d.fmc = d.flc = 0;
  p.torsion.d3 = p.torsion.d4 = 0;
  p.inertia.gravity = 0;  // with no input the lifts would fall
  const RobotModel model(p, true);
  Vector8 q = TaskPosture(model, 5.0, 0.3);
  PlantState x = EquilibriumState(model, q);
  Vector8 v;
  v << 0.05, 0.1, 0.001, 0.02, -0.001, 0.03, 0.5, -0.8;
  LoadVelocity(x) = v;
  for (int j = 0; j < kNumJoints; ++j) {
    x(34 + j) = p.drives[j].n2 * v(kJointCoordinate[j]);
    x(22 + j) = p.drives[j].n1 * x(34 + j);
  }
  PlantWorkspace w;
  const double e0 = TotalEnergy(model, x, w.data);
  const Vector6 u = Vector6::Zero();
  const double h = 1e-4;
  for (int i = 0; i < 100000; ++i) StepRk4(model, u, h, x, w);  // 10 s
  EXPECT_LT(std::abs(TotalEnergy(model, x, w.data) - e0) / e0, 1e-6);
  // The motion was not trivial: the arms turned by more than a radian.
  EXPECT_GT(std::abs(LoadPosition(x)(kB6) - q(kB6)), 1.0);
}

TEST(RobotPlant, EnergyWithGravityAndConstantHoldingTorque) {
  // A constant motor torque u does work u th_m: E - u . th_m is conserved.
  RobotParameters p = ShippedParameters();
  for (DriveParameters& d : p.drives) d.dm = d.di = d.dl = d.dr1 = d.dr2 = d.fmc = d.flc = 0;
  p.torsion.d3 = p.torsion.d4 = 0;
  const RobotModel model(p, true);
  Vector6 u;
  PlantState x = EquilibriumState(model, TaskPosture(model, 6.1, -1.0), &u);
  PlantWorkspace w;
  // At rest in equilibrium: nothing moves.
  PlantDerivative(model, x, u, w.data, &w.k1);
  EXPECT_LT(w.k1.cwiseAbs().maxCoeff(), 1e-6);
  LoadVelocity(x)(kB6) = -1.0;
  x(34 + 5) = p.drives[5].n2 * -1.0;
  x(22 + 5) = p.drives[5].n1 * x(34 + 5);
  auto energy = [&] { return TotalEnergy(model, x, w.data) - u.dot(MotorPosition(x)); };
  const double e0 = energy(), kinetic0 = KineticEnergy(model, LoadPosition(x), LoadVelocity(x), w.data);
  for (int i = 0; i < 20000; ++i) StepRk4(model, u, 1e-4, x, w);  // 2 s
  EXPECT_LT(std::abs(energy() - e0), 1e-6 * kinetic0);
}

TEST(RobotDrives, EquivalentDriveOfEquationFour) {
  DriveParameters d;
  d.n1 = 5;
  d.n2 = 30;
  d.jm = 4e-3;
  d.ji = 1e-3;
  d.dm = 1e-3;
  d.di = 2e-2;
  d.kr1 = 4000;
  d.kr2 = 4e6;
  d.dr1 = 5;
  d.dr2 = 5000;
  const EquivalentDrive e = MakeEquivalentDrive(d);
  EXPECT_DOUBLE_EQ(e.n_eq, 150.0);
  EXPECT_DOUBLE_EQ(e.j_eq, 4e-3 + 1e-3 / 25);
  EXPECT_DOUBLE_EQ(e.d_eq, 1e-3 + 2e-2 / 25);
  EXPECT_NEAR(e.k_req, 1.0 / (1.0 / (4000.0 * 900) + 1.0 / 4e6), 1e-6);  // 1.8947e6
  EXPECT_NEAR(e.d_req, 1.0 / (1.0 / (5.0 * 900) + 1.0 / 5000), 1e-9);
}

TEST(RobotDrives, TwoStageModeMatchesClosedFormQuadratic) {
  DriveParameters d;
  d.n2 = 20;
  d.ji = 3e-4;
  d.kr1 = 3.7e4;
  d.kr2 = 1.5e7;
  const double jl = 300, mi = d.ji * d.n2 * d.n2, k1 = d.kr1 * d.n2 * d.n2, k2 = d.kr2;
  // det([k1 + k2 - w2 mi, -k2; -k2, k2 - w2 jl]) = 0
  const double a = mi * jl, b = -(mi * k2 + jl * (k1 + k2)), c = k1 * k2;
  const double w2 = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  EXPECT_NEAR(TwoStageLockedMotorModeHz(d, jl), std::sqrt(w2) / (2 * M_PI), 1e-9);
}

TEST(RobotDrives, EquivalentDriveReproducesLockedMotorModeWithinTwoPercent) {
  const RobotModel model(ShippedParameters(), true);
  RobotData data;
  for (double e : {-1.0, 0.4, 1.8}) {
    ComputeMassMatrix(model, TaskPosture(model, 6.1, e), data);
    for (int j = 0; j < kNumJoints; ++j) {
      const int c = kJointCoordinate[j];
      const DriveParameters& d = model.parameters().drives[j];
      const double two = TwoStageLockedMotorModeHz(d, data.M(c, c));
      const double eq = EquivalentLockedMotorModeHz(d, data.M(c, c));
      EXPECT_NEAR(eq / two, 1.0, 0.02) << "joint " << j + 1 << " e " << e;
    }
  }
}

TEST(RobotDrives, LockedMotorModesNearTheirDesignTargets) {
  // docs/robot.md, Elastic drives: about 8, 10, 15, 15, 25, 25 Hz in the middle of the task.
  const RobotModel model(ShippedParameters(), true);
  RobotData data;
  ComputeMassMatrix(model, TaskPosture(model, 6.1, 0.4), data);
  const double targets[] = {8, 10, 15, 15, 25, 25};
  for (int j = 0; j < kNumJoints; ++j) {
    const int c = kJointCoordinate[j];
    EXPECT_NEAR(TwoStageLockedMotorModeHz(model.parameters().drives[j], data.M(c, c)), targets[j],
                0.05 * targets[j])
        << "joint " << j + 1;
  }
}

TEST(RobotParametersFile, UnknownAndBadKeysNameFileLineAndField) {
  const std::string good = ReadTextFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml");
  auto parse = [](const std::string& text) {
    return ReadRobotParameters(ConfigNode::Parse(text, "robot.yaml"));
  };
  EXPECT_NO_THROW(parse(good));
  std::string bad = good;
  bad.replace(bad.find("    kr2: 3.953e6"), 16, "    kr2: -3.953e6");
  try {
    parse(bad);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_EQ(e.location().field, "drives.joint2.kr2");
    EXPECT_EQ(e.location().file, "robot.yaml");
    EXPECT_GT(e.location().line, 0u);
    EXPECT_NE(std::string(e.what()).find("must be in [1e-12, 1e+12] N m/rad, got -3.953e6"),
              std::string::npos)
        << e.what();
  }
  bad = good;
  bad.replace(bad.find("  l0_m: 1.0"), 10, "  l0_mm: 1.0");
  try {
    parse(bad);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'torsion.l0_mm'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ilc::robot
