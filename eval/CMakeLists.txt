# stereocal_eval: projection difference between calibrations (mrcal's method), rectification and
# its quality, SGBM disparity and metrics, target depth against GNSS, summary.json, the report
# driver and the demo chain (docs/evaluation-notes.md).
file(GLOB STEREOCAL_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(stereocal_eval STATIC ${STEREOCAL_EVAL_SOURCES})
target_link_libraries(stereocal_eval
  PUBLIC stereocal_core
  PRIVATE ${OpenCV_LIBS} Ceres::ceres yaml-cpp Threads::Threads stereocal_warnings)
# Public headers (rectification.h, disparity.h) use cv::Mat.
target_include_directories(stereocal_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# report/ is found relative to the source tree (env STEREOCAL_REPORT_DIR overrides).
target_compile_definitions(stereocal_eval PRIVATE
  STEREOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STEREOCAL_PYTHON="${STEREOCAL_PYTHON}")
