// The robot's learning design (studies/robot_study.h) against closed forms
// computed here from the parameter file: the nominal equivalent drives of
// eq. (4) with the nominal scales, the learning filter of eq. (24) in the
// frequency domain, the kinematic conversion of the errors, the
// controller's gains, and the design file's round trip.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <numbers>
#include <string>

#include "ilc/io/config.h"
#include "ilc/robot/model.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/learning_workflow.h"
#include "ilc/studies/robot_study.h"

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

robot::RobotParameters Plant() {
  return robot::ReadRobotParameters(
      ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

struct Fixture {
  robot::RobotParameters plant = Plant();
  robot::SimulationOptions simulation;
  robot::Reference reference;
  RobotJointDesign joints;
  Fixture() {
    robot::TaskOptions task;
    reference = robot::BuildTaskReference(robot::RobotModel(plant, true), task);
    joints = BuildRobotJointDesign(plant, reference, simulation);
  }
};

// Eq. (4) by hand with the nominal stiffness scale 1.07 (the 0.93 inertia
// scale applies to the bodies, not to the motors).
struct HandDrive {
  double n_eq, j_eq, k_req, d_req;
};
HandDrive NominalByHand(const robot::DriveParameters& d) {
  const double sk = 1.07;
  HandDrive h;
  h.n_eq = d.n1 * d.n2;
  h.j_eq = d.jm + d.ji / (d.n1 * d.n1);  // NominalParameters scales the bodies only
  h.k_req = 1.0 / (1.0 / (sk * d.kr1 * d.n2 * d.n2) + 1.0 / (sk * d.kr2));
  h.d_req = 1.0 / (1.0 / (d.dr1 * d.n2 * d.n2) + 1.0 / d.dr2);
  return h;
}

TEST(RobotStudyDesign, JointModelsAreTheNominalEquivalentDrives) {
  const Fixture f;
  const NominalJointModel* models[2] = {&f.joints.joint1, &f.joints.joint2};
  for (int j = 0; j < 2; ++j) {
    const HandDrive h = NominalByHand(f.plant.drives[static_cast<std::size_t>(j)]);
    const robot::EquivalentDrive& d = models[j]->drive;
    EXPECT_DOUBLE_EQ(d.n_eq, h.n_eq) << "joint " << j + 1;
    EXPECT_NEAR(d.j_eq, h.j_eq, 1e-12 * h.j_eq) << "joint " << j + 1;
    EXPECT_NEAR(d.k_req, h.k_req, 1e-12 * h.k_req) << "joint " << j + 1;
    EXPECT_NEAR(d.d_req, h.d_req, 1e-12 * h.d_req) << "joint " << j + 1;
    // Not the plant's: the plant's series stiffness is 1/1.07 of it.
    const double plant_k = 1.0 / (1.0 / (f.plant.drives[static_cast<std::size_t>(j)].kr1 *
                                         f.plant.drives[static_cast<std::size_t>(j)].n2 *
                                         f.plant.drives[static_cast<std::size_t>(j)].n2) +
                                  1.0 / f.plant.drives[static_cast<std::size_t>(j)].kr2);
    EXPECT_NEAR(d.k_req / plant_k, 1.07, 1e-12);
  }
  // Joint 1 carries every body: J_l = 0.93 x the total mass.
  const robot::Inertia& in = f.plant.inertia;
  const double total = in.carriage_mass + in.link2.mass + in.link3.mass + in.link4.mass +
                       2.0 * (in.upper_arm.mass + in.forearm.mass + in.hand.mass) + in.payload.mass;
  EXPECT_NEAR(f.joints.joint1.j_l, 0.93 * total, 1e-9 * total);
  // Joint 2: the task mean lies inside the range, and the range is the
  // hand retracted (start) to extended (dwell).
  robot::RobotData data;
  const robot::RobotModel nominal(robot::NominalParameters(f.plant, f.simulation.nominal), true);
  robot::ComputeMassMatrix(nominal, f.reference.q.row(0).transpose(), data);
  EXPECT_NEAR(f.joints.joint2_inertia_min, data.M(1, 1), 1e-6 * data.M(1, 1));
  EXPECT_GT(f.joints.joint2.j_l, f.joints.joint2_inertia_min);
  EXPECT_LT(f.joints.joint2.j_l, f.joints.joint2_inertia_max);
  EXPECT_GT(f.joints.joint2_inertia_max, 2.0 * f.joints.joint2_inertia_min);
}

TEST(RobotStudyDesign, LearningFilterIsEq24OfTheNominalJoint) {
  const Fixture f;
  const LearningDesign design = ParseRobotLearningDesign(RobotLearningDesignJson(f.joints));
  ASSERT_EQ(design.law->channels().size(), 2u);
  const Eigen::VectorXd hz = Eigen::VectorXd::LinSpaced(51, 0.0, 5.0);
  for (int j = 0; j < 2; ++j) {
    const HandDrive h = NominalByHand(f.plant.drives[static_cast<std::size_t>(j)]);
    const double dl = f.plant.drives[static_cast<std::size_t>(j)].dl;
    const double jl = j == 0 ? f.joints.joint1.j_l : f.joints.joint2.j_l;
    const Eigen::VectorXcd l =
        design.law->channels()[static_cast<std::size_t>(j)].learning_filter().FrequencyResponse(hz);
    double worst = 0.0;
    for (Eigen::Index i = 0; i < hz.size(); ++i) {
      const std::complex<double> s(0.0, 2.0 * std::numbers::pi * hz(i));
      // L(s) = N_eq (J_l s^2 + (d_l + d_req) s + k_req) / (d_req s + k_req).
      const std::complex<double> closed =
          h.n_eq * (jl * s * s + (dl + h.d_req) * s + h.k_req) / (h.d_req * s + h.k_req);
      worst = std::max(worst, std::abs(l(i) - closed) / std::abs(closed));
    }
    // ZOH and ZPETC depart from the continuous form by O((2 pi f Ts)^2),
    // 1e-3 at 5 Hz.
    EXPECT_LT(worst, 2e-3) << "joint " << j + 1;
    // Static gain: N_eq motor rad per load unit.
    EXPECT_NEAR(l(0).real(), h.n_eq, 1e-9 * h.n_eq) << "joint " << j + 1;
  }
  // Channels, errors and signs of eqs. (17)-(18).
  EXPECT_EQ(design.channels[0].error_column, "delta_prime");
  EXPECT_EQ(design.channels[1].error_column, "phi_e");
  EXPECT_EQ(design.channels[0].error_sign, -1.0);
  EXPECT_EQ(design.channels[1].error_sign, -1.0);
  EXPECT_EQ(design.channels[0].corrects, "r_q1");
  EXPECT_EQ(design.channels[1].corrects, "r_q2");
  // Q: 5th-order Butterworth at 2 Hz run forward and backward, |H|^2 = 1/2 there.
  const Eigen::VectorXcd q =
      design.law->channels()[0].q_filter().FrequencyResponse(Eigen::Vector3d(0.0, 2.0, 4.0));
  EXPECT_NEAR(q(0).real(), 1.0, 1e-9);
  EXPECT_NEAR(q(1).real(), 0.5, 1e-3);
  EXPECT_NEAR(q(2).real(), 1.0 / (1.0 + std::pow(2.0, 10)), 1e-4);
  EXPECT_EQ(design.law->channels()[0].options().order, LearningOrder::kFilterBeforeLearning);
}

TEST(RobotStudyDesign, ErrorJacobianIsTheIdentityAtAnyPosture) {
  const robot::RobotModel model(Plant(), true);
  robot::Vector8 q = robot::Vector8::Zero();
  for (int trial = 0; trial < 3; ++trial) {
    q(robot::kX1) = 0.3 * trial - 0.2;
    q(robot::kTh2) = 0.05 * trial;
    q(robot::kPh3) = 1e-3 * trial;
    q(robot::kPh4) = -2e-3 * trial;
    q(robot::kZ3) = q(robot::kZ4) = 1.0;
    q(robot::kB5) = robot::ArmAngleForExtension(model, -1.0);
    q(robot::kB6) = robot::ArmAngleForExtension(model, 0.9 * trial - 1.0);
    for (int hand : {5, 6}) {
      const Eigen::Matrix2d jac = ErrorJacobian(model, q, hand);
      // A carriage move shifts delta' 1:1 (eqs. 14-15, O_J2 moves with it);
      // a Joint 2 rotation turns phi_e 1:1 (eq. 11) and leaves delta'.
      EXPECT_NEAR(jac(0, 0), 1.0, 1e-8) << "posture " << trial << " hand " << hand;
      EXPECT_NEAR(jac(1, 1), 1.0, 1e-8) << "posture " << trial << " hand " << hand;
      EXPECT_NEAR(jac(0, 1), 0.0, 1e-8) << "posture " << trial << " hand " << hand;
      EXPECT_NEAR(jac(1, 0), 0.0, 1e-8) << "posture " << trial << " hand " << hand;
    }
  }
  EXPECT_THROW(ErrorJacobian(model, q, 4), std::invalid_argument);
}

TEST(RobotStudyDesign, GainsAreTheSimulatorCascadeInPidForm) {
  const Fixture f;
  // Joint 1: K_v = 2 pi 4 Hz (J_eq + M / N^2), k_p = 2 pi 1 Hz, w_i = 2 pi 4 / 4.
  const HandDrive h = NominalByHand(f.plant.drives[0]);
  const double kv =
      2.0 * std::numbers::pi * 4.0 * (h.j_eq + f.joints.joint1.j_l / (h.n_eq * h.n_eq));
  const double kp = 2.0 * std::numbers::pi * 1.0, wi = 2.0 * std::numbers::pi;
  EXPECT_NEAR(f.joints.gains1.kd, kv, 1e-12 * kv);
  EXPECT_NEAR(f.joints.gains1.kp, kv * (kp + wi), 1e-12 * kv * (kp + wi));
  EXPECT_NEAR(f.joints.gains1.ki, kv * wi * kp, 1e-12 * kv * wi * kp);
}

TEST(RobotStudyDesign, DesignFileRoundTripKeepsTheFingerprint) {
  const Fixture f;
  const nlohmann::json json = RobotLearningDesignJson(f.joints);
  const LearningDesign in_memory = ParseRobotLearningDesign(json);
  const fs::path dir =
      fs::temp_directory_path() / ("ilc_robot_study_design_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "design.yaml";
  WriteYaml(file, json);
  const LearningDesign read = LoadLearningDesign(file);
  EXPECT_EQ(read.fingerprint, in_memory.fingerprint);
  EXPECT_EQ(read.fingerprint.size(), 16u);
  EXPECT_EQ(read.samples, f.reference.samples());
  EXPECT_DOUBLE_EQ(read.sample_time, 1e-3);
  // The same law: identical updates of the same errors.
  const Eigen::Index n = read.samples;
  Eigen::MatrixXd errors(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    errors(k, 0) = 1e-4 * std::sin(2.0 * std::numbers::pi * 0.6 * t);
    errors(k, 1) = 1e-3 * std::sin(2.0 * std::numbers::pi * 0.4 * t) * std::exp(-t);
  }
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(n, 2);
  const Eigen::MatrixXd a = in_memory.law->Update(zero, errors);
  const Eigen::MatrixXd b = read.law->Update(zero, errors);
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(a.cwiseAbs().maxCoeff(), 0.0);
  // The taper: the first correction sample is zero.
  EXPECT_EQ(a(0, 0), 0.0);
  EXPECT_EQ(a(0, 1), 0.0);
  // Another cutoff is another design.
  RobotLearningOptions other;
  other.q_filter.cutoff_hz = 2.5;
  EXPECT_NE(ParseRobotLearningDesign(RobotLearningDesignJson(f.joints, other)).fingerprint,
            read.fingerprint);
  fs::remove_all(dir);
}

TEST(RobotStudyDesign, InvalidOptionsNameTheField) {
  const Fixture f;
  RobotLearningOptions bad;
  bad.learning_gain = -1.0;
  try {
    RobotLearningDesignJson(f.joints, bad);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("learning_gain"), std::string::npos) << e.what();
  }
  bad = RobotLearningOptions{};
  bad.taper_start_s = -0.1;
  EXPECT_THROW(BuildRobotJointDesign(f.plant, f.reference, f.simulation, bad),
               std::invalid_argument);
}

}  // namespace
}  // namespace ilc::studies

namespace ilc::studies {
using namespace ::ilc::design;
namespace {

// Eq. (23)-(24): with the correction feedforward of eq. (20) the nominal
// map from r_q to the load is P_eu = P_lu / P_mu, which L inverts exactly,
// so the nominal factor |Q (1 - L P_eu)| vanishes; through the feedback
// alone (T_l = P_lu C S_p) it does not.
TEST(RobotStudyDesign, NominalConvergenceFactorWithAndWithoutTheEq20Feedforward) {
  RobotStudyOptions options;
  options.iterations = 0;
  options.task.height_m = 1.6;
  const RobotStudyResult with = RunRobotStudy(Plant(), options);
  // 1.5e-5 measured: rounding in the cancelled common poles of the ratio.
  EXPECT_LT(with.analysis.joint1.max_factor, 1e-4);
  EXPECT_LT(with.analysis.joint2.max_factor, 1e-4);
  options.simulation.controller.correction_feedforward = false;
  const RobotStudyResult without = RunRobotStudy(Plant(), options);
  EXPECT_GT(without.analysis.joint1.max_factor, 0.1);
  EXPECT_GT(without.analysis.joint2.max_factor, 0.1);
  EXPECT_LT(without.analysis.joint1.max_factor, 1.0);
  EXPECT_LT(without.analysis.joint2.max_factor, 1.0);
}

}  // namespace
}  // namespace ilc::studies
