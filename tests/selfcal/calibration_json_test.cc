// The reference calibration as self-calibration reads it: `stereocal calibrate` on the OpenCV
// stereo chessboard pairs (tests/data/opencv_stereo_chess) writes a calibration.json that the
// schema accepts (docs/schemas/calibration.schema.json), that reads back through the typed view
// (core/calibration_json.h), and whose 1-sigma the SRE prior adds to the drift.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "core/calibration_io.h"
#include "selfcal/self_calibrator.h"
#include "tests/selfcal/check_schema.h"
#include "tests/test_util.h"
#include "tests/zhang/session_util.h"

using namespace stereocal;
using namespace stereocal::selfcal;

TEST_CASE("calibrate's calibration.json: schema, typed view and the SRE prior",
          "[selfcal][calibration_json]") {
  stereocal::test::TempDir tmp("calibration-json");
  stereocal::test::MakeSession(
      tmp / "session",
      {stereocal::test::OpenCvStereoImages("left"), stereocal::test::OpenCvStereoImages("right")},
      640, 480, stereocal::test::Chessboard(9, 6, 1.0));
  for (const std::string backend : {"mrcal", "opencv"}) {
    INFO(backend);
    const std::string caldir = tmp / ("cal-" + backend);
    const auto r =
        stereocal::test::RunCli("calibrate --session " + (tmp / "session") + " --out " + caldir +
                                " --backend " + backend + " --detector classic --quiet");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    selfcal::test::CheckCalibrationSchema(caldir);

    const Calibration cal = ReadCalDir(caldir);
    const CalibrationInfo info = ParseCalibrationInfo(cal.info);
    CHECK(info.method.rfind("reference", 0) == 0);
    CHECK(info.lens_model == "LENSMODEL_OPENCV5");
    CHECK(info.timings_s.count("total") == 1);
    REQUIRE(info.state);
    CHECK(info.state->names.size() == info.state->values.size());
    CHECK(info.state->covariance.size() == info.state->names.size());
    const std::optional<double> fx_sigma = info.state->SigmaOf("left.fx");
    const std::optional<double> ry_sigma = info.state->SigmaOf("right_from_left.ry");
    REQUIRE(fx_sigma);
    REQUIRE(ry_sigma);
    CHECK(*fx_sigma > 0);
    // The extras (residuals, board, per-view figures) come through verbatim.
    CHECK(info.extra.at("residuals").at("rms_px").get<double>() > 0);
    CHECK(ToJson(info) == cal.info);

    // The prior: each free parameter's reference 1-sigma in quadrature with the drift; the
    // reference's right_from_left.ry stands for yaw.
    const RigState mean = RigState::FromRig(cal.rig);
    const PriorSpec prior = PriorFromCalibrationInfo(info, mean, {"left.fx", "yaw"}, false);
    CHECK(prior.sigma.at("left.fx") ==
          Approx(std::hypot(DefaultDriftSigma("left.fx", mean), *fx_sigma)).epsilon(1e-12));
    CHECK(prior.sigma.at("yaw") ==
          Approx(std::hypot(DefaultDriftSigma("yaw", mean), *ry_sigma)).epsilon(1e-12));
  }
}
