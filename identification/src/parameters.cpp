#include "ilc/identification/parameters.h"

#include <cmath>

#include "ilc/core/errors.h"

namespace ilc::identification {

bool ParameterSpec::IsValid(std::string* why) const {
  auto fail = [&](const std::string& what) {
    if (why != nullptr) *why = "parameter '" + name + "': " + what;
    return false;
  };
  if (name.empty()) {
    if (why != nullptr) *why = "parameter with an empty name";
    return false;
  }
  if (std::isnan(lower) || std::isnan(upper)) return fail("bounds must not be NaN");
  if (lower > upper) {
    return fail(::ilc::internal::Concat("lower bound ", lower, " > upper bound ", upper));
  }
  if (!std::isfinite(initial)) return fail(::ilc::internal::Concat("initial value ", initial, " is not finite"));
  if (initial < lower || initial > upper) {
    return fail(::ilc::internal::Concat("initial value ", initial, " outside the bounds [", lower, ", ",
                                 upper, "]"));
  }
  if (prior.has_value()) {
    if (!std::isfinite(prior->mean)) return fail("prior mean must be finite");
    if (!(prior->std > 0.0) || !std::isfinite(prior->std)) {
      return fail(::ilc::internal::Concat("prior std must be finite and > 0, got ", prior->std));
    }
  }
  if (!(scale >= 0.0) || !std::isfinite(scale)) {
    return fail(::ilc::internal::Concat("scale must be finite and >= 0, got ", scale));
  }
  return true;
}

double ParameterSpec::EffectiveScale() const {
  if (scale > 0.0) return scale;
  if (initial != 0.0) return std::abs(initial);
  if (prior.has_value() && prior->mean != 0.0) return std::abs(prior->mean);
  const double span = upper - lower;
  if (std::isfinite(span) && span > 0.0) return span;
  return 1.0;
}

ParameterSet::ParameterSet(std::vector<ParameterSpec> specs) {
  for (auto& s : specs) Add(std::move(s));
}

void ParameterSet::Add(ParameterSpec spec) {
  ILC_CHECK_ARGUMENT(IndexOf(spec.name) < 0, "parameter '", spec.name, "' is defined twice");
  specs_.push_back(std::move(spec));
}

const ParameterSpec& ParameterSet::at(int i) const {
  ILC_CHECK_ARGUMENT(i >= 0 && i < size(), "parameter index ", i, " out of range [0, ", size(),
                     ")");
  return specs_[static_cast<std::size_t>(i)];
}

ParameterSpec& ParameterSet::at(int i) {
  return const_cast<ParameterSpec&>(static_cast<const ParameterSet&>(*this).at(i));
}

int ParameterSet::IndexOf(std::string_view name) const {
  for (int i = 0; i < size(); ++i) {
    if (specs_[static_cast<std::size_t>(i)].name == name) return i;
  }
  return -1;
}

const ParameterSpec& ParameterSet::at(std::string_view name) const {
  const int i = IndexOf(name);
  if (i < 0) {
    std::string known;
    for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
    throw std::invalid_argument(
        ::ilc::internal::Concat("unknown parameter '", name, "'; the model has: ", known));
  }
  return specs_[static_cast<std::size_t>(i)];
}

ParameterSpec& ParameterSet::at(std::string_view name) {
  return const_cast<ParameterSpec&>(static_cast<const ParameterSet&>(*this).at(name));
}

Eigen::VectorXd ParameterSet::InitialValues() const {
  Eigen::VectorXd v(size());
  for (int i = 0; i < size(); ++i) v[i] = specs_[static_cast<std::size_t>(i)].initial;
  return v;
}

void ParameterSet::SetInitialValues(const Eigen::Ref<const Eigen::VectorXd>& values) {
  ILC_CHECK_ARGUMENT(values.size() == size(), "expected ", size(), " parameter values, got ",
                     values.size());
  for (int i = 0; i < size(); ++i) specs_[static_cast<std::size_t>(i)].initial = values[i];
}

Eigen::VectorXd ParameterSet::Scales() const {
  Eigen::VectorXd v(size());
  for (int i = 0; i < size(); ++i) v[i] = specs_[static_cast<std::size_t>(i)].EffectiveScale();
  return v;
}

std::vector<int> ParameterSet::FreeIndices() const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    if (!specs_[static_cast<std::size_t>(i)].fixed) out.push_back(i);
  }
  return out;
}

std::vector<int> ParameterSet::PriorIndices() const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    if (specs_[static_cast<std::size_t>(i)].prior.has_value()) out.push_back(i);
  }
  return out;
}

bool ParameterSet::IsValid(std::string* why) const {
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    if (!specs_[i].IsValid(why)) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (specs_[j].name == specs_[i].name) {
        if (why != nullptr) *why = "parameter '" + specs_[i].name + "' is defined twice";
        return false;
      }
    }
  }
  return true;
}

void ParameterSet::Validate() const {
  std::string why;
  if (!IsValid(&why)) throw std::invalid_argument(why);
}

}  // namespace ilc::identification
