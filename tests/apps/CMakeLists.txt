# End-to-end tests of the `ilc` command: each *_test.cpp runs the built
# executable (path in ILC_EXECUTABLE) on files it writes to a temporary
# directory.
if(NOT TARGET ilc)
  return()
endif()
file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${app_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  ilc_add_test(apps_${test_name} SOURCES ${test_file} LIBS ilc::robot ilc::plot LABELS apps)
  target_compile_definitions(apps_${test_name} PRIVATE ILC_EXECUTABLE="$<TARGET_FILE:ilc>")
  add_dependencies(apps_${test_name} ilc)
endforeach()
