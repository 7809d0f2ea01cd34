# Simulator tests. Unit: scenario parsing and validation, noise model statistics, geometry helpers,
# and the simulator's phases on their own (scenario pieces, scene parts, session info, nav).
# Integration (render through the CLI, a few frames each): chessboard/AprilTag detection against
# truth, calibrateCamera focal length, depth maps vs geometry, invalid files, determinism.
stereocal_test(sim_unit_tests LABEL unit
  SOURCES sim_unit_test.cc sim_phase_test.cc sim_realnav_test.cc
  LIBS stereocal_sim stereocal_core)
stereocal_test(sim_render_tests LABEL integration
  SOURCES sim_render_test.cc perturb_cli_test.cc
  LIBS stereocal_sim stereocal_core yaml-cpp apriltag::apriltag ${OpenCV_LIBS})
target_include_directories(sim_render_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
stereocal_test(sim_perturb_tests LABEL unit
  SOURCES perturb_test.cc
  LIBS stereocal_sim stereocal_eval stereocal_core ${OpenCV_LIBS})
target_include_directories(sim_perturb_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
