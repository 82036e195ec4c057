# libFuzzer harnesses (clang only; scripts/fuzz.sh configures and runs
# them): the CSV and .mat log readers, the YAML/JSON configuration parser
# and the validation of each command's configuration (sandbox, learning
# design, identification) under AddressSanitizer and
# UndefinedBehaviorSanitizer. Only the sources these need are compiled
# here, instrumented, so that the fuzz build does not build the commands.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ILC_BUILD_FUZZERS needs clang (libFuzzer); configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ or run scripts/fuzz.sh")
endif()

set(fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined
               -fno-omit-frame-pointer -g)
file(GLOB fuzz_reader_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/lib/src/config/*.cpp
  ${PROJECT_SOURCE_DIR}/lib/src/log/*.cpp
  ${PROJECT_SOURCE_DIR}/lib/src/io/*.cpp)
add_library(ilc_fuzz_readers STATIC ${fuzz_reader_sources}
  ${PROJECT_SOURCE_DIR}/lib/src/core/errors.cpp)
target_include_directories(ilc_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/lib/include)
target_compile_features(ilc_fuzz_readers PUBLIC cxx_std_20)
target_compile_options(ilc_fuzz_readers PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link
                       -Wall -Wextra -Wpedantic)
target_link_libraries(ilc_fuzz_readers
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp PkgConfig::LIBYAML PkgConfig::MATIO ZLIB::ZLIB)

# fuzz_<harness> from fuzz_<harness>.cpp, linked with `library`.
function(ilc_fuzz_harness harness library)
  add_executable(fuzz_${harness} fuzz_${harness}.cpp)
  target_compile_options(fuzz_${harness} PRIVATE ${fuzz_flags} -fsanitize=fuzzer
                         -Wall -Wextra -Wpedantic)
  target_link_options(fuzz_${harness} PRIVATE ${fuzz_flags} -fsanitize=fuzzer)
  target_link_libraries(fuzz_${harness} PRIVATE ${library})
endfunction()

foreach(harness log_csv log_mat config)
  ilc_fuzz_harness(${harness} ilc_fuzz_readers)
endforeach()

# The commands' configuration validation: the LTI sandbox config
# (`ilc lti`), the learning design (`ilc update`) and the identification
# config (`ilc identify`), instrumented as the readers are. Each library
# below holds exactly the translation units that its harnesses' link
# pulls in (a static library's member is linked only for a symbol that is
# still undefined), each compiled once: the parsers and checks and what
# they call (state-space and transfer-function analysis, discretisation,
# Q filters, plant inversion, Ipopt's option registry), not the solvers,
# the lifted convergence analysis, the trial loop or the estimators. The
# checks live in their own files beside the solvers for this
# (norm_optimal_options.cpp, ipopt_options.cpp, estimator_options.cpp,
# lti_sandbox_config.cpp, learning_design.cpp, identify_config.cpp). A
# validation that starts calling more shows up as an undefined reference
# when a harness links: add the file that defines it to the list.
set(src ${PROJECT_SOURCE_DIR})

# Shared by sandbox_config and design_config: the design layer's options
# and the filters and plant inversions they build.
add_library(ilc_fuzz_design STATIC
  ${src}/lib/src/lti/analysis.cpp
  ${src}/lib/src/lti/discretize.cpp
  ${src}/lib/src/lti/simulate.cpp
  ${src}/lib/src/lti/state_space.cpp
  ${src}/lib/src/lti/transfer_function.cpp
  ${src}/lib/src/filter/butterworth.cpp
  ${src}/lib/src/filter/filter.cpp
  ${src}/design/src/ipopt_options.cpp
  ${src}/design/src/norm_optimal_options.cpp
  ${src}/design/src/serial_ilc.cpp
  ${src}/design/src/zpetc.cpp
  ${src}/studies/src/design_config.cpp)
target_link_libraries(ilc_fuzz_design PUBLIC ilc_fuzz_readers PRIVATE PkgConfig::IPOPT)

add_library(ilc_fuzz_sandbox STATIC ${src}/studies/src/lti_sandbox_config.cpp)
target_link_libraries(ilc_fuzz_sandbox PUBLIC ilc_fuzz_design)

add_library(ilc_fuzz_learning STATIC
  ${src}/design/src/learning_filter.cpp
  ${src}/studies/src/learning_design.cpp)
target_link_libraries(ilc_fuzz_learning PUBLIC ilc_fuzz_design)

# identify_config: the drive models' defaults and checks, the parameter
# specs and the estimators' option checks (the NLopt algorithm names).
add_library(ilc_fuzz_identify STATIC
  ${src}/identification/src/drive_models.cpp
  ${src}/identification/src/estimator_options.cpp
  ${src}/identification/src/parameters.cpp
  ${src}/studies/src/identify_config.cpp)
target_link_libraries(ilc_fuzz_identify PUBLIC ilc_fuzz_readers PRIVATE NLopt::nlopt)

foreach(library ilc_fuzz_design ilc_fuzz_sandbox ilc_fuzz_learning ilc_fuzz_identify)
  target_include_directories(${library} PUBLIC
    ${src}/design/include ${src}/studies/include ${src}/identification/include
    ${src}/robot/include)
  target_compile_options(${library} PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link
                         -Wall -Wextra -Wpedantic)
endforeach()

ilc_fuzz_harness(sandbox_config ilc_fuzz_sandbox)
ilc_fuzz_harness(design_config ilc_fuzz_learning)
ilc_fuzz_harness(identify_config ilc_fuzz_identify)
