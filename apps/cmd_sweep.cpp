// `ilc sweep SPEC --out DIR [--workers N] [--scheduler ADDRESS] [--quiet]`:
// a grid or Monte Carlo sweep of lti, simulate, reproduce-paper or compare
// on Dask (docs/python.md). A thin front end: it runs the Python package's
// sweep (`python3 -m ilc sweep ...`, python/ilc/sweep.py) with the package
// found beside this executable (the build tree's build/python, or the
// installed <prefix>/lib/python3*/dist-packages) on PYTHONPATH, and exits
// with the sweep's code (0, 1 bad input, 2 a point failed, 3 output not
// written).
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "exit_codes.h"

namespace ilc::app {
namespace {
namespace fs = std::filesystem;

struct SweepOptions {
  std::string spec;
  std::string out;
  int workers = 0;
  std::string scheduler;
  bool quiet = false;
};

#ifdef ILC_PYTHON_EXECUTABLE
// The folder holding the ilc package: build/python beside build/apps/ilc,
// or <prefix>/<install dir> beside <prefix>/bin/ilc.
fs::path PackageFolder() {
  const fs::path exe = ExecutablePath();
  const std::vector<fs::path> candidates = {
      exe.parent_path().parent_path() / "python",
      exe.parent_path().parent_path() / ILC_PYTHON_INSTALL_DIR,
  };
  std::error_code ec;
  for (const fs::path& c : candidates) {
    if (fs::exists(c / "ilc" / "__init__.py", ec)) return c;
  }
  throw std::runtime_error("the Python package ilc was not found beside " + exe.string() +
                           " (looked in " + candidates[0].string() + " and " +
                           candidates[1].string() + ")");
}
#endif

int RunSweep(const SweepOptions& o) {
#ifndef ILC_PYTHON_EXECUTABLE
  (void)o;
  throw std::runtime_error(
      "this ilc was built without the Python package (pybind11 not found); install "
      "pybind11-dev and python3-distributed (scripts/setup.sh) and build again");
#else
  const fs::path folder = PackageFolder();
  std::vector<std::string> args = {ILC_PYTHON_EXECUTABLE, "-m", "ilc", "sweep", o.spec,
                                   "--out", o.out};
  if (o.workers > 0) args.insert(args.end(), {"--workers", std::to_string(o.workers)});
  if (!o.scheduler.empty()) args.insert(args.end(), {"--scheduler", o.scheduler});
  if (o.quiet) args.emplace_back("--quiet");
  std::string path = folder.string();
  if (const char* existing = std::getenv("PYTHONPATH"); existing && *existing) {
    path += std::string(":") + existing;
  }
  std::cout.flush();
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error(std::string("cannot start python: ") + strerror(errno));
  if (child == 0) {
    setenv("PYTHONPATH", path.c_str(), 1);
    setenv("OPENBLAS_NUM_THREADS", "1", 0);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::cerr << "ilc sweep: error: cannot run " << args[0] << ": " << strerror(errno) << "\n";
    _exit(ToInt(ExitCode::kComputationFailed));
  }
  int status = 0;
  while (waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waiting for python: " + std::string(strerror(errno)));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return ToInt(ExitCode::kComputationFailed);  // killed by a signal
#endif
}

}  // namespace

void RegisterSweepCommand(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Run a grid or Monte Carlo sweep of lti, simulate, reproduce-paper or compare on Dask "
      "(a local cluster or --scheduler): DIR/points/*.json, DIR/table.csv, DIR/sweep.png; "
      "resumes a sweep stopped in DIR");
  cmd->add_option("spec", o->spec, "Sweep specification (YAML or JSON, docs/python.md)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", o->out, "Output directory (resumed if it holds this sweep)")
      ->required();
  cmd->add_option("--workers", o->workers,
                  "Worker processes of the local cluster (default: one per core)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--scheduler", o->scheduler,
                  "Address of an existing Dask scheduler (tcp://host:port) instead of a local "
                  "cluster");
  cmd->add_flag("--quiet,-q", o->quiet, "No progress on stderr");
  cmd->callback([o] {
    const int code = RunSweep(*o);
    if (code != 0) throw ExitStatus{code};
  });
}

}  // namespace ilc::app
