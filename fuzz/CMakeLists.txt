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
# config (`ilc identify`), with the design-layer and identification
# sources they call, instrumented as the readers are.
file(GLOB fuzz_workflow_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/lib/src/lti/*.cpp
  ${PROJECT_SOURCE_DIR}/lib/src/filter/*.cpp
  ${PROJECT_SOURCE_DIR}/lib/src/trajectory/*.cpp
  ${PROJECT_SOURCE_DIR}/lib/src/plot/*.cpp
  ${PROJECT_SOURCE_DIR}/lib/src/learning_state/*.cpp
  ${PROJECT_SOURCE_DIR}/design/src/*.cpp)
file(GLOB fuzz_core_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/src/core/*.cpp)
list(REMOVE_ITEM fuzz_core_sources ${PROJECT_SOURCE_DIR}/lib/src/core/errors.cpp)
add_library(ilc_fuzz_workflows STATIC ${fuzz_workflow_sources} ${fuzz_core_sources}
  robot_simulate_unused.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/lti_sandbox.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/lti_sandbox_config.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/design_config.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/trial_loop.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/learning_workflow.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/learning_design.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/design/src/riccati_kernels_avx2.cpp
    PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
endif()
target_include_directories(ilc_fuzz_workflows PUBLIC
  ${PROJECT_SOURCE_DIR}/design/include ${PROJECT_SOURCE_DIR}/studies/include
  ${PROJECT_SOURCE_DIR}/identification/include ${PROJECT_SOURCE_DIR}/robot/include)
target_compile_options(ilc_fuzz_workflows PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link
                       -Wall -Wextra -Wpedantic)
target_link_libraries(ilc_fuzz_workflows PUBLIC ilc_fuzz_readers
  PRIVATE SuiteSparse::CHOLMOD PkgConfig::IPOPT NLopt::nlopt)

file(GLOB fuzz_identification_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/identification/src/*.cpp)
add_library(ilc_fuzz_identify STATIC ${fuzz_identification_sources}
  ${PROJECT_SOURCE_DIR}/studies/src/identify.cpp
  ${PROJECT_SOURCE_DIR}/studies/src/identify_config.cpp)
target_compile_options(ilc_fuzz_identify PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link
                       -Wall -Wextra -Wpedantic)
target_link_libraries(ilc_fuzz_identify PUBLIC ilc_fuzz_workflows
  PRIVATE Ceres::ceres NLopt::nlopt)

ilc_fuzz_harness(sandbox_config ilc_fuzz_workflows)
ilc_fuzz_harness(design_config ilc_fuzz_workflows)
ilc_fuzz_harness(identify_config ilc_fuzz_identify)
