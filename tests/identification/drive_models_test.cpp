// The scalar-templated drive models and the RK4 integrator: accuracy
// against the matrix exponential, fourth order, ceres::Jet derivatives, no
// heap allocation per step, and eq. (4) against the robot module's own
// implementation.

#define EIGEN_RUNTIME_NO_MALLOC
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <iostream>

#include <unsupported/Eigen/MatrixFunctions>

#include "eigen_compare.h"
#include "ilc/robot/drives.h"
#include "ilc/identification/drive_models.h"

namespace ilc::identification {
namespace {

using Vec4 = Eigen::Matrix<double, 4, 1>;

// A frictionless two-mass drive: x' = A x + B u, exactly linear.
Eigen::VectorXd LinearTwoMass() {
  Eigen::VectorXd p(TwoMassDrive::kParameters);
  p << 4e-3, 1e-3, 0.0, 0.0, 2.0, 0.5, 0.0, 0.0, 5000.0, 10.0, 10.0, 1.0, 0.0;
  return p;
}

Eigen::Matrix4d SystemMatrix(const Eigen::VectorXd& p, Eigen::Vector4d* B) {
  using M = TwoMassDrive;
  const double N = p[M::kN], k = p[M::kKr], d = p[M::kDr], Jm = p[M::kJm], Jl = p[M::kJl];
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A(0, 1) = 1.0;
  A(1, 0) = -k / (N * N * Jm);
  A(1, 1) = -(p[M::kDm] + d / (N * N)) / Jm;
  A(1, 2) = k / (N * Jm);
  A(1, 3) = d / (N * Jm);
  A(2, 3) = 1.0;
  A(3, 0) = k / (N * Jl);
  A(3, 1) = d / (N * Jl);
  A(3, 2) = -k / Jl;
  A(3, 3) = -(d + p[M::kDl]) / Jl;
  *B << 0.0, 1.0 / Jm, 0.0, 0.0;
  return A;
}

// Error after 0.2 s with constant torque, against expm of the augmented system.
double Rk4Error(int substeps) {
  const Eigen::VectorXd p = LinearTwoMass();
  Eigen::Vector4d B;
  const Eigen::Matrix4d A = SystemMatrix(p, &B);
  const double u = 0.7, T = 0.2, Ts = 1e-3;
  Eigen::Matrix<double, 5, 5> Aug = Eigen::Matrix<double, 5, 5>::Zero();
  Aug.topLeftCorner<4, 4>() = A;
  Aug.topRightCorner<4, 1>() = B * u;
  Eigen::Matrix<double, 5, 1> z0;
  z0 << 0.1, -2.0, 0.01, 0.3, 1.0;
  const Eigen::Matrix<double, 5, 1> exact = (Aug * T).exp() * z0;

  const TwoMassDrive model;
  Vec4 x = z0.head<4>();
  for (int k = 0; k < static_cast<int>(std::lround(T / Ts)); ++k) {
    IntegrateSample(model, p.data(), u, u, Ts, substeps, InputHold::kZeroOrder, &x);
  }
  return (x - exact.head<4>()).cwiseQuotient(exact.head<4>().cwiseAbs().cwiseMax(1e-3)).cwiseAbs().maxCoeff();
}

TEST(Rk4, MatchesMatrixExponentialWithFourthOrderConvergence) {
  const double e1 = Rk4Error(1), e2 = Rk4Error(2), e4 = Rk4Error(4);
  std::cout << "RK4 relative errors " << e1 << " " << e2 << " " << e4 << "\n";
  EXPECT_LT(e1, 1e-5);
  // Fourth order: halving the step divides the error by about 16 (measured:
  // 10.0 from 1 to 2 substeps, 13.5 from 2 to 4, approaching 16).
  EXPECT_GT(e1 / e2, 8.0);
  EXPECT_GT(e2 / e4, 12.0);
  EXPECT_LT(e2 / e4, 20.0);
}

TEST(Rk4, JetDerivativeMatchesCentralDifference) {
  using J = ceres::Jet<double, 1>;
  const Eigen::VectorXd p = LinearTwoMass();
  const TwoMassDrive model;
  auto final_state = [&](double k) {
    Eigen::VectorXd q = p;
    q[TwoMassDrive::kKr] = k;
    Vec4 x(0.0, 0.0, 0.0, 0.0);
    for (int i = 0; i < 200; ++i) IntegrateSample(model, q.data(), 1.0, 1.0, 1e-3, 1, InputHold::kZeroOrder, &x);
    return x;
  };
  std::vector<J> pj(static_cast<std::size_t>(p.size()));
  for (Eigen::Index i = 0; i < p.size(); ++i) pj[static_cast<std::size_t>(i)] = J(p[i]);
  pj[TwoMassDrive::kKr].v[0] = 1.0;
  Eigen::Matrix<J, 4, 1> x;
  x.setConstant(J(0.0));
  for (int i = 0; i < 200; ++i) IntegrateSample(model, pj.data(), 1.0, 1.0, 1e-3, 1, InputHold::kZeroOrder, &x);
  const double h = 1e-5 * p[TwoMassDrive::kKr];
  const Vec4 fd = (final_state(p[TwoMassDrive::kKr] + h) - final_state(p[TwoMassDrive::kKr] - h)) / (2 * h);
  Vec4 ad;
  for (int i = 0; i < 4; ++i) ad[i] = x[i].v[0];
  EXPECT_TRUE(ilc::testing::CompareMatrices(ad, fd, 1e-5, ilc::testing::Tolerance::kRelative));
}

TEST(Rk4, NoHeapAllocationPerStep) {
  TwoStageDrive model;
  Eigen::VectorXd p = Eigen::VectorXd::Ones(TwoStageDrive::kParameters);
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 100; ++i) IntegrateSample(model, p.data(), 0.1, 0.2, 1e-3, 4, InputHold::kLinear, &x);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(x.allFinite());
  EXPECT_NE(x[0], 0.0);
}

TEST(SmoothSign, ApproachesSignAwayFromZero) {
  EXPECT_NEAR(SmoothSign(0.026, 0.01), 1.0, 0.011);  // 2.6 v_s: within ~1 %
  EXPECT_DOUBLE_EQ(SmoothSign(-0.5, 0.01), -1.0);
  EXPECT_DOUBLE_EQ(SmoothSign(0.0, 0.01), 0.0);
}

// Eq. (4) here and in the robot module (written independently).
TEST(EquivalentTwoMass, AgreesWithTheRobotModule) {
  robot::DriveParameters d;
  d.n1 = 5.0;
  d.n2 = 30.0;
  d.jm = 4e-3;
  d.ji = 1e-3;
  d.dm = 8e-4;
  d.di = 0.01;
  d.dl = 18.0;
  d.kr1 = 4392.0;
  d.dr1 = 5.592;
  d.kr2 = 3.953e6;
  d.dr2 = 5033.0;
  d.fmc = 0.24;
  d.flc = 36.0;
  const robot::EquivalentDrive e = robot::MakeEquivalentDrive(d);
  using S = TwoStageDrive;
  using M = TwoMassDrive;
  Eigen::VectorXd s = Eigen::VectorXd::Zero(S::kParameters);
  s[S::kJm] = d.jm;
  s[S::kJi] = d.ji;
  s[S::kDm] = d.dm;
  s[S::kDi] = d.di;
  s[S::kDl] = d.dl;
  s[S::kN1] = d.n1;
  s[S::kN2] = d.n2;
  s[S::kKr1] = d.kr1;
  s[S::kDr1] = d.dr1;
  s[S::kKr2] = d.kr2;
  s[S::kDr2] = d.dr2;
  s[S::kFmc] = d.fmc;
  s[S::kFlc] = d.flc;
  const Eigen::VectorXd m = EquivalentTwoMass(s);
  EXPECT_DOUBLE_EQ(m[M::kN], e.n_eq);
  EXPECT_DOUBLE_EQ(m[M::kJm], e.j_eq);
  EXPECT_DOUBLE_EQ(m[M::kDm], e.d_eq);
  EXPECT_NEAR(m[M::kKr], e.k_req, 1e-9 * e.k_req);
  EXPECT_NEAR(m[M::kDr], e.d_req, 1e-9 * e.d_req);
  EXPECT_DOUBLE_EQ(m[M::kDl], e.dl);
}

// The two friction laws: closed-form values of S(v), and a rigid drive under
// a constant torque settling at the velocity where u - tau_0 = d v + f_c S(v)
// (the root found here by bisection).
TEST(FrictionLaw, SmoothSignsAndTheRigidDriveSteadyState) {
  const double vs = 0.02;
  EXPECT_NEAR(SmoothSign(vs, vs, FrictionLaw::kTanh), std::tanh(1.0), 1e-15);
  EXPECT_NEAR(SmoothSign(vs, vs, FrictionLaw::kAlgebraic), 1.0 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(SmoothSign(-3 * vs, vs, FrictionLaw::kAlgebraic), -3.0 / std::sqrt(10.0), 1e-15);
  EXPECT_NEAR(1.0 - SmoothSign(100 * vs, vs, FrictionLaw::kAlgebraic), 0.5e-4, 1e-7);
  // J, d, f_c, tau_0, gain; u = 0.35 N m: (u - tau_0) / f_c = 0.5 of the
  // Coulomb level, so the friction acts in its smooth part.
  Eigen::VectorXd p(RigidDrive::kParameters);
  p << 0.05, 0.5, 0.5, 0.1, 1.0;
  const double u = 0.35;
  for (FrictionLaw law : {FrictionLaw::kTanh, FrictionLaw::kAlgebraic}) {
    RigidDrive model;
    model.velocity_scale = vs;
    model.friction_law = law;
    Eigen::Vector2d x(0.0, 0.0);
    for (int k = 0; k < 5000; ++k) IntegrateSample(model, p.data(), u, u, 1e-3, 1, InputHold::kZeroOrder, &x);
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 200; ++i) {
      const double v = 0.5 * (lo + hi);
      (u - p[3] - p[1] * v - p[2] * SmoothSign(v, vs, law) > 0 ? lo : hi) = v;
    }
    EXPECT_NEAR(x[1], lo, 1e-9) << static_cast<int>(law);
  }
  // The laws differ there by far more than that.
  RigidDrive a, b;
  a.velocity_scale = b.velocity_scale = vs;
  b.friction_law = FrictionLaw::kAlgebraic;
  EXPECT_GT(std::abs(a.Sgn(vs) - b.Sgn(vs)), 0.05);
}

}  // namespace
}  // namespace ilc::identification
