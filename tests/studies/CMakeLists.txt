# Tests of ilc::studies (the workflows, and the estimators and laws on the
# simulated robot): every *_test.cpp is one executable.
file(GLOB studies_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_file ${studies_tests})
  get_filename_component(test_name ${test_file} NAME_WE)
  ilc_add_test(studies_${test_name} SOURCES ${test_file} LIBS ilc::studies LABELS studies)
endforeach()
