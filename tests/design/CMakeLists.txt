# Tests of ilc::design (ilc::io reads their reference data): every
# *_test.cpp is one executable; data and the
# scripts that made it live in data/.
file(GLOB design_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${design_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  ilc_add_test(design_${test_name} SOURCES ${test_file} LIBS ilc::design ilc::io LABELS design)
endforeach()
