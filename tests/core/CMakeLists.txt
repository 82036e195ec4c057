# Tests of ilc::core. Every file <module>_<what>_test.cpp (or
# <module>_test.cpp) is one executable linked to ilc_core_<module>; test data
# and the scripts that made it live in data/.
file(GLOB core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${core_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  string(REGEX MATCH "^[a-z0-9]+" module ${test_name})
  ilc_add_test(core_${test_name} SOURCES ${test_file} LIBS ilc_core_${module} LABELS core)
endforeach()
