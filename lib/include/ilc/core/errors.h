#pragma once
// Errors for bad input and misuse.
//
// Misuse of an API (wrong sizes, NaN where a number is needed, an unstable
// model where a stable one is required) throws std::invalid_argument with
// the sizes and a hint. Bad input read from a file (logs, configuration,
// parameter files) throws ilc::InputError, which names the file, line and
// column or field so the user can find the fault. An optimiser that fails
// is not an exception: it is an outcome in that solver's Summary.

#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ilc {

/// Where in a user's file a fault is. Empty/zero members are unknown and
/// left out of the message.
struct InputLocation {
  std::string file;    ///< path as the user gave it
  std::size_t line = 0;    ///< 1-based line number, 0 if unknown
  std::string field;   ///< column name or configuration key, e.g. "law.Q"
};

/// Bad content in a user's file. what() reads
/// "<file>:<line>: field '<field>': <message>".
class InputError : public std::runtime_error {
 public:
  InputError(InputLocation location, const std::string& message);
  const InputLocation& location() const { return location_; }
  /// The message without the location prefix.
  const std::string& message() const { return message_; }

 private:
  InputLocation location_;
  std::string message_;
};

/// Formats "<file>:<line>: field '<field>': " for the parts that are known.
std::string FormatLocation(const InputLocation& location);

namespace internal {
template <typename... Args>
std::string Concat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

/// The failing branch of a Validate(std::string* why) check: stores the
/// message in *why (unless why is null) and returns false, so that a check
/// reads `if (!ok) return Fail(why, "...");`.
inline bool Fail(std::string* why, const std::string& message) {
  if (why != nullptr) *why = message;
  return false;
}
}  // namespace internal

}  // namespace ilc

/// Throws std::invalid_argument with the streamed message unless cond holds.
/// Use for API misuse: ILC_CHECK_ARGUMENT(A.rows() == A.cols(), "A must be
/// square, got ", A.rows(), "x", A.cols()).
#define ILC_CHECK_ARGUMENT(cond, ...)                                       \
  do {                                                                      \
    if (!(cond)) {                                                          \
      throw std::invalid_argument(::ilc::internal::Concat(__VA_ARGS__));    \
    }                                                                       \
  } while (false)
