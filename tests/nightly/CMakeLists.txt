# nightly tests: integration (stereocal nightly on short simulated sessions, dry runs with the
# shipped profiles, bad input, a night on a single-node Slurm cluster), unit (make_index.py's
# alerts and trends on hand-made records),
# browser (index.html in headless Chromium).
stereocal_test(nightly_integration_tests LABEL integration
  SOURCES nightly_test.cc
  LIBS stereocal_selfcal stereocal_core ${OpenCV_LIBS})
target_include_directories(nightly_integration_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# The hidden [slurm] case on a throwaway single-node Slurm cluster that with_slurm.sh starts and
# stops around it; exit 77 (skipped, with the reason) where the cluster cannot run.
add_test(NAME nightly_slurm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_slurm.sh $<TARGET_FILE:nightly_integration_tests>
          "[slurm]"
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
set_tests_properties(nightly_slurm PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 1200)

stereocal_test(nightly_unit_tests LABEL unit
  SOURCES nightly_index_test.cc
  LIBS stereocal_core)

stereocal_test(nightly_browser_tests LABEL browser
  SOURCES nightly_browser_test.cc
  LIBS stereocal_core ${OpenCV_LIBS})
target_include_directories(nightly_browser_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
