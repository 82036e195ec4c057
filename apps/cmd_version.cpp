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
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"

namespace ilc::app {
namespace {

// Shared objects mapped into this process whose file name contains one of
// the BLAS/LAPACK library names, in load order, without repeats.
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
  if (path.find("atlas") != std::string::npos) return "ATLAS";
  if (path.find("mkl") != std::string::npos) return "Intel MKL";
  if (path.find("blis") != std::string::npos) return "BLIS";
  return "reference (netlib)";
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

  // OpenBLAS can describe itself (version, kernel, threading); look it up at
  // run time so the command works with any BLAS.
  using ConfigFn = char* (*)();
  const auto openblas_config =
      reinterpret_cast<ConfigFn>(dlsym(RTLD_DEFAULT, "openblas_get_config"));
  const std::vector<std::string> blas =
      LoadedLibraries({"libblas", "libopenblas", "libatlas", "libsatlas", "libtatlas", "libmkl_rt",
                       "libblis", "libcblas"});
  if (blas.empty()) std::cout << "BLAS: none loaded\n";
  // One line per implementation, listing the files it was loaded from
  // (Debian's libblas.so.3 alternative and the library behind it).
  std::vector<std::string> implementations;
  for (const std::string& path : blas) {
    if (std::find(implementations.begin(), implementations.end(), Implementation(path)) ==
        implementations.end()) {
      implementations.push_back(Implementation(path));
    }
  }
  for (const std::string& name : implementations) {
    std::cout << "BLAS: " << name;
    if (name == "OpenBLAS" && openblas_config != nullptr)
      std::cout << " (" << openblas_config() << ")";
    std::cout << " from";
    for (const std::string& path : blas) {
      if (Implementation(path) == name) std::cout << " " << path;
    }
    std::cout << "\n";
  }
  if (implementations.size() > 1) {
    std::cout << "warning: more than one BLAS implementation is loaded\n";
  }
  for (const std::string& path : LoadedLibraries({"liblapack"})) {
    std::cout << "LAPACK: " << Implementation(path) << " " << path << "\n";
  }
}

}  // namespace

void RegisterVersionCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "version", "Print the versions of ilc and its numerical libraries and the BLAS in use");
  cmd->callback(PrintVersion);
}

}  // namespace ilc::app
