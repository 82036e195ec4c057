# The direction of dependency between folders (cmake/CheckLayering.cmake),
# on the source tree, and on a small tree with three known violations, which
# the check must report (so that a check that finds nothing cannot pass).
add_test(NAME layering.source_tree
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake)
add_test(NAME layering.violations_are_reported
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/violating
    -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayering.cmake)
set_tests_properties(layering.source_tree PROPERTIES LABELS layering)
set_tests_properties(layering.violations_are_reported PROPERTIES LABELS layering
  PASS_REGULAR_EXPRESSION "draws.h:2:.*draws.h:3:.*uses_robot.cpp:3:.*3 include\\(s\\) against")
