// Eq. (4) of the paper written twice, independently: the robot's
// equivalent drive (robot/drives.h) and identification's two-mass
// equivalent of a two-stage drive (identification/drive_models.h).
#include <gtest/gtest.h>

#include "ilc/identification/drive_models.h"
#include "ilc/robot/drives.h"

namespace ilc::identification {
namespace {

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

}  // namespace
}  // namespace ilc::identification
