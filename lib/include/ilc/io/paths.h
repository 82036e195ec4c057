#pragma once
// Path comparisons for the rule that no output overwrites an input.

#include <filesystem>

namespace ilc {

/// True if a and b name the same file, also through links or "./" detours,
/// whether or not they exist yet.
bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

}  // namespace ilc
