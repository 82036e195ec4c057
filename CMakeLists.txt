cmake_minimum_required(VERSION 3.22)
project(ilc VERSION 0.1.0 LANGUAGES CXX)

# Iterative learning control design toolkit.
# Targets, each depending only on those below it:
#   the `ilc` command (apps/), the Python package ilc (python/)
#   ilc::studies (studies/): workflows, figures, output folders
#   ilc::design (design/), ilc::identification (identification/),
#   ilc::robot (robot/): never each other
#   ilc::core, ilc::io, ilc::plot (lib/)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ILC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ILC_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(ILC_BUILD_EXAMPLES "Build the examples" ON)
option(ILC_BUILD_APPS "Build the ilc command" ON)
option(ILC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ILC_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only; scripts/fuzz.sh)" OFF)
# The Python package `import ilc` (python/): built when pybind11 is found;
# not with the sanitizers (an instrumented module needs an instrumented
# interpreter).
option(ILC_BUILD_PYTHON "Build the Python module ilc (pybind11)" ON)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(IlcHelpers)

include(IlcDependencies)

add_subdirectory(lib)
add_subdirectory(robot)
add_subdirectory(identification)
add_subdirectory(design)
add_subdirectory(studies)
if(ILC_BUILD_PYTHON AND NOT ILC_SANITIZE)
  add_subdirectory(python)
endif()
if(ILC_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(ILC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(ILC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ILC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(ILC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(IlcInstall)
