// `stereocal perturb` through the CLI: exit 2 with the reason for a distorted calibration and for
// an existing output without --force; exit 0 and a session that opens otherwise.
#include <catch2/catch.hpp>
#include <filesystem>

#include "core/calibration_io.h"
#include "core/session.h"
#include "tests/eval/synthetic_session.h"
#include "tests/test_util.h"

using namespace stereocal;

TEST_CASE("perturb CLI: exit 2 on a distorted calibration, 0 on a pinhole one",
          "[integration][sim][perturb]") {
  test::TempDir dir("perturb-cli");
  test::WriteSyntheticSession(dir / "session", {1, false, 320, 240, std::nullopt});
  Calibration distorted;
  distorted.rig = test::SyntheticTruthRig();
  WriteCalDir(dir / "distorted", distorted, false);
  const std::string args = "perturb --session " + dir / "session" + " --out " + dir / "out" +
                           " --right-rotation-deg 0,0,0.05 --right-focal-scale 1.001 --cal ";
  const test::CommandResult refused = test::RunCli(args + dir / "distorted");
  INFO(refused.output);
  CHECK(refused.exit_code == 2);
  CHECK(refused.output.find("distortion") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "out/session.yaml"));

  Calibration pinhole = distorted;
  for (CameraModel* m : {&pinhole.rig.left, &pinhole.rig.right})
    *m =
        CameraModel(LensModel::kPinhole, {m->fx(), m->fy(), m->cx(), m->cy()}, m->width, m->height);
  WriteCalDir(dir / "pinhole", pinhole, false);
  const test::CommandResult ok = test::RunCli(args + dir / "pinhole");
  INFO(ok.output);
  CHECK(ok.exit_code == 0);
  CHECK(Session::Open(dir / "out").frames(1).size() == 1);
  CHECK(test::RunCli(args + dir / "pinhole").exit_code == 2);  // --out exists, no --force
  CHECK(test::RunCli(args + dir / "pinhole --force").exit_code == 0);
}
