// The simulator's phases (sim/simulator.cc), declared for their unit tests; Simulate is the API.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/navigation.h"
#include "core/rigid3.h"
#include "core/session.h"
#include "sim/renderer.h"
#include "sim/scenario.h"
#include "sim/scene.h"

namespace stereocal::sim::internal {

// session.yaml's contents for a simulated session of `s` (board or boats, rig, provenance).
SessionInfo MakeSessionInfo(const Scenario& s, uint64_t seed);

// Range (m) from cam0 to target 0's hull centre per frame, -1 where it is not in both images.
std::vector<double> TargetRanges(const Scenario& s, const StereoRig& rig);

// Times begin_s, begin_s + 1 / rate_hz, ... up to end_s (inclusive, up to round-off).
std::vector<double> SampleTimes(double begin_s, double end_s, double rate_hz);

// Draws the per-frame jitters of s->timing (TimingDraws) from the session seed, one stream each,
// so that frame i's draws do not depend on --frames.
void DrawTimingJitter(Scenario* s, uint64_t seed);

// The own ship's reported track (nav0/data.csv): truth plus the scenario's GNSS/INS errors at
// `times`, clock shifted by nav_clock_offset_ms, with the systematic errors of
// s.nav_systematics (NavSystematicError).
std::vector<NavSample> ReportedNav(const Scenario& s, uint64_t seed, const LocalNed& ned,
                                   const std::vector<double>& times);

// Everything the frame loop needs that is fixed over the session.
struct RenderSetup {
  std::unique_ptr<StaticScene> scene;
  std::vector<Rigid3> board_poses;  // onshore: cam0_from_board per frame
  BoardGeometry board{};            // onshore
  std::unique_ptr<CameraRays> rays[2];
  Rigid3 left_from_right;
};
RenderSetup PrepareRendering(const Scenario& s, const StereoRig& rig, uint64_t seed, int threads);

// Frame i's scene: the static scene plus the boats (and the onshore board) at its time.
FrameScene MakeFrameScene(const Scenario& s, const RenderSetup& setup, int i, uint64_t frame_seed,
                          const Rigid3& world_from_cam0);

}  // namespace stereocal::sim::internal
