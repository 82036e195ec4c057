#include "ilc/design/learning_filter.h"

#include <cmath>
#include <complex>

#include "ilc/core/errors.h"

namespace ilc::design {
namespace {

using ::ilc::internal::Fail;

}  // namespace

bool NominalJointModel::IsValid(std::string* why) const {
  const struct {
    const char* name;
    double value;
    bool positive;  // > 0 required, else >= 0
  } fields[] = {{"drive.j_eq", drive.j_eq, true},    {"j_l", j_l, true},
                {"drive.k_req", drive.k_req, true},  {"drive.d_eq", drive.d_eq, false},
                {"drive.d_req", drive.d_req, false}, {"drive.dl", drive.dl, false}};
  for (const auto& f : fields) {
    if (!std::isfinite(f.value) || (f.positive ? !(f.value > 0.0) : !(f.value >= 0.0))) {
      return Fail(why, internal::Concat(f.name, " = ", f.value, " must be finite and ",
                                        f.positive ? "> 0" : ">= 0"));
    }
  }
  if (!std::isfinite(drive.n_eq) || drive.n_eq == 0.0) {
    return Fail(why, internal::Concat("drive.n_eq = ", drive.n_eq, " must be finite and != 0"));
  }
  return true;
}

bool FeedbackGains::IsValid(std::string* why) const {
  if (!std::isfinite(kp) || !(kp > 0.0)) {
    return Fail(why, internal::Concat("kp = ", kp, " must be finite and > 0"));
  }
  if (!std::isfinite(ki) || ki < 0.0) {
    return Fail(why, internal::Concat("ki = ", ki, " must be finite and >= 0"));
  }
  if (!std::isfinite(kd) || kd < 0.0) {
    return Fail(why, internal::Concat("kd = ", kd, " must be finite and >= 0"));
  }
  return true;
}

StateSpace JointPlant(const NominalJointModel& model) {
  std::string why;
  ILC_CHECK_ARGUMENT(model.IsValid(&why), "JointPlant: invalid nominal joint model: ", why);
  const double n = model.drive.n_eq, jm = model.drive.j_eq, jl = model.j_l;
  const double k = model.drive.k_req, d = model.drive.d_req;
  StateSpace sys;
  sys.A = Eigen::MatrixXd::Zero(4, 4);
  sys.A(0, 1) = 1.0;
  sys.A(1, 0) = -k / (n * n * jm);
  sys.A(1, 1) = -(model.drive.d_eq + d / (n * n)) / jm;
  sys.A(1, 2) = k / (n * jm);
  sys.A(1, 3) = d / (n * jm);
  sys.A(2, 3) = 1.0;
  sys.A(3, 0) = k / (n * jl);
  sys.A(3, 1) = d / (n * jl);
  sys.A(3, 2) = -k / jl;
  sys.A(3, 3) = -(model.drive.dl + d) / jl;
  sys.B = Eigen::MatrixXd::Zero(4, 1);
  sys.B(1, 0) = 1.0 / jm;
  sys.C = Eigen::MatrixXd::Zero(2, 4);
  sys.C(0, 0) = 1.0;
  sys.C(1, 2) = 1.0;
  sys.D = Eigen::MatrixXd::Zero(2, 1);
  return sys;
}

StateSpace PidController(const FeedbackGains& gains, double sample_time) {
  std::string why;
  ILC_CHECK_ARGUMENT(gains.IsValid(&why), "PidController: invalid gains: ", why);
  ILC_CHECK_ARGUMENT(std::isfinite(sample_time) && sample_time > 0.0,
                     "PidController: sample_time = ", sample_time, " s, expected > 0");
  const double ts = sample_time;
  StateSpace c;
  c.A = Eigen::MatrixXd::Zero(2, 2);
  c.A(0, 0) = 1.0;
  c.B = Eigen::MatrixXd(2, 1);
  c.B << ts, 1.0;
  c.C = Eigen::MatrixXd(1, 2);
  c.C << gains.ki, -gains.kd / ts;
  c.D = Eigen::MatrixXd::Constant(1, 1, gains.kp + gains.ki * ts + gains.kd / ts);
  c.sample_time = ts;
  return c;
}

StateSpace SelectOutput(const StateSpace& sys, Eigen::Index output) {
  ILC_CHECK_ARGUMENT(output >= 0 && output < sys.outputs(), "SelectOutput: output ", output,
                     " does not exist (the system has ", sys.outputs(), " outputs)");
  StateSpace out = sys;
  out.C = sys.C.row(output);
  out.D = sys.D.row(output);
  return out;
}

PlantInverse LearningFilterFromRatio(const StateSpace& p_lu, const StateSpace& p_mu,
                                     const PlantInverseOptions& options) {
  ValidateStateSpace(p_lu, "LearningFilterFromRatio: P_lu");
  ValidateStateSpace(p_mu, "LearningFilterFromRatio: P_mu");
  for (const StateSpace* p : {&p_lu, &p_mu}) {
    ILC_CHECK_ARGUMENT(p->IsDiscrete() && p->inputs() == 1 && p->outputs() == 1,
                       "LearningFilterFromRatio: ", p == &p_lu ? "P_lu" : "P_mu",
                       " must be discrete SISO, got ", p->inputs(), " inputs, ", p->outputs(),
                       " outputs, sample_time ", p->sample_time);
  }
  ILC_CHECK_ARGUMENT(std::abs(p_lu.sample_time - p_mu.sample_time) <= 1e-12 * p_mu.sample_time,
                     "LearningFilterFromRatio: sample times differ: P_lu ", p_lu.sample_time,
                     " s, P_mu ", p_mu.sample_time, " s");
  const int r_lu = RelativeDegree(p_lu), r_mu = RelativeDegree(p_mu);
  ILC_CHECK_ARGUMENT(r_lu >= r_mu, "LearningFilterFromRatio: relative degree of P_lu (", r_lu,
                     ") is below that of P_mu (", r_mu,
                     "): L = P_lu^-1 P_mu would be strictly "
                     "proper in the wrong direction; check the order of the arguments");
  const double h_lu = MarkovParameters(p_lu, r_lu)[static_cast<std::size_t>(r_lu)](0, 0);
  const double h_mu = MarkovParameters(p_mu, r_mu)[static_cast<std::size_t>(r_mu)](0, 0);
  return PlantInverse(Zeros(p_lu), Zeros(p_mu), h_lu / h_mu, p_mu.sample_time, options);
}

PlantInverse JointLearningFilter(const NominalJointModel& model, double sample_time,
                                 const PlantInverseOptions& options) {
  ILC_CHECK_ARGUMENT(std::isfinite(sample_time) && sample_time > 0.0,
                     "JointLearningFilter: sample_time = ", sample_time, " s, expected > 0");
  const StateSpace plant = Discretize(JointPlant(model), sample_time);
  return LearningFilterFromRatio(SelectOutput(plant, 1), SelectOutput(plant, 0), options);
}

JointLearningModel BuildJointLearningModel(const NominalJointModel& model,
                                           const FeedbackGains& gains, double sample_time,
                                           const PlantInverseOptions& options) {
  ILC_CHECK_ARGUMENT(std::isfinite(sample_time) && sample_time > 0.0,
                     "BuildJointLearningModel: sample_time = ", sample_time, " s, expected > 0");
  const StateSpace plant = Discretize(JointPlant(model), sample_time);
  const StateSpace controller = PidController(gains, sample_time);
  Eigen::MatrixXd select_motor = Eigen::MatrixXd::Zero(1, 2);
  select_motor(0, 0) = 1.0;
  const StateSpace loop =
      Feedback(Series(controller, plant), StaticGain(select_motor, sample_time));
  const Eigen::VectorXcd poles = Poles(loop);
  const double radius = poles.size() > 0 ? poles.cwiseAbs().maxCoeff() : 0.0;
  ILC_CHECK_ARGUMENT(radius < 1.0, "BuildJointLearningModel: the closed loop with kp = ", gains.kp,
                     ", ki = ", gains.ki, ", kd = ", gains.kd, " is unstable (largest pole radius ",
                     radius, "); lower the gains or the bandwidth");
  return JointLearningModel{
      plant, loop,
      LearningFilterFromRatio(SelectOutput(plant, 1), SelectOutput(plant, 0), options)};
}

}  // namespace ilc::design
