#include "ilc/identification/torsion_model.h"

#include <cmath>
#include <numbers>

#include "ilc/core/errors.h"

namespace ilc::identification {

using robot::kPh3;
using robot::kPh4;
using robot::kTh2;
using robot::kZ3;
using robot::kZ4;

double SeriesTorsionStiffness(double k3, double k4, double l0, double z3, double z4) {
  ILC_CHECK_ARGUMENT(k3 > 0.0 && k4 > 0.0 && l0 > 0.0, "SeriesTorsionStiffness: k3 ", k3, ", k4 ",
                     k4, " and l0 ", l0, " must be > 0");
  ILC_CHECK_ARGUMENT(l0 + z3 > 0.0 && l0 + z4 > 0.0,
                     "SeriesTorsionStiffness: l0 + z must be > 0, "
                     "got z3 ",
                     z3, ", z4 ", z4);
  return l0 / ((l0 + z3) / k3 + (l0 + z4) / k4);
}

Eigen::Vector2d TorsionHeightLaw(double k_t, double z3, double z4, double k4_over_k3, double l0) {
  ILC_CHECK_ARGUMENT(k_t > 0.0 && k4_over_k3 > 0.0 && l0 > 0.0, "TorsionHeightLaw: k_t ", k_t,
                     ", ratio ", k4_over_k3, " and l0 ", l0, " must be > 0");
  const double k3 = k_t * ((l0 + z3) + (l0 + z4) / k4_over_k3) / l0;
  return {k3, k4_over_k3 * k3};
}

DriveData CoupledTorsionData(const LumpedTorsion& mode,
                             const Eigen::Ref<const Eigen::MatrixXd>& joint_positions,
                             const Eigen::Ref<const Eigen::VectorXd>& hand_yaw, double sample_time,
                             const std::string& name) {
  ILC_CHECK_ARGUMENT(joint_positions.cols() == 6, "CoupledTorsionData: expected 6 columns of joint "
                     "positions (q_l1 .. q_l6), got ", joint_positions.cols());
  ILC_CHECK_ARGUMENT(joint_positions.rows() == hand_yaw.size(), "CoupledTorsionData: ",
                     joint_positions.rows(), " samples of joint positions but ", hand_yaw.size(),
                     " of the hand yaw");
  ILC_CHECK_ARGUMENT(hand_yaw.size() >= 2, "CoupledTorsionData: need at least 2 samples, got ",
                     hand_yaw.size());
  ILC_CHECK_ARGUMENT(sample_time > 0.0, "CoupledTorsionData: sample time must be > 0, got ",
                     sample_time);
  DriveData d;
  d.name = name;
  d.sample_time = sample_time;
  d.input = joint_positions * mode.joint_coupling;
  d.outputs = (hand_yaw - joint_positions.col(1) + d.input).eval();
  return d;
}

LumpedTorsion LumpedTorsionMode(const robot::RobotModel& model, const robot::Vector8& q) {
  const robot::Torsion& t = model.parameters().torsion;
  const Eigen::Vector2d k = robot::TorsionStiffness(model, q);
  LumpedTorsion r;
  r.stiffness = SeriesTorsionStiffness(t.k3, t.k4, t.l0, q(kZ3), q(kZ4));
  r.split = Eigen::Vector2d(r.stiffness / k(0), r.stiffness / k(1));
  robot::RobotData data;
  robot::ComputeMassMatrix(model, q, data);
  Eigen::Matrix2d Mpp;
  Mpp << data.M(kPh3, kPh3), data.M(kPh3, kPh4), data.M(kPh4, kPh3), data.M(kPh4, kPh4);
  const Eigen::Vector2d Mp2(data.M(kPh3, kTh2), data.M(kPh4, kTh2));
  r.inertia = r.split.dot(Mpp * r.split);
  r.base_coupling = r.split.dot(Mp2) / r.inertia;
  for (std::size_t j = 0; j < robot::kJointCoordinate.size(); ++j) {
    const int q_j = robot::kJointCoordinate[j];
    r.joint_coupling[static_cast<Eigen::Index>(j)] =
        (r.split(0) * data.M(kPh3, q_j) + r.split(1) * data.M(kPh4, q_j)) / r.inertia;
  }
  r.damping = r.split(0) * r.split(0) * t.d3 + r.split(1) * r.split(1) * t.d4;
  r.frequency_hz = std::sqrt(r.stiffness / r.inertia) / (2.0 * std::numbers::pi);
  r.damping_ratio = r.damping / (2.0 * std::sqrt(r.stiffness * r.inertia));
  return r;
}

}  // namespace ilc::identification
