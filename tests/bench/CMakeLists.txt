# The bench scripts run from a fresh clone: one short campaign run (label integration).
add_test(NAME bench_selfcal_methods_smoke
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/methods_smoke.sh ${CMAKE_BINARY_DIR})
set_tests_properties(bench_selfcal_methods_smoke PROPERTIES LABELS integration TIMEOUT 900)

# The KITTI analysis helpers against OpenCV, SciPy and hand values (no KITTI data needed).
add_test(NAME bench_kitti_helpers
  COMMAND ${STEREOCAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/kitti_helpers_test.py)
set_tests_properties(bench_kitti_helpers PROPERTIES LABELS unit TIMEOUT 60 SKIP_RETURN_CODE 77)

# bench/kitti_table.py (the table of bench/bench_kitti.sh) on hand-made run files: the KITTI
# fixture of the import-kitti tests is too small for selfcal to run (label bench).
add_test(NAME bench_kitti_table
  COMMAND ${STEREOCAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/kitti_table_test.py)
set_tests_properties(bench_kitti_table PROPERTIES LABELS bench TIMEOUT 60 SKIP_RETURN_CODE 77)
