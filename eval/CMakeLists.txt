# stereocal_eval (namespace stereocal::eval): projection difference between calibrations (mrcal's
# method), rectification quality, SGBM disparity and metrics, target depth against GNSS,
# summary.json, the disparity regression gate (docs/evaluation-notes.md). It starts no process:
# the report, demo and nightly drivers are in apps/.
file(GLOB STEREOCAL_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(stereocal_eval STATIC ${STEREOCAL_EVAL_SOURCES})
target_link_libraries(stereocal_eval
  PUBLIC stereocal_core
  PRIVATE ${OpenCV_LIBS} Ceres::ceres yaml-cpp Threads::Threads stereocal_warnings)
# Public headers (rectification.h, disparity.h) use cv::Mat.
target_include_directories(stereocal_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
