# ilc::design: learning laws (plant inverse, ZPETC, Q-filters, serial ILC,
# norm-optimal ILC on lifted systems with CHOLMOD and Ipopt), convergence
# checks and tuning (NLopt).
file(GLOB design_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
ilc_add_library(design SOURCES ${design_sources}
  PUBLIC_LIBS ilc::core
  PRIVATE_LIBS SuiteSparse::CHOLMOD PkgConfig::IPOPT NLopt::nlopt)
# The SIMD stage kernels of the Riccati recursion (AVX2/FMA, and the Gram
# product on AVX-512): these files alone get the ISA flags; they include no
# Eigen and expose only pointer interfaces, called after a run-time CPU
# check (see src/riccati_kernels.h).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/riccati_kernels_avx2.cpp
    PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/riccati_kernels_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-mavx512f;-mfma")
endif()
