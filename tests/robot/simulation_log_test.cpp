// The log and summary of a closed-loop run: the column layout, a
// bit-exact CSV round trip, and the summary numbers against computations
// made here from the raw samples.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ilc/robot/parameters_io.h"
#include "ilc/robot/simulation_log.h"
#include "ilc/robot/vibration.h"

namespace ilc::robot {
namespace {

namespace fs = std::filesystem;

RobotParameters Shipped() {
  return ReadRobotParameters(ConfigNode::LoadFile(ILC_SOURCE_DIR "/data/robots/lcd_robot.yaml"));
}

TaskOptions ShortTask() {
  TaskOptions task;
  task.height_m = 1.6;
  task.still_s = 0.2;
  task.move_s = 0.8;
  task.dwell_s = 0.3;
  return task;
}

// One short Joint 6 run at the lowest height, shared by the tests.
const SimulationResult& ShortRun() {
  static const SimulationResult result = [] {
    const RobotParameters p = Shipped();
    const RobotModel model(p, true);
    return Simulate(p, BuildTaskReference(model, ShortTask()), SimulationOptions{});
  }();
  return result;
}

TEST(RobotSimulationLog, ColumnsNamesUnitsAndValues) {
  const SimulationResult& r = ShortRun();
  const Log log = SimulationLog(r);
  const std::vector<std::string> expected = {
      "t",     "q_m1",        "q_m2",       "q_m3",      "q_m4",      "q_m5",       "q_m6",
      "q_l1",  "q_l2",        "q_l3",       "q_l4",      "q_l5",      "q_l6",       "ph3",
      "ph4",   "tau_1",       "tau_2",      "tau_3",     "tau_4",     "tau_5",      "tau_6",
      "q_mr1", "q_mr2",       "q_mr3",      "q_mr4",     "q_mr5",     "q_mr6",      "tip_x",
      "tip_y", "base_x",      "base_y",     "tip_ref_x", "tip_ref_y", "base_ref_x", "base_ref_y",
      "phi_e", "delta_prime", "tip_x_error"};
  EXPECT_EQ(log.names(), expected);
  EXPECT_EQ(SimulationLogColumns(), expected);
  EXPECT_EQ(log.time_column(), "t");
  EXPECT_EQ(log.NumSamples(), r.time.size());
  EXPECT_EQ(log.Unit("t"), "s");
  EXPECT_EQ(log.Unit("q_m3"), "rad");
  EXPECT_EQ(log.Unit("q_l1"), "m");
  EXPECT_EQ(log.Unit("q_l2"), "rad");
  EXPECT_EQ(log.Unit("q_l3"), "m");
  EXPECT_EQ(log.Unit("q_l4"), "m");
  EXPECT_EQ(log.Unit("q_l5"), "rad");
  EXPECT_EQ(log.Unit("q_l6"), "rad");
  EXPECT_EQ(log.Unit("ph4"), "rad");
  EXPECT_EQ(log.Unit("tau_6"), "N m");
  EXPECT_EQ(log.Unit("q_mr2"), "rad");
  EXPECT_EQ(log.Unit("base_ref_y"), "m");
  EXPECT_EQ(log.Unit("phi_e"), "rad");
  EXPECT_EQ(log.Unit("delta_prime"), "m");
  EXPECT_EQ(log.Unit("tip_x_error"), "m");
  // Each column is the result's array it names.
  EXPECT_EQ(Eigen::VectorXd(log.Column("q_l3")), Eigen::VectorXd(r.q.col(kZ3)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("q_l6")), Eigen::VectorXd(r.q.col(kB6)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("ph3")), Eigen::VectorXd(r.q.col(kPh3)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("q_m5")), Eigen::VectorXd(r.encoder.col(4)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("tau_2")), Eigen::VectorXd(r.motor_torque.col(1)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("q_mr1")), Eigen::VectorXd(r.motor_reference.col(0)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("base_y")), Eigen::VectorXd(r.base.col(1)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("tip_ref_x")), Eigen::VectorXd(r.tip_reference.col(0)));
  EXPECT_EQ(Eigen::VectorXd(log.Column("delta_prime")), r.delta_prime);
  // tip_x_error = tip_ref_x - tip_x, sample by sample.
  const Eigen::VectorXd e = log.Column("tip_ref_x") - log.Column("tip_x");
  EXPECT_EQ(Eigen::VectorXd(log.Column("tip_x_error")), e);
  EXPECT_NEAR(log.SampleTime(), 1e-3, 1e-15);
}

TEST(RobotSimulationLog, CsvRoundTripIsBitExact) {
  const Log log = SimulationLog(ShortRun());
  const fs::path dir = fs::temp_directory_path() / "ilc_robot_simulation_log_test";
  fs::create_directories(dir);
  const fs::path path = dir / "log.csv";
  WriteLog(path, log);
  const Log back = ReadLog(path);
  EXPECT_EQ(back.names(), log.names());
  EXPECT_EQ(back.units(), log.units());
  ASSERT_EQ(back.data().rows(), log.data().rows());
  ASSERT_EQ(back.data().cols(), log.data().cols());
  EXPECT_EQ((back.data() - log.data()).cwiseAbs().maxCoeff(), 0.0);
  fs::remove_all(dir);
}

TEST(RobotSimulationLog, SummaryNumbersAgainstTheRawSamples) {
  const RobotParameters p = Shipped();
  const SimulationResult& r = ShortRun();
  const SimulationSummary s = SummarizeSimulation(p, r, SimulationOptions{});
  const Eigen::Index n = r.time.size();
  double sum2 = 0, lo = INFINITY, hi = -INFINITY, base2 = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double e = (r.tip_reference(k, 0) - r.tip(k, 0)) * 1000.0;
    sum2 += e * e;
    lo = std::min(lo, e);
    hi = std::max(hi, e);
    const double b = (r.base_reference(k, 0) - r.base(k, 0)) * 1000.0;
    base2 += b * b;
  }
  EXPECT_NEAR(s.tip_x_rms_mm, std::sqrt(sum2 / n), 1e-12);
  EXPECT_NEAR(s.tip_x_min_mm, lo, 1e-12);
  EXPECT_NEAR(s.tip_x_max_mm, hi, 1e-12);
  EXPECT_NEAR(s.base_x_rms_mm, std::sqrt(base2 / n), 1e-12);
  EXPECT_EQ(s.samples, n);
  EXPECT_NEAR(s.duration_s, 0.2 + 0.8 + 0.3 + 0.8 + 0.2, 1e-9);
  EXPECT_EQ(s.real_time_factor, r.real_time_factor);
  EXPECT_GT(s.real_time_factor, 0.0);
  // The run at 1.6 m still vibrates (and is not a constant).
  EXPECT_GT(s.tip_x_rms_mm, 1e-3);
  EXPECT_LT(s.tip_x_min_mm, 0.0);
  EXPECT_GT(s.energy_fraction_below_2hz, 0.0);
  EXPECT_LE(s.energy_fraction_below_2hz, 1.0);

  // Torsional mode: the plant at the dwell posture, where the Joint 6 hand
  // is at its far end (extension 1.8 m), from the reference directly.
  const RobotModel model(p, true);
  const TaskOptions task = ShortTask();
  const Reference ref = BuildTaskReference(model, task);
  const Eigen::Index dwell = static_cast<Eigen::Index>((task.still_s + task.move_s + 0.15) * 1000);
  EXPECT_NEAR(ExtensionForArmAngle(model, ref.q(dwell, kB6)), 1.8, 1e-9);
  EXPECT_NEAR(s.torsional_mode_hz, TorsionalModeHz(model, ref.q.row(dwell).transpose()), 1e-9);
  // Without payload the mode is higher (less inertia on the same springs).
  SimulationOptions empty;
  empty.payload = false;
  EXPECT_GT(SummarizeSimulation(p, r, empty).torsional_mode_hz, s.torsional_mode_hz);

  const nlohmann::json j = SummaryToJson(s);
  for (const char* key :
       {"tip_x_rms_mm", "tip_x_min_mm", "tip_x_max_mm", "dominant_frequency_hz",
        "torsional_mode_hz", "phi_e_twist_correlation", "base_x_rms_mm", "real_time_factor"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["tip_x_rms_mm"].get<double>(), s.tip_x_rms_mm);
  EXPECT_EQ(j["samples"].get<std::int64_t>(), n);
}

TEST(RobotSimulationLog, CorrelationAndPeakOfKnownSignals) {
  // Replace the run's signals by known ones: phi_e identical to the twist
  // gives correlation 1, its negative -1; a sine tip error of 5 whole periods
  // peaks at its frequency.
  SimulationResult r = ShortRun();
  const Eigen::Index n = r.time.size();
  const double f = 5.0 / 3.3, a = 2e-3;  // 5 periods in the 3.3 s run
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = r.time(k);
    r.q(k, kPh3) = 1e-4 * std::sin(2 * M_PI * 0.7 * t) + 3e-5 * t;
    r.q(k, kPh4) = 5e-5 * std::cos(2 * M_PI * 3.1 * t);
    r.tip_x_error(k) = a * std::sin(2 * M_PI * f * t);
  }
  r.phi_e = r.q.col(kPh3) + r.q.col(kPh4);
  const RobotParameters p = Shipped();
  SimulationSummary s = SummarizeSimulation(p, r, SimulationOptions{});
  EXPECT_NEAR(s.phi_e_twist_correlation, 1.0, 1e-12);
  EXPECT_NEAR(s.dominant_frequency_hz, f, kSummarySpectrumDfHz);
  EXPECT_NEAR(s.tip_x_rms_mm, std::sqrt((r.tip_x_error * 1e3).squaredNorm() / n), 1e-12);
  EXPECT_NEAR(s.tip_x_max_mm, a * 1e3, 1e-3);
  r.phi_e = -2.0 * r.phi_e;
  s = SummarizeSimulation(p, r, SimulationOptions{});
  EXPECT_NEAR(s.phi_e_twist_correlation, -1.0, 1e-12);
}

TEST(RobotSimulationLog, MismatchedArraysAreRejectedWithTheirSizes) {
  SimulationResult r = ShortRun();
  r.phi_e.conservativeResize(r.phi_e.size() - 1);
  try {
    SimulationLog(r);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("phi_e"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(r.time.size())), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(SummarizeSimulation(Shipped(), r, SimulationOptions{}), std::invalid_argument);
  EXPECT_THROW(SimulationLog(SimulationResult{}), std::invalid_argument);
}

}  // namespace
}  // namespace ilc::robot
