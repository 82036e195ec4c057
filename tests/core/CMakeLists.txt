# Tests of lib/: every file <module>_<what>_test.cpp is one executable
# linked to the one target that holds the module (ilc::core for lti,
# filter, trajectory and common; ilc::io for config, log, learning_state;
# ilc::plot for plot), so that a test cannot lean on a target above it.
# Test data and the scripts that made it live in data/.
set(io_modules config log learning_state)
set(plot_modules plot)
file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${core_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  set(target ilc::core)
  foreach(module ${io_modules})
    if(test_name MATCHES "^${module}_")
      set(target ilc::io)
    endif()
  endforeach()
  if(test_name MATCHES "^plot_")
    set(target ilc::plot)
  endif()
  ilc_add_test(core_${test_name} SOURCES ${test_file} LIBS ${target} LABELS core)
endforeach()
