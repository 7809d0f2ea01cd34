# The bench scripts run from a fresh clone: one short campaign run (label integration).
add_test(NAME bench_selfcal_methods_smoke
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/methods_smoke.sh ${CMAKE_BINARY_DIR})
set_tests_properties(bench_selfcal_methods_smoke PROPERTIES LABELS integration TIMEOUT 900)
