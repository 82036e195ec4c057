# Tests of ilc::identification (logs read through ilc::io): every *_test.cpp is one executable; data and the
# scripts that made it live in data/.
file(GLOB identification_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${identification_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  ilc_add_test(identification_${test_name} SOURCES ${test_file} LIBS ilc::identification ilc::io LABELS identification)
endforeach()
