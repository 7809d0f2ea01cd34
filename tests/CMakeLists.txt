# Catch2 tests, one executable per module and label. Labels (ctest -L): unit (seconds),
# integration (CLI and multi-module runs), data (real public data in tests/data), regression,
# browser; bench (tests/bench: the bench scripts' helpers, Python).
add_library(stereocal_test_main OBJECT test_main.cc)
target_link_libraries(stereocal_test_main PUBLIC Catch2::Catch2)

add_custom_target(unit_tests)

# stereocal_test(NAME LABEL label SOURCES ... LIBS ...)
function(stereocal_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE stereocal_test_main Catch2::Catch2 ${T_LIBS} stereocal_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    STEREOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STEREOCAL_CLI="$<TARGET_FILE:stereocal>"
    STEREOCAL_PYTHON="${STEREOCAL_PYTHON}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # A test that cannot run prints STEREOCAL-SKIPPED (STEREOCAL_SKIP in test_util.h): CTest
  # reports it skipped, not passed (Catch2 2.x has no SKIP of its own).
  catch_discover_tests(${name} PROPERTIES LABELS ${T_LABEL}
    SKIP_REGULAR_EXPRESSION "STEREOCAL-SKIPPED"
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(T_LABEL STREQUAL "unit")
    add_dependencies(unit_tests ${name})
  endif()
  if(NOT T_LABEL STREQUAL "unit")
    add_dependencies(${name} stereocal)
  endif()
endfunction()

# Every test folder is listed: a missing one stops the configure step instead of dropping its
# tests from the count.
add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(zhang)
add_subdirectory(selfcal)
add_subdirectory(eval)
add_subdirectory(bagio)
add_subdirectory(nightly)
add_subdirectory(bench)
