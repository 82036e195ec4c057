# Small programs that show the libraries' use. Each example_<name> is also a
# CTest test (label `examples`): it passes only if the program prints its
# own final "check: ...: ok" line (it returns nonzero otherwise).
set(ILC_EXAMPLES norm_optimal_lti zero_phase_filter serial_ilc_joint constrained_norm_optimal)

if(ILC_BUILD_TESTS)
  # The top-level enable_testing() comes after this directory.
  enable_testing()
endif()

foreach(name ${ILC_EXAMPLES})
  add_executable(example_${name} ${name}.cpp)
  target_link_libraries(example_${name} PRIVATE ilc::design ilc::io ilc_warnings ilc_sanitizers)
  if(ILC_BUILD_TESTS)
    add_test(NAME examples.${name} COMMAND example_${name}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(examples.${name} PROPERTIES LABELS examples TIMEOUT 60
      ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
      PASS_REGULAR_EXPRESSION "check: [^\n]*: ok")
  endif()
endforeach()
