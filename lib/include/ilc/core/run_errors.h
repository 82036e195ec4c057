#pragma once
// How a run ends when it does not succeed, beyond a bad input
// (ilc::InputError, errors.h): an output that cannot be written, or a
// computation that failed. The `ilc` command maps each to its exit code
// (docs/exit-codes.md).

#include <stdexcept>

namespace ilc {

/// An output file or folder that cannot be written (no permission, disk
/// full, a file where a folder must be); what() names the path. The `ilc`
/// command exits 3 for it.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A computation that failed or diverged (a solver's failure status, a
/// non-finite or exploding error), thrown after the outputs that record the
/// failure are written. The `ilc` command exits 2 for it.
class ComputationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ilc
