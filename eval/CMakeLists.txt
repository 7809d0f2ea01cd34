# stereocal_eval (namespace stereocal::eval): projection difference between calibrations (mrcal's
# method), rectification quality, SGBM disparity and metrics, target depth against GNSS,
# summary.json, the disparity regression gate (docs/evaluation-notes.md). It starts no process:
# the report, demo and nightly drivers are in apps/.
add_library(stereocal_eval STATIC
  compare.cc depth_gnss.cc depth_lidar.cc disparity.cc disparity_metrics.cc evaluate.cc output_files.cc
  projection_diff.cc rectification.cc regress.cc regress_html.cc regress_suite.cc
  session_disparity.cc summary.cc)
# OpenCV is public: the headers (rectification.h, disparity.h, disparity_metrics.h, depth_gnss.h,
# regress.h, session_disparity.h) use cv::Mat. Ceres stays private: no eval header includes it.
target_link_libraries(stereocal_eval
  PUBLIC stereocal_core ${OpenCV_LIBS}
  PRIVATE Ceres::ceres yaml-cpp Threads::Threads stereocal_warnings)
target_include_directories(stereocal_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
