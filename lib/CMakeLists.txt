# The shared layer, three targets:
#   ilc::core  numerics: errors, LTI/LTV models and discretization,
#              transfer functions, Butterworth and zero-phase filters,
#              trajectories (Eigen only);
#   ilc::io    configuration files (YAML/JSON), logs (CSV, MATLAB .mat),
#              learning state, atomic file writes and path checks;
#   ilc::plot  gnuplot figures and terminal progress.
# A user of the LTI code links ilc::core alone: no yaml-cpp, matio or
# gnuplot. Sources live in src/<module>/, public headers under
# include/ilc/{core,io,plot}/.

function(ilc_lib_sources out)
  set(sources)
  foreach(module ${ARGN})
    file(GLOB module_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/*.cpp)
    list(APPEND sources ${module_sources})
  endforeach()
  set(${out} ${sources} PARENT_SCOPE)
endfunction()

ilc_lib_sources(core_sources core lti filter trajectory)
ilc_add_library(core SOURCES ${core_sources} PUBLIC_LIBS Eigen3::Eigen)

ilc_lib_sources(io_sources io config log learning_state)
ilc_add_library(io SOURCES ${io_sources}
  PUBLIC_LIBS ilc::core nlohmann_json::nlohmann_json
  PRIVATE_LIBS yaml-cpp PkgConfig::LIBYAML PkgConfig::MATIO ZLIB::ZLIB)

ilc_lib_sources(plot_sources plot)
ilc_add_library(plot SOURCES ${plot_sources} PUBLIC_LIBS ilc::io)
