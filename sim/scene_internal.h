// The phases of BuildStaticScene (sim/scene.cc), declared for their unit tests.
#pragma once

#include "sim/scenario.h"
#include "sim/scene.h"

namespace stereocal::sim::internal {

// libapriltag's tag36h11 bitmaps of every id the scenario's tag boards and onshore board use.
void LoadTagCells(const Scenario& s, StaticScene* scene);
// The boxes' faces, each box with its own seeded texture (generated on `threads` threads).
void AddBoxes(const Scenario& s, int threads, StaticScene* scene);
// The vertical AprilTag boards at sea (needs LoadTagCells first).
void AddTagBoards(const Scenario& s, StaticScene* scene);
// Boat hull/deck, ground, sea wave, glint and cloud textures.
void AddSurfaceTextures(const Scenario& s, StaticScene* scene);

}  // namespace stereocal::sim::internal
