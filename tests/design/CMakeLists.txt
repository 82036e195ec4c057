# Tests of ilc::design (ilc::io reads their reference data): every
# *_test.cpp is one executable; data and the
# scripts that made it live in data/.
file(GLOB design_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${design_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  ilc_add_test(design_${test_name} SOURCES ${test_file} LIBS ilc::design ilc::io LABELS design)
endforeach()
# The stage-kernel test calls the private kernels of design/src directly.
target_include_directories(design_riccati_kernels_test PRIVATE ${PROJECT_SOURCE_DIR}/design/src)
