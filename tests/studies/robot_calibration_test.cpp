// The robot calibration (studies/robot_calibration.h): the values map onto
// the parameter file as their definitions say (closed forms), the fit
// recovers a friction level that made the targets (known answer), the
// calibrated file reads back as the calibrated plant, bad configs are
// refused at their key, and edges and missed targets are reported.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "ilc/io/atomic_file.h"
#include "ilc/io/config.h"
#include "ilc/robot/parameters_io.h"
#include "ilc/studies/robot_calibration.h"

namespace {

using namespace ilc;
using namespace ilc::studies;
using ::testing::HasSubstr;
using ::testing::Not;

// The calibration's input: the specification's plant (friction 2 %).
const char* kParams = ILC_SOURCE_DIR "/data/robots/lcd_robot_spec.yaml";

robot::RobotParameters Shipped() { return robot::LoadRobotParameters(kParams); }

RobotCalibrationOptions ShortOptions() {
  RobotCalibrationOptions o;
  o.parameter_file = kParams;
  o.study.iterations = 2;
  o.sensitivity_points = 0;
  return o;
}

// zeta = d / (2 sqrt(k l0 / (l0 + lift_max) I)), docs/robot.md, Torsion.
double Zeta(const robot::RobotParameters& p, double k, double d, double inertia) {
  return d / (2.0 * std::sqrt(k * p.torsion.l0 / (p.torsion.l0 + p.geometry.lift_max) * inertia));
}

TEST(RobotCalibration, ValuesMapOntoTheParameterFile) {
  const robot::RobotParameters p = Shipped();
  const RobotCalibrationOptions o = ShortOptions();
  // The shipped file: friction at 2 % of the rated torques (its comment),
  // damping as the closed form says.
  EXPECT_NEAR(CurrentCalibrationValue(CalibrationValue::kCoulombFrictionPercent, p, o.study, o),
              2.0, 1e-9);
  const double zeta = 0.5 * (Zeta(p, p.torsion.k3, p.torsion.d3, 850.0) +
                             Zeta(p, p.torsion.k4, p.torsion.d4, 850.0));
  EXPECT_NEAR(CurrentCalibrationValue(CalibrationValue::kTorsionDampingRatio, p, o.study, o), zeta,
              1e-12);
  EXPECT_GT(zeta, 0.03);
  EXPECT_LT(zeta, 0.06);
  EXPECT_DOUBLE_EQ(CurrentCalibrationValue(CalibrationValue::kNominalModelErrorPercent, p, o.study, o),
                   7.0);

  robot::RobotParameters q;
  RobotStudyOptions s;
  ApplyCalibrationValues({{CalibrationValue::kTorsionDampingRatio, 0.06},
                          {CalibrationValue::kCoulombFrictionPercent, 1.0},
                          {CalibrationValue::kTorsionStiffnessScale, 1.1},
                          {CalibrationValue::kMoveTime, 1.4},
                          {CalibrationValue::kNominalModelErrorPercent, 5.0}},
                         o, p, o.study, &q, &s);
  EXPECT_DOUBLE_EQ(q.torsion.k3, 1.1 * p.torsion.k3);
  EXPECT_DOUBLE_EQ(q.torsion.k4, 1.1 * p.torsion.k4);
  // The damping ratio is that of the scaled springs.
  EXPECT_NEAR(Zeta(q, q.torsion.k3, q.torsion.d3, 850.0), 0.06, 1e-12);
  EXPECT_NEAR(Zeta(q, q.torsion.k4, q.torsion.d4, 850.0), 0.06, 1e-12);
  // 1 % of 12 N m on Joint 1's motor, times N1 N2 = 250 rad/m on its load.
  EXPECT_NEAR(q.drives[0].fmc, 0.12, 1e-15);
  EXPECT_NEAR(q.drives[0].flc, 30.0, 1e-12);
  EXPECT_NEAR(q.drives[3].fmc, 0.10, 1e-15);                // Joint 4: 10 N m rated
  EXPECT_NEAR(q.drives[3].flc, 0.10 * 3 * 314.16, 1e-9);
  EXPECT_DOUBLE_EQ(s.task.move_s, 1.4);
  EXPECT_DOUBLE_EQ(s.simulation.nominal.inertia_scale, 0.95);
  EXPECT_DOUBLE_EQ(s.simulation.nominal.stiffness_scale, 1.05);
  // Untouched values stay.
  EXPECT_EQ(q.drives[1].kr2, p.drives[1].kr2);
  EXPECT_EQ(q.inertia.payload.mass, p.inertia.payload.mass);
}

TEST(RobotCalibration, CostIsZeroOnlyOnThePaperInsideTheBands) {
  RobotCalibrationTargets t;
  PaperLearningResult paper;
  CalibrationMetrics m;
  m.first_rms_mm = 2.0;
  m.first_min_mm = -7.0;
  m.first_max_mm = 2.0;
  m.rms_after_iteration_1_mm = 0.3;
  m.rms_last_mm = 0.2;
  m.peak_to_peak_reduction_percent = 85.6;
  EXPECT_EQ(CalibrationCost(m, paper, t), 0.0);
  // ((0.4 - 0.2) / 0.2)^2 = 1, and the reduction 14.4 points short: 1.
  m.rms_last_mm = 0.4;
  m.peak_to_peak_reduction_percent = 71.2;
  EXPECT_NEAR(CalibrationCost(m, paper, t), 2.0, 1e-12);
  // Fig. 4's minimum 1 mm above its band [-8, -6] of width 2: 100 (1/2)^2.
  m.first_min_mm = -5.0;
  EXPECT_NEAR(CalibrationCost(m, paper, t), 27.0, 1e-12);
  const auto checks = CheckCalibrationTargets(m, t);
  int missed = 0;
  for (const auto& c : checks) missed += c.met ? 0 : 1;
  EXPECT_EQ(missed, 3);  // rms_last, reduction, first_min
}

// A friction level makes the "paper's" numbers; the fit must find it.
TEST(RobotCalibration, RecoversAKnownFrictionLevel) {
  RobotCalibrationOptions o = ShortOptions();
  o.study.iterations = 1;
  robot::RobotParameters truth = Shipped();
  const double percent = 1.2;
  for (std::size_t j = 0; j < truth.drives.size(); ++j) {
    truth.drives[j].fmc = percent / 100.0 * o.rated_motor_torque_nm[j];
    truth.drives[j].flc = truth.drives[j].fmc * truth.drives[j].n1 * truth.drives[j].n2;
  }
  const CalibrationMetrics made = MeasureCalibrationMetrics(RunRobotStudy(truth, o.study));
  o.paper.rms_after_iteration_1_mm = made.rms_after_iteration_1_mm;
  o.paper.rms_last_mm = made.rms_last_mm;
  o.paper.peak_to_peak_reduction_percent = made.peak_to_peak_reduction_percent;
  o.fit = {{CalibrationValue::kCoulombFrictionPercent, 0.5, 4.0}};
  o.max_evaluations = 12;
  const RobotCalibrationResult r = RunRobotCalibration(o);
  ASSERT_EQ(r.calibrated_values.size(), 1u);
  std::printf("friction %.4f %% after %d studies, cost %.3g\n", r.calibrated_values[0],
              r.fit_evaluations, r.calibrated_cost);
  EXPECT_NEAR(r.start_values[0], 2.0, 1e-9);
  EXPECT_NEAR(r.calibrated_values[0], percent, 0.03);
  EXPECT_LT(r.calibrated_cost, 1e-3);
  EXPECT_GT(r.original_cost, 0.1);
  EXPECT_NEAR(r.calibrated.rms_after_iteration_1_mm, made.rms_after_iteration_1_mm,
              0.02 * made.rms_after_iteration_1_mm);
  EXPECT_NEAR(r.calibrated_plant.drives[1].fmc, truth.drives[1].fmc, 0.03 * 0.12);
  EXPECT_LE(r.fit_evaluations, 12);
}

TEST(RobotCalibration, CalibratedFileReadsBackAsTheCalibratedPlant) {
  const std::string text = ReadTextFile(kParams);
  const ConfigNode root = ConfigNode::Parse(text, "lcd_robot.yaml");
  const robot::RobotParameters p = robot::ReadRobotParameters(root);
  RobotCalibrationOptions o = ShortOptions();
  o.fit = {{CalibrationValue::kTorsionDampingRatio, 0.02, 0.1},
           {CalibrationValue::kCoulombFrictionPercent, 0.5, 4.0},
           {CalibrationValue::kTorsionStiffnessScale, 0.85, 1.15}};
  RobotCalibrationResult r;
  r.start_values = {0.043, 2.0, 1.0};
  r.calibrated_values = {0.071, 0.8, 0.93};
  robot::RobotParameters q;
  RobotStudyOptions s;
  ApplyCalibrationValues({{o.fit[0].value, 0.071}, {o.fit[1].value, 0.8}, {o.fit[2].value, 0.93}},
                         o, p, o.study, &q, &s);
  const std::string calibrated =
      CalibratedParameterFileText(text, root, "lcd_robot.yaml", p, q, o, r);
  const robot::RobotParameters back =
      robot::ReadRobotParameters(ConfigNode::Parse(calibrated, "robot.yaml"));
  auto near = [](double a, double b) { return std::abs(a - b) <= 1e-5 * std::abs(b); };
  EXPECT_TRUE(near(back.torsion.k3, q.torsion.k3)) << back.torsion.k3;
  EXPECT_TRUE(near(back.torsion.k4, q.torsion.k4));
  EXPECT_TRUE(near(back.torsion.d3, q.torsion.d3)) << back.torsion.d3 << " " << q.torsion.d3;
  EXPECT_TRUE(near(back.torsion.d4, q.torsion.d4));
  for (std::size_t j = 0; j < q.drives.size(); ++j) {
    EXPECT_TRUE(near(back.drives[j].fmc, q.drives[j].fmc)) << j;
    EXPECT_TRUE(near(back.drives[j].flc, q.drives[j].flc)) << j;
    EXPECT_EQ(back.drives[j].kr2, p.drives[j].kr2) << j;  // untouched, as written
  }
  EXPECT_EQ(back.inertia.link2.izz, p.inertia.link2.izz);
  // The header names the values and ranges; the source's comments stay.
  EXPECT_THAT(calibrated, HasSubstr("torsion_damping_ratio: 0.071 (range [0.02, 0.1], "
                                    "lcd_robot.yaml: 0.043)"));
  EXPECT_THAT(calibrated, HasSubstr("# Link 2 twist (Joint 3)"));
  EXPECT_THAT(calibrated, HasSubstr("# carriage along X (prismatic)"));
}

RobotCalibrationOptions Parse(const std::string& text) {
  return ParseRobotCalibrationConfig(ConfigNode::Parse(text, "cal.yaml"));
}

std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RobotCalibration, ConfigIsReadAndBadOnesAreRefusedAtTheirKey) {
  const RobotCalibrationOptions o = Parse(
      "fit:\n  torsion_damping_ratio: [0.02, 0.1]\n  coulomb_friction_percent: [0.5, 4]\n"
      "sensitivity: {points: 3, values: {move_s: [1.2, 1.6]}}\n"
      "targets: {rms_last_mm: 0.25, first_min_mm: [-9, -5]}\n"
      "study: {iterations: 5, height_m: 4.6}\noptimizer: {max_evaluations: 12}\n");
  ASSERT_EQ(o.fit.size(), 2u);
  EXPECT_EQ(o.fit[1].value, CalibrationValue::kCoulombFrictionPercent);
  EXPECT_EQ(o.fit[1].max, 4.0);
  ASSERT_EQ(o.sensitivity.size(), 1u);
  EXPECT_EQ(o.sensitivity[0].value, CalibrationValue::kMoveTime);
  EXPECT_EQ(o.sensitivity_points, 3);
  EXPECT_EQ(o.targets.max_rms_last_mm, 0.25);
  EXPECT_EQ(o.targets.first_min_mm[0], -9.0);
  EXPECT_EQ(o.targets.max_rms_after_iteration_1_mm, 0.35);  // default kept
  EXPECT_EQ(o.study.iterations, 5);
  EXPECT_EQ(o.study.task.height_m, 4.6);
  EXPECT_EQ(o.max_evaluations, 12);

  EXPECT_THAT(ErrorOf("fit:\n  torsion_damping: [0.02, 0.1]\n"),
              HasSubstr("cal.yaml:2: unknown key 'fit.torsion_damping' (did you mean "
                        "'torsion_damping_ratio'"));
  EXPECT_THAT(ErrorOf("fit:\n  move_s: [1.2, 1.6]\n"),
              HasSubstr("cal.yaml:2: field 'fit.move_s': not a value of the parameter file"));
  EXPECT_THAT(ErrorOf("fit:\n  coulomb_friction_percent: [4, 0.5]\n"),
              HasSubstr("fit.coulomb_friction_percent: the range must be [min, max] with min < "
                        "max, got [4, 0.5]"));
  EXPECT_THAT(ErrorOf("fit:\n  coulomb_friction_percent: [1, 2, 3]\n"),
              HasSubstr("cal.yaml:2: field 'fit.coulomb_friction_percent': expected [min, max]"));
  EXPECT_THAT(ErrorOf("fit: {coulomb_friction_percent: [1, 2]}\n"
                      "sensitivity: {values: {coulomb_friction_percent: [1, 3]}}\n"),
              HasSubstr("already fitted"));
  EXPECT_THAT(ErrorOf("fit: {coulomb_friction_percent: [1, 2]}\nstudy: {iterations: 0}\n"),
              HasSubstr("study.iterations"));
  EXPECT_THAT(ErrorOf("fit: {coulomb_friction_percent: [1, 2]}\nfitt: 1\n"),
              HasSubstr("unknown key 'fitt'"));
  EXPECT_THAT(ErrorOf("fit: {}\n"), HasSubstr("give at least one value"));
  // No internal names in any of them.
  EXPECT_THAT(ErrorOf("fit:\n  coulomb_friction_percent: [4, 0.5]\n"),
              Not(HasSubstr("Options")));
}

TEST(RobotCalibration, EdgesExcludedStartsAndMissedTargetsAreReported) {
  RobotCalibrationOptions o = ShortOptions();
  o.study.iterations = 1;
  // The file's 2 % lies outside; the paper's numbers want less friction,
  // so the fit ends at the lower edge; the paper's 0.2 mm is not reached.
  o.fit = {{CalibrationValue::kCoulombFrictionPercent, 2.5, 4.0}};
  o.max_evaluations = 4;
  const RobotCalibrationResult r = RunRobotCalibration(o);
  std::string all;
  for (const std::string& w : r.warnings) all += w + "\n";
  EXPECT_THAT(all, HasSubstr("fit.coulomb_friction_percent: the range [2.5, 4] excludes the value "
                             "of lcd_robot_spec.yaml, 2"));
  EXPECT_THAT(all, HasSubstr("fit.coulomb_friction_percent: ended at the lower edge of its range "
                             "[2.5, 4] (2.5)"));
  EXPECT_THAT(all, HasSubstr("target rms_last_mm <= 0.22 not reached"));
  EXPECT_FALSE(r.all_targets_met);
  EXPECT_NEAR(r.calibrated_values[0], 2.5, 1e-6);
  // The summary carries the same warnings and says the targets are missed.
  const nlohmann::json s = RobotCalibrationSummaryJson(r, o);
  EXPECT_EQ(s["warnings"].size(), r.warnings.size());
  EXPECT_FALSE(s["all_targets_met"].get<bool>());
  EXPECT_FALSE(s["calibrated"]["targets"]["rms_last_mm"]["met"].get<bool>());
  EXPECT_EQ(s["values"]["coulomb_friction_percent"]["calibrated"].get<double>(),
            r.calibrated_values[0]);
}

}  // namespace
