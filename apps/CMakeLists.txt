# The `ilc` command: parses options and configuration files and calls the
# libraries. It holds no numerics.
find_package(CLI11 REQUIRED)
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT app_sources)
  return()
endif()
add_executable(ilc ${app_sources})
target_link_libraries(ilc PRIVATE ilc::studies
  CLI11::CLI11 ilc_warnings ilc_sanitizers)
# `ilc version` asks these libraries for their versions and looks up the
# loaded BLAS with dlsym.
target_link_libraries(ilc PRIVATE Ceres::ceres PkgConfig::IPOPT NLopt::nlopt
  SuiteSparse::CHOLMOD ${CMAKE_DL_LIBS})
# BLAS and LAPACK come first among the shared libraries so that the dynamic
# linker binds dgemm_ and friends to the system alternative (OpenBLAS after
# scripts/setup.sh): libceres also needs ATLAS's libf77blas, which would
# otherwise serve every BLAS call of the process, CHOLMOD's and Ipopt's too.
target_link_options(ilc BEFORE PRIVATE
  "LINKER:--push-state,--no-as-needed,-lblas,-llapack,--pop-state")
target_compile_definitions(ilc PRIVATE ILC_VERSION="${PROJECT_VERSION}")
install(TARGETS ilc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# `ilc sweep` runs the Python package's sweep (python/): the interpreter it
# was built for and where the package is installed, relative to the prefix.
if(TARGET ilc_python)
  target_compile_definitions(ilc PRIVATE ILC_PYTHON_EXECUTABLE="${PYTHON_EXECUTABLE}"
    ILC_PYTHON_INSTALL_DIR="${ILC_PYTHON_INSTALL_DIR}")
  add_dependencies(ilc ilc_python)
endif()
