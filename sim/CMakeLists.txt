# stereocal_sim: scenario files, scene, ray-casting renderer through the true lens model, noise
# models, and the session/truth writer (docs/simulator-notes.md, docs/scenario-format.md).
# Debian splits libapriltag: image_u8_* (used to free apriltag_to_image's bitmaps) live in
# libapriltag-utils, which apriltag::apriltag does not link.
find_library(STEREOCAL_APRILTAG_UTILS_LIBRARY NAMES apriltag-utils)
add_library(stereocal_sim STATIC
  scenario.cc texture.cc scene.cc renderer.cc nav_noise.cc simulator.cc perturb.cc)
target_include_directories(stereocal_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(stereocal_sim PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(stereocal_sim
  PUBLIC stereocal_core
  PRIVATE ${OpenCV_LIBS} yaml-cpp apriltag::apriltag Threads::Threads stereocal_warnings)
if(STEREOCAL_APRILTAG_UTILS_LIBRARY)
  target_link_libraries(stereocal_sim PRIVATE ${STEREOCAL_APRILTAG_UTILS_LIBRARY})
endif()
# Presets are found relative to the source tree as a fallback (sim/scenario.cc FindPreset).
target_compile_definitions(stereocal_sim PRIVATE STEREOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
