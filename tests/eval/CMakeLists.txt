# eval/ tests: unit (seconds), integration (CLI: compare vs mrcal, eval on a synthetic session,
# bad input), data (Middlebury metrics vs numpy), browser (report in headless Chromium),
# regression (the disparity-quality gate).
stereocal_test(eval_unit_tests LABEL unit
  SOURCES eval_unit_test.cc depth_lidar_test.cc
  LIBS stereocal_eval stereocal_core ${OpenCV_LIBS})
target_include_directories(eval_unit_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(eval_integration_tests LABEL integration
  SOURCES eval_cli_test.cc
  LIBS stereocal_eval stereocal_core ${OpenCV_LIBS})
target_include_directories(eval_integration_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(eval_data_tests LABEL data
  SOURCES eval_data_test.cc
  LIBS stereocal_eval stereocal_core ${OpenCV_LIBS})
target_include_directories(eval_data_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(eval_browser_tests LABEL browser
  SOURCES eval_browser_test.cc
  LIBS stereocal_eval stereocal_core ${OpenCV_LIBS})
target_include_directories(eval_browser_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# The disparity-quality gate: stereocal regress against tests/baselines/, eval --thresholds.
stereocal_test(eval_regression_tests LABEL regression
  SOURCES regress_test.cc
  LIBS stereocal_eval stereocal_core ${OpenCV_LIBS})
target_include_directories(eval_regression_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
