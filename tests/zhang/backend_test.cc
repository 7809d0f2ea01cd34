// The mrcal and OpenCV backends on synthetic corners of a known rig: noise-free they recover the
// truth; with noise the errors are consistent with the reported 1-sigma.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "tests/zhang/synthetic.h"
#include "zhang/reference_calibrator.h"

using namespace stereocal;
using namespace stereocal::zhang;

namespace {

double Sigma(const nlohmann::json& info, const std::string& name) {
  const auto& names = info["state"]["names"];
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return info["state"]["sigma"][i].get<double>();
  FAIL("no state " << name);
  return 0;
}

}  // namespace

TEST_CASE("Both backends recover a synthetic stereo rig from noise-free corners", "[zhang]") {
  const test::SyntheticRig rig;
  const auto dets = rig.Detections(20, 0.0, true);
  for (Backend backend : {Backend::kMrcal, Backend::kOpenCv}) {
    INFO(BackendName(backend));
    ReferenceCalibrationOptions opt;
    opt.backend = backend;
    opt.optimize_board_warp = false;
    opt.outlier_rejection = false;
    const auto r = ReferenceCalibrator(opt).CalibrateDetections(dets, rig.board);
    const StereoRig& est = r.calibration.rig;
    REQUIRE(r.calibration.has_right);
    for (int i = 0; i < 4; ++i) {
      CHECK(est.left.intrinsics[i] == Approx(rig.left.intrinsics[i]).epsilon(2e-5));
      CHECK(est.right.intrinsics[i] == Approx(rig.right.intrinsics[i]).epsilon(2e-5));
    }
    // mrcal's regularisation pulls distortion slightly towards 0, even noise-free.
    CHECK(est.left.intrinsics[4] == Approx(rig.left.intrinsics[4]).margin(5e-4));
    CHECK((est.right_from_left.translation - rig.right_from_left.translation).norm() < 1e-5);
    CHECK(RotationAngleBetween(est.right_from_left.rotation, rig.right_from_left.rotation) < 1e-5);
    CHECK(r.calibration.info["residuals"]["rms_px"].get<double>() < 1e-3);
  }
}

TEST_CASE("With 0.3 px noise errors are consistent with the reported 1-sigma", "[zhang]") {
  const test::SyntheticRig rig;
  const auto dets = rig.Detections(25, 0.3, true);
  ReferenceCalibrationOptions opt;
  opt.optimize_board_warp = false;
  const auto r = ReferenceCalibrator(opt).CalibrateDetections(dets, rig.board);
  const auto& info = r.calibration.info;
  // Residual RMS of 2D errors with per-axis sigma 0.3: about 0.3 * sqrt(2).
  CHECK(info["residuals"]["rms_px"].get<double>() == Approx(0.3 * std::sqrt(2.0)).epsilon(0.1));
  CHECK(info["residuals"]["noise_sigma_px"].get<double>() == Approx(0.3).epsilon(0.1));
  const char* names[4] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    const double s = Sigma(info, std::string("left.") + names[i]);
    CHECK(s > 0);
    CHECK(s < 5);
    CHECK(std::abs(r.calibration.rig.left.intrinsics[i] - rig.left.intrinsics[i]) < 5 * s);
  }
  const double stx = Sigma(info, "right_from_left.tx");
  CHECK(std::abs(r.calibration.rig.right_from_left.translation.x() -
                 rig.right_from_left.translation.x()) < 5 * stx);
  CHECK(info["state"]["covariance"].size() == info["state"]["names"].size());
}

TEST_CASE("Mono calibration through both backends agrees on noisy corners", "[zhang]") {
  const test::SyntheticRig rig;
  const auto dets = rig.Detections(15, 0.2, false);
  ReferenceCalibrationOptions opt;
  opt.optimize_board_warp = false;
  opt.outlier_rejection = false;
  opt.backend = Backend::kMrcal;
  const auto a = ReferenceCalibrator(opt).CalibrateDetections(dets, rig.board);
  opt.backend = Backend::kOpenCv;
  const auto b = ReferenceCalibrator(opt).CalibrateDetections(dets, rig.board);
  CHECK_FALSE(a.calibration.has_right);
  // Same least-squares problem (no regularisation effect at this level): same optimum.
  CHECK(a.calibration.rig.left.fx() == Approx(b.calibration.rig.left.fx()).epsilon(1e-3));
  CHECK(a.calibration.rig.left.cx() == Approx(b.calibration.rig.left.cx()).margin(0.3));
  const double s = Sigma(b.calibration.info, "left.fx");
  CHECK(s > 0);
  CHECK(std::abs(b.calibration.rig.left.fx() - rig.left.fx()) < 4 * s);
}

TEST_CASE("Bad detections: too few views, mixed sizes, no board", "[zhang]") {
  const test::SyntheticRig rig;
  ReferenceCalibrationOptions opt;
  auto dets = rig.Detections(15, 0.0, false);
  {
    auto few = dets;
    int kept = 0;
    for (auto& d : few[0])
      if (d.found && ++kept > 2) {
        d.found = false;
        d.ids.clear();
        d.corners.clear();
      }
    try {
      ReferenceCalibrator(opt).CalibrateDetections(few, rig.board);
      FAIL("no exception");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains("only 2 of"));
      CHECK_THAT(e.what(), Catch::Contains("left"));
    }
  }
  {
    auto mixed = dets;
    mixed[0][3].width = 320;
    try {
      ReferenceCalibrator(opt).CalibrateDetections(mixed, rig.board);
      FAIL("no exception");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains("left3.png"));
      CHECK_THAT(e.what(), Catch::Contains("mixed image sizes"));
    }
  }
  {
    auto none = dets;
    for (auto& d : none[0]) d.found = false;
    try {
      ReferenceCalibrator(opt).CalibrateDetections(none, rig.board);
      FAIL("no exception");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains("no chessboard:9x6:0.03 board found"));
      CHECK_THAT(e.what(), Catch::Contains("left0.png"));
    }
  }
}
