#include "ilc/robot/model.h"

#include <cmath>

#include "ilc/core/errors.h"
#include "ilc/robot/drives.h"

namespace ilc::robot {
namespace {

// Angle table (see model.h): th2, th2+ph3, psi4, psi4+b5, psi4-b5, psi4+b6, psi4-b6.
enum Angle { kA2 = 0, kA3, kA4, kA5Plus, kA5Minus, kA6Plus, kA6Minus };

Vector8 Unit(int i) {
  Vector8 e = Vector8::Zero();
  e(i) = 1.0;
  return e;
}

// Adds a term, merging it with an existing one on the same angle.
void AddTerm(std::vector<RobotModel::Term>& terms, int angle, const Eigen::Vector2d& v) {
  for (RobotModel::Term& t : terms) {
    if (t.angle == angle) {
      t.v += v;
      return;
    }
  }
  terms.push_back({angle, v});
}

}  // namespace

RobotModel::RobotModel(const RobotParameters& parameters, bool payload)
    : parameters_(parameters), payload_(payload) {
  std::string why;
  ILC_CHECK_ARGUMENT(parameters.IsValid(&why), "RobotModel: invalid parameters: ", why);
  const Geometry& geo = parameters.geometry;
  const Inertia& in = parameters.inertia;
  const double a = geo.arm_link_length;

  layout_.angle_coefficients[kA2] = Unit(kTh2);
  layout_.angle_coefficients[kA3] = Unit(kTh2) + Unit(kPh3);
  layout_.angle_coefficients[kA4] = layout_.angle_coefficients[kA3] + Unit(kPh4);
  layout_.angle_coefficients[kA5Plus] = layout_.angle_coefficients[kA4] + Unit(kB5);
  layout_.angle_coefficients[kA5Minus] = layout_.angle_coefficients[kA4] - Unit(kB5);
  layout_.angle_coefficients[kA6Plus] = layout_.angle_coefficients[kA4] + Unit(kB6);
  layout_.angle_coefficients[kA6Minus] = layout_.angle_coefficients[kA4] - Unit(kB6);

  const Vector8 lift3 = Unit(kZ3), lift4 = Unit(kZ3) + Unit(kZ4);
  auto body = [&](double mass, double izz, const Vector8& yaw, const Vector8& vertical,
                  const std::vector<Term>& terms) {
    Body b;
    b.mass = mass;
    b.izz = izz;
    b.yaw = yaw;
    b.vertical = vertical;
    b.terms = terms;
    layout_.bodies.push_back(std::move(b));
  };
  body(in.carriage_mass, 0.0, Vector8::Zero(), Vector8::Zero(), {});
  body(in.link2.mass, in.link2.izz, layout_.angle_coefficients[kA2], Vector8::Zero(), {});
  std::vector<Term> o3{{kA2, geo.c3}};
  body(in.link3.mass, in.link3.izz, layout_.angle_coefficients[kA3], lift3, o3);
  std::vector<Term> o4 = o3;
  AddTerm(o4, kA3, geo.c4);
  body(in.link4.mass, in.link4.izz, layout_.angle_coefficients[kA4], lift4, o4);
  layout_.points[static_cast<int>(Point::kJoint3Axis)] = o3;
  layout_.points[static_cast<int>(Point::kJoint4Axis)] = o4;

  for (int hand : {5, 6}) {
    const int plus = hand == 5 ? kA5Plus : kA6Plus;
    const int minus = hand == 5 ? kA5Minus : kA6Minus;
    std::vector<Term> shoulder = o4;
    AddTerm(shoulder, kA4, hand == 5 ? geo.s5 : geo.s6);
    std::vector<Term> upper = shoulder;
    AddTerm(upper, plus, {0.0, 0.5 * a});
    body(in.upper_arm.mass, in.upper_arm.izz, layout_.angle_coefficients[plus], lift4, upper);
    std::vector<Term> fore = shoulder;
    AddTerm(fore, plus, {0.0, a});
    AddTerm(fore, minus, {0.0, 0.5 * a});
    body(in.forearm.mass, in.forearm.izz, layout_.angle_coefficients[minus], lift4, fore);
    std::vector<Term> wrist = shoulder;
    AddTerm(wrist, plus, {0.0, a});
    AddTerm(wrist, minus, {0.0, a});
    std::vector<Term> hand_com = wrist;
    AddTerm(hand_com, kA4, {0.0, geo.hand_com_offset});
    body(in.hand.mass, in.hand.izz, layout_.angle_coefficients[kA4], lift4, hand_com);
    if (payload && parameters.payload_hand == hand) {
      std::vector<Term> load = wrist;
      AddTerm(load, kA4, {0.0, in.payload_com_offset});
      body(in.payload.mass, in.payload.izz, layout_.angle_coefficients[kA4], lift4, load);
    }
    std::vector<Term> base = wrist, tip = wrist;
    AddTerm(base, kA4, {0.0, geo.tracker_base_offset});
    AddTerm(tip, kA4, {0.0, geo.tracker_tip_offset});
    layout_.points[static_cast<int>(hand == 5 ? Point::kWrist5 : Point::kWrist6)] = wrist;
    layout_.points[static_cast<int>(hand == 5 ? Point::kTrackerBase5 : Point::kTrackerBase6)] = base;
    layout_.points[static_cast<int>(hand == 5 ? Point::kTrackerTip5 : Point::kTrackerTip6)] = tip;
  }

  layout_.P.setZero();
  layout_.Q.setZero();
  for (Eigen::Vector2d& v : layout_.V) v.setZero();
  layout_.constant_mass.setZero();
  layout_.gravity_force.setZero();
  for (const Body& b : layout_.bodies) {
    layout_.total_mass += b.mass;
    for (const Term& tk : b.terms) {
      layout_.V[tk.angle] += b.mass * tk.v;
      for (const Term& tl : b.terms) {
        layout_.P(tk.angle, tl.angle) += b.mass * tk.v.dot(tl.v);
        layout_.Q(tk.angle, tl.angle) += b.mass * (tk.v.x() * tl.v.y() * -1.0 + tk.v.y() * tl.v.x());
      }
    }
    layout_.constant_mass += b.izz * b.yaw * b.yaw.transpose() + b.mass * b.vertical * b.vertical.transpose();
    layout_.gravity_force += b.mass * in.gravity * b.vertical;
  }
  layout_.A.setZero();
  layout_.A(0, kX1) = 1.0;
  for (int k = 0; k < kNumAngles; ++k) layout_.A.row(k + 1) = layout_.angle_coefficients[k].transpose();
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      if (layout_.A(i, j) != 0.0) layout_.A_entries.push_back({i, j, layout_.A(i, j)});
    }
  }
}

Eigen::Vector2d TorsionStiffness(const RobotModel& model, const Vector8& q) {
  const Torsion& t = model.parameters().torsion;
  return {t.k3 * t.l0 / (t.l0 + q(kZ3)), t.k4 * t.l0 / (t.l0 + q(kZ4))};
}

namespace {

void ComputeAngles(const Vector8& q, const Vector8* qd, RobotData& data) {
  // The angle table th2, th2+ph3, psi4, psi4 +- b5, psi4 +- b6 by angle
  // addition from five sin/cos pairs.
  const double c2 = std::cos(q(kTh2)), s2 = std::sin(q(kTh2));
  const double c3 = std::cos(q(kPh3)), s3 = std::sin(q(kPh3));
  const double c4 = std::cos(q(kPh4)), s4 = std::sin(q(kPh4));
  const double c5 = std::cos(q(kB5)), s5 = std::sin(q(kB5));
  const double c6 = std::cos(q(kB6)), s6 = std::sin(q(kB6));
  auto& C = data.cos_angle;
  auto& S = data.sin_angle;
  C[kA2] = c2;
  S[kA2] = s2;
  C[kA3] = c2 * c3 - s2 * s3;
  S[kA3] = s2 * c3 + c2 * s3;
  C[kA4] = C[kA3] * c4 - S[kA3] * s4;
  S[kA4] = S[kA3] * c4 + C[kA3] * s4;
  C[kA5Plus] = C[kA4] * c5 - S[kA4] * s5;
  S[kA5Plus] = S[kA4] * c5 + C[kA4] * s5;
  C[kA5Minus] = C[kA4] * c5 + S[kA4] * s5;
  S[kA5Minus] = S[kA4] * c5 - C[kA4] * s5;
  C[kA6Plus] = C[kA4] * c6 - S[kA4] * s6;
  S[kA6Plus] = S[kA4] * c6 + C[kA4] * s6;
  C[kA6Minus] = C[kA4] * c6 + S[kA4] * s6;
  S[kA6Minus] = S[kA4] * c6 - C[kA4] * s6;
  auto& r = data.rate;
  if (qd) {
    const Vector8& v = *qd;
    r[kA2] = v(kTh2);
    r[kA3] = r[kA2] + v(kPh3);
    r[kA4] = r[kA3] + v(kPh4);
    r[kA5Plus] = r[kA4] + v(kB5);
    r[kA5Minus] = r[kA4] - v(kB5);
    r[kA6Plus] = r[kA4] + v(kB6);
    r[kA6Minus] = r[kA4] - v(kB6);
  } else {
    r.fill(0.0);
  }
}

// W (8 x 8 over [translation, angles]) and h = -sum_l w_l^2 C_kl (velocity
// products), from the constant sums of the model:
//   (R_k u) . (R_l v) = u^T R(th_l - th_k) v,  R(f) = cos f I + sin f S
//   (S R_k u) . (R_l v) = sin(th_l - th_k) u.v - cos(th_l - th_k) u^T S v.
void AccumulateMass(const RobotModel& model, RobotData& data, bool velocity_terms) {
  constexpr int n = RobotModel::kNumAngles;
  Matrix8& W = data.W;
  Vector8& h = data.h;
  W(0, 0) = model.layout().total_mass;
  h(0) = 0.0;
  for (int k = 0; k < n; ++k) {
    const double ck = data.cos_angle[k], sk = data.sin_angle[k];
    const Eigen::Vector2d& Vk = model.layout().V[k];
    // Translation x angle k: e_x . (S R_k V_k) = -(R_k V_k).y.
    W(0, k + 1) = W(k + 1, 0) = -(sk * Vk.x() + ck * Vk.y());
    if (velocity_terms) {
      const double w2 = data.rate[k] * data.rate[k];
      h(0) -= w2 * (ck * Vk.x() - sk * Vk.y());
    }
  }
  for (int k = 0; k < n; ++k) {
    const double ck = data.cos_angle[k], sk = data.sin_angle[k];
    W(k + 1, k + 1) = model.layout().P(k, k);
    double hk = 0.0;
    for (int l = 0; l < n; ++l) {
      if (l == k) continue;
      const double cl = data.cos_angle[l], sl = data.sin_angle[l];
      const double cd = cl * ck + sl * sk, sd = sl * ck - cl * sk;  // of th_l - th_k
      if (l > k) W(k + 1, l + 1) = W(l + 1, k + 1) = cd * model.layout().P(k, l) + sd * model.layout().Q(k, l);
      if (velocity_terms) {
        hk -= data.rate[l] * data.rate[l] * (sd * model.layout().P(k, l) - cd * model.layout().Q(k, l));
      }
    }
    // The translation's velocity product: (S R_k V_k) . (-w_0^2 ...) is 0 as
    // the translation has no centripetal term; h_k for k >= 1 only.
    h(k + 1) = hk;
  }
  // M = A^T W A + constant part, with A's few non-zeros (it is 0/+-1).
  data.WA.setZero();
  for (const RobotModel::Entry& e : model.layout().A_entries) data.WA.col(e.col) += e.value * W.col(e.row);
  data.M = model.layout().constant_mass;
  for (const RobotModel::Entry& e : model.layout().A_entries) data.M.row(e.col) += e.value * data.WA.row(e.row);
  data.c.setZero();
  if (velocity_terms) {
    for (const RobotModel::Entry& e : model.layout().A_entries) data.c(e.col) += e.value * h(e.row);
  }
}

void Potential(const RobotModel& model, const Vector8& q, RobotData& data) {
  data.g = model.layout().gravity_force;
  const Torsion& t = model.parameters().torsion;
  const Eigen::Vector2d k = TorsionStiffness(model, q);
  data.g(kPh3) += k(0) * q(kPh3);
  data.g(kPh4) += k(1) * q(kPh4);
  // dV/dz of 1/2 k l0 / (l0 + z) ph^2.
  data.g(kZ3) -= 0.5 * t.k3 * t.l0 / ((t.l0 + q(kZ3)) * (t.l0 + q(kZ3))) * q(kPh3) * q(kPh3);
  data.g(kZ4) -= 0.5 * t.k4 * t.l0 / ((t.l0 + q(kZ4)) * (t.l0 + q(kZ4))) * q(kPh4) * q(kPh4);
}

}  // namespace

void ComputeMassMatrix(const RobotModel& model, const Vector8& q, RobotData& data) {
  ComputeAngles(q, nullptr, data);
  AccumulateMass(model, data, false);
}

void ComputeDynamics(const RobotModel& model, const Vector8& q, const Vector8& qd,
                     RobotData& data) {
  ComputeAngles(q, &qd, data);
  AccumulateMass(model, data, true);
  Potential(model, q, data);
}

Vector8 TorsionDamping(const RobotModel& model, const Vector8& qd) {
  Vector8 f = Vector8::Zero();
  f(kPh3) = model.parameters().torsion.d3 * qd(kPh3);
  f(kPh4) = model.parameters().torsion.d4 * qd(kPh4);
  return f;
}

void CholeskySolveInPlace(const Matrix8& M, Matrix8& L, Vector8& b) {
  // Unblocked Cholesky: at 8 x 8 it is several times faster than the
  // general-purpose factorisations.
  for (int j = 0; j < 8; ++j) {
    double d = M(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    ILC_CHECK_ARGUMENT(d > 0.0, "CholeskySolveInPlace: matrix not positive definite at pivot ", j,
                       " (", d, ")");
    const double ljj = std::sqrt(d);
    L(j, j) = ljj;
    for (int i = j + 1; i < 8; ++i) {
      double s = M(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s / ljj;
    }
  }
  for (int i = 0; i < 8; ++i) {
    double s = b(i);
    for (int k = 0; k < i; ++k) s -= L(i, k) * b(k);
    b(i) = s / L(i, i);
  }
  for (int i = 7; i >= 0; --i) {
    double s = b(i);
    for (int k = i + 1; k < 8; ++k) s -= L(k, i) * b(k);
    b(i) = s / L(i, i);
  }
}

Vector8 ForwardDynamics(const RobotModel& model, const Vector8& q, const Vector8& qd,
                        const Vector8& Q, RobotData& data) {
  ComputeDynamics(model, q, qd, data);
  Vector8 rhs = Q - data.c - data.g - TorsionDamping(model, qd);
  CholeskySolveInPlace(data.M, data.L, rhs);
  return rhs;
}

Vector8 RigidInverseDynamics(const RobotModel& model, const Vector8& q, const Vector8& qd,
                             const Vector8& qdd, RobotData& data) {
  Vector8 qr = q, vr = qd, ar = qdd;
  for (int i : {kPh3, kPh4}) qr(i) = vr(i) = ar(i) = 0.0;
  ComputeDynamics(model, qr, vr, data);
  return data.M * ar + data.c + data.g;
}

double KineticEnergy(const RobotModel& model, const Vector8& q, const Vector8& qd,
                     RobotData& data) {
  ComputeMassMatrix(model, q, data);
  return 0.5 * qd.dot(data.M * qd);
}

double PotentialEnergy(const RobotModel& model, const Vector8& q) {
  double v = model.layout().gravity_force.dot(q);
  const Eigen::Vector2d k = TorsionStiffness(model, q);
  return v + 0.5 * k(0) * q(kPh3) * q(kPh3) + 0.5 * k(1) * q(kPh4) * q(kPh4);
}

namespace {
Eigen::Vector2d TermsPosition(const RobotModel& model, const std::vector<RobotModel::Term>& terms,
                              const Vector8& q) {
  Eigen::Vector2d p(q(kX1), 0.0);
  for (const RobotModel::Term& t : terms) {
    const double angle = model.layout().angle_coefficients[t.angle].dot(q);
    const double c = std::cos(angle), s = std::sin(angle);
    p += Eigen::Vector2d(c * t.v.x() - s * t.v.y(), s * t.v.x() + c * t.v.y());
  }
  return p;
}
}  // namespace

Eigen::Vector2d BodyPosition(const RobotModel& model, std::size_t body, const Vector8& q) {
  ILC_CHECK_ARGUMENT(body < model.layout().bodies.size(), "BodyPosition: body ", body,
                     " out of range, the model has ", model.layout().bodies.size());
  return TermsPosition(model, model.layout().bodies[body].terms, q);
}

Eigen::Vector2d PointPosition(const RobotModel& model, Point point, const Vector8& q) {
  return TermsPosition(model, model.layout().points[static_cast<int>(point)], q);
}

double ArmAngleForExtension(const RobotModel& model, double extension) {
  const double two_a = 2.0 * model.parameters().geometry.arm_link_length;
  ILC_CHECK_ARGUMENT(std::abs(extension) <= two_a, "ArmAngleForExtension: extension ", extension,
                     " m is out of reach, |e| <= ", two_a, " m");
  return std::acos(extension / two_a);
}

double ExtensionForArmAngle(const RobotModel& model, double b) {
  return 2.0 * model.parameters().geometry.arm_link_length * std::cos(b);
}

}  // namespace ilc::robot
