# ilc::robot: the LCD substrate transfer robot (docs/robot.md): multibody
# plant, two-stage elastic drives, the twisting columns, the controller,
# sensors and tasks, and its parameter file. It draws nothing and knows no
# learning law or estimator: reference corrections reach it as signals.
file(GLOB robot_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
ilc_add_library(robot SOURCES ${robot_sources} PUBLIC_LIBS ilc::core ilc::io)
# The shipped robot parameter file: found in the source tree, or installed
# beside the `ilc` executable (ShippedRobotParametersFile).
target_compile_definitions(ilc_robot PRIVATE
  ILC_SOURCE_ROBOT_PARAMETERS="${PROJECT_SOURCE_DIR}/data/robots/lcd_robot.yaml")
install(FILES ${PROJECT_SOURCE_DIR}/data/robots/lcd_robot.yaml
  ${PROJECT_SOURCE_DIR}/data/robots/lcd_robot_spec.yaml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/ilc/robots)
