#pragma once
// The offline learning workflow: trial j's log + learning state j ->
// corrections and learning state j+1, with the serial ILC law
// (serial_ilc.h). The same code runs for a real robot (`ilc update`, logs
// from elsewhere) and for simulated iterations (UpdateLearningState in a
// loop).
//
// Design file (YAML or JSON, read with ilc::ConfigNode; unknown keys are
// errors; defaults in brackets):
//
//   name: lcd_serial                  # free text [""]
//   sample_time_s: 0.001              # of the trial logs and the corrections
//   samples: 4800                     # N, samples per trial
//   time_column: t                    # [t] time column of the logs (s)
//   sampling_tolerance: 1.0e-6        # [1e-6] relative, on the log's sample time
//   defaults:                         # optional: entries every channel inherits
//     q_filter: {type: butterworth, order: 5, cutoff_hz: 2.0}
//   channels:
//     - name: joint1                  # unique
//       error_column: delta_prime     # log column with the measured signal
//       error_sign: -1                # e = error_sign * column: eq. (17) learns
//                                     # from -delta', eq. (18) from -phi_e [1]
//       corrects: r_q1                # name of the correction column written to
//                                     # corrections.csv [<name>]
//       unit: m                       # unit of that column [""]
//       learning_filter:              # L, see below
//         type: joint                 # eq. (24) from the nominal joint model:
//         n_eq: 250                   #   N_eq, j_eq, d_eq, k_req, d_req, d_l, j_l
//         j_eq: 0.0041                #   (learning_filter.h; d_eq, d_l [0])
//         k_req: 2.0e6
//         d_req: 1.0e3
//         j_l: 1500
//         inversion: zpetc            # [zpetc] | stable_inversion | exact
//         cancellable_zero_radius: 1  # [1] (zpetc.h)
//         extension: odd_reflection   # [odd_reflection] | hold | zero
//       # or  learning_filter: {type: inverse, numerator: [...], denominator: [...],
//       #                       domain: discrete | continuous, inversion: ...}
//       #     L = inverse of the model P given in z (discrete, at sample_time_s)
//       #     or in s (continuous, ZOH-discretized), descending powers.
//       q_filter:                     # [butterworth, order 5, cutoff 2 Hz, zero phase]
//         type: butterworth           # butterworth | continuous | none
//         order: 5
//         cutoff_hz: 2.0
//         zero_phase: true            # [true]
//         pad: constant               # [constant] | odd | even | none
//         # continuous: numerator: [...], denominator: [...] (in s, ZOH)
//       learning_gain: 1.0            # [1]
//       order: filter_before_learning # [filter_before_learning] | filter_after_learning
//       taper_start_s: 0.0            # [0]
//       taper_end_s: 0.0              # [0]
//
// The design's fingerprint is the FNV-1a 64-bit hash (hex) of the design
// file's content as canonical JSON (ConfigNode::ToJson, keys sorted), so
// comments and formatting do not change it, any value does.
//
// One update (UpdateLearningState):
//  1. the trial log must have exactly `samples` samples, the design's
//     sample time (to sampling_tolerance) and every error column; otherwise
//     ilc::InputError naming the log and what differs;
//  2. the state must belong to the design (ilc::DescribeMismatch of the
//     design keys); otherwise ilc::InputError naming the state file;
//  3. e_j = error_sign * column for each channel, r_{j+1} = SerialIlc
//     update of (r_j, e_j); the new state has iteration j + 1 and a history
//     record of trial j (RMS and peak-to-peak of e_j).
// The first trial has no state: RunUpdate with no state path, or with a
// state path that does not exist, starts from r_0 = 0 (iteration 0).

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ilc/io/config.h"
#include "ilc/io/learning_state.h"
#include "ilc/io/log.h"
#include "ilc/design/learning_law.h"
#include "ilc/design/serial_ilc.h"

namespace ilc::studies {

/// One channel of a design file (besides its L and Q).
struct LearningChannelSpec {
  std::string name;
  std::string error_column;
  double error_sign = 1.0;
  std::string corrects;  ///< column name in corrections.csv
  std::string unit;
};

/// A parsed design: the channels, the law and what identifies it.
struct LearningDesign {
  std::string name;
  std::string fingerprint;
  std::string file;  ///< the design file as given ("" if parsed from text)
  double sample_time = 0.0;
  Eigen::Index samples = 0;
  std::string time_column = "t";
  double sampling_tolerance = 1e-6;
  std::vector<LearningChannelSpec> channels;
  std::shared_ptr<const design::SerialIlc> law;  ///< one channel per entry of `channels`
  /// Valid but most likely not meant, one sentence each naming the file,
  /// line and key: a learning gain >= 2 (|1 - g| >= 1: no convergence even
  /// on an exact model). Printed by `ilc update` on stderr and recorded in
  /// the state's history.
  std::vector<std::string> warnings;

  /// name, fingerprint, sample time, samples, channel names.
  LearningDesignKey Key() const;
};

/// Parses a design from its root node (see the file comment).
/// @throws ilc::InputError naming the file, line and field for every
///         fault: missing or unknown keys, wrong types or ranges, a cutoff
///         above Nyquist, a model that cannot be inverted (the inversion's
///         message, at the learning_filter key), repeated channel names.
LearningDesign ParseLearningDesign(const ConfigNode& root);

/// The fingerprint of a design given as JSON: the same as that of a file
/// holding it (ParseLearningDesign hashes the file's canonical JSON).
std::string LearningDesignFingerprint(const nlohmann::json& design);

/// Reads and parses a design file. @throws ilc::InputError as above.
LearningDesign LoadLearningDesign(const std::filesystem::path& path);

/// The N x c errors e_j (error_sign applied) of a trial log.
/// @throws ilc::InputError naming the log (its source()) and what differs
///         when its length, sampling or columns do not match the design.
Eigen::MatrixXd ExtractErrors(const LearningDesign& design, const Log& trial_log);

/// What an update did.
struct UpdateSummary {
  int trial = 0;                     ///< j, the trial learned from
  std::vector<std::string> channels;
  Eigen::VectorXd error_rms;         ///< of e_j per channel
  Eigen::VectorXd error_peak_to_peak;
  Eigen::VectorXd correction_max_abs;  ///< of r_{j+1}
  Eigen::VectorXd correction_change_rms;  ///< of r_{j+1} - r_j
  std::vector<std::string> warnings;      ///< the design's (LearningDesign::warnings)
  /// One line per channel.
  std::string BriefReport() const;
};

/// One update in memory: the state of trial j+1 from the state of trial j
/// and trial j's log. `log_name` goes into the history record.
/// @throws ilc::InputError for a mismatched log or state (see above).
LearningState UpdateLearningState(const LearningDesign& design, const LearningState& previous,
                                  const Log& trial_log, UpdateSummary* summary = nullptr);

/// The corrections of `state` as a log: time column design.time_column
/// (k Ts), then one column per channel named `corrects`, unit `unit`.
Log CorrectionsLog(const LearningDesign& design, const LearningState& state);

/// The `ilc update` step behind the LearningLaw interface, for a trial
/// loop (trial_loop.h) that runs exactly what `ilc update` does between
/// trials: each Update is UpdateLearningState(design, state, trial log)
/// followed by the new state's CorrectionsLog, whose columns (in the
/// design's channel order) are u_{j+1} (N x c, the channels' units). The
/// log of trial j is given by SetTrialLog before its update; the errors
/// are read from it as `ilc update` reads them (ExtractErrors), so e_j and
/// y_j of Update are checked for size but not used. The state starts at
/// LearningState::Initial (r_0 = 0).
class LearningStateLaw final : public design::LearningLaw {
 public:
  /// `design` must outlive the law.
  explicit LearningStateLaw(const LearningDesign& design);
  const char* name() const override { return "plant-inverse"; }
  Eigen::Index samples() const override { return design_.samples; }
  Eigen::Index inputs() const override {
    return static_cast<Eigen::Index>(design_.channels.size());
  }
  Eigen::Index outputs() const override { return inputs(); }

  /// The log of the trial the next Update learns from.
  void SetTrialLog(Log trial_log);
  /// The learning state after the latest update.
  const LearningState& state() const { return state_; }

 protected:
  /// @throws std::invalid_argument if no trial log was given since the
  ///         last update; ilc::InputError as UpdateLearningState.
  design::LearningLawSummary DoUpdate(const Eigen::Ref<const Eigen::MatrixXd>& u_j,
                                      const Eigen::Ref<const Eigen::MatrixXd>& e_j,
                                      const Eigen::Ref<const Eigen::MatrixXd>& y_j,
                                      Eigen::MatrixXd* u_next) override;

 private:
  const LearningDesign& design_;
  LearningState state_;
  std::optional<Log> log_;
};

/// The files of `ilc update`.
struct UpdateFiles {
  std::filesystem::path design;
  std::filesystem::path log;
  std::filesystem::path state;  ///< "" or missing file: first trial, r_0 = 0
  std::filesystem::path out;    ///< directory: corrections.csv, state.json
};

/// Reads the design, the log (CSV or .mat, ilc::ReadLog) and the state,
/// makes one update and writes out/corrections.csv and out/state.json:
/// the folder `out` is replaced whole (ilc/io/output_folder.h), so it holds
/// either both new files or its previous contents.
/// @throws ilc::InputError for bad or mismatched files;
///         std::invalid_argument if `out` holds an input (the design, the
///         log or the state) or is an existing file.
UpdateSummary RunUpdate(const UpdateFiles& files);

}  // namespace ilc::studies
