// LinearTimeVarying: simulation against closed forms and the LTI code, and
// lifting against simulation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "eigen_compare.h"
#include "ilc/core/lti.h"
#include "ilc/core/ltv.h"

namespace ilc {
namespace {

using ::ilc::testing::CompareMatrices;
using ::testing::HasSubstr;

StateSpace DiscreteMimo() {
  StateSpace sys;
  sys.A.resize(3, 3);
  sys.A << 0.9, 0.1, 0.0, -0.2, 0.7, 0.3, 0.0, 0.05, 0.5;
  sys.B.resize(3, 2);
  sys.B << 1.0, 0.0, 0.5, 1.0, 0.0, 2.0;
  sys.C.resize(2, 3);
  sys.C << 1.0, 0.0, 1.0, 0.0, 1.0, -1.0;
  sys.D.resize(2, 2);
  sys.D << 0.1, 0.0, 0.0, 0.2;
  sys.sample_time = 0.001;
  return sys;
}

// A MIMO model whose matrices vary smoothly with k.
LinearTimeVarying VaryingMimo(Eigen::Index N) {
  LinearTimeVarying ltv = ToLinearTimeVarying(DiscreteMimo(), N);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double s = std::sin(0.3 * static_cast<double>(k));
    ltv.A[i](0, 0) += 0.05 * s;
    ltv.B[i](1, 1) *= 1.0 + 0.5 * s;
    ltv.C[i](0, 2) -= 0.2 * s;
    ltv.D[i](1, 0) = 0.1 * s;
  }
  return ltv;
}

TEST(LtiLtv, ConstantModelMatchesLtiSimulation) {
  const StateSpace sys = DiscreteMimo();
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(50, 2);
  const Eigen::VectorXd x0 = Eigen::Vector3d(1.0, -0.5, 0.25);
  Eigen::VectorXd xf_lti, xf_ltv;
  const Eigen::MatrixXd y_lti = Simulate(sys, u, x0, &xf_lti);
  const Eigen::MatrixXd y_ltv = Simulate(ToLinearTimeVarying(sys, 50), u, x0, &xf_ltv);
  EXPECT_TRUE(CompareMatrices(y_ltv, y_lti, 1e-15));
  EXPECT_TRUE(CompareMatrices(xf_ltv, xf_lti, 1e-15));
}

TEST(LtiLtv, ScalarFreeResponseIsProductOfPoles) {
  // x[k+1] = a_k x[k]: x[N] = (prod a_k) x0, y[k] = c_k x[k].
  const Eigen::Index N = 12;
  LinearTimeVarying ltv;
  ltv.sample_time = 0.01;
  double product = 1.0;
  Eigen::VectorXd expected(N);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double a = 0.5 + 0.04 * static_cast<double>(k), c = 1.0 + static_cast<double>(k);
    expected(k) = c * product * 2.0;
    product *= a;
    ltv.A.push_back(Eigen::MatrixXd::Constant(1, 1, a));
    ltv.B.push_back(Eigen::MatrixXd::Ones(1, 1));
    ltv.C.push_back(Eigen::MatrixXd::Constant(1, 1, c));
    ltv.D.push_back(Eigen::MatrixXd::Zero(1, 1));
  }
  Eigen::VectorXd xf;
  const Eigen::MatrixXd y =
      Simulate(ltv, Eigen::MatrixXd::Zero(N, 1), Eigen::VectorXd::Constant(1, 2.0), &xf);
  EXPECT_TRUE(CompareMatrices(y.col(0), expected, 1e-14, ::ilc::testing::Tolerance::kRelative));
  EXPECT_NEAR(xf(0), 2.0 * product, 1e-15);
}

TEST(LtiLtv, LiftedMapsReproduceSimulation) {
  const Eigen::Index N = 25;
  const LinearTimeVarying ltv = VaryingMimo(N);
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(N, 2);
  const Eigen::VectorXd x0 = Eigen::Vector3d(0.3, 0.2, -0.1);
  const LiftedMaps maps = Lift(ltv);
  ASSERT_EQ(maps.G.rows(), N * 2);
  ASSERT_EQ(maps.G.cols(), N * 2);
  // Stack row-major: u[0], u[1], ... as one vector.
  const Eigen::MatrixXd ut = u.transpose();
  const Eigen::VectorXd u_stacked = Eigen::Map<const Eigen::VectorXd>(ut.data(), ut.size());
  const Eigen::VectorXd y_stacked = maps.G * u_stacked + maps.O * x0;
  const Eigen::MatrixXd y = Simulate(ltv, u, x0).transpose();
  EXPECT_TRUE(
      CompareMatrices(y_stacked, Eigen::Map<const Eigen::VectorXd>(y.data(), y.size()), 1e-13));
  // Causality: the blocks above the diagonal are zero.
  EXPECT_EQ(maps.G.block(0, 2, 2, 2 * (N - 1)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(LtiLtv, LiftedLtiIsMarkovToeplitz) {
  const StateSpace sys = DiscreteMimo();
  const Eigen::Index N = 6;
  const LiftedMaps maps = Lift(ToLinearTimeVarying(sys, N));
  const std::vector<Eigen::MatrixXd> h = MarkovParameters(sys, static_cast<int>(N));
  for (Eigen::Index k = 0; k < N; ++k) {
    for (Eigen::Index j = 0; j <= k; ++j) {
      EXPECT_TRUE(CompareMatrices(maps.G.block(k * 2, j * 2, 2, 2),
                                  h[static_cast<std::size_t>(k - j)], 1e-15))
          << "block (" << k << "," << j << ")";
    }
  }
  EXPECT_TRUE(CompareMatrices(SampleAt(ToLinearTimeVarying(sys, N), 3).A, sys.A, 0.0));
}

TEST(LtiLtv, RejectsBadModelsAndInputs) {
  LinearTimeVarying ltv = VaryingMimo(5);
  ltv.B[3] = Eigen::MatrixXd::Zero(2, 2);
  std::string why;
  EXPECT_FALSE(IsValid(ltv, &why));
  EXPECT_EQ(why, "B[3] is 2x2, expected 3x2");
  ltv = VaryingMimo(5);
  ltv.D.pop_back();
  try {
    Simulate(ltv, Eigen::MatrixXd::Zero(5, 2));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Simulate: sequence lengths differ: A has 5, B 5, C 5, D 4"));
  }
  ltv = VaryingMimo(5);
  try {
    Simulate(ltv, Eigen::MatrixXd::Zero(4, 2));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("u is 4x2, expected 5x2"));
  }
  ltv.sample_time = 0.0;
  EXPECT_FALSE(IsValid(ltv, &why));
  EXPECT_THAT(why, HasSubstr("sample_time = 0, expected a finite value > 0"));
  EXPECT_FALSE(IsValid(LinearTimeVarying{}, &why));
  EXPECT_THAT(why, HasSubstr("the horizon is empty"));
  EXPECT_THROW(SampleAt(VaryingMimo(5), 5), std::invalid_argument);
}

}  // namespace
}  // namespace ilc
