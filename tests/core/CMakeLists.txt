stereocal_test(core_unit_tests LABEL unit
  SOURCES rigid3_test.cc lens_model_test.cc
  LIBS stereocal_core Ceres::ceres mrcal::mrcal ${OpenCV_LIBS})
target_include_directories(core_unit_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

# Calibration files and `stereocal convert` (owned with core/calibration_io.cc).
include(${CMAKE_CURRENT_SOURCE_DIR}/io_tests.cmake)
# Navigation, geodesy and session folders (owned with core/navigation.cc, core/session.cc).
include(${CMAKE_CURRENT_SOURCE_DIR}/nav_session_tests.cmake)
