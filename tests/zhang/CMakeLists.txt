# zhang/ tests. unit: closed form, board specs, backends on synthetic corners (seconds).
# data: real images in tests/data (OpenCV's and BoofCV's published answers, mrcal's own tool).
# integration: the CLI on bad input and on a short simulated onshore session; the calibration report.
stereocal_test(zhang_unit_tests LABEL unit
  SOURCES zhang_init_test.cc backend_test.cc saddle_refine_test.cc covariance_test.cc
    mrcal_model_test.cc
  LIBS stereocal_zhang stereocal_core ${OpenCV_LIBS})
target_include_directories(zhang_unit_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(zhang_data_tests LABEL data
  SOURCES real_data_test.cc
  LIBS stereocal_zhang stereocal_core ${OpenCV_LIBS})
target_include_directories(zhang_data_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(zhang_integration_tests LABEL integration
  SOURCES cli_test.cc
  LIBS stereocal_zhang stereocal_core ${OpenCV_LIBS})
target_include_directories(zhang_integration_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# The reference calibration's report (report/make_calreport.py through the CLI) on short
# simulated onshore sessions, checked against mrcal's own functions.
stereocal_test(zhang_report_tests LABEL integration
  SOURCES calreport_test.cc
  LIBS stereocal_core)
