// `ilc version`: the toolkit's version, the versions of the numerical
// libraries it was built with (or, where the library can tell, runs with)
// and the BLAS/LAPACK libraries actually loaded, so a user can see that
// OpenBLAS and not the reference BLAS or ATLAS is in use.
#include <ceres/version.h>
#include <cholmod.h>
#include <coin/IpoptConfig.h>
#include <dlfcn.h>
#include <nlopt.h>

#include <Eigen/Core>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"

namespace ilc::app {
namespace {

// Shared objects mapped into this process whose file name starts with one
// of the given library names, in load order, without repeats.
std::vector<std::string> LoadedLibraries(const std::vector<std::string>& stems) {
  std::vector<std::string> found;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    const std::string file = path.substr(path.rfind('/') + 1);
    const bool match = std::any_of(stems.begin(), stems.end(), [&](const std::string& stem) {
      return file.rfind(stem, 0) == 0;
    });
    if (match && std::find(found.begin(), found.end(), path) == found.end()) {
      found.push_back(path);
    }
  }
  return found;
}

std::string Implementation(const std::string& path) {
  if (path.find("openblas") != std::string::npos) return "OpenBLAS";
  // libf77blas is ATLAS's Fortran interface.
  if (path.find("atlas") != std::string::npos || path.find("libf77blas") != std::string::npos) {
    return "ATLAS";
  }
  if (path.find("mkl") != std::string::npos) return "Intel MKL";
  if (path.find("blis") != std::string::npos) return "BLIS";
  return "reference (netlib)";
}

// "BLAS: OpenBLAS (<its configuration>) /path/libblas.so.3": the library
// the dynamic linker binds `symbol` to, i.e. the one every call goes to.
void PrintProvider(const std::string& kind, const char* symbol) {
  std::cout << kind << ": ";
  void* address = dlsym(RTLD_DEFAULT, symbol);
  Dl_info info{};
  if (address == nullptr || dladdr(address, &info) == 0 || info.dli_fname == nullptr) {
    std::cout << "none loaded (no " << symbol << ")\n";
    return;
  }
  std::error_code ec;
  std::string path = std::filesystem::canonical(info.dli_fname, ec).string();
  if (ec) path = info.dli_fname;
  const std::string name = Implementation(path);
  std::cout << name;
  // OpenBLAS can describe itself (version, kernel, threading); looked up at
  // run time so that the command works with any BLAS.
  using ConfigFn = char* (*)();
  const auto config = reinterpret_cast<ConfigFn>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  if (name == "OpenBLAS" && config != nullptr) std::cout << " (" << config() << ")";
  std::cout << " " << path << " (" << symbol << ")\n";
}

void PrintVersion() {
  std::cout << "ilc " << ILC_VERSION << "\n";
  std::cout << "Eigen " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
            << EIGEN_MINOR_VERSION << "\n";
  std::cout << "Ceres " << CERES_VERSION_STRING << "\n";
  std::cout << "Ipopt " << IPOPT_VERSION << "\n";
  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  std::cout << "NLopt " << major << "." << minor << "." << bugfix << "\n";
  int cholmod[3] = {0, 0, 0};
  cholmod_version(cholmod);
  int suitesparse[3] = {0, 0, 0};
  SuiteSparse_version(suitesparse);
  std::cout << "CHOLMOD " << cholmod[0] << "." << cholmod[1] << "." << cholmod[2]
            << " (SuiteSparse " << suitesparse[0] << "." << suitesparse[1] << "." << suitesparse[2]
            << ")\n";

  PrintProvider("BLAS", "dgemm_");
  PrintProvider("LAPACK", "dpotrf_");
  // Several implementations can be loaded at once (libceres links ATLAS's
  // libf77blas on Debian); only the one printed above serves the calls.
  const std::vector<std::string> loaded =
      LoadedLibraries({"libblas", "libopenblas", "libatlas", "libsatlas", "libtatlas", "libf77blas",
                       "libcblas", "liblapack", "libmkl_rt", "libblis"});
  std::vector<std::string> implementations;
  std::cout << "BLAS/LAPACK libraries loaded:";
  for (const std::string& path : loaded) {
    std::cout << " " << path;
    if (std::find(implementations.begin(), implementations.end(), Implementation(path)) ==
        implementations.end()) {
      implementations.push_back(Implementation(path));
    }
  }
  std::cout << "\n";
  if (implementations.size() > 1) {
    std::cout << "warning: more than one BLAS implementation is loaded; the calls go to the "
                 "one named on the BLAS line\n";
  }
}

}  // namespace

void RegisterVersionCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "version", "Print the versions of ilc and its numerical libraries and the BLAS in use");
  cmd->callback(PrintVersion);
}

}  // namespace ilc::app
