# ilc::design: learning laws (plant inverse, ZPETC, Q-filters, serial ILC,
# norm-optimal ILC on lifted systems with CHOLMOD and Ipopt), convergence
# checks and tuning (NLopt).
file(GLOB design_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
ilc_add_library(design SOURCES ${design_sources}
  PUBLIC_LIBS ilc::core
  PRIVATE_LIBS SuiteSparse::CHOLMOD PkgConfig::IPOPT NLopt::nlopt)
