# Navigation, geodesy, session folders, the YAML reader and the KITTI import (core/navigation.cc,
# core/session*.cc, core/yaml_reader.h, core/kitti*.cc, apps/cmd_inspect.cc, apps/cmd_kitti.cc).
stereocal_test(nav_session_unit_tests LABEL unit
  SOURCES navigation_test.cc session_test.cc yaml_reader_test.cc kitti_test.cc
  LIBS stereocal_core ${OpenCV_LIBS})
target_include_directories(nav_session_unit_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
stereocal_test(nav_session_cli_tests LABEL integration
  SOURCES session_cli_test.cc kitti_cli_test.cc kitti_extract_cli_test.cc
  LIBS stereocal_core nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(nav_session_cli_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
