#pragma once
// The learning state of an offline ILC: what one trial-to-trial update
// hands to the next, in one documented JSON file.
//
// Format (state.json; every key required unless marked optional, no other
// keys allowed; written with the keys sorted):
//
//   {
//     "format": "ilc-learning-state",
//     "version": 1,
//     "iteration": 3,                  // j: the corrections below are r_j^ILC,
//                                      // to be applied in trial j (0 = first trial)
//     "design": {                      // the design these corrections belong to
//       "name": "lcd_serial",          // free text, from the design file
//       "fingerprint": "9f3a...",      // hash of the design's content (hex), or ""
//       "sample_time_s": 0.001,        // > 0
//       "samples": 4800,               // N >= 1
//       "channels": ["joint1", "joint2"]  // c >= 1 unique non-empty names
//     },
//     "corrections": {                 // one list of N numbers per channel, in
//       "joint1": [0.0, ...],          // the units of the corrected reference
//       "joint2": [0.0, ...]
//     },
//     "history": [                     // optional: one record per update made,
//       {"iteration": 0,               // the trial whose log was learned from
//        "error_rms": {"joint1": 2.1e-3, "joint2": 1.0e-4},
//        "error_peak_to_peak": {"joint1": 9e-3, "joint2": 4e-4},
//        "log": "trial_0.csv",         // the log file as given
//        "warnings": ["..."]}          // optional: what the design made suspicious
//     ]
//   }
//
// Numbers are written with 17 significant digits, so a round trip is exact.
// The first trial has no state: r_0 = 0 (LearningState::Initial).
// Files are written atomically (WriteFileAtomically) and read through
// ilc::ConfigNode, so every fault is reported as ilc::InputError naming the
// file, line and field ("state.json:9: field 'design.samples': must be > 0,
// got 0"; "field 'corrections.joint2': 4799 samples, expected 4800
// (design.samples)").

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace ilc {

/// What identifies the design a learning state belongs to.
struct LearningDesignKey {
  std::string name;                   ///< free text
  std::string fingerprint;            ///< hash of the design content, "" if unknown
  double sample_time = 0.0;           ///< s, > 0
  Eigen::Index samples = 0;           ///< N >= 1
  std::vector<std::string> channels;  ///< c >= 1 unique non-empty names

  /// False with the field and the violated condition in *why.
  bool IsValid(std::string* why) const;
};

/// Empty if `actual` belongs to `expected`; otherwise what differs, e.g.
/// "samples 4799, expected 4800", "channels [joint1] , expected [joint1,
/// joint2]", "fingerprint 12ab, expected 9f3a (the design file changed)".
/// The sample times are compared to 1e-9 relative; an empty fingerprint on
/// either side is not compared.
std::string DescribeMismatch(const LearningDesignKey& expected, const LearningDesignKey& actual);

/// One update made (learning from trial `iteration`).
struct LearningRecord {
  int iteration = 0;
  std::map<std::string, double> error_rms;           ///< per channel, error units
  std::map<std::string, double> error_peak_to_peak;  ///< per channel
  std::string log;                                   ///< the log learned from
  /// Valid but most likely not meant in the design at this update (e.g. a
  /// learning gain >= 2), one sentence each; written only if not empty.
  std::vector<std::string> warnings;
};

/// The state between two trials.
struct LearningState {
  /// j >= 0: corrections holds r_j^ILC, to be applied in trial j.
  int iteration = 0;
  LearningDesignKey design;
  /// N x c, column i is channel design.channels[i].
  Eigen::MatrixXd corrections;
  /// Updates made so far, oldest first.
  std::vector<LearningRecord> history;

  /// Iteration 0 with zero corrections (N x c) for `design`.
  /// @throws std::invalid_argument if !design.IsValid().
  static LearningState Initial(const LearningDesignKey& design);

  /// False with the field and the violated condition in *why (design
  /// valid, iteration >= 0, corrections N x c and finite).
  bool IsValid(std::string* why) const;
};

/// The JSON of the file format above.
/// @throws std::invalid_argument if !state.IsValid().
nlohmann::json LearningStateToJson(const LearningState& state);

/// Writes `state` to `path` atomically.
/// @throws std::invalid_argument if !state.IsValid();
///         std::runtime_error naming the path if writing fails (the
///         previous file is then untouched).
void WriteLearningState(const std::filesystem::path& path, const LearningState& state);

/// Reads and validates a state file.
/// @throws ilc::InputError naming the file, line and field for a missing or
///         unreadable file, bad JSON, a wrong format or version, missing or
///         misspelt keys, wrong types, non-finite numbers, a channel without
///         corrections or a corrections list of the wrong length.
LearningState ReadLearningState(const std::filesystem::path& path);

}  // namespace ilc
