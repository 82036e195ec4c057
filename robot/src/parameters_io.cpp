#include "ilc/robot/parameters_io.h"

#include <cmath>
#include <string>

namespace ilc::robot {
namespace {

Eigen::Vector2d ReadVector2(const ConfigNode& node) {
  const std::vector<double> v = node.As<std::vector<double>>();
  if (v.size() != 2) {
    throw node.Error("expected a list of 2 numbers [x, y] in m, got " + std::to_string(v.size()));
  }
  return {v[0], v[1]};
}

BodyInertia ReadBody(const ConfigNode& node) {
  node.RequireOnlyKeys({"mass_kg", "izz_kgm2"});
  return {node.GetPositive<double>("mass_kg"), node.GetPositive<double>("izz_kgm2")};
}

double NonNegative(const ConfigNode& map, const std::string& key) {
  const ConfigNode node = map[key];
  const double v = node.As<double>();
  if (!(v >= 0.0) || !std::isfinite(v)) throw node.Error("must be finite and >= 0");
  return v;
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
    geo.arm_link_length = g.GetPositive<double>("arm_link_length_m");
    geo.hand_com_offset = g.Get<double>("hand_com_offset_m");
    geo.tracker_base_offset = g.Get<double>("tracker_base_offset_m");
    geo.tracker_tip_offset = g.Get<double>("tracker_tip_offset_m");
    if (geo.tracker_tip_offset == geo.tracker_base_offset) {
      throw g["tracker_tip_offset_m"].Error("must differ from tracker_base_offset_m");
    }
    geo.base_height = g.Get<double>("base_height_m");
    geo.upper_hand_height = g.Get<double>("upper_hand_height_m");
    geo.lift_max = g.GetPositive<double>("lift_max_m");
  }
  {
    const ConfigNode n = root["inertia"];
    n.RequireOnlyKeys({"gravity_mps2", "carriage_mass_kg", "link2", "link3", "link4", "upper_arm",
                       "forearm", "hand", "payload"});
    Inertia& in = p.inertia;
    in.gravity = NonNegative(n, "gravity_mps2");
    in.carriage_mass = n.GetPositive<double>("carriage_mass_kg");
    in.link2 = ReadBody(n["link2"]);
    in.link3 = ReadBody(n["link3"]);
    in.link4 = ReadBody(n["link4"]);
    in.upper_arm = ReadBody(n["upper_arm"]);
    in.forearm = ReadBody(n["forearm"]);
    in.hand = ReadBody(n["hand"]);
    const ConfigNode pl = n["payload"];
    pl.RequireOnlyKeys({"mass_kg", "izz_kgm2", "com_offset_m", "hand"});
    in.payload.mass = NonNegative(pl, "mass_kg");
    in.payload.izz = NonNegative(pl, "izz_kgm2");
    in.payload_com_offset = pl.Get<double>("com_offset_m");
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
    p.torsion.k3 = t.GetPositive<double>("k3_nm_per_rad");
    p.torsion.k4 = t.GetPositive<double>("k4_nm_per_rad");
    p.torsion.l0 = t.GetPositive<double>("l0_m");
    p.torsion.d3 = NonNegative(t, "d3_nms_per_rad");
    p.torsion.d4 = NonNegative(t, "d4_nms_per_rad");
  }
  {
    const ConfigNode f = root["friction"];
    f.RequireOnlyKeys({"coulomb_velocity_scale_rad_per_s"});
    p.coulomb_velocity_scale = f.GetPositive<double>("coulomb_velocity_scale_rad_per_s");
  }
  {
    const ConfigNode d = root["drives"];
    d.RequireOnlyKeys({"joint1", "joint2", "joint3", "joint4", "joint5", "joint6"});
    for (int j = 0; j < kNumJoints; ++j) {
      const ConfigNode n = d["joint" + std::to_string(j + 1)];
      n.RequireOnlyKeys({"n1", "n2", "jm_kgm2", "ji_kgm2", "kr1_nm_per_rad", "dr1_nms_per_rad",
                         "kr2", "dr2", "dm_nms_per_rad", "di_nms_per_rad", "dl", "fmc_nm", "flc"});
      DriveParameters& dp = p.drives[j];
      dp.n1 = n.GetPositive<double>("n1");
      dp.n2 = n.GetPositive<double>("n2");
      dp.jm = n.GetPositive<double>("jm_kgm2");
      dp.ji = n.GetPositive<double>("ji_kgm2");
      dp.kr1 = n.GetPositive<double>("kr1_nm_per_rad");
      dp.dr1 = n.GetPositive<double>("dr1_nms_per_rad");
      dp.kr2 = n.GetPositive<double>("kr2");
      dp.dr2 = n.GetPositive<double>("dr2");
      dp.dm = NonNegative(n, "dm_nms_per_rad");
      dp.di = NonNegative(n, "di_nms_per_rad");
      dp.dl = NonNegative(n, "dl");
      dp.fmc = NonNegative(n, "fmc_nm");
      dp.flc = NonNegative(n, "flc");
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
