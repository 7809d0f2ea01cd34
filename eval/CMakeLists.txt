# stereocal_eval: projection difference between calibrations (mrcal's method), rectification and
# its quality, SGBM disparity and metrics, target depth against GNSS, summary.json, the report
# driver and the demo chain (docs/evaluation-notes.md).
add_library(stereocal_eval STATIC
  compare.cc depth_gnss.cc disparity.cc disparity_metrics.cc evaluate.cc nightly.cc
  projection_diff.cc rectification.cc regress.cc regress_html.cc regress_suite.cc report_demo.cc
  session_disparity.cc)
# OpenCV is public: the headers (rectification.h, disparity.h, disparity_metrics.h, depth_gnss.h,
# regress.h, session_disparity.h) use cv::Mat. Ceres stays private: no eval header includes it.
target_link_libraries(stereocal_eval
  PUBLIC stereocal_core ${OpenCV_LIBS}
  PRIVATE Ceres::ceres yaml-cpp Threads::Threads stereocal_warnings)
target_include_directories(stereocal_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# report/ is found relative to the source tree (env STEREOCAL_REPORT_DIR overrides).
target_compile_definitions(stereocal_eval PRIVATE
  STEREOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" STEREOCAL_PYTHON="${STEREOCAL_PYTHON}")
