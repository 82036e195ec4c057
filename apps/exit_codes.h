#pragma once
// The exit codes of every `ilc` command, defined once (docs/exit-codes.md
// holds the same table). main.cpp maps each exception type to its code.
//
//   0  success
//   1  bad input or usage: an unknown command or option, a bad option value,
//      a configuration or log that cannot be read or is invalid
//      (ilc::InputError, std::invalid_argument, CLI11's parse errors)
//   2  the computation failed or diverged (ilc::ComputationError, thrown
//      after the outputs recording the failure are written; out of memory)
//   3  an output could not be written (ilc::OutputError, a folder that
//      cannot be created)

namespace ilc::app {

enum class ExitCode : int {
  kSuccess = 0,
  kBadInput = 1,
  kComputationFailed = 2,
  kOutputNotWritten = 3,
};

constexpr int ToInt(ExitCode code) { return static_cast<int>(code); }

}  // namespace ilc::app
