# stereocal_core: geometry, lens models, camera/rig, navigation, session and calibration files.
# OpenCV is used privately (opencv.yml writing needs stereoRectify) and in no header of core's API;
# only the header-only core/opencv_camera.h includes it, for source files that use OpenCV themselves.
# Sources are listed, not globbed: a file added or removed shows in review, and a listed file that
# is missing stops the configure step.
add_library(stereocal_core STATIC
  atomic_file.cc calibration_io.cc calibration_io_convert.cc calibration_io_kalibr.cc
  calibration_io_npz.cc calibration_io_opencv.cc calibration_io_ros.cc calibration_json.cc
  camera_model.cc json_fields.cc lens_model.cc navigation.cc rectify.cc kitti_calibration.cc kitti_import.cc kitti_extract.cc
  kitti_streams.cc parallel.cc pfm.cc python_literal.cc rigid3.cc session.cc session_inspect.cc
  version.cc)
target_include_directories(stereocal_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocal_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE Ceres::ceres ${OpenCV_LIBS} GeographicLib::GeographicLib ZLIB::ZLIB stereocal_warnings)
target_include_directories(stereocal_core PRIVATE ${OpenCV_INCLUDE_DIRS})
# Only version.cc sees the revision, so a new commit recompiles one file, not all of core.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/version.cc PROPERTIES COMPILE_DEFINITIONS
  "STEREOCAL_VERSION=\"${PROJECT_VERSION}\";STEREOCAL_GIT=\"${STEREOCAL_GIT}\"")
