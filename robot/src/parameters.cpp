#include "ilc/robot/parameters.h"

#include <cmath>

#include "ilc/core/errors.h"

namespace ilc::robot {
namespace {

struct Checker {
  std::string* why;
  bool ok = true;
  void Positive(const std::string& field, double v) {
    if (ok && !(std::isfinite(v) && v > 0.0)) Fail(field, "must be finite and > 0", v);
  }
  void NonNegative(const std::string& field, double v) {
    if (ok && !(std::isfinite(v) && v >= 0.0)) Fail(field, "must be finite and >= 0", v);
  }
  void Finite(const std::string& field, double v) {
    if (ok && !std::isfinite(v)) Fail(field, "must be finite", v);
  }
  void Fail(const std::string& field, const char* condition, double v) {
    ok = false;
    if (why) *why = internal::Concat(field, " ", condition, ", got ", v);
  }
};

}  // namespace

bool RobotParameters::IsValid(std::string* why) const {
  Checker c{why};
  const Geometry& g = geometry;
  for (int i = 0; i < 2; ++i) {
    c.Finite("geometry.c3", g.c3(i));
    c.Finite("geometry.c4", g.c4(i));
    c.Finite("geometry.s5", g.s5(i));
    c.Finite("geometry.s6", g.s6(i));
  }
  c.Positive("geometry.arm_link_length", g.arm_link_length);
  c.Finite("geometry.hand_com_offset", g.hand_com_offset);
  c.Finite("geometry.tracker_base_offset", g.tracker_base_offset);
  c.Finite("geometry.tracker_tip_offset", g.tracker_tip_offset);
  c.Finite("geometry.base_height", g.base_height);
  c.Finite("geometry.upper_hand_height", g.upper_hand_height);
  c.Positive("geometry.lift_max", g.lift_max);
  if (c.ok && g.tracker_tip_offset == g.tracker_base_offset) {
    c.Fail("geometry.tracker_tip_offset", "must differ from tracker_base_offset",
           g.tracker_tip_offset);
  }
  const Inertia& in = inertia;
  c.Positive("inertia.carriage_mass", in.carriage_mass);
  const std::pair<const char*, const BodyInertia*> bodies[] = {
      {"link2", &in.link2},   {"link3", &in.link3},     {"link4", &in.link4},
      {"upper_arm", &in.upper_arm}, {"forearm", &in.forearm}, {"hand", &in.hand}};
  for (const auto& [name, b] : bodies) {
    c.Positive(internal::Concat("inertia.", name, ".mass_kg"), b->mass);
    c.Positive(internal::Concat("inertia.", name, ".izz_kgm2"), b->izz);
  }
  c.NonNegative("inertia.payload.mass_kg", in.payload.mass);
  c.NonNegative("inertia.payload.izz_kgm2", in.payload.izz);
  c.Finite("inertia.payload_com_offset", in.payload_com_offset);
  c.NonNegative("inertia.gravity", in.gravity);
  c.Positive("torsion.k3", torsion.k3);
  c.Positive("torsion.k4", torsion.k4);
  c.Positive("torsion.l0", torsion.l0);
  c.NonNegative("torsion.d3", torsion.d3);
  c.NonNegative("torsion.d4", torsion.d4);
  for (int j = 0; j < kNumJoints && c.ok; ++j) {
    const DriveParameters& d = drives[j];
    const std::string p = internal::Concat("drives[", j, "].");
    c.Positive(p + "n1", d.n1);
    c.Positive(p + "n2", d.n2);
    c.Positive(p + "jm", d.jm);
    c.Positive(p + "ji", d.ji);
    c.Positive(p + "kr1", d.kr1);
    c.Positive(p + "kr2", d.kr2);
    c.NonNegative(p + "dm", d.dm);
    c.NonNegative(p + "di", d.di);
    c.NonNegative(p + "dl", d.dl);
    c.NonNegative(p + "dr1", d.dr1);
    c.NonNegative(p + "dr2", d.dr2);
    c.NonNegative(p + "fmc", d.fmc);
    c.NonNegative(p + "flc", d.flc);
  }
  c.Positive("coulomb_velocity_scale", coulomb_velocity_scale);
  if (c.ok && payload_hand != 0 && payload_hand != 5 && payload_hand != 6) {
    c.Fail("payload_hand", "must be 0, 5 or 6", payload_hand);
  }
  return c.ok;
}

}  // namespace ilc::robot
