// Modal analysis of the robot and its drives. GCC 12 reports a false
// -Wmaybe-uninitialized inside Eigen 3.4's symmetric eigen solvers; it is
// silenced for this file only, before Eigen is first included.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Dense>
#include <cmath>

#include "ilc/core/errors.h"
#include "ilc/robot/drives.h"
#include "ilc/robot/model.h"

namespace ilc::robot {

double TwoStageLockedMotorModeHz(const DriveParameters& d, double j_l) {
  ILC_CHECK_ARGUMENT(j_l > 0, "TwoStageLockedMotorModeHz: load inertia must be > 0, got ", j_l);
  // Intermediate in load units: x_i = th_i / N2, inertia J_i N2^2, stage-1
  // stiffness k_r1 N2^2 to ground (the locked motor).
  Eigen::MatrixXd M(2, 2), K(2, 2);
  M << d.ji * d.n2 * d.n2, 0.0, 0.0, j_l;
  K << d.kr1 * d.n2 * d.n2 + d.kr2, -d.kr2, -d.kr2, d.kr2;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(K, M);
  return std::sqrt(eig.eigenvalues()(0)) / (2.0 * M_PI);
}

double EquivalentLockedMotorModeHz(const DriveParameters& d, double j_l) {
  ILC_CHECK_ARGUMENT(j_l > 0, "EquivalentLockedMotorModeHz: load inertia must be > 0, got ", j_l);
  return std::sqrt(MakeEquivalentDrive(d).k_req / j_l) / (2.0 * M_PI);
}

double TwoStageFastestModeHz(const DriveParameters& d, double j_l) {
  ILC_CHECK_ARGUMENT(j_l > 0, "TwoStageFastestModeHz: load inertia must be > 0, got ", j_l);
  // Coordinates in load units: motor th_m / (N1 N2), intermediate th_i / N2, load.
  const double n = d.n1 * d.n2;
  const double k1 = d.kr1 * d.n2 * d.n2, k2 = d.kr2;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, 3), K(3, 3);
  M.diagonal() << d.jm * n * n, d.ji * d.n2 * d.n2, j_l;
  K << k1, -k1, 0.0, -k1, k1 + k2, -k2, 0.0, -k2, k2;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(K, M);
  return std::sqrt(std::max(eig.eigenvalues()(2), 0.0)) / (2.0 * M_PI);
}

namespace {

Matrix8 LockedStiffness(const RobotModel& model, const Vector8& q) {
  Matrix8 K = Matrix8::Zero();
  for (int j = 0; j < kNumJoints; ++j) {
    const int c = kJointCoordinate[j];
    K(c, c) = MakeEquivalentDrive(model.parameters().drives[j]).k_req;
  }
  const Eigen::Vector2d k = TorsionStiffness(model, q);
  K(kPh3, kPh3) = k(0);
  K(kPh4, kPh4) = k(1);
  return K;
}

}  // namespace

Vector8 LockedMotorModesHz(const RobotModel& model, const Vector8& q) {
  RobotData data;
  ComputeMassMatrix(model, q, data);
  const Eigen::MatrixXd K = LockedStiffness(model, q), M = data.M;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(K, M);
  return eig.eigenvalues().cwiseMax(0.0).cwiseSqrt() / (2.0 * M_PI);
}

double TorsionalModeHz(const RobotModel& model, const Vector8& q) {
  RobotData data;
  ComputeMassMatrix(model, q, data);
  const Eigen::MatrixXd K = LockedStiffness(model, q), M = data.M;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(K, M);
  int best = 0;
  double best_share = -1.0;
  for (int m = 0; m < kNumCoordinates; ++m) {
    const Eigen::VectorXd phi = eig.eigenvectors().col(m);
    const double total = phi.dot(K * phi);
    const double twist =
        K(kPh3, kPh3) * phi(kPh3) * phi(kPh3) + K(kPh4, kPh4) * phi(kPh4) * phi(kPh4);
    const double share = total > 0.0 ? twist / total : 0.0;
    if (share > 0.5) return std::sqrt(std::max(eig.eigenvalues()(m), 0.0)) / (2.0 * M_PI);
    if (share > best_share) {
      best_share = share;
      best = m;
    }
  }
  return std::sqrt(std::max(eig.eigenvalues()(best), 0.0)) / (2.0 * M_PI);
}

}  // namespace ilc::robot
