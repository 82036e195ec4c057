#include "ilc/identification/torsion_model.h"

#include "ilc/core/errors.h"

namespace ilc::identification {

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

}  // namespace ilc::identification
