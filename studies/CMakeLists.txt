# ilc::studies: the workflows that combine the libraries: the LTI sandbox
# and its tuning, the robot study (the paper's serial ILC), the comparison
# with norm-optimal ILC, the `ilc update` step between trials, and the
# identify workflow. The only place where laws, estimators and the robot
# meet; it reads configurations, writes output folders and draws figures.
file(GLOB studies_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
ilc_add_library(studies SOURCES ${studies_sources}
  PUBLIC_LIBS ilc::design ilc::identification ilc::robot ilc::io ilc::plot
  PRIVATE_LIBS NLopt::nlopt)
