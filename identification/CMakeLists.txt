# ilc::identification: grey-box drive and torsion models and their
# estimators (equation error, output error with Ceres, NLopt global start,
# covariance; the modal model and the damped-sinusoid fit by separable least
# squares).
file(GLOB identification_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
ilc_add_library(identification SOURCES ${identification_sources}
  PUBLIC_LIBS ilc::core
  PRIVATE_LIBS Ceres::ceres NLopt::nlopt)
