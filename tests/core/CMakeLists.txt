stereocal_test(core_unit_tests LABEL unit
  SOURCES rigid3_test.cc lens_model_test.cc
  LIBS stereocal_core Ceres::ceres mrcal::mrcal ${OpenCV_LIBS})
target_include_directories(core_unit_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
