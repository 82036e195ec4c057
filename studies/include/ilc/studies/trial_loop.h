#pragma once
// One trial loop for every study: a learning law (design/learning_law.h)
// and a plant adapter run trials j = 0, 1, ..., trials - 1,
//
//   trial j:  (e_j, y_j) = plant(u_j)           (u_0 given, zero by default)
//   update:   u_{j+1} = law(u_b, e_b [, y_b])   (b: the latest accepted trial)
//
// Signals are N x channels matrices (rows are samples): u is N x c, e and
// y are N x p, in the adapter's units. Every trial is accepted unless the
// `accept` hook says otherwise (a trust region over trials: a rejected
// trial is recorded, and the next update starts again from the last
// accepted one). The error the law learns from can be transformed first
// (the `learning_error` hook, e.g. a low-pass).
//
// Adapters:
//  - LtiTrialPlant: a discrete LTI plant driven by a reference and the
//    correction (the LTI sandbox, lti_sandbox.h): w = sum_i e_{ri} r_i +
//    sum_l e_{cl} u_l, y = P w from rest, e = r - y.
//  - RobotTrialPlant: one trial of the simulated robot (robot/simulator.h)
//    with the Joint 1 and Joint 2 motor reference corrections u = (r_q1,
//    r_q2) (N x 2, motor rad, eq. 13), tracker-noise seed seed + j for
//    trial j; y = (delta', phi_e) (eqs. 14 and 11, m and rad) and
//    e = -y (eqs. 17-18).

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ilc/core/lti.h"
#include "ilc/core/lti_simulator.h"
#include "ilc/design/learning_law.h"
#include "ilc/robot/simulator.h"

namespace ilc::studies {

/// One trial of the loop.
struct TrialRecord {
  int trial = 0;            ///< j, 0-based
  Eigen::MatrixXd input;    ///< u_j applied, N x c
  Eigen::MatrixXd error;    ///< e_j, N x p
  Eigen::MatrixXd output;   ///< y_j, N x p (0 x 0 if the adapter does not measure it)
  double error_norm = 0.0;  ///< |e_j|_2 over all samples and channels
  /// False if the accept hook rejected the trial (the next update starts
  /// from the last accepted trial). Trial 0 is always accepted.
  bool accepted = true;
  /// The update that produced u_j (status kNotRun for trial 0).
  design::LearningLawSummary update;
  double run_time_s = 0.0;  ///< running the trial on the plant, s
};

/// A plant that runs whole trials.
class TrialPlant {
 public:
  virtual ~TrialPlant() = default;
  virtual Eigen::Index samples() const = 0;  ///< N
  virtual Eigen::Index inputs() const = 0;   ///< c
  virtual Eigen::Index outputs() const = 0;  ///< p
  /// Runs trial j with u_j (N x c): *error = e_j (N x p), *output = y_j
  /// (N x p, or 0 x 0 if not measured). error and output may hold the
  /// storage of an earlier trial (TrialLoopOptions::keep_signals).
  virtual void Run(int trial, const Eigen::MatrixXd& input, Eigen::MatrixXd* error,
                   Eigen::MatrixXd* output) = 0;
};

struct TrialLoopOptions {
  /// Trials to run, >= 1 (trial 0 with the initial input, then one update
  /// before each further trial).
  int trials = 10;
  /// Stop (kDiverged) when |e_j| is not finite or exceeds
  /// divergence_factor * max(|e_0|, 1e-300); 0: never. >= 0.
  double divergence_factor = 1e12;
  /// Stop (kLawFailed) when an update reports kInfeasible or kFailed,
  /// without running the next trial. False: run it with the law's
  /// u_{j+1} (= u_j for such an outcome).
  bool stop_on_law_failure = true;
  /// Also update after the last trial, for a trial after this run
  /// (TrialLoopResult::next_input).
  bool update_after_last_trial = false;
  /// Keep every trial's signals (input, error, output) in
  /// TrialLoopResult::trials. False: a record holds its signals only while
  /// the loop needs them (the trial just run and the accepted trial the
  /// next update starts from); the other records keep their numbers
  /// (trial, error_norm, accepted, update, run_time_s) with empty signals,
  /// and the loop reuses their storage for the next trials. With a plant
  /// and a law that write into matrices of the right size (LtiTrialPlant;
  /// the laws of learning_law.h but SerialLaw) the trials after the first
  /// then allocate no signal. At the end the last trial and the accepted trial its input
  /// was learned from hold their signals. Keep what else is needed in the
  /// on_trial hook.
  bool keep_signals = true;
  bool IsValid(std::string* why) const;
};

/// Optional hooks of the loop.
struct TrialLoopHooks {
  /// The error the law learns from, from e_b (N x p); default e_b.
  std::function<Eigen::MatrixXd(const Eigen::MatrixXd& error)> learning_error;
  /// Called for each trial j >= 1 with its record and that of the accepted
  /// trial its update started from; returns whether the trial is accepted.
  /// May change the law (e.g. its weights) for the next update.
  std::function<bool(const TrialRecord& trial, const TrialRecord& base)> accept;
  /// Called after each trial (after `accept`), with its record.
  std::function<void(const TrialRecord& trial)> on_trial;
};

struct TrialLoopResult {
  enum class Termination {
    kNotRun,     ///< RunTrialLoop has not run
    kCompleted,  ///< all trials ran
    kLawFailed,  ///< an update did not succeed (stop_on_law_failure)
    kDiverged,   ///< the error became non-finite or exploded
  };
  Termination termination = Termination::kNotRun;
  std::string message;
  std::vector<TrialRecord> trials;  ///< the trials run, in order
  /// Every update made, in order: updates[j] produced trial j + 1's input
  /// (the last one may have failed, with no trial after it).
  std::vector<design::LearningLawSummary> updates;
  /// With update_after_last_trial: u for the trial after the last one
  /// (N x c); empty otherwise.
  Eigen::MatrixXd next_input;
  double wall_time_s = 0.0;

  int trials_run() const { return static_cast<int>(trials.size()); }
  bool IsCompleted() const { return termination == Termination::kCompleted; }
};
const char* ToString(TrialLoopResult::Termination termination);

/// Runs the loop. `initial_input` is u_0 (N x c), empty for zero.
/// @throws std::invalid_argument if the options are invalid, the law's and
///         the plant's channels or samples differ, or initial_input has the
///         wrong size; the law's and the plant's own exceptions pass through.
TrialLoopResult RunTrialLoop(design::LearningLaw& law, TrialPlant& plant,
                             const TrialLoopOptions& options, const TrialLoopHooks& hooks = {},
                             const Eigen::MatrixXd& initial_input = Eigen::MatrixXd());

/// A discrete LTI plant P (m inputs, p outputs) over the N samples of a
/// reference r (N x p); see the file comment.
class LtiTrialPlant final : public TrialPlant {
 public:
  /// reference_inputs: p distinct plant inputs driven by the reference
  /// columns, or none; correction_inputs: c >= 1 distinct plant inputs the
  /// correction is added to.
  /// @throws std::invalid_argument on a continuous plant, sizes that do not
  ///         match or indices out of range.
  LtiTrialPlant(StateSpace plant, Eigen::MatrixXd reference,
                const std::vector<Eigen::Index>& reference_inputs,
                std::vector<Eigen::Index> correction_inputs);
  Eigen::Index samples() const override { return reference_.rows(); }
  Eigen::Index inputs() const override {
    return static_cast<Eigen::Index>(correction_inputs_.size());
  }
  Eigen::Index outputs() const override { return plant_.outputs(); }
  void Run(int trial, const Eigen::MatrixXd& input, Eigen::MatrixXd* error,
           Eigen::MatrixXd* output) override;

 private:
  StateSpace plant_;
  Eigen::MatrixXd reference_;
  std::vector<Eigen::Index> correction_inputs_;
  Eigen::MatrixXd w_reference_, w_;  // N x m plant input: the reference's part, the whole
  LtiSimulator simulator_;           // of plant_, reset at each trial
};

/// One trial of the simulated robot per Run; see the file comment.
class RobotTrialPlant final : public TrialPlant {
 public:
  /// The plant, the task's reference and the simulation options (trial j
  /// uses tracker-noise seed simulation.sensors.seed + j). The references
  /// are kept, not copied: they must outlive the adapter.
  RobotTrialPlant(const robot::RobotParameters& plant, const robot::Reference& reference,
                  const robot::SimulationOptions& simulation);
  /// Trial 0 was already run (uncorrected, seed simulation.sensors.seed):
  /// Run(0, 0) returns it instead of simulating it again.
  void SetFirstTrial(robot::SimulationResult run) { first_ = std::move(run); }

  Eigen::Index samples() const override { return reference_.samples(); }
  Eigen::Index inputs() const override { return 2; }
  Eigen::Index outputs() const override { return 2; }
  /// An input that is exactly zero runs the uncorrected task (no correction
  /// signals given to the simulator).
  void Run(int trial, const Eigen::MatrixXd& input, Eigen::MatrixXd* error,
           Eigen::MatrixXd* output) override;

  /// The simulation of the latest trial run.
  const robot::SimulationResult& last_run() const { return last_; }
  /// The options trial j runs with (its noise seed).
  robot::SimulationOptions TrialOptions(int trial) const;

 private:
  const robot::RobotParameters& plant_;
  const robot::Reference& reference_;
  robot::SimulationOptions simulation_;
  std::optional<robot::SimulationResult> first_;
  robot::SimulationResult last_;
};

}  // namespace ilc::studies
