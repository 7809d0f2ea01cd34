# stereocal_zhang: reference calibration (board detection, Zhang's closed form, mrcal and OpenCV
# refinement). See docs/reference-calibration.md.
add_library(stereocal_zhang STATIC
  board.cc detection.cc saddle_refine.cc zhang_init.cc problem.cc backend_mrcal.cc backend_opencv.cc
  reference_calibrator.cc covariance.cc valid_intrinsics_region.cc)
target_include_directories(stereocal_zhang PUBLIC ${PROJECT_SOURCE_DIR})
# OpenCV is public: saddle_refine.h takes a cv::Mat. Ceres stays private: no zhang header
# includes it.
target_include_directories(stereocal_zhang SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stereocal_zhang
  PUBLIC stereocal_core ${OpenCV_LIBS}
  PRIVATE Ceres::ceres mrcal::mrcal apriltag::apriltag Threads::Threads stereocal_warnings)
