#pragma once
// Option checks with short messages ("--duration: expected a number > 0,
// got '-3'"; CLI11's own ranges print their bounds up to DBL_MAX in full).

#include <CLI/CLI.hpp>
#include <cmath>
#include <functional>
#include <string>

namespace ilc::app {

/// Accepts a whole-text number for which `accept` holds; otherwise
/// "expected <expectation>, got '<text>'". `label` is shown in --help.
inline CLI::Validator NumberCheck(std::function<bool(double)> accept, std::string expectation,
                                  std::string label) {
  return CLI::Validator(
      [accept = std::move(accept),
       expectation = std::move(expectation)](std::string& text) -> std::string {
        double value = 0.0;
        std::size_t used = 0;
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == text.size() && used > 0 && std::isfinite(value) && accept(value)) return "";
        return "expected " + expectation + ", got '" + text + "'";
      },
      std::move(label));
}

/// "--duration: expected a number > 0, got '-3'".
inline CLI::Validator Positive(const std::string& what) {
  return NumberCheck([](double v) { return v > 0.0; }, what + " > 0", "X>0");
}

inline CLI::Validator NonNegative(const std::string& what) {
  return NumberCheck([](double v) { return v >= 0.0; }, what + " >= 0", "X>=0");
}

inline CLI::Validator JointNumber() {
  return NumberCheck([](double v) { return v == std::floor(v) && v >= 1 && v <= 6; },
                     "a joint number in 1..6", "1..6");
}

}  // namespace ilc::app
