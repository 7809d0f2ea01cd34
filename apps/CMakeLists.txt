file(GLOB STEREOCAL_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
add_executable(stereocal main.cc ${STEREOCAL_CMD_SOURCES})
target_include_directories(stereocal PRIVATE ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stereocal PRIVATE
  stereocal_core stereocal_sim stereocal_zhang stereocal_selfcal stereocal_eval
  CLI11::CLI11 ${OpenCV_LIBS} Threads::Threads stereocal_warnings)
# import-bag/export-bag run tools/bagio with the venv made by tools/setup.sh in the source tree.
target_compile_definitions(stereocal PRIVATE STEREOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
