// stereocal calibrate: reference calibration of an onshore board session (zhang/).
#include <iostream>

#include "apps/calibration_report.h"
#include "apps/commands.h"
#include "apps/pair_tolerance.h"
#include "core/error.h"
#include "zhang/reference_calibrator.h"

namespace stereocal::apps {

namespace {
struct CalibrateArgs {
  std::string session, out, backend = "mrcal", lensmodel = "LENSMODEL_OPENCV5", board,
                            detector = "sb", refine = "auto";
  bool single = false, force = false, json = false, no_outliers = false, no_warp = false,
       fix_intrinsics = false, quiet = false, radial_only = false, no_report = false;
  std::string thresholds, compare;  // the report's (apps/calibration_report.h)
  int threads = 0;
  double max_rms = 5.0;
  std::optional<double> pair_tolerance_ms;
};

void AddCalibrateOptions(CLI::App* cmd, CalibrateArgs* args) {
  cmd->add_option("--session", args->session, "session folder (session.yaml, cam0/, cam1/)")
      ->required();
  cmd->add_option("--out", args->out, "calibration folder to write (CALDIR)")->required();
  cmd->add_option("--backend", args->backend, "refinement: mrcal (default) or opencv");
  cmd->add_option("--lensmodel", args->lensmodel,
                  "LENSMODEL_PINHOLE|OPENCV4|OPENCV5 (default)|OPENCV8");
  cmd->add_option("--board", args->board,
                  "chessboard:COLSxROWS:SQUARE_M | apriltag-grid:COLSxROWS:SIZE_M:SPACING[:FAMILY]"
                  " (default: session.yaml target; COLSxROWS = inner corners / tags)");
  cmd->add_option("--detector", args->detector,
                  "chessboard detector: sb (findChessboardCornersSB, default) or classic "
                  "(findChessboardCorners); both refined by cornerSubPix");
  cmd->add_option("--refine", args->refine,
                  "chessboard corner refinement after cornerSubPix: auto (saddle after sb, none "
                  "after classic), cornersubpix (none), saddle (blurred-corner model fit)");
  cmd->add_flag("--single", args->single, "calibrate cam0 only (automatic for one camera)");
  cmd->add_flag("--force", args->force, "replace an existing CALDIR");
  cmd->add_flag("--json", args->json, "print calibration.json's summary as JSON on stdout");
  cmd->add_option("--threads", args->threads, "detection threads (0: all cores)");
  cmd->add_option("--max-rms", args->max_rms,
                  "RMS reprojection error (px) above which the solve counts as failed");
  cmd->add_flag("--no-outlier-rejection", args->no_outliers, "mrcal: keep every corner");
  cmd->add_flag("--no-board-warp", args->no_warp, "mrcal: do not solve for the board's flex");
  cmd->add_flag("--fix-intrinsics", args->fix_intrinsics,
                "opencv stereo: stereoCalibrate with CALIB_FIX_INTRINSIC");
  cmd->add_flag("--radial-only", args->radial_only,
                "opencv: hold p1 p2 k3 at 0 (radial k1 k2 only, e.g. to compare with BoofCV)");
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  AddPairToleranceOption(cmd, &args->pair_tolerance_ms);
  cmd->add_option(
      "--thresholds", args->thresholds,
      "the report's verdict thresholds (YAML, default report/calreport_thresholds.yaml);"
      " exit 3 when the verdict fails");
  cmd->add_option("--compare", args->compare,
                  "an earlier reference CALDIR: the report shows the projection difference to it");
  cmd->add_flag("--no-report", args->no_report,
                "write no report.html / calibration_report.json (faster)");
}

CalibrationReportOptions ReportOptions(const CalibrateArgs& args) {
  CalibrationReportOptions o;
  o.caldir = args.out;
  o.session = args.session;
  o.thresholds = args.thresholds;
  o.compare = args.compare;
  o.force = true;  // the CALDIR was just written, so its report is this calibration's
  o.quiet = args.quiet;
  return o;
}

zhang::ReferenceCalibrationOptions CalibrationOptions(const CalibrateArgs& args) {
  using namespace stereocal::zhang;
  ReferenceCalibrationOptions opt;
  opt.backend = BackendFromName(args.backend);
  const auto lens = LensModelFromName(args.lensmodel);
  if (!lens) throw InputError("--lensmodel " + args.lensmodel + ": unknown lens model");
  opt.lens = *lens;
  if (!args.board.empty()) opt.board = BoardSpec::Parse(args.board);
  opt.detection.detector = DetectorFromName(args.detector);
  opt.detection.refinement = RefinementFromName(args.refine);
  opt.detection.threads = args.threads;
  opt.single = args.single;
  opt.pair_tolerance_ms = args.pair_tolerance_ms;
  opt.max_rms_px = args.max_rms;
  opt.outlier_rejection = !args.no_outliers;
  opt.optimize_board_warp = !args.no_warp;
  opt.opencv_fix_intrinsics_in_stereo = args.fix_intrinsics;
  opt.radial_only = args.radial_only;
  opt.verbose = !args.quiet;
  return opt;
}

// calibration.json's summary (--json) or a few human lines on stdout.
void PrintCalibrationSummary(const zhang::ReferenceCalibration& result, const CalibrateArgs& args) {
  const nlohmann::json& info = result.calibration.info;
  if (args.json) {
    nlohmann::json out = info;
    out.erase("per_view");
    out["state"].erase("covariance");
    out["caldir"] = args.out;
    std::cout << out.dump(2) << "\n";
    return;
  }
  const StereoRig& rig = result.calibration.rig;
  const auto& r = info["residuals"];
  std::cout << "calibrate: " << info["backend"].get<std::string>() << " "
            << info["lens_model"].get<std::string>() << ", " << info["images"]["used"] << "/"
            << info["images"]["total"] << " images with the board, RMS "
            << r["rms_px"].get<double>() << " px, " << r["outliers"] << " outliers, "
            << info["timings_s"]["total"].get<double>() << " s\n";
  std::cout << "  left  fx " << rig.left.fx() << " fy " << rig.left.fy() << " cx " << rig.left.cx()
            << " cy " << rig.left.cy() << "\n";
  if (result.calibration.has_right) {
    std::cout << "  right fx " << rig.right.fx() << " fy " << rig.right.fy() << " cx "
              << rig.right.cx() << " cy " << rig.right.cy() << "\n";
    std::cout << "  baseline " << rig.Baseline() << " m\n";
  }
  std::cout << "  wrote " << args.out << "\n";
}

int RunCalibrate(const CalibrateArgs& args) {
  if (args.no_report && !(args.thresholds.empty() && args.compare.empty()))
    throw InputError("calibrate: --thresholds and --compare need the report (no --no-report)");
  if (!args.no_report) CheckCalibrationReportInputs(ReportOptions(args));
  const zhang::ReferenceCalibrator calibrator(CalibrationOptions(args));
  const zhang::ReferenceCalibration result = calibrator.CalibrateSession(args.session);
  zhang::WriteReferenceCalibration(args.out, result, args.force);
  PrintCalibrationSummary(result, args);
  if (!args.no_report) {
    MakeCalibrationReport(ReportOptions(args));
    if (!args.json) std::cout << "  report " << ReportHtmlPath(ReportOptions(args)) << "\n";
  }
  return 0;
}

}  // namespace

void AddCalibrateCommand(CLI::App& root, Runner* run) {
  AddCommand<CalibrateArgs>(
      root, run, "calibrate",
      "Reference calibration of a board session: detection, Zhang's closed form, mrcal or "
      "OpenCV refinement; writes a CALDIR (+ corners.vnl for mrcal-calibrate-cameras)",
      AddCalibrateOptions, RunCalibrate);
}

}  // namespace stereocal::apps
