// LtiSimulator: step-by-step simulation without allocation, against the
// state recursion written out by hand.
//
// EIGEN_RUNTIME_NO_MALLOC makes Eigen check every heap allocation with
// eigen_assert, which NDEBUG (Release) compiles away; so this file counts
// failed Eigen assertions instead, in every build type. Both definitions
// must precede every Eigen include.
namespace ilc_test {
inline int eigen_assert_failures = 0;
}
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                            \
  do {                                             \
    if (!(x)) ++::ilc_test::eigen_assert_failures; \
  } while (false)
#include "ilc/core/lti_simulator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "eigen_compare.h"
#include "ilc/core/lti.h"

namespace ilc {
namespace {

using ::ilc::testing::CompareMatrices;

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

TEST(LtiSimulator, RunDoesNotAllocateAndMatchesRecursion) {
  const StateSpace sys = DiscreteMimo();
  const Eigen::Index N = 200;
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(N, 2);
  const Eigen::VectorXd x0 = Eigen::Vector3d(0.5, -1.0, 2.0);
  LtiSimulator simulator(sys);
  simulator.Reset(x0);
  Eigen::MatrixXd y(N, 2);
  ilc_test::eigen_assert_failures = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  simulator.Run(u, y);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ilc_test::eigen_assert_failures, 0) << "Run allocated on the heap";

  // x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k], evaluated one sample at a time.
  Eigen::VectorXd x = x0;
  Eigen::MatrixXd expected(N, 2);
  for (Eigen::Index k = 0; k < N; ++k) {
    const Eigen::VectorXd uk = u.row(k).transpose();
    expected.row(k) = (sys.C * x + sys.D * uk).transpose();
    x = (sys.A * x + sys.B * uk).eval();
  }
  EXPECT_TRUE(CompareMatrices(y, expected, 1e-13));
  EXPECT_TRUE(CompareMatrices(simulator.state(), x, 1e-13));

  // The check itself works: an allocation in the guarded region is counted.
  Eigen::internal::set_is_malloc_allowed(false);
  { const Eigen::VectorXd probe = u.col(0); }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(ilc_test::eigen_assert_failures, 0);
}

TEST(LtiSimulator, StepsContinueWhereRunStoppedAndAgreeWithSimulate) {
  const StateSpace sys = DiscreteMimo();
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(30, 2);
  const Eigen::MatrixXd whole = Simulate(sys, u);
  LtiSimulator simulator(sys);
  Eigen::MatrixXd first(10, 2);
  simulator.Run(u.topRows(10), first);
  Eigen::VectorXd y(2);
  Eigen::MatrixXd rest(20, 2);
  const Eigen::MatrixXd ut = u.transpose();  // columns are contiguous samples
  ilc_test::eigen_assert_failures = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (Eigen::Index k = 0; k < 20; ++k) {
    simulator.Step(ut.col(10 + k), y);
    rest.row(k) = y.transpose();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ilc_test::eigen_assert_failures, 0) << "Step allocated on the heap";
  EXPECT_TRUE(CompareMatrices(first, whole.topRows(10), 1e-15));
  EXPECT_TRUE(CompareMatrices(rest, whole.bottomRows(20), 1e-15));
  simulator.Reset();
  EXPECT_EQ(simulator.state().norm(), 0.0);
}

TEST(LtiSimulator, RejectsBadUse) {
  StateSpace continuous = DiscreteMimo();
  continuous.sample_time = 0.0;
  try {
    LtiSimulator s(continuous);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("LtiSimulator: the system must be discrete"));
  }
  LtiSimulator simulator(DiscreteMimo());
  Eigen::MatrixXd y(4, 2);
  try {
    simulator.Run(Eigen::MatrixXd::Zero(5, 2), y);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("y is 4x2, expected 5x2"));
  }
  try {
    simulator.Reset(Eigen::VectorXd::Zero(2));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("x0 has 2 entries, expected 3"));
  }
}

}  // namespace
}  // namespace ilc
