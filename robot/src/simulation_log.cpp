#include "ilc/robot/simulation_log.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ilc/core/errors.h"
#include "ilc/robot/model.h"
#include "ilc/robot/vibration.h"

namespace ilc::robot {
namespace {

struct ColumnSpec {
  std::string name;
  std::string unit;
};

const std::vector<ColumnSpec>& Columns() {
  static const std::vector<ColumnSpec> columns = [] {
    std::vector<ColumnSpec> c;
    c.push_back({"t", "s"});
    for (int j = 1; j <= kNumJoints; ++j) c.push_back({"q_m" + std::to_string(j), "rad"});
    for (int j = 0; j < kNumJoints; ++j) {
      const int coordinate = kJointCoordinate[j];
      const bool prismatic = coordinate == kX1 || coordinate == kZ3 || coordinate == kZ4;
      c.push_back({"q_l" + std::to_string(j + 1), prismatic ? "m" : "rad"});
    }
    c.push_back({"ph3", "rad"});
    c.push_back({"ph4", "rad"});
    for (int j = 1; j <= kNumJoints; ++j) c.push_back({"tau_" + std::to_string(j), "N m"});
    for (int j = 1; j <= kNumJoints; ++j) c.push_back({"q_mr" + std::to_string(j), "rad"});
    for (const char* name : {"tip_x", "tip_y", "base_x", "base_y", "tip_ref_x", "tip_ref_y",
                             "base_ref_x", "base_ref_y"})
      c.push_back({name, "m"});
    c.push_back({"phi_e", "rad"});
    c.push_back({"delta_prime", "m"});
    c.push_back({"tip_x_error", "m"});
    return c;
  }();
  return columns;
}

void CheckRows(const char* what, Eigen::Index rows, Eigen::Index cols, Eigen::Index n,
               Eigen::Index expected_cols) {
  ILC_CHECK_ARGUMENT(rows == n && cols == expected_cols, "SimulationLog: result.", what, " is ",
                     rows, "x", cols, ", expected ", n, "x", expected_cols,
                     " (one row per sample of result.time)");
}

void CheckResult(const SimulationResult& r) {
  const Eigen::Index n = r.time.size();
  ILC_CHECK_ARGUMENT(n >= 2, "SimulationLog: the result has ", n, " samples, need at least 2");
  CheckRows("q", r.q.rows(), r.q.cols(), n, kNumCoordinates);
  CheckRows("encoder", r.encoder.rows(), r.encoder.cols(), n, kNumJoints);
  if (r.link_encoder.size() > 0)
    CheckRows("link_encoder", r.link_encoder.rows(), r.link_encoder.cols(), n, kNumJoints);
  CheckRows("motor_torque", r.motor_torque.rows(), r.motor_torque.cols(), n, kNumJoints);
  CheckRows("motor_reference", r.motor_reference.rows(), r.motor_reference.cols(), n, kNumJoints);
  CheckRows("load_reference", r.load_reference.rows(), r.load_reference.cols(), n, kNumCoordinates);
  CheckRows("tip", r.tip.rows(), r.tip.cols(), n, 2);
  CheckRows("base", r.base.rows(), r.base.cols(), n, 2);
  CheckRows("tip_reference", r.tip_reference.rows(), r.tip_reference.cols(), n, 2);
  CheckRows("base_reference", r.base_reference.rows(), r.base_reference.cols(), n, 2);
  CheckRows("phi_e", r.phi_e.size(), 1, n, 1);
  CheckRows("delta_prime", r.delta_prime.size(), 1, n, 1);
  CheckRows("tip_x_error", r.tip_x_error.size(), 1, n, 1);
}

double RmsOf(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::sqrt(v.squaredNorm() / static_cast<double>(v.size()));
}

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  return buffer;
}

}  // namespace

const std::vector<std::string>& SimulationLogColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const ColumnSpec& c : Columns()) n.push_back(c.name);
    return n;
  }();
  return names;
}

Log SimulationLog(const SimulationResult& r) {
  CheckResult(r);
  const std::vector<ColumnSpec>& spec = Columns();
  const Eigen::Index n = r.time.size();
  Eigen::MatrixXd data(n, static_cast<Eigen::Index>(spec.size()));
  Eigen::Index c = 0;
  data.col(c++) = r.time;
  for (int j = 0; j < kNumJoints; ++j) data.col(c++) = r.encoder.col(j);
  for (int j = 0; j < kNumJoints; ++j) {
    data.col(c++) = r.link_encoder.size() > 0 ? Eigen::VectorXd(r.link_encoder.col(j))
                                              : Eigen::VectorXd(r.q.col(kJointCoordinate[j]));
  }
  data.col(c++) = r.q.col(kPh3);
  data.col(c++) = r.q.col(kPh4);
  for (int j = 0; j < kNumJoints; ++j) data.col(c++) = r.motor_torque.col(j);
  for (int j = 0; j < kNumJoints; ++j) data.col(c++) = r.motor_reference.col(j);
  for (const Eigen::MatrixXd* m : {&r.tip, &r.base, &r.tip_reference, &r.base_reference}) {
    data.col(c++) = m->col(0);
    data.col(c++) = m->col(1);
  }
  data.col(c++) = r.phi_e;
  data.col(c++) = r.delta_prime;
  data.col(c++) = r.tip_x_error;
  std::vector<std::string> names, units;
  for (const ColumnSpec& s : spec) {
    names.push_back(s.name);
    units.push_back(s.unit);
  }
  return Log(std::move(names), std::move(units), std::move(data), "t");
}

SimulationSummary SummarizeSimulation(const RobotParameters& parameters, const SimulationResult& r,
                                      const SimulationOptions& options) {
  CheckResult(r);
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "SummarizeSimulation: ", why);
  const Eigen::Index n = r.time.size();
  SimulationSummary s;
  s.samples = n;
  s.duration_s = r.time(n - 1) - r.time(0);
  const Eigen::VectorXd e_mm = r.tip_x_error * 1e3;
  s.tip_x_rms_mm = RmsOf(e_mm);
  s.tip_x_min_mm = e_mm.minCoeff();
  s.tip_x_max_mm = e_mm.maxCoeff();
  const double h = s.duration_s / static_cast<double>(n - 1);
  const Spectrum spectrum = AmplitudeSpectrum(e_mm, h, kSummarySpectrumDfHz, kSummarySpectrumMaxHz);
  s.dominant_frequency_hz = spectrum.PeakHz();
  s.energy_fraction_below_2hz = spectrum.EnergyFractionBelow(2.0);

  // The posture of the reference with the tracked hand extended farthest:
  // extension 2 a cos(b) is largest where cos(b) is.
  const RobotModel model(parameters, options.payload);
  const int arm = r.tracked_hand == 5 ? kB5 : kB6;
  Eigen::Index far = 0;
  r.load_reference.col(arm).array().cos().maxCoeff(&far);
  s.torsional_mode_hz = TorsionalModeHz(model, r.load_reference.row(far).transpose());

  const Eigen::VectorXd twist = r.q.col(kPh3) + r.q.col(kPh4);
  s.phi_e_twist_correlation = Correlation(r.phi_e, twist);
  s.base_x_rms_mm = RmsOf((r.base_reference.col(0) - r.base.col(0)) * 1e3);
  s.real_time_factor = r.real_time_factor;
  return s;
}

std::string SimulationSummary::BriefReport() const {
  return "tip X error " + Fixed(tip_x_min_mm, 2) + " .. " + Fixed(tip_x_max_mm, 2) + " mm, RMS " +
         Fixed(tip_x_rms_mm, 2) + " mm, peak " + Fixed(dominant_frequency_hz, 2) +
         " Hz, torsional mode " + Fixed(torsional_mode_hz, 2) + " Hz, corr(phi_e, ph3+ph4) " +
         Fixed(phi_e_twist_correlation, 4) + ", base X RMS " + Fixed(base_x_rms_mm, 3) + " mm, " +
         Fixed(real_time_factor, 1) + "x real time";
}

nlohmann::json SummaryToJson(const SimulationSummary& s) {
  nlohmann::json j = nlohmann::json::object();
  j["tip_x_rms_mm"] = s.tip_x_rms_mm;
  j["tip_x_min_mm"] = s.tip_x_min_mm;
  j["tip_x_max_mm"] = s.tip_x_max_mm;
  j["dominant_frequency_hz"] = s.dominant_frequency_hz;
  j["energy_fraction_below_2hz"] = s.energy_fraction_below_2hz;
  j["torsional_mode_hz"] = s.torsional_mode_hz;
  j["phi_e_twist_correlation"] = s.phi_e_twist_correlation;
  j["base_x_rms_mm"] = s.base_x_rms_mm;
  j["real_time_factor"] = s.real_time_factor;
  j["duration_s"] = s.duration_s;
  j["samples"] = static_cast<std::int64_t>(s.samples);
  return j;
}

}  // namespace ilc::robot
