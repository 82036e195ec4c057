#include "ilc/studies/learning_workflow.h"

// Reading and checking the `ilc update` learning design
// (ParseLearningDesign: learning filters, Q filters, tapers, the warnings
// on the nominal model), apart from the update step between trials
// (learning_workflow.cpp).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "design_config.h"
#include "ilc/core/errors.h"
#include "ilc/core/lti.h"
#include "ilc/core/transfer_function.h"
#include "ilc/design/learning_filter.h"

namespace ilc::studies {

using namespace ::ilc::design;
namespace {

namespace fs = std::filesystem;

std::string Fingerprint(const std::string& text) {
  std::uint64_t hash = 14695981039346656037ull;  // FNV-1a 64
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(hash));
  return hex;
}

// A channel's entry, falling back to the design's `defaults` map.
class ChannelNode {
 public:
  ChannelNode(ConfigNode channel, ConfigNode defaults)
      : channel_(std::move(channel)), defaults_(std::move(defaults)) {}
  bool Has(const std::string& key) const { return channel_.Has(key) || defaults_.Has(key); }
  ConfigNode operator[](const std::string& key) const {
    return channel_.Has(key) || !defaults_.Has(key) ? channel_[key] : defaults_[key];
  }
  template <class T>
  T Get(const std::string& key, const T& fallback) const {
    return Has(key) ? (*this)[key].template As<T>() : fallback;
  }
  const ConfigNode& node() const { return channel_; }

 private:
  ConfigNode channel_, defaults_;
};

PlantInverse ParseLearningFilter(const ConfigNode& node, double sample_time) {
  const std::string type = node.GetChoice("type", {"joint", "inverse"});
  try {
    if (type == "joint") {
      node.RequireOnlyKeys({"type", "n_eq", "j_eq", "d_eq", "k_req", "d_req", "d_l", "j_l",
                            "inversion", "cancellable_zero_radius", "extension"});
      NominalJointModel model;
      model.drive.n_eq = node.Get<double>("n_eq");
      model.drive.j_eq = node.GetPositive<double>("j_eq");
      model.drive.d_eq = node.GetInRange<double>("d_eq", 0.0, 1e300, 0.0);
      model.drive.k_req = node.GetPositive<double>("k_req");
      model.drive.d_req = node.GetInRange<double>("d_req", 0.0, 1e300);
      model.drive.dl = node.GetInRange<double>("d_l", 0.0, 1e300, 0.0);
      model.j_l = node.GetPositive<double>("j_l");
      std::string why;
      if (!model.IsValid(&why)) throw node.Error(why);
      return JointLearningFilter(model, sample_time, ParseInversionOptions(node));
    }
    node.RequireOnlyKeys({"type", "numerator", "denominator", "domain", "inversion",
                          "cancellable_zero_radius", "extension"});
    const std::string domain = node.GetChoice("domain", {"discrete", "continuous"});
    TransferFunction tf{node.Get<Eigen::VectorXd>("numerator"),
                        node.Get<Eigen::VectorXd>("denominator"),
                        domain == "discrete" ? sample_time : 0.0};
    std::string why;
    if (!IsValid(tf, &why)) throw node.Error(why);
    if (!IsProper(tf)) throw node["numerator"].Error("the model P must be proper");
    const PlantInverseOptions options = ParseInversionOptions(node);
    if (domain == "discrete") return PlantInverse::FromTransferFunction(tf, options);
    return PlantInverse::FromStateSpace(Discretize(ToStateSpace(tf), sample_time), options);
  } catch (const std::invalid_argument& e) {
    throw node.Error(WithoutApiPrefix(e.what()));
  }
}

QFilter ParseQFilter(const ConfigNode& node, double sample_time) {
  return QFilter(ParseQFilterOptions(node, sample_time), sample_time);
}

}  // namespace

LearningDesignKey LearningDesign::Key() const {
  LearningDesignKey key;
  key.name = name;
  key.fingerprint = fingerprint;
  key.sample_time = sample_time;
  key.samples = samples;
  for (const LearningChannelSpec& c : channels) key.channels.push_back(c.name);
  return key;
}

LearningDesign ParseLearningDesign(const ConfigNode& root) {
  if (!root.IsMap()) throw root.Error("expected a learning design (a map)");
  root.RequireOnlyKeys({"name", "sample_time_s", "samples", "time_column", "sampling_tolerance",
                        "defaults", "channels"});
  LearningDesign design;
  design.file = root.file();
  design.fingerprint = Fingerprint(root.ToJson().dump());
  design.name = root.Get("name", "");
  design.sample_time = root.GetPositive<double>("sample_time_s");
  design.samples = root.GetPositive<int>("samples");
  // Corrections, errors and state hold several doubles per sample and
  // channel; 1e8 samples (28 h at 1 kHz) is 0.8 GB for each of them.
  constexpr int kMaxSamples = 100'000'000;
  if (design.samples > kMaxSamples) {
    throw root["samples"].Error(internal::Concat(
        "samples = ", design.samples, " would need about ",
        8.0 * design.samples * 4 / 1e9, " GB per channel (corrections, errors, state); at most ",
        kMaxSamples, " are accepted"));
  }
  design.time_column = root.Get("time_column", "t");
  if (design.time_column.empty()) {
    throw root["time_column"].Error("expected a column name, got an empty string");
  }
  design.sampling_tolerance = root.GetInRange<double>("sampling_tolerance", 0.0, 1.0, 1e-6);
  const ConfigNode defaults = root.Has("defaults") ? root["defaults"] : ConfigNode();
  const std::vector<std::string> inherited = {"error_sign",    "unit",          "learning_filter",
                                              "q_filter",      "learning_gain", "order",
                                              "taper_start_s", "taper_end_s"};
  if (root.Has("defaults")) defaults.RequireOnlyKeys(inherited);

  const std::vector<ConfigNode> entries = root["channels"].Elements();
  if (entries.empty()) throw root["channels"].Error("must list at least one channel");
  std::vector<SerialIlcChannel> law;
  std::set<std::string> names;
  for (const ConfigNode& entry : entries) {
    std::vector<std::string> allowed = inherited;
    allowed.insert(allowed.end(), {"name", "error_column", "corrects"});
    entry.RequireOnlyKeys(allowed);
    const ChannelNode channel(entry, defaults);
    LearningChannelSpec spec;
    spec.name = entry.Get<std::string>("name");
    if (spec.name.empty()) throw entry["name"].Error("must not be empty");
    if (!names.insert(spec.name).second) {
      throw entry["name"].Error("channel '" + spec.name + "' is defined twice");
    }
    spec.error_column = entry.Get<std::string>("error_column");
    spec.error_sign = channel.Get<double>("error_sign", 1.0);
    if (spec.error_sign != 1.0 && spec.error_sign != -1.0) {
      throw channel["error_sign"].Error("must be 1 or -1");
    }
    spec.corrects = entry.Get("corrects", spec.name.c_str());
    spec.unit = channel.Get<std::string>("unit", "");

    SerialIlcOptions options;
    if (channel.Has("learning_gain")) {
      options.learning_gain = channel["learning_gain"].AsPositive<double>();
    }
    if (channel.Has("order")) options.order = channel["order"].AsEnum(kLearningOrderNames);
    const double duration = static_cast<double>(design.samples) * design.sample_time;
    if (channel.Has("taper_start_s")) {
      options.taper_start_s = channel["taper_start_s"].AsInRange(0.0, duration);
    }
    if (channel.Has("taper_end_s")) {
      options.taper_end_s = channel["taper_end_s"].AsInRange(0.0, duration);
    }
    if (options.taper_start_s + options.taper_end_s > duration) {
      throw entry.Error(internal::Concat(
          "taper_start_s + taper_end_s = ", options.taper_start_s + options.taper_end_s,
          " s exceeds the trial's ", duration, " s"));
    }
    const std::string where = "channel '" + spec.name + "': ";
    if (options.learning_gain >= 2.0) {
      design.warnings.push_back(
          FormatLocation({root.file(), channel["learning_gain"].location().line, ""}) + where +
          internal::Concat("learning_gain = ", options.learning_gain,
                           " >= 2: |1 - g| >= 1, so the error does not shrink even with an exact "
                           "model (0 < g < 2 converges, g = 1 in one trial)"));
    }

    PlantInverse l = ParseLearningFilter(channel["learning_filter"], design.sample_time);
    QFilterOptions default_q;
    QFilter q = channel.Has("q_filter") ? ParseQFilter(channel["q_filter"], design.sample_time)
                                        : QFilter(default_q, design.sample_time);
    if (options.learning_gain < 2.0) {
      // On its own learning-filter model P the law's error factor per trial
      // is |Q (1 - g L P)| (serial_ilc.h); above 1 somewhere it does not
      // converge monotonically even on that model.
      const Eigen::VectorXd f = Eigen::VectorXd::LinSpaced(513, 0.0, 0.5 / design.sample_time);
      const Eigen::VectorXcd qf = q.FrequencyResponse(f);
      const Eigen::VectorXcd lp = l.FrequencyResponse(f).cwiseProduct(l.ModelFrequencyResponse(f));
      Eigen::Index worst = 0;
      const Eigen::VectorXd factor =
          (qf.array() * (1.0 - options.learning_gain * lp.array())).abs().matrix();
      const double max_factor = factor.maxCoeff(&worst);
      if (std::isfinite(max_factor) && max_factor > 1.0 + 1e-6) {
        design.warnings.push_back(
            FormatLocation({root.file(), entry.location().line, ""}) + where +
            internal::Concat("|Q (1 - g L P)| = ", max_factor, " > 1 at ", f(worst),
                             " Hz on the learning filter's own model P: the error grows there "
                             "from trial to trial even if the model is exact"));
      }
    }
    law.emplace_back(spec.name, std::move(l), std::move(q), options);
    design.channels.push_back(std::move(spec));
  }
  design.law = std::make_shared<const SerialIlc>(std::move(law));
  return design;
}

std::string LearningDesignFingerprint(const nlohmann::json& design) {
  return Fingerprint(design.dump());
}

LearningDesign LoadLearningDesign(const fs::path& path) {
  return ParseLearningDesign(ConfigNode::LoadFile(path));
}

}  // namespace ilc::studies
