#include "ilc/robot/plant.h"

#include <cmath>

namespace ilc::robot {
namespace {

// Smooth sign v / sqrt(v^2 + vs^2): like tanh(v / vs) it is 0 at rest and
// tends to +-1, but costs a square root instead of an exponential.
inline double SmoothSign(double v, double vs) { return v / std::sqrt(v * v + vs * vs); }

}  // namespace

namespace {

// Intermediate angle and rate for drive j (see plant.h): the first-order
// force balance of the massless intermediate, or the series-spring
// position when the stage has no damping.
inline void Intermediate(const DriveParameters& d, double thm, double thmd, double q, double qd,
                         double thi_state, double* thi, double* thid) {
  const double damping = d.dr1 + d.dr2 / (d.n2 * d.n2) + d.di;
  if (damping > 0.0) {
    *thi = thi_state;
    *thid = (d.kr1 * (thm / d.n1 - thi_state) + d.dr1 * thmd / d.n1 -
             d.kr2 / d.n2 * (thi_state / d.n2 - q) + d.dr2 / d.n2 * qd) /
            damping;
  } else {
    *thi = (d.kr1 * thm / d.n1 + d.kr2 * q / d.n2) / (d.kr1 + d.kr2 / (d.n2 * d.n2));
    *thid = 0.0;
  }
}

}  // namespace

void PlantDerivative(const RobotModel& model, const PlantState& x, const Vector6& u,
                     RobotData& data, PlantState* xdot) {
  const RobotParameters& p = model.parameters();
  const Vector8 q = LoadPosition(x), qd = LoadVelocity(x);
  Vector8 Q = Vector8::Zero();
  const double vs = p.coulomb_velocity_scale;
  for (int j = 0; j < kNumJoints; ++j) {
    const DriveParameters& d = p.drives[j];
    const int c = kJointCoordinate[j];
    const double thm = x(16 + j), thmd = x(22 + j);
    double thi, thid;
    Intermediate(d, thm, thmd, q(c), qd(c), x(28 + j), &thi, &thid);
    const double tau1 = d.kr1 * (thm / d.n1 - thi) + d.dr1 * (thmd / d.n1 - thid);
    const double tau2 = d.kr2 * (thi / d.n2 - q(c)) + d.dr2 * (thid / d.n2 - qd(c));
    const double fm = d.fmc != 0.0 ? d.fmc * SmoothSign(thmd, vs) : 0.0;
    const double fl = d.flc != 0.0 ? d.flc * SmoothSign(qd(c), vs / (d.n1 * d.n2)) : 0.0;
    (*xdot)(16 + j) = thmd;
    (*xdot)(22 + j) = (u(j) - d.dm * thmd - fm - tau1 / d.n1) / (d.jm + d.ji / (d.n1 * d.n1));
    (*xdot)(28 + j) = thid;
    (*xdot)(34 + j) = 0.0;
    Q(c) += tau2 - d.dl * qd(c) - fl;
  }
  xdot->segment<8>(0) = qd;
  xdot->segment<8>(8) = ForwardDynamics(model, q, qd, Q, data);
}

void StepRk4(const RobotModel& model, const Vector6& u, double h, PlantState& x,
             PlantWorkspace& w) {
  PlantDerivative(model, x, u, w.data, &w.k1);
  w.tmp = x + (0.5 * h) * w.k1;
  PlantDerivative(model, w.tmp, u, w.data, &w.k2);
  w.tmp = x + (0.5 * h) * w.k2;
  PlantDerivative(model, w.tmp, u, w.data, &w.k3);
  w.tmp = x + h * w.k3;
  PlantDerivative(model, w.tmp, u, w.data, &w.k4);
  x += (h / 6.0) * (w.k1 + 2.0 * w.k2 + 2.0 * w.k3 + w.k4);
}

double TotalEnergy(const RobotModel& model, const PlantState& x, RobotData& data) {
  const RobotParameters& p = model.parameters();
  const Vector8 q = LoadPosition(x), qd = LoadVelocity(x);
  double e = KineticEnergy(model, q, qd, data) + PotentialEnergy(model, q);
  for (int j = 0; j < kNumJoints; ++j) {
    const DriveParameters& d = p.drives[j];
    const int c = kJointCoordinate[j];
    const double thm = x(16 + j), thmd = x(22 + j);
    double thi, thid;
    Intermediate(d, thm, thmd, q(c), x(8 + c), x(28 + j), &thi, &thid);
    const double s1 = thm / d.n1 - thi, s2 = thi / d.n2 - q(c);
    e += 0.5 * ((d.jm + d.ji / (d.n1 * d.n1)) * thmd * thmd + d.kr1 * s1 * s1 + d.kr2 * s2 * s2);
  }
  return e;
}

PlantState EquilibriumState(const RobotModel& model, const Vector8& q, Vector6* holding_torque) {
  RobotData data;
  ComputeDynamics(model, q, Vector8::Zero(), data);
  PlantState x = PlantState::Zero();
  LoadPosition(x) = q;
  for (int j = 0; j < kNumJoints; ++j) {
    const DriveParameters& d = model.parameters().drives[j];
    const double tau2 = data.g(kJointCoordinate[j]);
    const double thi = d.n2 * (q(kJointCoordinate[j]) + tau2 / d.kr2);
    const double tau1 = tau2 / d.n2;
    x(28 + j) = thi;
    x(16 + j) = d.n1 * (thi + tau1 / d.kr1);
    if (holding_torque) (*holding_torque)(j) = tau1 / d.n1;
  }
  return x;
}

}  // namespace ilc::robot
