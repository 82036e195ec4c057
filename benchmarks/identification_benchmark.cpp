// Identification timing (benchmarks/README.md): output error (continuity
// enforced) and the K-step prediction-error method on a 25k-sample rigid
// drive log, and the KUKA KR300 axis-1 logs (skipped when
// ../shared/data/kuka-kr300 is absent).

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include "ilc/io/log.h"
#include "ilc/identification/output_error.h"

namespace {

using namespace ilc::identification;
namespace fs = std::filesystem;

DriveModelOptions Rigid() {
  DriveModelOptions m;
  m.kind = DriveKind::kRigid;
  m.friction_velocity_scale = 0.01;
  return m;
}

// 25 s at 1 kHz: a rigid drive (J 0.05, d 0.2, f_c 0.5, tau_0 0.3) driven by
// the offset plus a multisine torque, simulated by the toolkit's RK4 (8
// steps per sample), 2e-4 rad of encoder noise.
const DriveData& RigidLog() {
  static const DriveData d = [] {
    constexpr Eigen::Index n = 25000;
    constexpr double Ts = 1e-3;
    Eigen::VectorXd u(n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const double t = Ts * static_cast<double>(k);
      u[k] = 0.3 + 0.8 * std::sin(2 * std::numbers::pi * 0.7 * t) +
             0.4 * std::sin(2 * std::numbers::pi * 2.3 * t + 1.0) +
             0.2 * std::sin(2 * std::numbers::pi * 5.1 * t + 2.0);
    }
    Eigen::VectorXd p(5);
    p << 0.05, 0.2, 0.5, 0.3, 1.0;
    DriveData out;
    out.name = "rigid 25k";
    out.sample_time = Ts;
    out.input = u;
    out.outputs = SimulateDrive(Rigid(), p, Eigen::Vector2d::Zero(), u, Ts, 8, InputHold::kZeroOrder);
    std::mt19937 rng(1u);
    std::normal_distribution<double> w(0.0, 2e-4);
    for (Eigen::Index k = 0; k < n; ++k) out.outputs(k, 0) += w(rng);
    return out;
  }();
  return d;
}

ParameterSet RigidStart() {
  ParameterSet p = DefaultParameters(Rigid());
  p.at("J").initial = 0.06;
  p.at("d").initial = 0.15;
  p.at("f_c").initial = 0.4;
  p.at("tau_0").initial = 0.2;
  return p;
}

void BM_Rigid25k(benchmark::State& state) {
  OutputErrorOptions o;
  o.shooting_interval = 100;
  o.continuity = state.range(0) == 0 ? Continuity::kEnforced : Continuity::kPenalty;
  double error = 0.0;
  for (auto _ : state) {
    const OutputErrorSummary s = EstimateOutputError(Rigid(), RigidStart(), {RigidLog()}, o);
    error = std::abs(s.result.estimates[0] / 0.05 - 1.0);
    benchmark::DoNotOptimize(s.result.estimates.data());
  }
  state.SetLabel(state.range(0) == 0 ? "output_error" : "prediction_error");
  state.counters["J_relative_error"] = error;
}
BENCHMARK(BM_Rigid25k)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(3);

fs::path KukaDir() { return fs::path(ILC_SOURCE_DIR) / ".." / "shared" / "data" / "kuka-kr300"; }

DriveData KukaAxis1(const char* file) {
  ilc::LogReadOptions o;
  const double deg = std::numbers::pi / 180.0;
  o.columns = {"q_mot_deg_1", "q_se_deg_1", "tau_abs_Nm_1"};
  o.scale = {{"q_mot_deg_1", deg}, {"q_se_deg_1", deg}};
  const ilc::Log log = ilc::ReadLog(KukaDir() / file, o);
  DriveData d;
  d.name = file;
  d.sample_time = log.SampleTime();
  d.input = log.Column("tau_abs_Nm_1");
  d.outputs = log.Gather({"q_mot_deg_1", "q_se_deg_1"});
  return d;
}

// The motor equation of the gear model with the example's start: the
// authors' gear ratio and motor inertia held, tau_m held at 0, e_l free.
DriveModelOptions KukaModel() {
  DriveModelOptions m;
  m.kind = DriveKind::kTwoMassGear;
  m.motor_output_on_load_side = true;
  m.friction_velocity_scale = 0.005;
  return m;
}

ParameterSet KukaStart(const DriveModelOptions& m) {
  ParameterSet p = DefaultParameters(m);
  p.at("N").initial = 256.86;
  p.at("N").fixed = true;
  p.at("J_m").initial = 0.00923;
  p.at("J_m").fixed = true;
  p.at("f_mc").initial = 1.0;
  p.at("tau_m").initial = 0.0;
  p.at("tau_m").fixed = true;
  p.at("k_r").initial = 1.3e6;
  p.at("d_r").initial = 1e3;
  p.at("e_l").initial = 0.0;
  p.at("e_l").fixed = false;
  p.at("e_l").scale = 1e-3;
  return p;
}

OutputErrorOptions KukaOptions() {
  OutputErrorOptions o;
  o.motor_equation_only = true;
  o.shooting_interval = 50;
  o.substeps = 2;
  return o;
}

// The example's model with the benchmark's own start, d_m free (gear:
// range 1 backlash + Dahl, 0 linear), segments off.
void BM_KukaAxis1(benchmark::State& state) {
  if (!fs::exists(KukaDir() / "rec_FF_A_08ms.csv")) {
    state.SkipWithError("KUKA logs not found");
    return;
  }
  const DriveData a = KukaAxis1("rec_FF_A_08ms.csv");
  DriveModelOptions m = KukaModel();
  if (state.range(0) == 1) {
    m.gear_stiffness = GearStiffness::kBacklash;
    m.gear_hysteresis = GearHysteresis::kDahl;
  }
  ParameterSet p = KukaStart(m);
  p.at("d_m").initial = 0.01;
  p.at("b").initial = 2e-4;
  p.at("b").scale = 1e-4;
  p.at("k_b").initial = 3e5;
  p.at("k_h").initial = 2e6;
  p.at("f_h").initial = 1000.0;
  const OutputErrorOptions o = KukaOptions();
  double k = 0.0;
  for (auto _ : state) {
    const OutputErrorSummary s = EstimateOutputError(m, p, {a}, o);
    k = s.result.estimates[TwoMassDrive::kKr];
  }
  state.SetLabel(state.range(0) == 1 ? "backlash+dahl" : "linear");
  state.counters["k_r"] = k;
}
BENCHMARK(BM_KukaAxis1)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1);

// examples/identify/kuka_axis1.yaml as `ilc identify` runs it (linear
// gear, d_m held at 0, K 50, 2 RK4 steps, the log A fit), split into its
// phases by the arguments {starts, segments, covariance}: the
// continuation alone {0, 0, 0}, with the covariance {0, 0, 1}, with the
// example's 4 starts {4, 0, 1}, and the whole fit {4, 4, 1}.
void BM_KukaExample(benchmark::State& state) {
  if (!fs::exists(KukaDir() / "rec_FF_A_08ms.csv")) {
    state.SkipWithError("KUKA logs not found");
    return;
  }
  const DriveData a = KukaAxis1("rec_FF_A_08ms.csv");
  const DriveModelOptions m = KukaModel();
  ParameterSet p = KukaStart(m);
  p.at("d_m").initial = 0.0;
  p.at("d_m").fixed = true;
  OutputErrorOptions o = KukaOptions();
  o.starts = static_cast<int>(state.range(0));
  o.segments = static_cast<int>(state.range(1));
  o.compute_covariance = state.range(2) != 0;
  OutputErrorSummary s;
  for (auto _ : state) s = EstimateOutputError(m, p, {a}, o);
  state.counters["cost"] = s.ceres.final_cost;
  state.counters["k_r"] = s.result.estimates[TwoMassDrive::kKr];
  state.counters["d_r"] = s.result.estimates[TwoMassDrive::kDr];
  state.counters["f_mc"] = s.result.estimates[TwoMassDrive::kFmc];
  state.counters["e_l_mrad"] = 1e3 * s.result.estimates[TwoMassDrive::kEl];
  if (s.result.covariance_ok) {
    state.counters["k_r_std"] = s.result.std[TwoMassDrive::kKr];
    state.counters["d_r_std"] = s.result.std[TwoMassDrive::kDr];
    state.counters["f_mc_std"] = s.result.std[TwoMassDrive::kFmc];
    state.counters["e_l_std_mrad"] = 1e3 * s.result.std[TwoMassDrive::kEl];
  }
  state.counters["iterations"] = s.iterations;
  state.counters["held_at_bound"] = static_cast<double>(s.held_at_bound.size());
}
BENCHMARK(BM_KukaExample)
    ->Args({0, 0, 0})
    ->Args({0, 0, 1})
    ->Args({4, 0, 1})
    ->Args({4, 4, 1})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
