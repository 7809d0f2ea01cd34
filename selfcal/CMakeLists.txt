# stereocal_selfcal: SRE self-calibration (docs/selfcal.md): features and three-view matching
# (OpenCV), SRE + coplanarity residuals, Ceres solve, priors, covariance, observability.
file(GLOB STEREOCAL_SELFCAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(stereocal_selfcal STATIC ${STEREOCAL_SELFCAL_SOURCES})
target_include_directories(stereocal_selfcal PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(stereocal_selfcal PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stereocal_selfcal
  PUBLIC stereocal_core
  PRIVATE Ceres::ceres ${OpenCV_LIBS} Threads::Threads stereocal_warnings)
