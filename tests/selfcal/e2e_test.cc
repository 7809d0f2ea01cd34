// End to end: a short simulated s2-facade session through `stereocal selfcal`, compared with the
// simulator's truth (independent of selfcal: truth/*.cameramodel).
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/calibration_io.h"
#include "selfcal/sre_state.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::RunCli;
using stereocal::test::TempDir;

TEST_CASE("selfcal on a short simulated s2-facade session stays at the true rig",
          "[selfcal][e2e]") {
  TempDir tmp("selfcal-e2e");
  const auto sim =
      RunCli("simulate --preset s2-facade --frames 12 --threads 2 --quiet --out " + tmp / "s");
  REQUIRE(sim.exit_code == 0);
  // Init = truth: a run must not walk away from it (the drift figures are in docs/selfcal.md).
  const auto r = RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "s/truth" +
                        " --out " + tmp / "out" + " --temporal-gap 4");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const Calibration est = ReadCalDir(tmp / "out");
  const Calibration truth = ReadCalDir(tmp / "s/truth");
  const selfcal::SreState e = selfcal::SreState::FromRig(est.rig),
                          t = selfcal::SreState::FromRig(truth.rig);
  CHECK(std::abs(e.rotation[selfcal::kYaw] - t.rotation[selfcal::kYaw]) * selfcal::kRadToDeg <
        0.02);
  CHECK(std::abs(e.rotation[selfcal::kPitch] - t.rotation[selfcal::kPitch]) * selfcal::kRadToDeg <
        0.02);
  CHECK(std::abs(e.left[0] / t.left[0] - 1) < 0.005);
  CHECK(est.info["method"] == "sre");
  CHECK(est.info["triplets"]["sre1"]["used"].get<int>() > 50);
  CHECK(est.info["triplets"]["sre2"]["used"].get<int>() > 50);
  CHECK(est.info["observability"]["weakest"].size() > 0);
  // Output exists: a second run without --force is refused.
  CHECK(RunCli("selfcal --session " + tmp / "s" + " --init " + tmp / "s/truth" + " --out " +
               tmp / "out")
            .exit_code == 2);
}
