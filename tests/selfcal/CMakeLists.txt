stereocal_test(selfcal_unit_tests LABEL unit
  SOURCES sre_test.cc nav_error_test.cc focal_prior_test.cc acceptance_wiring_test.cc
    triplets_test.cc uncertainty_test.cc estimator_test.cc
  LIBS stereocal_selfcal stereocal_sim stereocal_core Ceres::ceres ${OpenCV_LIBS})
target_compile_options(selfcal_unit_tests PRIVATE -Wno-maybe-uninitialized)
# triplets_test.cc reaches the triplet builder's phases (selfcal/triplets_internal.h, OpenCV types).
target_include_directories(selfcal_unit_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# CLI errors (bad session, nav, sizes, options), end-to-end runs and calibrate's calibration.json
# as the prior: runs the stereocal binary.
stereocal_test(selfcal_integration_tests LABEL integration
  SOURCES cli_test.cc e2e_test.cc epipolar_cli_test.cc calibration_json_test.cc
  LIBS stereocal_selfcal stereocal_core ${OpenCV_LIBS})
target_include_directories(selfcal_integration_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# Do-no-harm acceptance test (method-independent); OpenCV's rectification is the reference.
stereocal_test(selfcal_acceptance_tests LABEL unit
  SOURCES acceptance_test.cc
  LIBS stereocal_selfcal stereocal_core ${OpenCV_LIBS})
target_include_directories(selfcal_acceptance_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# Epipolar (navigation-free) self-calibration: Jacobian, synthetic recovery, filter.
stereocal_test(selfcal_epipolar_tests LABEL unit
  SOURCES epipolar_test.cc
  LIBS stereocal_selfcal stereocal_core Ceres::ceres)
