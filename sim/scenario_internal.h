// Pieces of the scenario reader (sim/scenario.cc), declared for their unit tests; LoadScenario is
// the API.
#pragma once

#include <string>

#include "core/yaml_reader.h"
#include "sim/scenario.h"

namespace stereocal::sim::internal {

// ownship / targets[i].trajectory: waypoints (strictly increasing t_s) and the seaway motion.
Trajectory ReadTrajectory(const YamlNode& n);

// `rig:` as a file name (relative to `scenario_path`, a file holding {rig: ...}) or inline.
RigSpec ReadRigReference(const YamlNode& n, const std::string& scenario_path);

// `timing:` over the defaults in `timing`.
TimingSpec ReadTiming(const YamlNode& n, TimingSpec timing);

}  // namespace stereocal::sim::internal
