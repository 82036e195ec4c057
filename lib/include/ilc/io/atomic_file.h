#pragma once
// Writing outputs whole or not at all.
//
// Every file the toolkit writes (logs, summaries, learning state, parameter
// files, plots' data) goes through WriteFileAtomically: the content is
// written to a temporary file in the same directory and renamed over the
// destination only after it was written and flushed without error, so a
// crash or a full disk never leaves a half-written file and never destroys
// the previous version.

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace ilc {

/// Writes `path` through `writer`, atomically (temporary file + rename).
/// Creates missing parent directories.
/// @throws std::runtime_error naming the path if the file cannot be written
///         or `writer` throws (the destination is then left untouched).
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& writer);

/// Same for a whole string.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

/// Reads a whole text file. @throws std::runtime_error naming the path.
std::string ReadTextFile(const std::filesystem::path& path);

}  // namespace ilc
