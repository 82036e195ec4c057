// Identification on real, closed-loop, quantized logs: axis 1 of a KUKA
// KR300 R2500 with motor and link-side encoders (Weigand et al., IROS 2021;
// ../shared/data/kuka-kr300, read in place, never copied; skipped when
// absent).
//
// Model: elastic two-mass drive with the motor position reported on the
// load side (q_mot is already divided by the gear ratio), gear ratio 256.86
// and motor inertia 0.00923 kg m^2 fixed at the authors' values. Axis 1
// turns about the vertical, so there is no gravity: tau_l is fixed at 0;
// a constant motor-side torque tau_m absorbs the torque measurement offset,
// and the encoder offset e_l the constant apparent deflection (about
// 0.08 deg in logs A and B). Estimated on log A, validated on log B.
//
// What the real data give (measured once, 2 cores, Ceres 2.1): starting
// from k_r = 1e6, k_r = 1.34e6 N m/rad (+-1.7 %), a factor 3.4 below the
// authors' nominal 4.578e6 (their value comes from another model; a
// static fit of deflection against transmitted torque gives 1.3-1.5e6 on
// each of logs A, B, C, with strong hysteresis). J_l = 1770 kg m^2.
// Prediction NRMSE (25-sample shooting, 0.1 s) on log A: positions 4e-4
// and 1.3e-3, deflection 0.59; on log B: positions 1.4e-3 and 1.5e-3,
// deflection 0.53. The linear spring explains about half the deflection's
// variance: the rest is friction and hysteresis inside the gear.

#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "ilc/io/log.h"
#include "ilc/identification/output_error.h"

namespace ilc::identification {
namespace {

namespace fs = std::filesystem;

fs::path DataDir() {
  if (const char* env = std::getenv("ILC_KUKA_DATA_DIR")) return env;
  return fs::path(ILC_SOURCE_DIR) / ".." / "shared" / "data" / "kuka-kr300";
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

TEST(KukaAxis1, ElasticModelFromLogAValidatesOnLogB) {
  if (!fs::exists(DataDir() / "rec_FF_A_08ms.csv") || !fs::exists(DataDir() / "rec_FF_B_08ms.csv")) {
    GTEST_SKIP() << "KUKA logs not found in " << DataDir();
  }
  const DriveData a = LoadAxis1("rec_FF_A_08ms.csv");
  const DriveData b = LoadAxis1("rec_FF_B_08ms.csv");
  ASSERT_NEAR(a.sample_time, 0.004, 1e-6);

  DriveModelOptions m;
  m.kind = DriveKind::kTwoMass;
  m.motor_output_on_load_side = true;
  m.friction_velocity_scale = 0.005;  // rad/s on the load side
  ParameterSet p = DefaultParameters(m);
  p.at("N").initial = 256.86;
  p.at("J_m").initial = 0.00923;
  p.at("J_m").fixed = true;
  p.at("d_m").initial = 0.01;
  p.at("f_mc").initial = 1.0;
  p.at("tau_m").scale = 0.5;
  p.at("J_l").initial = 1000.0;
  p.at("d_l").initial = 100.0;
  p.at("f_lc").initial = 100.0;
  p.at("tau_l").fixed = true;
  p.at("k_r").initial = 1e6;
  p.at("k_r").lower = 1e5;
  p.at("k_r").upper = 1e8;
  p.at("d_r").initial = 1e3;
  p.at("d_r").lower = 1.0;
  p.at("d_r").upper = 1e6;
  p.at("e_l").fixed = false;
  p.at("e_l").scale = 1e-3;

  OutputErrorOptions o;
  o.shooting_interval = 25;
  o.substeps = 2;
  const OutputErrorSummary s = EstimateOutputError(m, p, {a}, o);
  ASSERT_NE(s.termination, Termination::kFailure) << s.FullReport();
  ASSERT_TRUE(s.result.covariance_ok) << s.FullReport();

  const double k = s.result.estimates[TwoMassDrive::kKr];
  const double nominal = 4.578e6;
  // Honest, loose bounds around what these data give (see the file comment).
  EXPECT_GT(k, nominal / 5.0) << s.FullReport();
  EXPECT_LT(k, nominal * 2.0) << s.FullReport();
  EXPECT_LT(s.result.std[TwoMassDrive::kKr], 0.1 * k);
  EXPECT_GT(s.result.estimates[TwoMassDrive::kJl], 500.0);
  EXPECT_LT(s.result.estimates[TwoMassDrive::kJl], 5000.0);
  // The encoder offset: about -0.083 deg.
  EXPECT_NEAR(s.result.estimates[TwoMassDrive::kEl], -1.45e-3, 0.3e-3);

  const auto& fa = s.fit.front().prediction;
  ASSERT_EQ(fa.size(), 3u);
  EXPECT_LT(fa[0].nrmse, 0.005);
  EXPECT_LT(fa[1].nrmse, 0.005);
  EXPECT_LT(fa[2].nrmse, 0.8);

  const ExperimentFit vb = ValidateOutputError(m, s.result.ToParameterSet(p), b, o);
  ASSERT_EQ(vb.prediction.size(), 3u);
  EXPECT_LT(vb.prediction[0].nrmse, 0.01);
  EXPECT_LT(vb.prediction[1].nrmse, 0.01);
  EXPECT_LT(vb.prediction[2].nrmse, 0.8);
  std::cout << "KUKA axis 1: k_r = " << k << " N m/rad (nominal " << nominal << "), "
            << "deflection NRMSE A " << fa[2].nrmse << ", B " << vb.prediction[2].nrmse << "\n";
}

}  // namespace
}  // namespace ilc::identification
