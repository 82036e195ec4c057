# libFuzzer harnesses (clang only; scripts/fuzz.sh configures and runs
# them): the CSV and .mat log readers and the YAML/JSON configuration
# parser under AddressSanitizer and UndefinedBehaviorSanitizer. Only the
# sources the readers need are compiled here, instrumented, so that the
# fuzz build does not rebuild the toolkit.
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
  PRIVATE yaml-cpp PkgConfig::MATIO ZLIB::ZLIB)

foreach(harness log_csv log_mat config)
  add_executable(fuzz_${harness} fuzz_${harness}.cpp)
  target_compile_options(fuzz_${harness} PRIVATE ${fuzz_flags} -fsanitize=fuzzer
                         -Wall -Wextra -Wpedantic)
  target_link_options(fuzz_${harness} PRIVATE ${fuzz_flags} -fsanitize=fuzzer)
  target_link_libraries(fuzz_${harness} PRIVATE ilc_fuzz_readers)
endforeach()
