# install + export so that another project can find_package(ilc) and link
# ilc::core, ilc::io, ilc::plot, ilc::robot, ilc::identification,
# ilc::design or ilc::studies.
include(CMakePackageConfigHelpers)

get_property(ilc_targets GLOBAL PROPERTY ILC_INSTALL_TARGETS)
install(TARGETS ${ilc_targets} ilc_warnings ilc_sanitizers EXPORT ilcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(dir lib robot identification design studies)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(EXPORT ilcTargets NAMESPACE ilc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ilc)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ilcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/ilcConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ilc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ilcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ilcConfig.cmake ${PROJECT_BINARY_DIR}/ilcConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/IlcDependencies.cmake ${PROJECT_SOURCE_DIR}/cmake/FindCHOLMOD.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ilc)
