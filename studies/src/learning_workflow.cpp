#include "ilc/studies/learning_workflow.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "design_config.h"
#include "ilc/core/errors.h"
#include "ilc/core/lti.h"
#include "ilc/io/output_folder.h"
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

double Rms(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return std::sqrt(x.squaredNorm() / static_cast<double>(x.size()));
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

namespace {

// The trial log's samples, sampling and error columns against the design.
// @throws ilc::InputError naming the log and what differs.
void CheckTrialLog(const LearningDesign& design, const Log& trial_log) {
  LogLayout expected;
  expected.samples = design.samples;
  expected.sample_time = design.sample_time;
  for (const LearningChannelSpec& c : design.channels) expected.columns.push_back(c.error_column);
  LogCompatibilityOptions options;
  options.sample_time_tolerance = design.sampling_tolerance;
  options.exact_columns = false;
  options.check_units = false;
  if (trial_log.NumSamples() < 2) {
    throw InputError(
        {trial_log.source(), 0, ""},
        internal::Concat(trial_log.NumSamples(), " samples, expected ", design.samples));
  }
  CheckCompatible(expected, trial_log, options);
}

}  // namespace

Eigen::MatrixXd ExtractErrors(const LearningDesign& design, const Log& trial_log) {
  CheckTrialLog(design, trial_log);
  std::vector<std::string> columns;
  for (const LearningChannelSpec& c : design.channels) columns.push_back(c.error_column);
  Eigen::MatrixXd errors = trial_log.Gather(columns);
  for (std::size_t i = 0; i < design.channels.size(); ++i) {
    const auto col = static_cast<Eigen::Index>(i);
    if (!errors.col(col).allFinite()) {
      throw InputError({trial_log.source(), 0, design.channels[i].error_column},
                       "holds NaN or Inf");
    }
    errors.col(col) *= design.channels[i].error_sign;
  }
  return errors;
}

std::string UpdateSummary::BriefReport() const {
  std::ostringstream out;
  out.precision(4);
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    out << "trial " << trial << " " << channels[i] << ": error rms " << error_rms(k)
        << ", peak-to-peak " << error_peak_to_peak(k) << "; next correction max |r| "
        << correction_max_abs(k) << ", change rms " << correction_change_rms(k) << "\n";
  }
  return out.str();
}

LearningState UpdateLearningState(const LearningDesign& design, const LearningState& previous,
                                  const Log& trial_log, UpdateSummary* summary) {
  const std::string mismatch = DescribeMismatch(design.Key(), previous.design);
  if (!mismatch.empty()) {
    throw InputError({"learning state", 0, "design"}, "belongs to another design: " + mismatch);
  }
  std::string why;
  if (!previous.IsValid(&why)) throw InputError({"learning state", 0, ""}, why);
  const Eigen::MatrixXd errors = ExtractErrors(design, trial_log);
  LearningState next;
  next.iteration = previous.iteration + 1;
  next.design = design.Key();
  next.corrections = design.law->Update(previous.corrections, errors);
  next.history = previous.history;
  LearningRecord record;
  record.iteration = previous.iteration;
  record.log = trial_log.source();
  record.warnings = design.warnings;
  UpdateSummary s;
  s.warnings = design.warnings;
  s.trial = previous.iteration;
  const auto c = static_cast<Eigen::Index>(design.channels.size());
  s.error_rms.resize(c);
  s.error_peak_to_peak.resize(c);
  s.correction_max_abs.resize(c);
  s.correction_change_rms.resize(c);
  for (Eigen::Index i = 0; i < c; ++i) {
    const std::string& name = design.channels[static_cast<std::size_t>(i)].name;
    s.channels.push_back(name);
    s.error_rms(i) = Rms(errors.col(i));
    s.error_peak_to_peak(i) = errors.col(i).maxCoeff() - errors.col(i).minCoeff();
    s.correction_max_abs(i) = next.corrections.col(i).cwiseAbs().maxCoeff();
    s.correction_change_rms(i) = Rms(next.corrections.col(i) - previous.corrections.col(i));
    record.error_rms[name] = s.error_rms(i);
    record.error_peak_to_peak[name] = s.error_peak_to_peak(i);
  }
  next.history.push_back(std::move(record));
  if (summary != nullptr) *summary = std::move(s);
  return next;
}

Log CorrectionsLog(const LearningDesign& design, const LearningState& state) {
  Log log = Log::WithUniformTime(design.samples, design.sample_time, 0.0, design.time_column);
  for (std::size_t i = 0; i < design.channels.size(); ++i) {
    log.AddColumn(design.channels[i].corrects, design.channels[i].unit,
                  state.corrections.col(static_cast<Eigen::Index>(i)));
  }
  return log;
}

LearningStateLaw::LearningStateLaw(const LearningDesign& design)
    : design_(design), state_(LearningState::Initial(design.Key())) {}

void LearningStateLaw::SetTrialLog(Log trial_log) { log_ = std::move(trial_log); }

design::LearningLawSummary LearningStateLaw::DoUpdate(
    const Eigen::Ref<const Eigen::MatrixXd>& /*u_j*/,
    const Eigen::Ref<const Eigen::MatrixXd>& /*e_j*/,
    const Eigen::Ref<const Eigen::MatrixXd>& /*y_j*/, Eigen::MatrixXd* u_next) {
  ILC_CHECK_ARGUMENT(log_.has_value(), "the `ilc update` law: no trial log given for trial ",
                     state_.iteration);
  state_ = UpdateLearningState(design_, state_, *log_);
  log_.reset();
  const Log corrections = CorrectionsLog(design_, state_);
  u_next->resize(design_.samples, inputs());
  for (std::size_t i = 0; i < design_.channels.size(); ++i) {
    u_next->col(static_cast<Eigen::Index>(i)) = corrections.Column(design_.channels[i].corrects);
  }
  design::LearningLawSummary s;
  s.status = design::LearningLawSummary::Status::kUpdated;
  return s;
}

UpdateSummary RunUpdate(const UpdateFiles& files) {
  std::error_code ec;
  // The corrections and the state of trial j+1 appear together or not at
  // all, and an --out folder that holds an input is refused.
  OutputFolder out(files.out, {files.design, files.log, files.state}, "--out");
  const LearningDesign design = LoadLearningDesign(files.design);
  LogReadOptions read;
  read.time_column = design.time_column;
  const Log trial_log = ReadLog(files.log, read);
  // The log is checked against the design (samples, sampling, columns)
  // before anything of the design's size is allocated.
  CheckTrialLog(design, trial_log);
  LearningState previous;
  if (files.state.empty() || !fs::exists(files.state, ec)) {
    previous = LearningState::Initial(design.Key());
  } else {
    previous = ReadLearningState(files.state);
    const std::string mismatch = DescribeMismatch(design.Key(), previous.design);
    if (!mismatch.empty()) {
      throw InputError({files.state.string(), 0, "design"},
                       "belongs to another design than " + files.design.string() + ": " + mismatch);
    }
  }
  UpdateSummary summary;
  const LearningState next = UpdateLearningState(design, previous, trial_log, &summary);
  WriteLog(out.Path("corrections.csv"), CorrectionsLog(design, next));
  WriteLearningState(out.Path("state.json"), next);
  out.Commit();
  return summary;
}

}  // namespace ilc::studies
