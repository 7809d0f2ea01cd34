// One spelling per key in calibration.json (core/calibration_json.h, core/version.h): the one
// software block (with the keys of older files still read), and extra files such as epochs.csv
// written with the CALDIR rather than after it.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/calibration_io.h"
#include "core/calibration_json.h"
#include "core/version.h"
#include "tests/test_util.h"

using namespace stereocal;

namespace {

Calibration SmallRig() {
  Calibration cal;
  cal.rig.left = CameraModel(LensModel::kPinhole, {500, 500, 320, 240}, 640, 480);
  cal.rig.right = cal.rig.left;
  cal.rig.right_from_left.translation = Eigen::Vector3d(-0.5, 0, 0);
  return cal;
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("calibration.json: one software block; older files' keys read into it",
          "[core][calibration_json]") {
  const CalibrationInfo old = ParseCalibrationInfo(
      nlohmann::json{{"software_version", "0.0.9"}, {"software_git", "abc123"}});
  CHECK(old.software.name == "stereocal");
  CHECK(old.software.version == "0.0.9");
  CHECK(old.software.git == "abc123");
  const nlohmann::json written = ToJson(old);
  CHECK(written.at("software") ==
        nlohmann::json({{"name", "stereocal"}, {"version", "0.0.9"}, {"git", "abc123"}}));
  CHECK_FALSE(written.contains("software_version"));
  CHECK_FALSE(written.contains("software_git"));
  CHECK_THROWS_WITH(ParseCalibrationInfo(nlohmann::json{{"software", {{"version", 1}}}}),
                    Catch::Contains("'software.version' must be a string"));

  // The CALDIR writer keeps the calibrator's block and adds this build's when there is none.
  Calibration cal = SmallRig();
  cal.info = written;
  CHECK(CalibrationFileJson(cal).at("software").at("version") == "0.0.9");
  cal.info = nlohmann::json::object();
  CHECK(CalibrationFileJson(cal).at("software") == ToJson(CurrentSoftware()));
  CHECK(CurrentSoftware().version == SoftwareVersion());
}

TEST_CASE("WriteCalDir: extra files appear with the CALDIR, and --force replaces them",
          "[core][calibration_json]") {
  stereocal::test::TempDir tmp("extra-files");
  const std::string dir = tmp / "cal";
  WriteCalDir(dir, SmallRig(), false, {{"epochs.csv", "#epoch\n0\n"}});
  CHECK(Slurp(dir + "/epochs.csv") == "#epoch\n0\n");
  CHECK(std::filesystem::exists(dir + "/calibration.json"));
  WriteCalDir(dir, SmallRig(), true, {{"epochs.csv", "#epoch\n1\n"}});
  CHECK(Slurp(dir + "/epochs.csv") == "#epoch\n1\n");
  // No temporary sibling is left behind.
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) entries += e.exists();
  CHECK(entries == 1);
}
