// The learning filter L = P_lu^-1 P_mu of eq. (24) for one joint, against
// the continuous closed form, scipy's ZOH discretization
// (data/learning_filter_reference.py) and the closed loop's own responses.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/design/learning_filter.h"

namespace ilc::design {
namespace {

using ilc::testing::CompareMatrices;
using ilc::testing::Tolerance;

// The values of data/learning_filter_reference.py (a Joint 2-like drive, docs/robot.md, Elastic drives).
NominalJointModel Joint2() {
  NominalJointModel m;
  m.drive.n_eq = 150.0;
  m.drive.j_eq = 4e-3 + 1e-3 / 25.0;
  m.drive.d_eq = 1e-3;
  m.j_l = 1500.0;
  m.drive.k_req = m.j_l * std::pow(2.0 * std::numbers::pi * 10.0, 2);
  m.drive.d_req = 2.0 * 0.03 * std::sqrt(m.drive.k_req * m.j_l);
  m.drive.dl = 10.0;
  return m;
}

// Motor-side loop of about 3 Hz on the total inertia J_eq + J_l / N^2.
FeedbackGains Gains() {
  const double j = 4.04e-3 + 1500.0 / (150.0 * 150.0);
  const double w = 2.0 * std::numbers::pi * 3.0;
  return FeedbackGains{j * w * w, 0.2 * j * w * w * w, 2.0 * 0.7 * j * w};
}

struct Reference {
  Eigen::VectorXd f;
  Eigen::VectorXcd discrete, continuous;
};

Reference ReadReference() {
  std::ifstream in(std::string(ILC_TEST_DATA_DIR) + "/learning_filter_joint2.csv");
  EXPECT_TRUE(in.good());
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'f') continue;
    std::stringstream fields(line);
    std::vector<double> row;
    std::string field;
    while (std::getline(fields, field, ',')) row.push_back(std::stod(field));
    rows.push_back(row);
  }
  Reference ref;
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  ref.f.resize(n);
  ref.discrete.resize(n);
  ref.continuous.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& r = rows[static_cast<std::size_t>(i)];
    ref.f(i) = r[0];
    ref.discrete(i) = {r[1], r[2]};
    ref.continuous(i) = {r[3], r[4]};
  }
  return ref;
}

TEST(SerialLearningFilter, StableInversionMatchesScipyZohRatio) {
  PlantInverseOptions options;
  options.method = InversionMethod::kStableInversion;
  const JointLearningModel joint = BuildJointLearningModel(Joint2(), Gains(), 1e-3, options);
  const Reference ref = ReadReference();
  ASSERT_EQ(ref.f.size(), 12);
  const Eigen::VectorXcd l = joint.learning_filter.FrequencyResponse(ref.f);
  for (Eigen::Index i = 0; i < ref.f.size(); ++i) {
    EXPECT_LT(std::abs(l(i) - ref.discrete(i)), 1e-8 * std::abs(ref.discrete(i)))
        << "f = " << ref.f(i) << ": " << l(i) << " vs " << ref.discrete(i);
  }
}

TEST(SerialLearningFilter, ZpetcMatchesClosedFormAtLowFrequency) {
  const JointLearningModel joint = BuildJointLearningModel(Joint2(), Gains(), 1e-3);
  const PlantInverse& l = joint.learning_filter;
  // P_lu's ZOH sampling zeros (-2 -/+ sqrt(3) as Ts -> 0; here the damper
  // zero k_req / d_req ~ 1/Ts moves the outer one to about -4.6): the one
  // outside the unit circle is kept by ZPETC, the others are cancelled.
  ASSERT_EQ(l.uncancelled_zeros().size(), 1);
  EXPECT_EQ(l.uncancelled_zeros()(0).imag(), 0.0);
  EXPECT_LT(l.uncancelled_zeros()(0).real(), -1.0);
  EXPECT_LT(l.cancelled_zeros().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_EQ(l.relative_degree(), 0);
  EXPECT_EQ(l.preview(), 1);
  const Reference ref = ReadReference();
  const Eigen::VectorXcd response = l.FrequencyResponse(ref.f);
  const double zu = l.uncancelled_zeros()(0).real();
  for (Eigen::Index i = 0; i < ref.f.size(); ++i) {
    // ZPETC = exact inverse times the real factor |B_u|^2 / B_u(1)^2.
    const double w = 2.0 * std::numbers::pi * ref.f(i) * 1e-3;
    const double factor = (1.0 + zu * zu - 2.0 * zu * std::cos(w)) / ((1.0 - zu) * (1.0 - zu));
    EXPECT_LT(std::abs(response(i) - factor * ref.discrete(i)), 1e-8 * std::abs(ref.discrete(i)))
        << "f = " << ref.f(i);
    // The continuous closed form N (J_l s^2 + (d_l + d_req) s + k_req) / (d_req s + k_req),
    // where ZOH and ZPETC effects vanish.
    if (ref.f(i) <= 0.1) {
      EXPECT_LT(std::abs(response(i) - ref.continuous(i)), 1e-6 * std::abs(ref.continuous(i)))
          << "f = " << ref.f(i);
    }
  }
  EXPECT_NEAR(l.FrequencyResponse(Eigen::VectorXd::Zero(1))(0).real(), 150.0, 1e-9 * 150.0);
}

TEST(SerialLearningFilter, ClosedLoopHasUnitMotorGainAndInvertsLoadToMotor) {
  PlantInverseOptions options;
  options.method = InversionMethod::kStableInversion;
  const JointLearningModel joint = BuildJointLearningModel(Joint2(), Gains(), 1e-3, options);
  // Integral action: th_m follows r at DC, th_l = th_m / N_eq.
  const Eigen::MatrixXd dc = DcGain(joint.closed_loop);
  EXPECT_NEAR(dc(0, 0), 1.0, 1e-9);
  EXPECT_NEAR(dc(1, 0), 1.0 / 150.0, 1e-11);
  // L applied to the load response gives the motor response: L T_l = T_m.
  const Eigen::Index n = 3000;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 200; k < 1200; ++k) {
    const double x = static_cast<double>(k - 200) / 1000.0;
    r(k) = 0.1 * std::pow(std::sin(std::numbers::pi * x), 4);
  }
  const Eigen::MatrixXd y = Simulate(joint.closed_loop, r);
  const Eigen::VectorXd motor = joint.learning_filter.Apply(y.col(1));
  EXPECT_TRUE(CompareMatrices(motor, y.col(0), 1e-7, Tolerance::kRelative));
}

TEST(SerialLearningFilter, RefusesInvalidModelsAndUnstableLoops) {
  NominalJointModel bad = Joint2();
  bad.j_l = -1.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why, "j_l = -1 must be finite and > 0");
  EXPECT_THROW(BuildJointLearningModel(bad, Gains(), 1e-3), std::invalid_argument);
  FeedbackGains huge = Gains();
  huge.kd *= 1e3;  // derivative gain far beyond what 1 kHz sampling allows
  try {
    BuildJointLearningModel(Joint2(), huge, 1e-3);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unstable"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ilc::design
