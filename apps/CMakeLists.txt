# The stereocal CLI: main.cc dispatches to one cmd_<command>.cc per subcommand (commands.h).
# demo, nightly and report run child processes, which only the CLI does (run_process.cc).
add_executable(stereocal main.cc
  cmd_bag.cc cmd_calibrate.cc cmd_compare.cc cmd_convert.cc cmd_demo.cc cmd_eval.cc cmd_inspect.cc
  cmd_kitti.cc
  cmd_nightly.cc cmd_perturb.cc cmd_regress.cc cmd_report.cc cmd_selfcal.cc cmd_simulate.cc
  calibration_report.cc demo.cc depth_checks.cc nightly.cc run_process.cc)
target_include_directories(stereocal PRIVATE ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stereocal PRIVATE
  stereocal_core stereocal_sim stereocal_zhang stereocal_selfcal stereocal_eval
  CLI11::CLI11 ${OpenCV_LIBS} Threads::Threads stereocal_warnings)
# regress finds its default suite and baseline in the source tree and caches sessions in the build
# tree; import-bag/export-bag run tools/bagio with the venv that tools/setup.sh makes in the source
# tree; report and nightly run report/ (env STEREOCAL_REPORT_DIR overrides) with STEREOCAL_PYTHON.
target_compile_definitions(stereocal PRIVATE
  STEREOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STEREOCAL_BUILD_DIR="${CMAKE_BINARY_DIR}"
  STEREOCAL_PYTHON="${STEREOCAL_PYTHON}")
