#include "ilc/io/output_folder.h"

#include "ilc/core/run_errors.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace ilc {
namespace fs = std::filesystem;
namespace {

std::string StagingPrefix(const fs::path& target) {
  std::string prefix(1, '.');
  prefix += target.filename().string();
  prefix += ".staging-";
  return prefix;
}

// Removes staging folders of earlier runs into the same target whose
// process is gone (kill -9 before their swap).
void RemoveStaleStaging(const fs::path& target) {
  std::error_code ec;
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string prefix = StagingPrefix(target);
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    const std::string pid_text = rest.substr(0, rest.find('-'));
    char* parsed_end = nullptr;
    const long pid = std::strtol(pid_text.c_str(), &parsed_end, 10);
    if (parsed_end == pid_text.c_str() || pid <= 0) continue;
    if (pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM) continue;  // still running
    std::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

}  // namespace

bool IsInside(const fs::path& path, const fs::path& folder) {
  std::error_code ec;
  const fs::path f = fs::weakly_canonical(folder, ec);
  if (ec) return false;
  fs::path p = fs::weakly_canonical(path, ec);
  if (ec) return false;
  for (;;) {
    if (p == f) return true;
    std::error_code eq;
    if (fs::exists(p, eq) && fs::exists(f, eq) && fs::equivalent(p, f, eq)) return true;
    if (!p.has_relative_path()) return false;
    const fs::path parent = p.parent_path();
    if (parent == p) return false;
    p = parent;
  }
}

void OutputFolder::CheckTarget(const fs::path& target, const std::vector<fs::path>& inputs,
                               const std::string& option) {
  if (target.empty()) throw std::invalid_argument(option + ": no output folder given");
  const fs::path folder = target.has_filename() ? target : target.parent_path();
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    throw std::invalid_argument(option + " " + folder.string() +
                                " exists and is not a folder; give a folder name");
  }
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    if (IsInside(input, folder)) {
      throw std::invalid_argument(option + " " + folder.string() + " holds the input " +
                                  input.string() +
                                  ", which writing the new results there would remove; choose "
                                  "another output folder");
    }
  }
}

OutputFolder::OutputFolder(fs::path target, const std::vector<fs::path>& inputs,
                           std::string option)
    : target_(std::move(target)), option_(std::move(option)) {
  CheckTarget(target_, inputs, option_);
  // "out/" and "out" are the same folder; the staging folder goes beside it.
  if (!target_.has_filename()) target_ = target_.parent_path();
  std::error_code ec;
  const fs::path parent = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  fs::create_directories(parent, ec);
  if (ec) {
    throw OutputError(option_ + " " + target_.string() + ": cannot create the folder " +
                             parent.string() + ": " + ec.message());
  }
  RemoveStaleStaging(target_);
  for (int attempt = 0;; ++attempt) {
    staging_ = parent / (StagingPrefix(target_) + std::to_string(::getpid()) + "-" +
                         std::to_string(attempt));
    if (fs::create_directory(staging_, ec)) break;
    if (ec || attempt > 1000) {
      throw OutputError(option_ + " " + target_.string() +
                               ": cannot create the staging folder " + staging_.string() + ": " +
                               (ec ? ec.message() : std::string("exists")));
    }
  }
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void OutputFolder::Commit() {
  if (committed_) return;
  std::error_code ec;
  if (fs::exists(target_, ec)) {
    // One atomic exchange: at every instant target_ is the old or the new folder.
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      throw OutputError(option_ + " " + target_.string() +
                               ": cannot replace the folder: " + std::strerror(errno) +
                               " (its previous contents are unchanged)");
    }
    committed_ = true;
    fs::remove_all(staging_, ec);  // now the previous contents
    return;
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    throw OutputError(option_ + " " + target_.string() + ": cannot create the folder: " +
                             ec.message());
  }
  committed_ = true;
}

}  // namespace ilc
