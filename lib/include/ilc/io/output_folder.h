#pragma once
// An output folder replaced whole or not at all.
//
// A command that writes a set of files into DIR (--out DIR) writes them
// into a staging folder beside it (DIR's parent, ".<name>.staging-<pid>")
// and, once every file is written, swaps the two folders with one
// rename(2) (renameat2 RENAME_EXCHANGE when DIR exists, a plain rename
// when it does not), then removes the old contents. Whatever happens before
// the swap (an error, a full disk, kill -9), DIR holds exactly its previous
// contents; after it, exactly the new ones. A staging folder left behind by
// a killed run is removed by the next run into the same DIR.
//
// It also enforces that nothing the user gave is overwritten: the inputs
// of the command (configs, logs, parameter files, states) may not lie in
// DIR, compared by file identity (links and "./" detours included), since
// replacing DIR would remove them.
//
//   OutputFolder out(options.out, {config_path, log_path}, "--out");
//   WriteLog(out.Path("log.csv"), log);   // into the staging folder
//   ...
//   out.Commit();                          // DIR now holds the new set

#include <filesystem>
#include <string>
#include <vector>

namespace ilc {

class OutputFolder {
 public:
  /// Creates the staging folder beside `target`. `option` names the
  /// setting in messages ("--out", "out").
  /// @throws std::invalid_argument naming the option if `target` is empty,
  ///         exists and is not a folder, or holds (or is) one of `inputs`;
  ///         ilc::OutputError (ilc/core/run_errors.h) if the staging folder cannot be created.
  OutputFolder(std::filesystem::path target, const std::vector<std::filesystem::path>& inputs,
               std::string option = "--out");
  /// The constructor's checks of `target` and `inputs` alone, without
  /// creating anything: for a command to refuse a bad --out before a long
  /// computation. @throws std::invalid_argument as the constructor.
  static void CheckTarget(const std::filesystem::path& target,
                          const std::vector<std::filesystem::path>& inputs,
                          const std::string& option = "--out");
  /// Removes the staging folder unless Commit succeeded.
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  /// The folder the outputs are written into before Commit.
  const std::filesystem::path& staging() const { return staging_; }
  /// staging() / name.
  std::filesystem::path Path(const std::string& name) const { return staging_ / name; }
  /// The folder named by the user.
  const std::filesystem::path& target() const { return target_; }

  /// Swaps the staging folder in for the target and removes the previous
  /// contents. @throws ilc::OutputError naming the target if the swap
  /// fails (the target then keeps its previous contents).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  std::string option_;
  bool committed_ = false;
};

/// True if `path` is `folder` or lies inside it, by file identity (links
/// and relative detours resolved; `path` need not exist).
bool IsInside(const std::filesystem::path& path, const std::filesystem::path& folder);

}  // namespace ilc
