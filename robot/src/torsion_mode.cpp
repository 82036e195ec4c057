#include "ilc/robot/torsion_mode.h"

#include <cmath>
#include <numbers>

namespace ilc::robot {

LumpedTorsion LumpedTorsionMode(const RobotModel& model, const Vector8& q) {
  const Torsion& t = model.parameters().torsion;
  const Eigen::Vector2d k = TorsionStiffness(model, q);
  LumpedTorsion r;
  r.stiffness = SeriesTorsionStiffness(t.k3, t.k4, t.l0, q(kZ3), q(kZ4));
  r.split = Eigen::Vector2d(r.stiffness / k(0), r.stiffness / k(1));
  RobotData data;
  ComputeMassMatrix(model, q, data);
  Eigen::Matrix2d Mpp;
  Mpp << data.M(kPh3, kPh3), data.M(kPh3, kPh4), data.M(kPh4, kPh3), data.M(kPh4, kPh4);
  const Eigen::Vector2d Mp2(data.M(kPh3, kTh2), data.M(kPh4, kTh2));
  r.inertia = r.split.dot(Mpp * r.split);
  r.base_coupling = r.split.dot(Mp2) / r.inertia;
  for (std::size_t j = 0; j < kJointCoordinate.size(); ++j) {
    const int q_j = kJointCoordinate[j];
    r.joint_coupling[static_cast<Eigen::Index>(j)] =
        (r.split(0) * data.M(kPh3, q_j) + r.split(1) * data.M(kPh4, q_j)) / r.inertia;
  }
  r.damping = r.split(0) * r.split(0) * t.d3 + r.split(1) * r.split(1) * t.d4;
  r.frequency_hz = std::sqrt(r.stiffness / r.inertia) / (2.0 * std::numbers::pi);
  r.damping_ratio = r.damping / (2.0 * std::sqrt(r.stiffness * r.inertia));
  return r;
}

}  // namespace ilc::robot
