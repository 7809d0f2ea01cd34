# nightly tests: integration (stereocal nightly on short simulated sessions, dry runs with the
# shipped profiles, bad input), unit (make_index.py's alerts and trends on hand-made records),
# browser (index.html in headless Chromium).
stereocal_test(nightly_integration_tests LABEL integration
  SOURCES nightly_test.cc
  LIBS stereocal_selfcal stereocal_core ${OpenCV_LIBS})
target_include_directories(nightly_integration_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

stereocal_test(nightly_unit_tests LABEL unit
  SOURCES nightly_index_test.cc
  LIBS stereocal_core)

stereocal_test(nightly_browser_tests LABEL browser
  SOURCES nightly_browser_test.cc
  LIBS stereocal_core ${OpenCV_LIBS})
target_include_directories(nightly_browser_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
