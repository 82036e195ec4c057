# GoogleTest suite, one executable per module, registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(ilc_test_support INTERFACE)
target_include_directories(ilc_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(ilc_test_support INTERFACE Eigen3::Eigen GTest::gtest)

add_subdirectory(core)
add_subdirectory(robot)
add_subdirectory(design)
add_subdirectory(identification)
add_subdirectory(studies)
if(ILC_BUILD_APPS)
  add_subdirectory(apps)
endif()
add_subdirectory(layering)
add_subdirectory(consumer)
