# Google Benchmark suite: every *_benchmark.cpp is one executable linked to
# every library (ilc::studies and below); identification_benchmark only to
# the estimators and the log reader it times. scripts/benchmarks.sh runs them and saves JSON under
# results/.
find_package(benchmark REQUIRED)
file(GLOB benchmark_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_benchmark.cpp)
foreach(source ${benchmark_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  if(name STREQUAL "identification_benchmark")
    target_link_libraries(${name} PRIVATE ilc::identification ilc::io benchmark::benchmark ilc_warnings)
  else()
    target_link_libraries(${name} PRIVATE ilc::studies benchmark::benchmark ilc_warnings)
  endif()
  target_compile_definitions(${name} PRIVATE ILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
