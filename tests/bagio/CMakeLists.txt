# import-bag / export-bag through the CLI; bag fixtures come from bag_fixtures.py (rosbags' own
# Writer) run with the project's venv.
stereocal_test(bagio_integration_tests LABEL integration
  SOURCES bag_cli_test.cc
  LIBS stereocal_core ${OpenCV_LIBS})
target_include_directories(bagio_integration_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
