# `import ilc`: the pybind11 module ilc._core (the studies workflows and the
# array-level API of the libraries) and the pure-Python package around it
# (python/ilc/*.py: the workflow functions, sweeps on Dask). Built into
# build/python/ilc/ so that PYTHONPATH=build/python finds it; installed for
# Debian's python3 into <prefix>/lib/python3/dist-packages (/usr) or
# <prefix>/lib/python3.X/dist-packages (any other prefix, which Debian's
# python3 reads for /usr/local).

# Debian's interpreter, not one found first on PATH (pyenv, conda), is the
# one the module is built for.
if(NOT PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the ilc module")
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "ilc Python module: pybind11 not found, not built (install pybind11-dev)")
  return()
endif()

set(ILC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "Folder holding the built ilc package")
# NO_EXTRAS: no link-time optimisation (slow links, GCC 12 false
# -Wstringop-overflow warnings through libstdc++).
pybind11_add_module(ilc_python MODULE NO_EXTRAS
  src/module.cpp src/workflows.cpp src/arrays.cpp)
set_target_properties(ilc_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${ILC_PYTHON_DIR}/ilc)
target_link_libraries(ilc_python PRIVATE ilc::studies ilc_warnings)
# As for the `ilc` command: BLAS and LAPACK bound to the system alternative
# (single-threaded OpenBLAS after scripts/setup.sh).
target_link_options(ilc_python BEFORE PRIVATE
  "LINKER:--push-state,--no-as-needed,-lblas,-llapack,--pop-state")

# The pure-Python part, copied beside the module at build time.
file(GLOB ilc_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ilc/*.py)
set(copied)
foreach(source ${ilc_python_sources})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${ILC_PYTHON_DIR}/ilc/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${ILC_PYTHON_DIR}/ilc/${name}
    DEPENDS ${source} COMMENT "ilc Python package: ${name}" VERBATIM)
  list(APPEND copied ${ILC_PYTHON_DIR}/ilc/${name})
endforeach()
add_custom_target(ilc_python_files ALL DEPENDS ${copied})
add_dependencies(ilc_python ilc_python_files)

execute_process(COMMAND ${PYTHON_EXECUTABLE} -c
  "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"
  OUTPUT_VARIABLE ilc_python_version OUTPUT_STRIP_TRAILING_WHITESPACE)
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(ilc_python_default_dest lib/python3/dist-packages)
else()
  set(ilc_python_default_dest lib/python${ilc_python_version}/dist-packages)
endif()
set(ILC_PYTHON_INSTALL_DIR ${ilc_python_default_dest} CACHE STRING
  "Where `cmake --install` puts the ilc package, relative to the prefix")
install(TARGETS ilc_python LIBRARY DESTINATION ${ILC_PYTHON_INSTALL_DIR}/ilc)
install(FILES ${ilc_python_sources} DESTINATION ${ILC_PYTHON_INSTALL_DIR}/ilc)
