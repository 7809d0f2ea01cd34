// Scenarios for the simulator's unit tests, built without files.
#pragma once

#include <Eigen/Core>

#include "core/yaml_reader.h"
#include "sim/scenario.h"
#include "sim/scenario_internal.h"

namespace stereocal::sim::test_scenes {

// A small valid rig, inline (`rig:` of a scenario file).
inline const char* kInlineRig = R"(rig:
  width: 320
  height: 256
  lens_model: LENSMODEL_OPENCV5
  left: {intrinsics: [320, 320, 160, 128, -0.3, 0.1, 0, 0, -0.02]}
  right: {intrinsics: [321, 321, 161, 127, -0.3, 0.1, 0, 0, -0.02]}
  baseline_m: 1.0
  body_from_cam0: {t_m: [0, 0, -2], rpy_deg: [90, 0, 90]}
)";

// A scenario without files: the inline rig, at sea, nothing around.
inline Scenario EmptySea() {
  const YamlNode rig = ParseYaml(kInlineRig, "rig.yaml")["rig"];
  Scenario s;
  s.path = "empty-sea.yaml";
  s.name = "empty-sea";
  s.rig = internal::ReadRigReference(rig, s.path);
  s.ownship.waypoints.push_back(Waypoint{0, Eigen::Vector3d::Zero(), 0.0});
  s.timing.frames = 3;
  return s;
}

}  // namespace stereocal::sim::test_scenes
