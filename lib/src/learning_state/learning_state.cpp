#include "ilc/io/learning_state.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "ilc/io/config.h"
#include "ilc/core/errors.h"

namespace ilc {
namespace {

constexpr const char* kFormat = "ilc-learning-state";
constexpr int kVersion = 1;

using ::ilc::internal::Fail;

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + names[i];
  return out + "]";
}

double FiniteNumber(const ConfigNode& node) {
  const double value = node.As<double>();
  if (!std::isfinite(value)) throw node.Error("must be a finite number");
  return value;
}

std::map<std::string, double> ReadChannelNumbers(const ConfigNode& node,
                                                 const std::vector<std::string>& channels) {
  node.RequireOnlyKeys(channels);
  std::map<std::string, double> out;
  for (const std::string& key : node.Keys()) out[key] = FiniteNumber(node[key]);
  return out;
}

}  // namespace

bool LearningDesignKey::IsValid(std::string* why) const {
  if (!std::isfinite(sample_time) || !(sample_time > 0.0)) {
    return Fail(why, internal::Concat("design.sample_time_s = ", sample_time,
                                      " must be finite and > 0"));
  }
  if (samples < 1) {
    return Fail(why, internal::Concat("design.samples = ", samples, " must be >= 1"));
  }
  if (channels.empty()) return Fail(why, "design.channels must name at least one channel");
  std::set<std::string> seen;
  for (const std::string& c : channels) {
    if (c.empty()) return Fail(why, "design.channels: a channel name is empty");
    if (!seen.insert(c).second) {
      return Fail(why, "design.channels: channel '" + c + "' is named twice");
    }
  }
  return true;
}

std::string DescribeMismatch(const LearningDesignKey& expected, const LearningDesignKey& actual) {
  std::vector<std::string> differences;
  if (!(std::abs(actual.sample_time - expected.sample_time) <= 1e-9 * expected.sample_time)) {
    differences.push_back(internal::Concat("sample time ", actual.sample_time, " s, expected ",
                                           expected.sample_time, " s"));
  }
  if (actual.samples != expected.samples) {
    differences.push_back(
        internal::Concat("samples ", actual.samples, ", expected ", expected.samples));
  }
  if (actual.channels != expected.channels) {
    differences.push_back("channels " + JoinNames(actual.channels) + ", expected " +
                          JoinNames(expected.channels));
  }
  if (!actual.fingerprint.empty() && !expected.fingerprint.empty() &&
      actual.fingerprint != expected.fingerprint) {
    differences.push_back("fingerprint " + actual.fingerprint + ", expected " +
                          expected.fingerprint + " (the design file changed)");
  }
  std::string out;
  for (std::size_t i = 0; i < differences.size(); ++i) out += (i ? "; " : "") + differences[i];
  return out;
}

LearningState LearningState::Initial(const LearningDesignKey& design) {
  std::string why;
  ILC_CHECK_ARGUMENT(design.IsValid(&why), "LearningState::Initial: ", why);
  LearningState state;
  state.design = design;
  state.corrections = Eigen::MatrixXd::Zero(design.samples,
                                            static_cast<Eigen::Index>(design.channels.size()));
  return state;
}

bool LearningState::IsValid(std::string* why) const {
  if (!design.IsValid(why)) return false;
  if (iteration < 0) return Fail(why, internal::Concat("iteration = ", iteration, " must be >= 0"));
  const auto c = static_cast<Eigen::Index>(design.channels.size());
  if (corrections.rows() != design.samples || corrections.cols() != c) {
    return Fail(why, internal::Concat("corrections are ", corrections.rows(), "x",
                                      corrections.cols(), ", expected ", design.samples, "x", c,
                                      " (design.samples x channels)"));
  }
  if (!corrections.allFinite()) return Fail(why, "corrections hold NaN or Inf");
  return true;
}

nlohmann::json LearningStateToJson(const LearningState& state) {
  std::string why;
  ILC_CHECK_ARGUMENT(state.IsValid(&why), "LearningStateToJson: invalid state: ", why);
  nlohmann::json out;
  out["format"] = kFormat;
  out["version"] = kVersion;
  out["iteration"] = state.iteration;
  out["design"] = {{"name", state.design.name},
                   {"fingerprint", state.design.fingerprint},
                   {"sample_time_s", state.design.sample_time},
                   {"samples", state.design.samples},
                   {"channels", state.design.channels}};
  nlohmann::json corrections = nlohmann::json::object();
  for (std::size_t i = 0; i < state.design.channels.size(); ++i) {
    corrections[state.design.channels[i]] =
        VectorToJson(state.corrections.col(static_cast<Eigen::Index>(i)));
  }
  out["corrections"] = corrections;
  nlohmann::json history = nlohmann::json::array();
  for (const LearningRecord& record : state.history) {
    nlohmann::json entry = {{"iteration", record.iteration},
                            {"error_rms", record.error_rms},
                            {"error_peak_to_peak", record.error_peak_to_peak},
                            {"log", record.log}};
    if (!record.warnings.empty()) entry["warnings"] = record.warnings;
    history.push_back(std::move(entry));
  }
  out["history"] = history;
  return out;
}

void WriteLearningState(const std::filesystem::path& path, const LearningState& state) {
  WriteJson(path, LearningStateToJson(state));
}

LearningState ReadLearningState(const std::filesystem::path& path) {
  const ConfigNode root = ConfigNode::LoadFile(path);
  if (!root.IsMap()) throw root.Error("expected a learning state (a JSON object)");
  root.RequireOnlyKeys({"format", "version", "iteration", "design", "corrections", "history"});
  if (root.Get<std::string>("format") != kFormat) {
    throw root["format"].Error(std::string("expected \"") + kFormat + "\", got \"" +
                               root.Get<std::string>("format") + "\"");
  }
  if (root.Get<int>("version") != kVersion) {
    throw root["version"].Error(internal::Concat("version ", root.Get<int>("version"),
                                                 " is not supported (expected ", kVersion, ")"));
  }
  LearningState state;
  state.iteration = root.GetInRange<int>("iteration", 0, 1 << 30);

  const ConfigNode design = root["design"];
  design.RequireOnlyKeys({"name", "fingerprint", "sample_time_s", "samples", "channels"});
  state.design.name = design.Get<std::string>("name");
  state.design.fingerprint = design.Get<std::string>("fingerprint");
  state.design.sample_time = design.GetPositive<double>("sample_time_s");
  if (!std::isfinite(state.design.sample_time)) {
    throw design["sample_time_s"].Error("must be a finite number");
  }
  state.design.samples = design.GetPositive<int>("samples");
  state.design.channels = design.Get<std::vector<std::string>>("channels");
  std::string why;
  if (!state.design.IsValid(&why)) throw design["channels"].Error(why);

  const ConfigNode corrections = root["corrections"];
  corrections.RequireOnlyKeys(state.design.channels);
  const auto c = static_cast<Eigen::Index>(state.design.channels.size());
  state.corrections.resize(state.design.samples, c);
  for (Eigen::Index i = 0; i < c; ++i) {
    const ConfigNode list = corrections[state.design.channels[static_cast<std::size_t>(i)]];
    const Eigen::VectorXd values = list.As<Eigen::VectorXd>();
    if (values.size() != state.design.samples) {
      throw list.Error(internal::Concat(values.size(), " samples, expected ",
                                        state.design.samples, " (design.samples)"));
    }
    for (Eigen::Index k = 0; k < values.size(); ++k) {
      if (!std::isfinite(values(k))) {
        throw list.Element(static_cast<std::size_t>(k)).Error("must be a finite number");
      }
    }
    state.corrections.col(i) = values;
  }

  if (root.Has("history")) {
    for (const ConfigNode& entry : root["history"].Elements()) {
      entry.RequireOnlyKeys({"iteration", "error_rms", "error_peak_to_peak", "log", "warnings"});
      LearningRecord record;
      record.iteration = entry.GetInRange<int>("iteration", 0, 1 << 30);
      record.error_rms = ReadChannelNumbers(entry["error_rms"], state.design.channels);
      record.error_peak_to_peak =
          ReadChannelNumbers(entry["error_peak_to_peak"], state.design.channels);
      record.log = entry.Get("log", "");
      if (entry.Has("warnings")) record.warnings = entry.Get<std::vector<std::string>>("warnings");
      state.history.push_back(std::move(record));
    }
  }
  return state;
}

}  // namespace ilc
