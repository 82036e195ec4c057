#include "design_config.h"

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "ilc/core/errors.h"

namespace ilc::studies {

using namespace ::ilc::design;

PlantInverseOptions ParseInversionOptions(const ConfigNode& node) {
  const PlantInverseOptions defaults;
  PlantInverseOptions options;
  options.method = node.GetEnum("inversion", kInversionMethodNames, defaults.method);
  if (node.Has("cancellable_zero_radius")) {
    const double radius = node["cancellable_zero_radius"].AsInRange(0.0, 1.0);
    if (!(radius > 0.0)) throw node["cancellable_zero_radius"].Error("must be in (0, 1], got 0");
    options.cancellable_zero_radius = radius;
  }
  options.extension = node.GetEnum("extension", kEndExtensionNames, defaults.extension);
  return options;
}

nlohmann::json InversionOptionsJson(const PlantInverseOptions& options) {
  nlohmann::json j = nlohmann::json::object();
  j["inversion"] = NameOf(kInversionMethodNames, options.method);
  j["cancellable_zero_radius"] = options.cancellable_zero_radius;
  j["extension"] = NameOf(kEndExtensionNames, options.extension);
  return j;
}

QFilterOptions ParseQFilterOptions(const ConfigNode& node, double sample_time) {
  node.RequireOnlyKeys(
      {"type", "order", "cutoff_hz", "numerator", "denominator", "zero_phase", "pad"});
  const QFilterOptions defaults;
  QFilterOptions options;
  options.kind = node.GetEnum("type", kQFilterKindNames);
  if (options.kind == QFilterKind::kButterworth) {
    options.order = node.GetInRange<int>("order", 1, 20, defaults.order);
    options.cutoff_hz = node.GetPositive<double>("cutoff_hz", defaults.cutoff_hz);
    if (!(options.cutoff_hz < 0.5 / sample_time)) {
      throw node["cutoff_hz"].Error(::ilc::internal::Concat("must be below the Nyquist frequency ",
                                                            0.5 / sample_time, " Hz"));
    }
  } else if (options.kind == QFilterKind::kContinuous) {
    options.numerator = node.Get<Eigen::VectorXd>("numerator");
    options.denominator = node.Get<Eigen::VectorXd>("denominator");
  }
  options.zero_phase = node.Get("zero_phase", defaults.zero_phase);
  options.pad_type = node.GetEnum("pad", kPadTypeNames, defaults.pad_type);
  std::string why;
  if (!options.IsValid(&why)) throw node.Error(why);
  try {
    const QFilter check(options, sample_time);
  } catch (const std::invalid_argument& e) {
    throw node.Error(e.what());
  }
  return options;
}

nlohmann::json QFilterOptionsJson(const QFilterOptions& options) {
  nlohmann::json j = nlohmann::json::object();
  j["type"] = NameOf(kQFilterKindNames, options.kind);
  if (options.kind == QFilterKind::kNone) return j;
  if (options.kind == QFilterKind::kButterworth) {
    j["order"] = options.order;
    j["cutoff_hz"] = options.cutoff_hz;
  } else if (options.kind == QFilterKind::kContinuous) {
    j["numerator"] = std::vector<double>(options.numerator.begin(), options.numerator.end());
    j["denominator"] = std::vector<double>(options.denominator.begin(), options.denominator.end());
  }
  j["zero_phase"] = options.zero_phase;
  j["pad"] = NameOf(kPadTypeNames, options.pad_type);
  return j;
}

}  // namespace ilc::studies
