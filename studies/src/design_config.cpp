#include "design_config.h"

#include <array>
#include <cctype>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "ilc/core/errors.h"

namespace ilc::studies {

std::string WithoutApiPrefix(const std::string& text) {
  // A name: letters, digits, '_', '.' and "::" ("LiftedSystem::Apply").
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (std::isalnum(c) || c == '_' || c == '.') {
      ++i;
    } else if (text.compare(i, 2, "::") == 0) {
      i += 2;
    } else {
      break;
    }
  }
  if (i == 0 || !std::isupper(static_cast<unsigned char>(text[0]))) return text;
  if (text.compare(i, 2, ": ") == 0) return text.substr(i + 2);
  if (text.compare(i, 2, " (") == 0) {
    const std::size_t close = text.find(')', i);
    if (close != std::string::npos && text.compare(close, 3, "): ") == 0) {
      return text.substr(i + 2, close - i - 2) + ": " + text.substr(close + 3);
    }
  }
  return text;
}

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
    options.order = node.Get<int>("order", defaults.order);
    options.cutoff_hz = node.Get<double>("cutoff_hz", defaults.cutoff_hz);
  } else if (options.kind == QFilterKind::kContinuous) {
    options.numerator = node.Get<Eigen::VectorXd>("numerator");
    options.denominator = node.Get<Eigen::VectorXd>("denominator");
  }
  options.zero_phase = node.Get("zero_phase", defaults.zero_phase);
  options.pad_type = node.GetEnum("pad", kPadTypeNames, defaults.pad_type);
  // Every condition is QFilterOptions::IsValid's; the error points at the
  // key of the field it names.
  std::string why, field;
  if (!options.IsValid(sample_time, &why, &field)) {
    throw node.Has(field) ? node[field].Error(why) : node.Error(why);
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

namespace {

// One key of the `solver:` map: its section and name, and how it is read
// into and written from its field of NormOptimalOptions.
struct SolverKey {
  std::string_view section, key;
  void (*read)(const ConfigNode& node, NormOptimalOptions* options);
  nlohmann::json (*write)(const NormOptimalOptions& options);
};

template <auto Field>
constexpr SolverKey Key(std::string_view section, std::string_view key) {
  return {section, key,
          [](const ConfigNode& node, NormOptimalOptions* options) {
            using T = std::remove_reference_t<decltype(options->*Field)>;
            if constexpr (std::is_same_v<T, Eigen::Index>) {
              options->*Field = node.As<int>();
            } else {
              options->*Field = node.As<T>();
            }
          },
          [](const NormOptimalOptions& options) { return nlohmann::json(options.*Field); }};
}

constexpr std::array kSolverKeys{
    Key<&NormOptimalOptions::riccati_stationary_tolerance>("riccati", "stationary_tolerance"),
    Key<&NormOptimalOptions::riccati_pack_min_bytes>("riccati", "pack_min_bytes"),
    Key<&NormOptimalOptions::cholmod_penalty>("cholmod", "penalty"),
    Key<&NormOptimalOptions::cholmod_tolerance>("cholmod", "tolerance"),
    Key<&NormOptimalOptions::cholmod_max_refinements>("cholmod", "max_refinements"),
    Key<&NormOptimalOptions::max_dense_entries>("dense", "max_entries"),
    Key<&NormOptimalOptions::ipm_tolerance>("ipm", "tolerance"),
    Key<&NormOptimalOptions::ipm_max_iterations>("ipm", "max_iterations"),
    Key<&NormOptimalOptions::ipm_warm_start>("ipm", "warm_start"),
    Key<&NormOptimalOptions::ipopt_tolerance>("ipopt", "tolerance"),
    Key<&NormOptimalOptions::ipopt_max_iterations>("ipopt", "max_iterations"),
    Key<&NormOptimalOptions::ipopt_warm_start>("ipopt", "warm_start"),
    Key<&NormOptimalOptions::ipopt_mehrotra>("ipopt", "mehrotra"),
    Key<&NormOptimalOptions::ipopt_print_level>("ipopt", "print_level"),
    Key<&NormOptimalOptions::ipopt_block_samples>("ipopt", "block_samples"),
    Key<&NormOptimalOptions::ipopt_linear_solver>("ipopt", "linear_solver"),
};
constexpr std::array<std::string_view, 5> kSolverSections{"riccati", "cholmod", "dense", "ipm",
                                                          "ipopt"};

// Throws at `node` if *options became invalid by the key just read.
void CheckAt(const ConfigNode& node, const NormOptimalOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw node.Error(why);
}

}  // namespace

void ParseSolverOptions(const ConfigNode& node, NormOptimalOptions* options) {
  ILC_CHECK_ARGUMENT(options != nullptr, "ParseSolverOptions: options is null");
  node.RequireOnlyKeys(std::vector<std::string>(kSolverSections.begin(), kSolverSections.end()));
  // Validated after every key: the options are valid before it, so the key
  // that makes them invalid is the one to point at.
  CheckAt(node, *options);
  for (const std::string_view section : kSolverSections) {
    const std::string name(section);
    if (!node.Has(name)) continue;
    const ConfigNode block = node[name];
    std::vector<std::string> allowed;
    for (const SolverKey& k : kSolverKeys) {
      if (k.section == section) allowed.emplace_back(k.key);
    }
    if (section == "ipopt") allowed.emplace_back("options");
    block.RequireOnlyKeys(allowed);
    for (const SolverKey& k : kSolverKeys) {
      const std::string key(k.key);
      if (k.section != section || !block.Has(key)) continue;
      k.read(block[key], options);
      CheckAt(block[key], *options);
    }
    if (section == "ipopt" && block.Has("options")) {
      const ConfigNode extra = block["options"];
      if (!extra.IsMap()) throw extra.Error("expected a map of Ipopt option names to values");
      for (const std::string& option : extra.Keys()) {
        options->ipopt_options[option] = extra[option].As<std::string>();
        CheckAt(extra[option], *options);
      }
    }
  }
}

nlohmann::json SolverOptionsJson(const NormOptimalOptions& options) {
  nlohmann::json j = nlohmann::json::object();
  for (const SolverKey& k : kSolverKeys) j[std::string(k.section)][std::string(k.key)] = k.write(options);
  nlohmann::json extra = nlohmann::json::object();
  for (const auto& [name, value] : options.ipopt_options) extra[name] = value;
  j["ipopt"]["options"] = extra;
  return j;
}

}  // namespace ilc::studies
