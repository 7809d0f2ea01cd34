# stereocal_selfcal: SRE self-calibration (docs/selfcal.md): features and three-view matching
# (OpenCV), SRE + coplanarity residuals, Ceres solve, priors, covariance, observability.
add_library(stereocal_selfcal STATIC
  acceptance.cc calibration_run.cc epipolar_calibrator.cc epipolar_consider.cc epipolar_solver.cc
  estimator.cc focal_prior.cc independent_check.cc nav_error.cc nav_scale_check.cc observability.cc
  rig_state.cc self_calibrator.cc sre_cost.cc sre_depth_split.cc sre_problem.cc sre_selection.cc sre_solver.cc
  triplets.cc
  uncertainty.cc)
target_include_directories(stereocal_selfcal PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(stereocal_selfcal PRIVATE ${OpenCV_INCLUDE_DIRS})
# Ceres is public: sre_cost.h (and epipolar_cost.h through it) defines Ceres cost functors.
# OpenCV stays private: no selfcal header includes it.
target_link_libraries(stereocal_selfcal
  PUBLIC stereocal_core Ceres::ceres
  PRIVATE ${OpenCV_LIBS} Threads::Threads stereocal_warnings)
