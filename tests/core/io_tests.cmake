# Calibration files (core/calibration_io*.cc) and `stereocal convert` (apps/cmd_convert.cc).
stereocal_test(core_io_tests LABEL unit
  SOURCES calibration_io_test.cc opencv_interop_test.cc calibration_json_forms_test.cc
    python_literal_test.cc
  LIBS stereocal_core mrcal::mrcal yaml-cpp ${OpenCV_LIBS})
target_include_directories(core_io_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(core_convert_cli_tests LABEL integration
  SOURCES convert_cli_test.cc
  LIBS stereocal_core)
