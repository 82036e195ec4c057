# Shared compile settings and helpers for the toolkit's targets.

add_library(ilc_warnings INTERFACE)
target_compile_options(ilc_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)

add_library(ilc_sanitizers INTERFACE)
if(ILC_SANITIZE)
  # Under ASan, Eigen stops assuming that malloc is 16-byte aligned (it
  # tests __SANITIZE_ADDRESS__) and allocates with its own offset scheme,
  # while the system's static libceres.a was built without ASan and frees
  # with std::free: linked into one executable, one side's instance of
  # Eigen's inline allocation functions serves both ("attempting free on
  # address which was not malloc()-ed" in ceres::Covariance). ASan's malloc
  # is 16-byte aligned on x86-64 Linux, so keep Eigen's non-ASan choice.
  # -Wno-maybe-uninitialized: GCC 12 reports it inside libstdc++'s
  # std::function/std::regex only when instrumenting (tests/apps/cli_test).
  target_compile_options(ilc_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  target_compile_definitions(ilc_sanitizers INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  target_link_options(ilc_sanitizers INTERFACE -fsanitize=address,undefined)
endif()

# ilc_add_library(<name> SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# A static library ilc::<name> with public headers under
# <folder>/include and warnings on; header-only (INTERFACE) while it has no
# sources. Installed and exported with the package.
function(ilc_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  set(target ilc_${name})
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    set(public PUBLIC)
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_link_libraries(${target} PRIVATE ${ARG_PRIVATE_LIBS}
      $<BUILD_INTERFACE:ilc_warnings> $<BUILD_INTERFACE:ilc_sanitizers>)
  else()
    add_library(${target} INTERFACE)
    set(public INTERFACE)
  endif()
  add_library(ilc::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  target_compile_features(${target} ${public} cxx_std_20)
  target_include_directories(${target} ${public}
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} ${public} ${ARG_PUBLIC_LIBS})
  set_property(GLOBAL APPEND PROPERTY ILC_INSTALL_TARGETS ${target})
endfunction()

# ilc_add_test(<name> SOURCES ... LIBS ... [LABELS ...])
# A GoogleTest executable registered with CTest, one CTest entry per test.
function(ilc_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} ilc_test_support
    GTest::gtest GTest::gmock GTest::gtest_main ilc_warnings ilc_sanitizers)
  target_compile_definitions(${name} PRIVATE
    ILC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    ILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ILC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(properties ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
  if(ARG_LABELS)
    list(APPEND properties LABELS "${ARG_LABELS}")
  endif()
  # Listed when CTest runs, not after each link: building never runs a test.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES ${properties})
endfunction()
