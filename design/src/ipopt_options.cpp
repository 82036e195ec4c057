#include "ipopt_options.h"

// The check of an Ipopt option's name and value against Ipopt's registry
// (CheckIpoptOption), apart from the backend that solves with Ipopt
// (ipopt_backend.cpp): a configuration is validated without the solver.
#include <IpIpoptApplication.hpp>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "ilc/design/norm_optimal.h"

namespace ilc::design::internal {

const Ipopt::SmartPtr<Ipopt::RegisteredOptions>& IpoptRegistry() {
  static const Ipopt::SmartPtr<Ipopt::RegisteredOptions> registry = [] {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    return app->RegOptions();
  }();
  return registry;
}

bool ParseNumber(const std::string& text, double* value) {
  const char* begin = text.c_str();
  char* end = nullptr;
  *value = std::strtod(begin, &end);
  return !text.empty() && end == begin + text.size() && std::isfinite(*value);
}
bool ParseInteger(const std::string& text, int* value) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), *value);
  return !text.empty() && error == std::errc() && end == text.data() + text.size();
}

}  // namespace ilc::design::internal

namespace ilc::design {

bool CheckIpoptOption(const std::string& name, const std::string& value, std::string* why) {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  const Ipopt::SmartPtr<const Ipopt::RegisteredOption> option =
      internal::IpoptRegistry()->GetOption(name);
  if (!Ipopt::IsValid(option)) return fail("Ipopt has no option '" + name + "'");
  std::ostringstream range;
  double number = 0.0;
  int integer = 0;
  switch (option->Type()) {
    case Ipopt::OT_Number:
      if (option->HasLower()) range << (option->LowerStrict() ? " > " : " >= ") << option->LowerNumber();
      if (option->HasUpper()) range << (option->UpperStrict() ? " < " : " <= ") << option->UpperNumber();
      if (!internal::ParseNumber(value, &number) || !option->IsValidNumberSetting(number)) {
        return fail("Ipopt option '" + name + "' expects a number" + range.str() + ", got '" +
                    value + "'");
      }
      return true;
    case Ipopt::OT_Integer:
      if (option->HasLower()) range << " >= " << option->LowerInteger();
      if (option->HasUpper()) range << " <= " << option->UpperInteger();
      if (!internal::ParseInteger(value, &integer) || !option->IsValidIntegerSetting(integer)) {
        return fail("Ipopt option '" + name + "' expects an integer" + range.str() + ", got '" +
                    value + "'");
      }
      return true;
    default:
      if (!option->IsValidStringSetting(value)) {
        return fail("Ipopt option '" + name + "' does not take the value '" + value +
                    "' (see Ipopt's documentation of the option for its values)");
      }
      return true;
  }
}

}  // namespace ilc::design
