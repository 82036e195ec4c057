#pragma once
// Runs the built `ilc` executable (ILC_EXECUTABLE) with arguments and
// captures its exit code, standard output and standard error.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "ilc/io/atomic_file.h"

namespace ilc::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< standard output
  std::string err;  ///< standard error
};

inline std::string ShellQuote(const std::string& s) {
  std::string quoted = "'";
  for (char c : s) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  quoted += '\'';
  return quoted;
}

/// A fresh, empty directory for one test's files.
inline std::filesystem::path FreshTempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("ilc_apps_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Runs `ilc args...` with stdout/stderr redirected to files in `dir`.
inline CommandResult RunIlc(const std::vector<std::string>& args,
                            const std::filesystem::path& dir) {
  std::string command = ShellQuote(ILC_EXECUTABLE);
  // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) about
  // "literal" + std::string&& here.
  for (const std::string& a : args) {
    command += ' ';
    command += ShellQuote(a);
  }
  const auto out = dir / "stdout.txt";
  const auto err = dir / "stderr.txt";
  command += " >";
  command += ShellQuote(out.string());
  command += " 2>";
  command += ShellQuote(err.string());
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = ReadTextFile(out);
  result.err = ReadTextFile(err);
  return result;
}

}  // namespace ilc::testing
