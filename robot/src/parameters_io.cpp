#include "ilc/robot/parameters_io.h"

#include <cmath>
#include <sstream>
#include <string>

namespace ilc::robot {
namespace {

// Sane magnitudes, SI. A value outside is a unit slip or a typo; it would
// otherwise surface far from the file, as a mass matrix or a drive model
// that cannot be factorised.
constexpr double kMinPhysical = 1e-12;  // masses, inertias, stiffnesses, damping, friction
constexpr double kMaxPhysical = 1e12;
constexpr double kMinRatio = 1e-6;  // gear ratios, motor rad per intermediate rad (per load unit)
constexpr double kMaxRatio = 1e6;
constexpr double kMinLength = 1e-6;  // m, lengths that must be > 0
constexpr double kMaxLength = 1e3;   // m, |any length or offset|
constexpr double kMaxGravity = 1e3;  // m/s^2

std::string Number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// "[lo, hi] unit" (no unit for ratios).
std::string Interval(double lo, double hi, const std::string& unit) {
  return "[" + Number(lo) + ", " + Number(hi) + "]" + (unit.empty() ? "" : " " + unit);
}

// The value as written in the file, for messages.
std::string AsWritten(const ConfigNode& node) { return node.As<std::string>(); }

// A finite value in [lo, hi] (in `unit`).
double InRange(const ConfigNode& node, double lo, double hi, const std::string& unit) {
  const double v = node.As<double>();
  if (!(std::isfinite(v) && v >= lo && v <= hi)) {
    throw node.Error("must be in " + Interval(lo, hi, unit) + ", got " + AsWritten(node));
  }
  return v;
}

// A value that must be > 0 (masses, inertias, stiffnesses, gear ratios,
// lengths): in [lo, hi].
double Positive(const ConfigNode& map, const std::string& key, double lo, double hi,
                const std::string& unit) {
  return InRange(map[key], lo, hi, unit);
}

// A value for which 0 is meaningful (damping, friction, an absent payload):
// 0 or in [kMinPhysical, hi].
double ZeroOrPositive(const ConfigNode& map, const std::string& key, const std::string& unit,
                      double hi = kMaxPhysical) {
  const ConfigNode node = map[key];
  const double v = node.As<double>();
  if (v == 0.0) return v;
  if (!(std::isfinite(v) && v >= kMinPhysical && v <= hi)) {
    throw node.Error("must be 0 or in " + Interval(kMinPhysical, hi, unit) + ", got " +
                     AsWritten(node));
  }
  return v;
}

// A signed length or offset, m.
double Length(const ConfigNode& map, const std::string& key) {
  return InRange(map[key], -kMaxLength, kMaxLength, "m");
}

Eigen::Vector2d ReadVector2(const ConfigNode& node) {
  const std::vector<double> v = node.As<std::vector<double>>();
  if (v.size() != 2) {
    throw node.Error("expected a list of 2 numbers [x, y] in m, got " + std::to_string(v.size()));
  }
  for (std::size_t i = 0; i < 2; ++i) {
    InRange(node.Element(i), -kMaxLength, kMaxLength, "m");
  }
  return {v[0], v[1]};
}

BodyInertia ReadBody(const ConfigNode& node) {
  node.RequireOnlyKeys({"mass_kg", "izz_kgm2"});
  return {Positive(node, "mass_kg", kMinPhysical, kMaxPhysical, "kg"),
          Positive(node, "izz_kgm2", kMinPhysical, kMaxPhysical, "kg m^2")};
}

}  // namespace

RobotParameters ReadRobotParameters(const ConfigNode& root) {
  RobotParameters p;
  {
    const ConfigNode g = root["geometry"];
    g.RequireOnlyKeys({"c3_m", "c4_m", "shoulder5_m", "shoulder6_m", "arm_link_length_m",
                       "hand_com_offset_m", "tracker_base_offset_m", "tracker_tip_offset_m",
                       "base_height_m", "upper_hand_height_m", "lift_max_m"});
    Geometry& geo = p.geometry;
    geo.c3 = ReadVector2(g["c3_m"]);
    geo.c4 = ReadVector2(g["c4_m"]);
    geo.s5 = ReadVector2(g["shoulder5_m"]);
    geo.s6 = ReadVector2(g["shoulder6_m"]);
    geo.arm_link_length = Positive(g, "arm_link_length_m", kMinLength, kMaxLength, "m");
    geo.hand_com_offset = Length(g, "hand_com_offset_m");
    geo.tracker_base_offset = Length(g, "tracker_base_offset_m");
    geo.tracker_tip_offset = Length(g, "tracker_tip_offset_m");
    if (geo.tracker_tip_offset == geo.tracker_base_offset) {
      throw g["tracker_tip_offset_m"].Error("must differ from tracker_base_offset_m");
    }
    geo.base_height = Length(g, "base_height_m");
    geo.upper_hand_height = Length(g, "upper_hand_height_m");
    geo.lift_max = Positive(g, "lift_max_m", kMinLength, kMaxLength, "m");
  }
  {
    const ConfigNode n = root["inertia"];
    n.RequireOnlyKeys({"gravity_mps2", "carriage_mass_kg", "link2", "link3", "link4", "upper_arm",
                       "forearm", "hand", "payload"});
    Inertia& in = p.inertia;
    in.gravity = InRange(n["gravity_mps2"], 0.0, kMaxGravity, "m/s^2");
    in.carriage_mass = Positive(n, "carriage_mass_kg", kMinPhysical, kMaxPhysical, "kg");
    in.link2 = ReadBody(n["link2"]);
    in.link3 = ReadBody(n["link3"]);
    in.link4 = ReadBody(n["link4"]);
    in.upper_arm = ReadBody(n["upper_arm"]);
    in.forearm = ReadBody(n["forearm"]);
    in.hand = ReadBody(n["hand"]);
    const ConfigNode pl = n["payload"];
    pl.RequireOnlyKeys({"mass_kg", "izz_kgm2", "com_offset_m", "hand"});
    in.payload.mass = ZeroOrPositive(pl, "mass_kg", "kg");
    in.payload.izz = ZeroOrPositive(pl, "izz_kgm2", "kg m^2");
    in.payload_com_offset = Length(pl, "com_offset_m");
    const ConfigNode hand = pl["hand"];
    p.payload_hand = hand.As<int>();
    if (p.payload_hand != 0 && p.payload_hand != 5 && p.payload_hand != 6) {
      throw hand.Error("expected 5, 6 or 0 (no payload), got " + std::to_string(p.payload_hand));
    }
  }
  {
    const ConfigNode t = root["torsion"];
    t.RequireOnlyKeys(
        {"k3_nm_per_rad", "k4_nm_per_rad", "l0_m", "d3_nms_per_rad", "d4_nms_per_rad"});
    p.torsion.k3 = Positive(t, "k3_nm_per_rad", kMinPhysical, kMaxPhysical, "N m/rad");
    p.torsion.k4 = Positive(t, "k4_nm_per_rad", kMinPhysical, kMaxPhysical, "N m/rad");
    p.torsion.l0 = Positive(t, "l0_m", kMinLength, kMaxLength, "m");
    p.torsion.d3 = ZeroOrPositive(t, "d3_nms_per_rad", "N m s/rad");
    p.torsion.d4 = ZeroOrPositive(t, "d4_nms_per_rad", "N m s/rad");
  }
  {
    const ConfigNode f = root["friction"];
    f.RequireOnlyKeys({"coulomb_velocity_scale_rad_per_s"});
    p.coulomb_velocity_scale =
        Positive(f, "coulomb_velocity_scale_rad_per_s", kMinRatio, kMaxRatio, "rad/s");
  }
  {
    const ConfigNode d = root["drives"];
    d.RequireOnlyKeys({"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"});
    for (int j = 0; j < kNumJoints; ++j) {
      const ConfigNode n = d["joint" + std::to_string(j + 1)];
      n.RequireOnlyKeys({"n1", "n2", "jm_kgm2", "ji_kgm2", "kr1_nm_per_rad", "dr1_nms_per_rad",
                         "kr2", "dr2", "dm_nms_per_rad", "di_nms_per_rad", "dl", "fmc_nm", "flc"});
      // Prismatic Joints 1, 3, 4 have load units m (n2 in rad/m, k_r2 in
      // N/m, ...), the rotary joints rad (robot/parameters.h).
      const bool prismatic = j == 0 || j == 2 || j == 3;
      const std::string n2_unit = prismatic ? "rad/m" : "";
      const std::string k_unit = prismatic ? "N/m" : "N m/rad";
      const std::string d_unit = prismatic ? "N s/m" : "N m s/rad";
      const std::string f_unit = prismatic ? "N" : "N m";
      DriveParameters& dp = p.drives[j];
      dp.n1 = Positive(n, "n1", kMinRatio, kMaxRatio, "");
      dp.n2 = Positive(n, "n2", kMinRatio, kMaxRatio, n2_unit);
      dp.jm = Positive(n, "jm_kgm2", kMinPhysical, kMaxPhysical, "kg m^2");
      dp.ji = Positive(n, "ji_kgm2", kMinPhysical, kMaxPhysical, "kg m^2");
      dp.kr1 = Positive(n, "kr1_nm_per_rad", kMinPhysical, kMaxPhysical, "N m/rad");
      dp.dr1 = Positive(n, "dr1_nms_per_rad", kMinPhysical, kMaxPhysical, "N m s/rad");
      dp.kr2 = Positive(n, "kr2", kMinPhysical, kMaxPhysical, k_unit);
      dp.dr2 = Positive(n, "dr2", kMinPhysical, kMaxPhysical, d_unit);
      dp.dm = ZeroOrPositive(n, "dm_nms_per_rad", "N m s/rad");
      dp.di = ZeroOrPositive(n, "di_nms_per_rad", "N m s/rad");
      dp.dl = ZeroOrPositive(n, "dl", d_unit);
      dp.fmc = ZeroOrPositive(n, "fmc_nm", "N m");
      dp.flc = ZeroOrPositive(n, "flc", f_unit);
    }
  }
  std::string why;
  if (!p.IsValid(&why)) throw root.Error("invalid robot parameters: " + why);
  return p;
}

RobotParameters LoadRobotParameters(const std::filesystem::path& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  root.RequireOnlyKeys({"geometry", "inertia", "torsion", "friction", "drives"});
  return ReadRobotParameters(root);
}

std::filesystem::path ShippedRobotParametersFile(const std::filesystem::path& ilc_binary) {
  std::error_code ec;
  if (!ilc_binary.empty()) {
    const std::filesystem::path installed =
        ilc_binary.parent_path().parent_path() / "share" / "ilc" / "robots" / "lcd_robot.yaml";
    if (std::filesystem::exists(installed, ec)) return installed;
  }
  return ILC_SOURCE_ROBOT_PARAMETERS;
}

}  // namespace ilc::robot
