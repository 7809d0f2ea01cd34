// Checks a CALDIR's calibration.json against docs/schemas/calibration.schema.json with the
// independent validator (tests/test_util.h ValidateJson).
#pragma once

#include <catch2/catch.hpp>
#include <string>

#include "tests/test_util.h"

namespace stereocal::selfcal::test {

inline void CheckCalibrationSchema(const std::string& caldir) {
  const auto v = stereocal::test::ValidateJson("calibration", caldir + "/calibration.json");
  INFO(caldir << ": " << v.output);
  CHECK(v.exit_code == 0);
}

}  // namespace stereocal::selfcal::test
