#include "design_config.h"

#include <stdexcept>
#include <string>

#include "ilc/core/errors.h"

namespace ilc::studies {

using namespace ::ilc::design;

PlantInverseOptions ParseInversionOptions(const ConfigNode& node) {
  PlantInverseOptions options;
  const std::string method =
      node.GetChoice("inversion", {"zpetc", "stable_inversion", "exact"}, "zpetc");
  options.method = method == "zpetc"              ? InversionMethod::kZpetc
                   : method == "stable_inversion" ? InversionMethod::kStableInversion
                                                  : InversionMethod::kExact;
  if (node.Has("cancellable_zero_radius")) {
    const double radius = node["cancellable_zero_radius"].AsInRange(0.0, 1.0);
    if (!(radius > 0.0)) throw node["cancellable_zero_radius"].Error("must be in (0, 1], got 0");
    options.cancellable_zero_radius = radius;
  }
  const std::string extension =
      node.GetChoice("extension", {"odd_reflection", "hold", "zero"}, "odd_reflection");
  options.extension = extension == "odd_reflection" ? EndExtension::kOddReflection
                      : extension == "hold"         ? EndExtension::kHold
                                                    : EndExtension::kZero;
  return options;
}

QFilterOptions ParseQFilterOptions(const ConfigNode& node, double sample_time,
                                   std::optional<double> default_cutoff_hz) {
  node.RequireOnlyKeys(
      {"type", "order", "cutoff_hz", "numerator", "denominator", "zero_phase", "pad"});
  QFilterOptions options;
  const std::string type = node.GetChoice("type", {"butterworth", "continuous", "none"});
  options.kind = type == "butterworth"  ? QFilterKind::kButterworth
                 : type == "continuous" ? QFilterKind::kContinuous
                                        : QFilterKind::kNone;
  if (options.kind == QFilterKind::kButterworth) {
    options.order = node.GetInRange<int>("order", 1, 20, 5);
    options.cutoff_hz = default_cutoff_hz
                            ? node.GetPositive<double>("cutoff_hz", *default_cutoff_hz)
                            : node.GetPositive<double>("cutoff_hz");
    if (!(options.cutoff_hz < 0.5 / sample_time)) {
      throw node["cutoff_hz"].Error(::ilc::internal::Concat("must be below the Nyquist frequency ",
                                                            0.5 / sample_time, " Hz"));
    }
  } else if (options.kind == QFilterKind::kContinuous) {
    options.numerator = node.Get<Eigen::VectorXd>("numerator");
    options.denominator = node.Get<Eigen::VectorXd>("denominator");
  }
  options.zero_phase = node.Get("zero_phase", true);
  const std::string pad = node.GetChoice("pad", {"constant", "odd", "even", "none"}, "constant");
  options.pad_type = pad == "constant" ? PadType::kConstant
                     : pad == "odd"    ? PadType::kOdd
                     : pad == "even"   ? PadType::kEven
                                       : PadType::kNone;
  std::string why;
  if (!options.IsValid(&why)) throw node.Error(why);
  try {
    const QFilter check(options, sample_time);
  } catch (const std::invalid_argument& e) {
    throw node.Error(e.what());
  }
  return options;
}

}  // namespace ilc::studies
