# Tests of ilc::robot: every *_test.cpp is one executable.
file(GLOB robot_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${robot_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  ilc_add_test(robot_${test_name} SOURCES ${test_file} LIBS ilc::robot LABELS robot)
endforeach()
