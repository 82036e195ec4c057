#pragma once
// Runs the built `ilc` executable (ILC_EXECUTABLE) with arguments and
// captures its exit code, standard output and standard error.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "ilc/core/atomic_file.h"

namespace ilc::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< standard output
  std::string err;  ///< standard error
};

inline std::string ShellQuote(const std::string& s) {
  std::string quoted = "'";
  for (char c : s) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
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
  for (const std::string& a : args) command += " " + ShellQuote(a);
  const auto out = dir / "stdout.txt";
  const auto err = dir / "stderr.txt";
  command += " >" + ShellQuote(out.string()) + " 2>" + ShellQuote(err.string());
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = ReadTextFile(out);
  result.err = ReadTextFile(err);
  return result;
}

}  // namespace ilc::testing
