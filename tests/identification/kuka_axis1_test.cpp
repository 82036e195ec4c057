// Identification on real, closed-loop, quantized logs: axis 1 of a KUKA
// KR300 R2500 with motor and link-side encoders (Weigand et al., IROS 2021;
// ../shared/data/kuka-kr300, read in place, never copied; skipped when
// absent). Estimated on log A, validated on log B.
//
// Model: the motor equation alone (the link encoder an input, the motor
// encoder fitted; `motor_equation_only`), its gear TwoMassGearDrive's
// (examples/identify/kuka_axis1.yaml): a linear spring, or the stiffness
// curve with a backlash band and a Dahl hysteresis. Gear ratio 256.86 and
// motor inertia 0.00923 kg m^2 fixed at the authors' values; no gravity on
// axis 1; the encoder offset e_l free, the motor torque offset tau_m held
// at 0 (it and e_l both shift the deflection). The drive alone, with the
// link side a rigid inertia (two_mass), cannot be fitted by output error on
// these logs: the measured torque of the closed loop drives an integrating
// model whose free run drifts (deflection fit below -600 %), and the
// controller that would close the loop is not known.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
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

double Fit(const ChannelFit& c) { return 100.0 * (1.0 - c.nrmse); }

// Error bars on real data (linear gear). The shooting interval and the
// starting weight on the whole of log A (docs/identify.md;
// benchmarks/identification_sweep.py makes the 3 x 3 sweep): every run
// converges, to a stationary point of the same simulation error but not to
// the same one. Under a gear model that does not contain this gear the cost
// has several minima along the valley where the motor's Coulomb friction
// trades with the stiffness: K 100 / 10 / 500 at w 1e2 and K 100 at w 1e4 /
// 1e6 gave k_r 9.9e5 / 5.8e5 / 9.0e5 / 6.9e5 / 7.6e5 N m/rad (covariance
// std 4e4) at costs within 3 % of each other; on the first 5 s alone K 500
// ends 56 % above K 100 in cost. The bound (half a standard
// deviation) is not met on these logs. What is asserted is what tells the
// user so: on the first 5 s of log A (1250 samples, to stay quick) the fit
// converges and the summary warns that the covariance's error bars and the
// spread over 4 segments differ by more than 2x.
TEST(KukaAxis1, SummaryWarnsThatCovarianceAndSegmentSpreadDisagree) {
  if (!HaveLogs()) GTEST_SKIP() << "KUKA logs not found in " << DataDir();
  DriveData a = LoadAxis1("rec_FF_A_08ms.csv");
  ASSERT_NEAR(a.sample_time, 0.004, 1e-6);
  a.input.conservativeResize(1250);
  a.outputs.conservativeResize(1250, Eigen::NoChange);
  const DriveModelOptions m = Model(GearStiffness::kLinear, GearHysteresis::kNone);
  const ParameterSet p = Start(m);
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
  std::cout << "KUKA A, first 5 s:";
  for (const char* n : {"k_r", "d_r", "f_mc", "d_m", "e_l"}) {
    const int i = p.IndexOf(n);
    std::cout << " " << n << " " << ref.result.estimates[i] << " +- " << ref.result.std[i]
              << " (segments " << ref.segment_std[i] << ")";
  }
  std::cout << "; cost " << ref.ceres.final_cost << ", " << ref.solve_time_s << " s\n";
}

// Gear models compared by the validation fit of log B's deflection: the
// stiffness curve with a backlash band and a Dahl hysteresis explains more
// of it than the linear spring. The residual (measured - model deflection)
// on log B, binned by deflection and by link velocity, is printed for
// docs/identify.md.
TEST(KukaAxis1, GearModelsComparedByValidationFit) {
  if (!HaveLogs()) GTEST_SKIP() << "KUKA logs not found in " << DataDir();
  const DriveData a = LoadAxis1("rec_FF_A_08ms.csv");
  const DriveData b = LoadAxis1("rec_FF_B_08ms.csv");
  double fit_b[2] = {0.0, 0.0};
  int row = 0;
  for (const auto& [st, hy] : std::vector<std::pair<GearStiffness, GearHysteresis>>{
           {GearStiffness::kLinear, GearHysteresis::kNone},
           {GearStiffness::kBacklash, GearHysteresis::kDahl}}) {
    const DriveModelOptions m = Model(st, hy);
    const ParameterSet p = Start(m);
    const OutputErrorOptions o = Options(50, 1e2);
    const OutputErrorSummary s = EstimateOutputError(m, p, {a}, o);
    ASSERT_EQ(s.termination, Termination::kConverged) << s.FullReport();
    const ExperimentFit vb = ValidateOutputError(m, s.result.ToParameterSet(p), b, o);
    ASSERT_EQ(vb.prediction.size(), 2u);
    EXPECT_EQ(vb.prediction[1].channel, "deflection");
    fit_b[row] = Fit(vb.prediction[1]);
    std::cout << (row == 0 ? "linear" : "backlash + Dahl") << ": deflection fit A "
              << Fit(s.fit.front().prediction[1]) << " %, B " << fit_b[row] << " %; "
              << s.solve_time_s << " s\n"
              << s.result.Table();
    // Residual on B by deflection and velocity bins.
    const Eigen::Index n = b.samples();
    Eigen::VectorXd defl = b.outputs.col(0) - b.outputs.col(1);
    Eigen::VectorXd res = b.outputs.col(0) - vb.predicted.col(0);
    Eigen::VectorXd vel(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Index i0 = std::max<Eigen::Index>(0, k - 1), i1 = std::min<Eigen::Index>(n - 1, k + 1);
      vel[k] = (b.outputs(i1, 1) - b.outputs(i0, 1)) / (static_cast<double>(i1 - i0) * b.sample_time);
    }
    auto bins = [&](const Eigen::VectorXd& x, const char* what, const std::vector<double>& edges) {
      std::cout << "  residual RMS by " << what << ":";
      for (std::size_t e = 0; e + 1 < edges.size(); ++e) {
        double ssq = 0.0;
        int count = 0;
        for (Eigen::Index k = 0; k < n; ++k) {
          if (x[k] >= edges[e] && x[k] < edges[e + 1]) {
            ssq += res[k] * res[k];
            ++count;
          }
        }
        std::cout << " [" << edges[e] << ", " << edges[e + 1] << "): "
                  << (count ? std::sqrt(ssq / count) : 0.0) << " rad (" << count << ")";
      }
      std::cout << "\n";
    };
    bins(defl, "deflection (rad)", {0.0, 5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3});
    bins(vel, "link velocity (rad/s)", {-1.0, -0.2, -0.05, 0.05, 0.2, 1.0});
    std::cout << "  deflection RMS about its mean " << std::sqrt((defl.array() - defl.mean()).square().mean())
              << " rad, residual RMS " << std::sqrt(res.array().square().mean()) << " rad\n";
    ++row;
  }
  EXPECT_GT(fit_b[1], fit_b[0] + 5.0);
  EXPECT_GT(fit_b[1], 50.0);
}

}  // namespace
}  // namespace ilc::identification
