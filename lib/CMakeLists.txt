# ilc::core: shared numerics (LTI models, filters, logs, trajectories,
# configuration files) and the robot simulation.
#
# Each module is a folder under src/ with its public headers under
# include/ilc/core/; ilc::core links them all. A module lists the modules
# it uses in ilc_core_module(... USES ...).

# ilc_core_module(<name> [USES <modules>...] [LIBS <libs>...])
function(ilc_core_module name)
  cmake_parse_arguments(ARG "" "" "USES;LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  set(uses)
  foreach(u ${ARG_USES})
    list(APPEND uses ilc_core_${u})
  endforeach()
  set_property(GLOBAL APPEND PROPERTY ILC_CORE_MODULES ${name})
  ilc_add_library(core_${name} SOURCES ${sources} PUBLIC_LIBS Eigen3::Eigen ${uses} ${ARG_LIBS})
endfunction()

ilc_core_module(common)
ilc_core_module(lti USES common)
ilc_core_module(filter USES common)
ilc_core_module(log USES common filter LIBS PkgConfig::MATIO)
ilc_core_module(config USES common LIBS yaml-cpp nlohmann_json::nlohmann_json)
ilc_core_module(learning_state USES common log config)
ilc_core_module(trajectory USES common)
ilc_core_module(plot USES common)
ilc_core_module(robot USES common log config trajectory plot)
# The shipped robot parameter file: found in the source tree, or installed
# beside the `ilc` executable (ShippedRobotParametersFile).
target_compile_definitions(ilc_core_robot PRIVATE
  ILC_SOURCE_ROBOT_PARAMETERS="${PROJECT_SOURCE_DIR}/data/robots/lcd_robot.yaml")
install(FILES ${PROJECT_SOURCE_DIR}/data/robots/lcd_robot.yaml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/ilc/robots)

add_library(ilc_core INTERFACE)
add_library(ilc::core ALIAS ilc_core)
set_target_properties(ilc_core PROPERTIES EXPORT_NAME core)
target_link_libraries(ilc_core INTERFACE
  ilc_core_common ilc_core_lti ilc_core_filter ilc_core_log ilc_core_config
  ilc_core_trajectory ilc_core_robot ilc_core_plot ilc_core_learning_state)
set_property(GLOBAL APPEND PROPERTY ILC_INSTALL_TARGETS ilc_core)
