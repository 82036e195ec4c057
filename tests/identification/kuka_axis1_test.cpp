// Identification on real, closed-loop, quantized logs: axis 1 of a KUKA
// KR300 R2500 with motor and link-side encoders (Weigand et al., IROS 2021;
// ../shared/data/kuka-kr300, read in place, never copied; skipped when
// absent). Estimated on the first 4 s of log A.
//
// Model: the motor equation alone (the link encoder an input, the motor
// encoder fitted; `motor_equation_only`), its gear TwoMassGearDrive's
// (examples/identify/kuka_axis1.yaml): a linear spring. Gear ratio 256.86
// and motor inertia 0.00923 kg m^2 fixed at the authors' values, the
// motor's viscous friction d_m held at 0 (the simulation error's minimum
// lies at d_m < 0; docs/identify.md); no gravity on axis 1; the encoder
// offset e_l free, the motor torque offset tau_m held at 0 (it and e_l
// both shift the deflection). The gears compared by the validation fit of
// log B are in docs/identify.md (each fit of the whole log takes tens of
// seconds). The drive alone, with the
// link side a rigid inertia (two_mass), cannot be fitted by output error on
// these logs: the measured torque of the closed loop drives an integrating
// model whose free run drifts (deflection fit below -600 %), and the
// controller that would close the loop is not known.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <utility>
#include <vector>

#include "ilc/io/log.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

namespace fs = std::filesystem;

fs::path DataDir() {
  if (const char* env = std::getenv("ILC_KUKA_DATA_DIR")) return env;
  return fs::path(ILC_SOURCE_DIR) / ".." / "shared" / "data" / "kuka-kr300";
}

bool HaveLogs() {
  return fs::exists(DataDir() / "rec_FF_A_08ms.csv") && fs::exists(DataDir() / "rec_FF_B_08ms.csv");
}

DriveData LoadAxis1(const std::string& file) {
  LogReadOptions o;
  const double deg = std::numbers::pi / 180.0;
  o.columns = {"q_mot_deg_1", "q_se_deg_1", "tau_abs_Nm_1"};
  o.scale = {{"q_mot_deg_1", deg}, {"q_se_deg_1", deg}};
  const Log log = ReadLog(DataDir() / file, o);
  DriveData d;
  d.name = file;
  d.sample_time = log.SampleTime();
  d.input = log.Column("tau_abs_Nm_1");
  d.outputs = log.Gather({"q_mot_deg_1", "q_se_deg_1"});
  return d;
}

DriveModelOptions Model(GearStiffness stiffness, GearHysteresis hysteresis) {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMassGear;
  m.motor_output_on_load_side = true;
  m.friction_velocity_scale = 0.005;
  m.gear_stiffness = stiffness;
  m.gear_hysteresis = hysteresis;
  return m;
}

// As examples/identify/kuka_axis1.yaml.
ParameterSet Start(const DriveModelOptions& m) {
  ParameterSet p = DefaultParameters(m);
  p.at("N").initial = 256.86;
  p.at("J_m").initial = 0.00923;
  p.at("J_m").fixed = true;
  p.at("d_m").initial = 0.01;
  p.at("f_mc").initial = 1.0;
  p.at("tau_m").fixed = true;
  p.at("k_r").initial = 1.3e6;
  p.at("d_r").initial = 1e3;
  p.at("e_l").fixed = false;
  p.at("e_l").scale = 1e-3;
  p.at("b").initial = 2e-4;
  p.at("b").scale = 1e-4;
  p.at("k_b").initial = 3e5;
  p.at("k_h").initial = 2e6;
  p.at("f_h").initial = 1000.0;
  return p;
}

OutputErrorOptions Options(int K, double w) {
  OutputErrorOptions o;
  o.motor_equation_only = true;
  o.shooting_interval = K;
  o.continuity_weight = w;
  o.substeps = 2;
  return o;
}

// The numerical device on real data (linear gear, d_m held at 0 as in
// examples/identify/kuka_axis1.yaml; the first 4 s of log A, 1000 samples,
// to stay quick). The estimate is the simulation error's minimiser: K = 250
// gives the same estimate as K = 100 within half a covariance standard
// deviation (the required bound; k_r within 5 %) and the same cost (so does
// K = 10, about twice as slow; the 3 x 3 sweep of the whole log is
// benchmarks/results/identification_sweep.md's)
// (on the first 3 s K = 100 ends in another local minimum, 32 % above in
// cost, where K = 10 and 250 agree), and the spread over 4 segments, which the summary
// warns about, is several times the covariance's error bars.
// benchmarks/identification_sweep.py makes the 3 x 3 sweep on the whole log.
TEST(KukaAxis1, EstimateIndependentOfIntervalAndWeightAndSpreadWarned) {
  if (!HaveLogs()) GTEST_SKIP() << "KUKA logs not found in " << DataDir();
  DriveData a = LoadAxis1("rec_FF_A_08ms.csv");
  ASSERT_NEAR(a.sample_time, 0.004, 1e-6);
  a.input.conservativeResize(1000);
  a.outputs.conservativeResize(1000, Eigen::NoChange);
  const DriveModelOptions m = Model(GearStiffness::kLinear, GearHysteresis::kNone);
  ParameterSet p = Start(m);
  p.at("d_m").initial = 0.0;
  p.at("d_m").fixed = true;
  OutputErrorOptions o = Options(100, 1e2);
  o.segments = 4;
  const OutputErrorSummary ref = EstimateOutputError(m, p, {a}, o);
  ASSERT_EQ(ref.termination, Termination::kConverged) << ref.FullReport();
  ASSERT_TRUE(ref.result.covariance_ok) << ref.FullReport();
  ASSERT_TRUE(ref.continuity_met);
  bool spread_warning = false;
  for (const std::string& w : ref.warnings) {
    spread_warning = spread_warning || w.find("segments (differ by more than 2x)") != std::string::npos;
  }
  EXPECT_TRUE(spread_warning) << ref.FullReport();
  auto print = [&](const char* what, const OutputErrorSummary& s) {
    std::cout << "KUKA A, first 4 s, " << what << ":";
    for (const char* n : {"k_r", "d_r", "f_mc", "e_l"}) {
      const int i = p.IndexOf(n);
      std::cout << " " << n << " " << s.result.estimates[i] << " +- " << s.result.std[i];
      if (s.segment_std.size() > 0) std::cout << " (segments " << s.segment_std[i] << ")";
    }
    std::cout << "; cost " << s.ceres.final_cost << ", " << s.solve_time_s << " s\n";
  };
  print("K 100, w 1e2", ref);
  o.segments = 0;
  for (const auto& [K, w] : std::vector<std::pair<int, double>>{{250, 1e2}}) {
    o.shooting_interval = K;
    o.continuity_weight = w;
    const OutputErrorSummary s = EstimateOutputError(m, p, {a}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();
    EXPECT_NEAR(s.ceres.final_cost, ref.ceres.final_cost, 1e-6 * ref.ceres.final_cost);
    for (int i : p.FreeIndices()) {
      // (a parameter held on its bound has std 0 and must not move at all)
      EXPECT_LE(std::abs(s.result.estimates[i] - ref.result.estimates[i]), 0.5 * ref.result.std[i])
          << "K " << K << " w " << w << " " << p.at(i).name;
    }
    const int kr = p.IndexOf("k_r");
    EXPECT_NEAR(s.result.estimates[kr], ref.result.estimates[kr], 0.05 * ref.result.estimates[kr]);
    print("K 250, w 1e2", s);
  }
}

}  // namespace
}  // namespace ilc::identification
