# Installs the package into the build tree and builds a tiny project that
# uses find_package(ilc) and links ilc::design, then runs it.
add_test(NAME consumer.find_package
  COMMAND ${CMAKE_COMMAND}
    -DILC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DBUILD_TYPE=$<CONFIG>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(consumer.find_package PROPERTIES LABELS consumer TIMEOUT 600)
