#include "ilc/core/errors.h"

namespace ilc {

std::string FormatLocation(const InputLocation& location) {
  std::string out;
  if (!location.file.empty()) out += location.file;
  if (location.line > 0) {
    out += ':';
    out += std::to_string(location.line);
  }
  if (!out.empty()) out += ": ";
  if (!location.field.empty()) {
    out += "field '";
    out += location.field;
    out += "': ";
  }
  return out;
}

InputError::InputError(InputLocation location, const std::string& message)
    : std::runtime_error(FormatLocation(location) + message),
      location_(std::move(location)),
      message_(message) {}

}  // namespace ilc
