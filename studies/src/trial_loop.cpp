#include "ilc/studies/trial_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>
#include <vector>

#include "ilc/core/errors.h"

namespace ilc::studies {
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

using ::ilc::internal::Fail;

const StateSpace& DiscretePlant(const StateSpace& plant) {
  ILC_CHECK_ARGUMENT(plant.sample_time > 0.0, "LtiTrialPlant: the plant must be discrete");
  return plant;
}

// Storage of released signals, one pool per role so that a matrix taken
// back has its role's size already.
struct SignalPool {
  std::vector<Eigen::MatrixXd> inputs, errors, outputs;
  SignalPool() {
    // A few of each: the loop holds at most three trials' signals at once.
    inputs.reserve(4);
    errors.reserve(4);
    outputs.reserve(4);
  }
  static Eigen::MatrixXd Take(std::vector<Eigen::MatrixXd>* pool) {
    if (pool->empty()) return Eigen::MatrixXd();
    Eigen::MatrixXd m = std::move(pool->back());
    pool->pop_back();
    return m;
  }
  static void Give(Eigen::MatrixXd* m, std::vector<Eigen::MatrixXd>* pool) {
    if (m->size() > 0) pool->push_back(std::move(*m));
    *m = Eigen::MatrixXd();
  }
  void Release(TrialRecord* record) {
    Give(&record->input, &inputs);
    Give(&record->error, &errors);
    Give(&record->output, &outputs);
  }
};

}  // namespace

bool TrialLoopOptions::IsValid(std::string* why) const {
  if (trials < 1) return Fail(why, internal::Concat("trials must be >= 1, got ", trials));
  if (!(divergence_factor >= 0.0)) {
    return Fail(why, internal::Concat("divergence_factor must be >= 0, got ", divergence_factor));
  }
  return true;
}

const char* ToString(TrialLoopResult::Termination termination) {
  switch (termination) {
    case TrialLoopResult::Termination::kNotRun:
      return "not run";
    case TrialLoopResult::Termination::kCompleted:
      return "completed";
    case TrialLoopResult::Termination::kLawFailed:
      return "law failed";
    case TrialLoopResult::Termination::kDiverged:
      return "diverged";
  }
  return "?";
}

TrialLoopResult RunTrialLoop(design::LearningLaw& law, TrialPlant& plant,
                             const TrialLoopOptions& options, const TrialLoopHooks& hooks,
                             const Eigen::MatrixXd& initial_input) {
  std::string why;
  ILC_CHECK_ARGUMENT(options.IsValid(&why), "RunTrialLoop: ", why);
  const Eigen::Index n = plant.samples(), c = plant.inputs(), p = plant.outputs();
  ILC_CHECK_ARGUMENT(law.inputs() == c && law.outputs() == p, "RunTrialLoop: the ", law.name(),
                     " law has ", law.inputs(), " inputs and ", law.outputs(),
                     " outputs, the plant ", c, " and ", p);
  ILC_CHECK_ARGUMENT(law.samples() == 0 || law.samples() == n, "RunTrialLoop: the ", law.name(),
                     " law is built for ", law.samples(), " samples, the plant's trial has ", n);
  ILC_CHECK_ARGUMENT(
      initial_input.size() == 0 || (initial_input.rows() == n && initial_input.cols() == c),
      "RunTrialLoop: the initial input is ", initial_input.rows(), "x", initial_input.cols(),
      ", expected ", n, "x", c, " or empty");
  const auto start = std::chrono::steady_clock::now();
  TrialLoopResult result;
  result.termination = TrialLoopResult::Termination::kCompleted;
  Eigen::MatrixXd u = initial_input.size() > 0 ? initial_input : Eigen::MatrixXd::Zero(n, c);
  design::LearningLawSummary producing;  // the update that produced u
  std::size_t base = 0;                  // the accepted trial the next update starts from
  SignalPool pool;  // without keep_signals: storage of the records no longer needed
  if (!options.keep_signals) {
    // No record nor update grows a vector during the trials.
    result.trials.reserve(static_cast<std::size_t>(options.trials));
    result.updates.reserve(static_cast<std::size_t>(options.trials));
  }
  for (int j = 0; j < options.trials; ++j) {
    TrialRecord record;
    record.trial = j;
    record.input = std::move(u);
    record.update = std::move(producing);
    if (!options.keep_signals) {
      record.error = SignalPool::Take(&pool.errors);
      record.output = SignalPool::Take(&pool.outputs);
    }
    const auto trial_start = std::chrono::steady_clock::now();
    plant.Run(j, record.input, &record.error, &record.output);
    record.run_time_s = Seconds(trial_start);
    record.error_norm = record.error.norm();
    if (j > 0 && hooks.accept) record.accepted = hooks.accept(record, result.trials[base]);
    result.trials.push_back(std::move(record));
    const TrialRecord& trial = result.trials.back();
    const std::size_t previous_base = base;
    if (trial.accepted) base = result.trials.size() - 1;
    if (hooks.on_trial) hooks.on_trial(trial);
    const double norm = trial.error_norm;
    if (options.divergence_factor > 0.0 &&
        (!std::isfinite(norm) ||
         norm > options.divergence_factor * std::max(result.trials.front().error_norm, 1e-300))) {
      result.termination = TrialLoopResult::Termination::kDiverged;
      result.message = internal::Concat("trial ", j, ": error norm ", norm);
      break;
    }
    if (j + 1 == options.trials && !options.update_after_last_trial) break;

    if (!options.keep_signals && j + 1 < options.trials) {
      // Only the base is needed from here on: release the other one of the
      // trial just run and the previous base, before the update can take
      // its storage.
      const std::size_t latest = result.trials.size() - 1;
      if (latest != base) pool.Release(&result.trials[latest]);
      if (previous_base != base && previous_base != latest) {
        pool.Release(&result.trials[previous_base]);
      }
    }
    const TrialRecord& from = result.trials[base];
    Eigen::MatrixXd next = options.keep_signals ? Eigen::MatrixXd() : SignalPool::Take(&pool.inputs);
    producing = hooks.learning_error
                    ? law.Update(from.input, hooks.learning_error(from.error), from.output, &next)
                    : law.Update(from.input, from.error, from.output, &next);
    result.updates.push_back(producing);
    u = std::move(next);
    if (j + 1 == options.trials) {
      result.next_input = std::move(u);
      break;
    }
    using S = design::LearningLawSummary::Status;
    if (options.stop_on_law_failure &&
        (producing.status == S::kFailed || producing.status == S::kInfeasible)) {
      result.termination = TrialLoopResult::Termination::kLawFailed;
      result.message = internal::Concat("update after trial ", j, ": ", producing.BriefReport());
      break;
    }
  }
  result.wall_time_s = Seconds(start);
  return result;
}

// ---------------------------------------------------------------- LtiTrialPlant

LtiTrialPlant::LtiTrialPlant(StateSpace plant, Eigen::MatrixXd reference,
                             const std::vector<Eigen::Index>& reference_inputs,
                             std::vector<Eigen::Index> correction_inputs)
    : plant_(std::move(plant)),
      reference_(std::move(reference)),
      correction_inputs_(std::move(correction_inputs)),
      simulator_(DiscretePlant(plant_)) {
  const Eigen::Index m = plant_.inputs(), p = plant_.outputs(), n = reference_.rows();
  ILC_CHECK_ARGUMENT(n >= 1 && reference_.cols() == p, "LtiTrialPlant: the reference is ",
                     reference_.rows(), "x", reference_.cols(), ", expected N x ", p,
                     " (one column per plant output)");
  ILC_CHECK_ARGUMENT(
      reference_inputs.empty() || static_cast<Eigen::Index>(reference_inputs.size()) == p,
      "LtiTrialPlant: ", reference_inputs.size(), " reference inputs, expected ", p, " or none");
  ILC_CHECK_ARGUMENT(!correction_inputs_.empty(), "LtiTrialPlant: no correction input");
  for (Eigen::Index i : reference_inputs) {
    ILC_CHECK_ARGUMENT(i >= 0 && i < m, "LtiTrialPlant: reference input ", i,
                       " is out of range 0..", m - 1);
  }
  for (Eigen::Index i : correction_inputs_) {
    ILC_CHECK_ARGUMENT(i >= 0 && i < m, "LtiTrialPlant: correction input ", i,
                       " is out of range 0..", m - 1);
  }
  w_reference_ = Eigen::MatrixXd::Zero(n, m);
  for (std::size_t i = 0; i < reference_inputs.size(); ++i) {
    w_reference_.col(reference_inputs[i]) += reference_.col(static_cast<Eigen::Index>(i));
  }
  w_.resize(n, m);
}

void LtiTrialPlant::Run(int /*trial*/, const Eigen::MatrixXd& input, Eigen::MatrixXd* error,
                        Eigen::MatrixXd* output) {
  ILC_CHECK_ARGUMENT(input.rows() == samples() && input.cols() == inputs(),
                     "LtiTrialPlant: the input is ", input.rows(), "x", input.cols(), ", expected ",
                     samples(), "x", inputs());
  w_ = w_reference_;
  for (Eigen::Index l = 0; l < inputs(); ++l) {
    w_.col(correction_inputs_[static_cast<std::size_t>(l)]) += input.col(l);
  }
  // Into the caller's matrices: no allocation when they have the size.
  output->resize(samples(), outputs());
  simulator_.Reset();
  simulator_.Run(w_, *output);
  *error = reference_ - *output;
}

// ---------------------------------------------------------------- RobotTrialPlant

RobotTrialPlant::RobotTrialPlant(const robot::RobotParameters& plant,
                                 const robot::Reference& reference,
                                 const robot::SimulationOptions& simulation)
    : plant_(plant), reference_(reference), simulation_(simulation) {}

robot::SimulationOptions RobotTrialPlant::TrialOptions(int trial) const {
  robot::SimulationOptions o = simulation_;
  o.sensors.seed = simulation_.sensors.seed + static_cast<std::uint64_t>(trial);
  return o;
}

void RobotTrialPlant::Run(int trial, const Eigen::MatrixXd& input, Eigen::MatrixXd* error,
                          Eigen::MatrixXd* output) {
  const Eigen::Index n = samples();
  ILC_CHECK_ARGUMENT(input.rows() == n && input.cols() == 2, "RobotTrialPlant: the input is ",
                     input.rows(), "x", input.cols(), ", expected ", n,
                     "x2 (the Joint 1 and Joint 2 corrections)");
  const bool uncorrected = input.isZero(0.0);
  if (trial == 0 && uncorrected && first_) {
    last_ = *first_;
  } else {
    robot::SimulationInputs inputs;
    if (!uncorrected) {
      inputs.joint1_correction = input.col(0);
      inputs.joint2_correction = input.col(1);
    }
    last_ = robot::Simulate(plant_, reference_, TrialOptions(trial), inputs);
  }
  output->resize(n, 2);
  output->col(0) = last_.delta_prime;
  output->col(1) = last_.phi_e;
  *error = -*output;
}

}  // namespace ilc::studies
