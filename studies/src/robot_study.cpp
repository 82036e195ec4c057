#include "ilc/studies/robot_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "design_config.h"
#include "ilc/io/config.h"
#include "ilc/core/errors.h"
#include "ilc/robot/drives.h"
#include "ilc/robot/model.h"
#include "ilc/robot/vibration.h"
#include "ilc/studies/trial_loop.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

using robot::kB5;
using robot::kB6;
using robot::kTh2;
using robot::kX1;

using ::ilc::internal::Fail;

double Rms(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return std::sqrt(x.squaredNorm() / static_cast<double>(x.size()));
}

std::string Fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", digits, value);
  return text;
}

nlohmann::json JointFilterJson(const NominalJointModel& m, const RobotLearningOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  j["type"] = "joint";
  j["n_eq"] = m.drive.n_eq;
  j["j_eq"] = m.drive.j_eq;
  j["d_eq"] = m.drive.d_eq;
  j["k_req"] = m.drive.k_req;
  j["d_req"] = m.drive.d_req;
  j["d_l"] = m.drive.dl;
  j["j_l"] = m.j_l;
  j["inversion"] = NameOf(kInversionMethodNames, o.inversion);
  j["extension"] = NameOf(kEndExtensionNames, o.extension);
  return j;
}

// The simulator's cascade (simulator.h) as the PID of FeedbackGains.
FeedbackGains CascadeGains(double total_motor_inertia, double velocity_hz, double position_hz) {
  const double kv = total_motor_inertia * 2.0 * M_PI * velocity_hz;
  const double wi = 2.0 * M_PI * velocity_hz / 4.0;
  const double kpp = 2.0 * M_PI * position_hz;
  FeedbackGains g;
  g.kp = kv * (kpp + wi);
  g.ki = kv * wi * kpp;
  g.kd = kv;
  return g;
}

Eigen::Index FarthestSample(const robot::Reference& reference) {
  const int arm = reference.tracked_hand == 5 ? kB5 : kB6;
  Eigen::Index far = 0;
  reference.q.col(arm).array().cos().maxCoeff(&far);
  return far;
}

}  // namespace

bool RobotLearningOptions::IsValid(std::string* why) const {
  if (!q_filter.IsValid(why)) return false;
  if (!(std::isfinite(learning_gain) && learning_gain > 0.0))
    return Fail(why, internal::Concat("learning_gain must be finite and > 0, got ", learning_gain));
  if (!(std::isfinite(taper_start_s) && taper_start_s >= 0.0))
    return Fail(why, internal::Concat("taper_start_s must be >= 0, got ", taper_start_s));
  if (!(std::isfinite(taper_end_s) && taper_end_s >= 0.0))
    return Fail(why, internal::Concat("taper_end_s must be >= 0, got ", taper_end_s));
  return true;
}

bool RobotStudyOptions::IsValid(std::string* why) const {
  if (iterations < 0)
    return Fail(why, internal::Concat("iterations must be >= 0, got ", iterations));
  if (!task.IsValid(why) || !simulation.IsValid(why)) return false;
  return learning.IsValid(why);
}

Eigen::Matrix2d ErrorJacobian(const robot::RobotModel& model, const robot::Vector8& q,
                              int tracked_hand) {
  ILC_CHECK_ARGUMENT(tracked_hand == 5 || tracked_hand == 6,
                     "ErrorJacobian: tracked_hand must be 5 or 6, got ", tracked_hand);
  const robot::Point tip =
      tracked_hand == 6 ? robot::Point::kTrackerTip6 : robot::Point::kTrackerTip5;
  const robot::Point base =
      tracked_hand == 6 ? robot::Point::kTrackerBase6 : robot::Point::kTrackerBase5;
  const Eigen::RowVector2d tip_ref = PointPosition(model, tip, q).transpose();
  const Eigen::RowVector2d base_ref = PointPosition(model, base, q).transpose();
  Eigen::RowVector2d o_j2(q(kX1), 0.0);
  // (delta', phi_e) of the rigid posture q + dq against the reference q.
  auto errors = [&](const robot::Vector8& qa) {
    const Eigen::RowVector2d tip_act = PointPosition(model, tip, qa).transpose();
    const Eigen::RowVector2d base_act = PointPosition(model, base, qa).transpose();
    const Eigen::VectorXd phi = robot::AngleError(tip_ref, base_ref, tip_act, base_act);
    const Eigen::VectorXd delta = robot::OffsetError(tip_act, tip_ref, phi, o_j2);
    return Eigen::Vector2d(delta(0), phi(0));
  };
  const double h = 1e-6;
  Eigen::Matrix2d jac;
  const int coordinates[2] = {kX1, kTh2};
  for (int c = 0; c < 2; ++c) {
    robot::Vector8 plus = q, minus = q;
    plus(coordinates[c]) += h;
    minus(coordinates[c]) -= h;
    jac.col(c) = (errors(plus) - errors(minus)) / (2.0 * h);
  }
  return jac;
}

RobotJointDesign BuildRobotJointDesign(const robot::RobotParameters& plant,
                                       const robot::Reference& reference,
                                       const robot::SimulationOptions& simulation,
                                       const RobotLearningOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(simulation.IsValid(&why), "BuildRobotJointDesign: ", why);
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "BuildRobotJointDesign: ", why);
  const Eigen::Index n = reference.samples();
  ILC_CHECK_ARGUMENT(n >= 2 && reference.q.cols() == 8, "BuildRobotJointDesign: reference is ",
                     reference.q.rows(), " x ", reference.q.cols(), ", expected N x 8, N >= 2");
  // The controller's model, never the plant's parameters.
  const robot::RobotParameters nominal = robot::NominalParameters(plant, simulation.nominal);
  const robot::RobotModel model(nominal, simulation.payload);

  RobotJointDesign d;
  d.sample_time = 1.0 / simulation.controller.rate_hz;
  d.samples = n;
  NominalJointModel* joints[2] = {&d.joint1, &d.joint2};
  FeedbackGains* gains[2] = {&d.gains1, &d.gains2};
  robot::RobotData data;
  Eigen::MatrixXd inertia(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    robot::ComputeMassMatrix(model, reference.q.row(k).transpose(), data);
    inertia(k, 0) = data.M(kX1, kX1);
    inertia(k, 1) = data.M(kTh2, kTh2);
  }
  for (int j = 0; j < 2; ++j) {
    joints[j]->drive = robot::MakeEquivalentDrive(nominal.drives[static_cast<std::size_t>(j)]);
    joints[j]->drive.fmc = joints[j]->drive.flc = 0.0;
    joints[j]->j_l = options.load_inertia == LoadInertiaChoice::kTaskMean ? inertia.col(j).mean()
                                                                          : inertia(0, j);
    const double n_eq = joints[j]->drive.n_eq;
    const double total = joints[j]->drive.j_eq + inertia(0, j) / (n_eq * n_eq);
    *gains[j] = CascadeGains(
        total, simulation.controller.velocity_bandwidth_hz[static_cast<std::size_t>(j)],
        simulation.controller.position_bandwidth_hz[static_cast<std::size_t>(j)]);
  }
  d.joint2_inertia_min = inertia.col(1).minCoeff();
  d.joint2_inertia_max = inertia.col(1).maxCoeff();
  d.error_jacobian = ErrorJacobian(model, reference.q.row(FarthestSample(reference)).transpose(),
                                   reference.tracked_hand);
  const double off_identity =
      (d.error_jacobian - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff();
  ILC_CHECK_ARGUMENT(off_identity <= 1e-6,
                     "BuildRobotJointDesign: d(delta', phi_e)/d(x1, th2) differs from the identity "
                     "by ",
                     off_identity,
                     "; the per-joint design of eqs. (17)-(18) assumes it is the identity");
  return d;
}

nlohmann::json RobotLearningDesignJson(const RobotJointDesign& joints,
                                       const RobotLearningOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RobotLearningDesignJson: ", why);
  nlohmann::json design = nlohmann::json::object();
  design["name"] = options.name;
  design["sample_time_s"] = joints.sample_time;
  design["samples"] = static_cast<long long>(joints.samples);
  design["time_column"] = "t";
  nlohmann::json defaults = nlohmann::json::object();
  defaults["q_filter"] = QFilterOptionsJson(options.q_filter);
  defaults["order"] = NameOf(kLearningOrderNames, options.order);
  // The error Jacobian is the identity (checked by BuildRobotJointDesign):
  // the conversion from the task-space errors to the joints' load units is 1.
  defaults["learning_gain"] = options.learning_gain;
  defaults["taper_start_s"] = options.taper_start_s;
  defaults["taper_end_s"] = options.taper_end_s;
  defaults["error_sign"] = -1;
  defaults["unit"] = "rad";
  design["defaults"] = defaults;
  nlohmann::json channels = nlohmann::json::array();
  nlohmann::json joint1 = nlohmann::json::object();
  joint1["name"] = "joint1";
  joint1["error_column"] = "delta_prime";  // eq. (17): e = -delta'
  joint1["corrects"] = "r_q1";
  joint1["learning_filter"] = JointFilterJson(joints.joint1, options);
  channels.push_back(joint1);
  nlohmann::json joint2 = nlohmann::json::object();
  joint2["name"] = "joint2";
  joint2["error_column"] = "phi_e";  // eq. (18): e = -phi_e
  joint2["corrects"] = "r_q2";
  joint2["learning_filter"] = JointFilterJson(joints.joint2, options);
  channels.push_back(joint2);
  design["channels"] = channels;
  return design;
}

LearningDesign BuildRobotLearningDesign(const RobotJointDesign& joints,
                                        const RobotLearningOptions& options) {
  const nlohmann::json file = RobotLearningDesignJson(joints, options);
  LearningDesign design;
  design.name = options.name;
  design.fingerprint = LearningDesignFingerprint(file);
  design.sample_time = joints.sample_time;
  design.samples = joints.samples;
  design.time_column = "t";
  // The channels of RobotLearningDesignJson: e = -delta' (eq. 17) corrects
  // r_q1, e = -phi_e (eq. 18) corrects r_q2.
  design.channels = {{"joint1", "delta_prime", -1.0, "r_q1", "rad"},
                     {"joint2", "phi_e", -1.0, "r_q2", "rad"}};
  PlantInverseOptions inversion;
  inversion.method = options.inversion;
  inversion.extension = options.extension;
  SerialIlcOptions law;
  law.order = options.order;
  law.learning_gain = options.learning_gain;
  law.taper_start_s = options.taper_start_s;
  law.taper_end_s = options.taper_end_s;
  std::vector<SerialIlcChannel> channels;
  const NominalJointModel* models[2] = {&joints.joint1, &joints.joint2};
  for (int j = 0; j < 2; ++j) {
    channels.emplace_back(design.channels[static_cast<std::size_t>(j)].name,
                          JointLearningFilter(*models[j], joints.sample_time, inversion),
                          QFilter(options.q_filter, joints.sample_time), law);
  }
  design.law = std::make_shared<const SerialIlc>(std::move(channels));
  return design;
}

LearningDesign ParseRobotLearningDesign(const nlohmann::json& design_json,
                                        const std::string& file_name) {
  return ParseLearningDesign(ConfigNode::Parse(ToYamlString(design_json), file_name));
}

robot::SimulationInputs InputsFromCorrections(const LearningDesign& design,
                                              const Log& corrections) {
  robot::SimulationInputs inputs;
  Eigen::VectorXd* targets[2] = {&inputs.joint1_correction, &inputs.joint2_correction};
  const char* names[2] = {"joint1", "joint2"};
  for (int j = 0; j < 2; ++j) {
    const auto it = std::find_if(design.channels.begin(), design.channels.end(),
                                 [&](const LearningChannelSpec& c) { return c.name == names[j]; });
    ILC_CHECK_ARGUMENT(it != design.channels.end(),
                       "InputsFromCorrections: the design has no channel '", names[j], "'");
    ILC_CHECK_ARGUMENT(corrections.Has(it->corrects),
                       "InputsFromCorrections: the corrections have no column '", it->corrects,
                       "'");
    *targets[j] = corrections.Column(it->corrects);
  }
  return inputs;
}

RobotStudyResult RunRobotStudy(const robot::RobotParameters& plant,
                               const RobotStudyOptions& options) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RunRobotStudy: ", why);
  const auto start = std::chrono::steady_clock::now();
  const robot::RobotModel plant_model(plant, options.simulation.payload);
  const robot::Reference reference =
      robot::BuildTaskReference(plant_model, options.task, options.simulation.controller.rate_hz);

  RobotStudyResult result;
  result.joints = BuildRobotJointDesign(plant, reference, options.simulation, options.learning);
  result.design_json = RobotLearningDesignJson(result.joints, options.learning);
  result.design = BuildRobotLearningDesign(result.joints, options.learning);

  // The design on its own nominal model.
  // From 0.05 Hz: P_mu integrates (a pole at z = 1).
  const Eigen::VectorXd frequencies = Eigen::VectorXd::LinSpaced(1000, 0.05, 50.0);
  PlantInverseOptions inversion;
  inversion.method = options.learning.inversion;
  inversion.extension = options.learning.extension;
  const NominalJointModel* joints[2] = {&result.joints.joint1, &result.joints.joint2};
  const FeedbackGains* gains[2] = {&result.joints.gains1, &result.joints.gains2};
  ConvergenceReport* reports[2] = {&result.analysis.joint1, &result.analysis.joint2};
  for (std::size_t j = 0; j < 2; ++j) {
    const JointLearningModel m = [&] {
      try {
        return BuildJointLearningModel(*joints[j], *gains[j], result.joints.sample_time, inversion);
      } catch (const std::invalid_argument&) {
        // The nominal joint model and its cascade gains come from the robot
        // parameter file: say it in its keys.
        std::ostringstream os;
        os.precision(3);
        os << "the Joint " << j + 1 << " feedback loop designed from the robot parameters is "
           << "unstable (kp " << gains[j]->kp << ", ki " << gains[j]->ki << ", kd " << gains[j]->kd
           << "): check drives.joint" << j + 1
           << " ('jm_kgm2', 'ji_kgm2', 'kr1_nm_per_rad', 'kr2', 'n1', 'n2') against the shipped "
              "file's";
        throw std::invalid_argument(os.str());
      }
    }();
    if (options.simulation.controller.correction_feedforward) {
      // With the feedforward of eq. (20) the nominal map from r_q to the
      // load is P_lu (P_mu^-1 + C) S_p = P_lu / P_mu = P_eu.
      const std::vector<Eigen::MatrixXcd> p = FrequencyResponse(m.plant, frequencies);
      Eigen::VectorXcd p_eu(frequencies.size());
      for (Eigen::Index i = 0; i < frequencies.size(); ++i) {
        const Eigen::MatrixXcd& pi = p[static_cast<std::size_t>(i)];
        p_eu(i) = pi(1, 0) / pi(0, 0);
      }
      *reports[j] = ConvergenceFactor(result.design.law->channels()[j], p_eu, frequencies);
    } else {
      *reports[j] = ConvergenceFactor(result.design.law->channels()[j],
                                      SelectOutput(m.closed_loop, 1), frequencies);
    }
  }

  // The trials through the `ilc update` path: trial j's log -> state j+1
  // -> its corrections, the input of trial j+1 (and after the last trial
  // the state for a next one).
  LearningStateLaw law(result.design);
  RobotTrialPlant robot_plant(plant, reference, options.simulation);
  TrialLoopOptions loop;
  loop.trials = options.iterations + 1;
  loop.divergence_factor = 0.0;
  loop.update_after_last_trial = true;
  TrialLoopHooks hooks;
  hooks.on_trial = [&](const TrialRecord& t) {
    const int j = t.trial;
    const robot::SimulationResult& run = robot_plant.last_run();
    Log log = robot::SimulationLog(run);
    log.set_source("trial_" + std::to_string(j));

    RobotStudyIteration it;
    it.iteration = j;
    it.summary = robot::SummarizeSimulation(plant, run, robot_plant.TrialOptions(j));
    it.tip_x_peak_to_peak_mm = it.summary.tip_x_max_mm - it.summary.tip_x_min_mm;
    const Eigen::VectorXd base_error = (run.base_reference.col(0) - run.base.col(0)) * 1e3;
    it.base_x_min_mm = base_error.minCoeff();
    it.base_x_max_mm = base_error.maxCoeff();
    it.delta_prime_rms_mm = Rms(run.delta_prime) * 1e3;
    it.phi_e_rms_mrad = Rms(run.phi_e) * 1e3;
    it.true_tip_x_rms_mm = Rms(run.tip_x_error_true) * 1e3;
    it.true_delta_prime_rms_mm = Rms(run.delta_prime_true) * 1e3;
    it.true_phi_e_rms_mrad = Rms(run.phi_e_true) * 1e3;
    if (j > 0) {
      it.correction1_max_abs = t.input.col(0).cwiseAbs().maxCoeff();
      it.correction2_max_abs = t.input.col(1).cwiseAbs().maxCoeff();
    }
    it.wall_time_s = t.run_time_s;
    law.SetTrialLog(std::move(log));
    result.iterations.push_back(it);
    if (j == 0) {
      result.first = run;
      const Eigen::VectorXd e = run.tip_x_error;
      result.analysis.tip_x_floor_rms_mm =
          Rms(e - result.design.law->channels().front().q_filter().Apply(e)) * 1e3;
    }
    if (j == options.iterations) result.last = run;
    if (options.on_trial) options.on_trial(it);
    if (options.on_run) options.on_run(it, run);
  };
  const TrialLoopResult trials = RunTrialLoop(law, robot_plant, loop, hooks);
  for (std::size_t j = 0; j < trials.updates.size() && j < result.iterations.size(); ++j) {
    result.iterations[j].wall_time_s += trials.updates[j].time_s;  // simulation and update
  }
  result.state = law.state();
  const double p2p0 = result.iterations.front().tip_x_peak_to_peak_mm;
  const double p2pn = result.iterations.back().tip_x_peak_to_peak_mm;
  result.peak_to_peak_reduction_percent = p2p0 > 0 ? 100.0 * (1.0 - p2pn / p2p0) : 0.0;
  double rise = 0.0;
  for (std::size_t j = 1; j < result.iterations.size(); ++j) {
    rise = std::max(rise, result.iterations[j].summary.tip_x_rms_mm /
                                  result.iterations[j - 1].summary.tip_x_rms_mm -
                              1.0);
  }
  result.max_rms_rise_percent = 100.0 * rise;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

namespace {

// The study's targets against its results.
struct Target {
  std::string name;
  double value;
  double bound;
  bool upper;  // value <= bound (else value >= bound)
  bool met() const { return upper ? value <= bound : value >= bound; }
};

std::vector<Target> Targets(const RobotStudyResult& r) {
  std::vector<Target> t;
  const auto& it = r.iterations;
  if (it.size() >= 2)
    t.push_back({"tip_x_rms_mm_after_iteration_1", it[1].summary.tip_x_rms_mm, 0.3, true});
  t.push_back({"tip_x_rms_mm_last", it.back().summary.tip_x_rms_mm, 0.2, true});
  t.push_back({"peak_to_peak_reduction_percent", r.peak_to_peak_reduction_percent, 85.6, false});
  t.push_back({"max_rms_increase_percent", r.max_rms_rise_percent, 5.0, true});
  return t;
}

}  // namespace

nlohmann::json RobotStudySummaryJson(const RobotStudyResult& r, const RobotStudyOptions& o) {
  nlohmann::json j = nlohmann::json::object();
  j["task"] = {{"height_m", o.task.height_m},
               {"move_s", o.task.move_s},
               {"samples", static_cast<long long>(r.joints.samples)},
               {"tracker_noise_m", o.simulation.sensors.tracker_noise_m},
               {"seed", o.simulation.sensors.seed},
               {"payload", o.simulation.payload}};
  j["design"] = {
      {"name", r.design.name},
      {"fingerprint", r.design.fingerprint},
      {"joint1_load_inertia", r.joints.joint1.j_l},
      {"joint2_load_inertia", r.joints.joint2.j_l},
      {"joint2_load_inertia_range", {r.joints.joint2_inertia_min, r.joints.joint2_inertia_max}},
      {"error_jacobian", MatrixToJson(r.joints.error_jacobian)}};
  j["analysis"] = {{"joint1_nominal_convergence_factor", r.analysis.joint1.max_factor},
                   {"joint1_nominal_convergence_factor_at_hz", r.analysis.joint1.max_at_hz},
                   {"joint2_nominal_convergence_factor", r.analysis.joint2.max_factor},
                   {"joint2_nominal_convergence_factor_at_hz", r.analysis.joint2.max_at_hz},
                   {"tip_x_floor_rms_mm", r.analysis.tip_x_floor_rms_mm}};
  nlohmann::json iterations = nlohmann::json::array();
  for (const RobotStudyIteration& it : r.iterations) {
    iterations.push_back({{"iteration", it.iteration},
                          {"tip_x_rms_mm", it.summary.tip_x_rms_mm},
                          {"tip_x_min_mm", it.summary.tip_x_min_mm},
                          {"tip_x_max_mm", it.summary.tip_x_max_mm},
                          {"tip_x_peak_to_peak_mm", it.tip_x_peak_to_peak_mm},
                          {"base_x_rms_mm", it.summary.base_x_rms_mm},
                          {"base_x_min_mm", it.base_x_min_mm},
                          {"base_x_max_mm", it.base_x_max_mm},
                          {"delta_prime_rms_mm", it.delta_prime_rms_mm},
                          {"phi_e_rms_mrad", it.phi_e_rms_mrad},
                          {"dominant_frequency_hz", it.summary.dominant_frequency_hz},
                          {"correction1_max_abs_rad", it.correction1_max_abs},
                          {"correction2_max_abs_rad", it.correction2_max_abs},
                          {"wall_time_s", it.wall_time_s}});
  }
  j["iterations"] = iterations;
  j["peak_to_peak_reduction_percent"] = r.peak_to_peak_reduction_percent;
  j["torsional_mode_hz"] = r.iterations.front().summary.torsional_mode_hz;
  j["paper"] = {{"tip_x_min_mm_first", -7.0},
                {"tip_x_max_mm_first", 2.0},
                {"tip_x_min_mm_last", -0.5},
                {"tip_x_max_mm_last", 0.8},
                {"tip_x_rms_mm_first", 2.0},
                {"tip_x_rms_mm_after_iteration_1", 0.3},
                {"tip_x_rms_mm_last", 0.2},
                {"peak_to_peak_reduction_percent", 85.6},
                {"iterations", 20}};
  nlohmann::json targets = nlohmann::json::object();
  for (const Target& t : Targets(r)) {
    targets[t.name] = {
        {"value", t.value}, {"bound", t.bound}, {"upper", t.upper}, {"met", t.met()}};
  }
  j["targets"] = targets;
  j["wall_time_s"] = r.wall_time_s;
  return j;
}

std::string RobotStudyReport(const RobotStudyResult& r) {
  std::ostringstream out;
  out << "iteration  tip X RMS mm  tip X min mm  tip X max mm  p-p mm  base X RMS mm  paper RMS "
         "mm\n";
  for (const RobotStudyIteration& it : r.iterations) {
    std::string paper = it.iteration == 0    ? "~2"
                        : it.iteration == 1  ? "~0.3"
                        : it.iteration == 20 ? "~0.2"
                                             : "";
    char line[200];
    std::snprintf(line, sizeof(line), "%9d  %12.3f  %12.3f  %12.3f  %6.3f  %13.3f  %12s\n",
                  it.iteration, it.summary.tip_x_rms_mm, it.summary.tip_x_min_mm,
                  it.summary.tip_x_max_mm, it.tip_x_peak_to_peak_mm, it.summary.base_x_rms_mm,
                  paper.c_str());
    out << line;
  }
  const RobotStudyIteration& first = r.iterations.front();
  const RobotStudyIteration& last = r.iterations.back();
  out << "tip X error, iteration 0: [" << Fixed(first.summary.tip_x_min_mm, 2) << ", "
      << Fixed(first.summary.tip_x_max_mm, 2) << "] mm (paper [-7, +2] mm); iteration "
      << last.iteration << ": [" << Fixed(last.summary.tip_x_min_mm, 2) << ", "
      << Fixed(last.summary.tip_x_max_mm, 2) << "] mm (paper at 20: [-0.5, +0.8] mm)\n";
  out << "peak-to-peak reduction " << Fixed(r.peak_to_peak_reduction_percent, 1)
      << " % (paper 85.6 %)\n";
  out << "floor (1 - Q) e_0: tip X RMS " << Fixed(r.analysis.tip_x_floor_rms_mm, 3)
      << " mm; nominal convergence factor max |Q (1 - L T_l)|: joint 1 "
      << Fixed(r.analysis.joint1.max_factor, 3) << " at " << Fixed(r.analysis.joint1.max_at_hz, 2)
      << " Hz, joint 2 " << Fixed(r.analysis.joint2.max_factor, 3) << " at "
      << Fixed(r.analysis.joint2.max_at_hz, 2) << " Hz\n";
  out << "targets:";
  for (const Target& t : Targets(r)) {
    out << " " << t.name << " " << Fixed(t.value, 3) << (t.upper ? " <= " : " >= ") << t.bound
        << (t.met() ? " met;" : " MISSED;");
  }
  out << "\n";
  return out.str();
}

Figure Figure8(const RobotStudyResult& r) {
  Figure f;
  f.title = "Position error along X of the Joint 6 hand (fig. 8)";
  f.width_px = 1000;
  f.height_px = 750;
  const std::string last = "iteration " + std::to_string(r.iterations.back().iteration);
  struct Side {
    const char* title;
    int point;  // 0 tip, 1 base
  };
  for (const Side side : {Side{"tip point", 0}, Side{"base point", 1}}) {
    PlotPanel& p =
        f.AddPanel(side.title, PlotAxis::Make("time", "s"), PlotAxis::Make("X error", "mm"));
    for (const robot::SimulationResult* run : {&r.first, &r.last}) {
      const Eigen::MatrixXd& ref = side.point == 0 ? run->tip_reference : run->base_reference;
      const Eigen::MatrixXd& act = side.point == 0 ? run->tip : run->base;
      const Eigen::VectorXd e = (ref.col(0) - act.col(0)) * 1e3;
      p.AddLine(run == &r.first ? "iteration 0" : last, run->time, e);
    }
  }
  return f;
}

Figure Figure9(const RobotStudyResult& r) {
  Figure f;
  f.title = "RMS X error of the tip point per iteration (fig. 9)";
  const auto n = static_cast<Eigen::Index>(r.iterations.size());
  Eigen::VectorXd it(n), tip(n), base(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const RobotStudyIteration& x = r.iterations[static_cast<std::size_t>(k)];
    it(k) = x.iteration;
    tip(k) = x.summary.tip_x_rms_mm;
    base(k) = x.summary.base_x_rms_mm;
  }
  PlotPanel& p =
      f.AddPanel("", PlotAxis::Make("iteration"), PlotAxis::Make("RMS X error", "mm", true));
  p.AddLine("tip point", it, tip).style = SeriesStyle::kLinesPoints;
  p.AddLine("base point", it, base).style = SeriesStyle::kLinesPoints;
  p.AddScatter("paper, tip", Eigen::Vector3d(0, 1, 20), Eigen::Vector3d(2.0, 0.3, 0.2)).point_size =
      1.5;
  return f;
}

Figure Figure10(const RobotStudyResult& r) {
  Figure f;
  f.title = "Tip point of the Joint 6 hand in the X-Y plane (fig. 10)";
  f.width_px = 800;
  f.height_px = 800;
  PlotPanel& p = f.AddPanel("", PlotAxis::Make("X - X_ref", "mm"), PlotAxis::Make("Y", "m"));
  const std::string last = "iteration " + std::to_string(r.iterations.back().iteration);
  for (const robot::SimulationResult* run : {&r.first, &r.last}) {
    const Eigen::VectorXd x = (run->tip.col(0) - run->tip_reference.col(0)) * 1e3;
    p.AddLine(run == &r.first ? "iteration 0" : last, x, run->tip.col(1));
  }
  return f;
}

}  // namespace ilc::studies
