// stereocal selfcal: self-calibration of a sea session (selfcal/self_calibrator.h: SRE,
// selfcal/epipolar_calibrator.h: epipolar).
#include <iomanip>
#include <iostream>
#include <vector>

#include "apps/commands.h"
#include "apps/depth_checks.h"
#include "apps/enum_option.h"
#include "apps/pair_tolerance.h"
#include "core/calibration_io.h"
#include "core/error.h"
#include "selfcal/epipolar_calibrator.h"
#include "selfcal/observability.h"
#include "selfcal/self_calibrator.h"

namespace stereocal::apps {

namespace {

enum class Method { kSre, kEpipolar };

struct SelfcalArgs {
  selfcal::SelfCalibrationOptions options;
  selfcal::EpipolarRunOptions epipolar;
  Method method = Method::kSre;
  LidarCheckOptions lidar_check;
  TargetCheckOptions target_check;
  std::vector<double> lidar_range_m;  // --lidar-check-range-m: empty or MIN MAX
  double detect_scale = 0;            // --detect-scale; 0: the method's (DetectScaleOf)
  bool json = false, no_ransac = false, no_whitening = false;
  // The options only one method honours (their groups in the help).
  CLI::Option_group* sre_only = nullptr;
  CLI::Option_group* epipolar_only = nullptr;
};

// An option of the other method is refused by name, before anything is read: it would otherwise
// be silently ignored.
void CheckMethodOptions(const SelfcalArgs& a) {
  const bool sre = a.method == Method::kSre;
  const CLI::Option_group* other = sre ? a.epipolar_only : a.sre_only;
  for (const CLI::Option* opt : other->get_options())
    if (opt->count() > 0)
      throw InputError(opt->get_name() + ": an option of --method " + (sre ? "epipolar" : "sre") +
                       " only; --method " + (sre ? "sre" : "epipolar") + " cannot honour it");
}

int PrintEpipolar(const selfcal::EpipolarCalibrationResult& r, const std::string& out, bool json) {
  if (json) {
    std::cout << ToJson(r.info).dump(2) << "\n";
    return 0;
  }
  const nlohmann::json& d = r.info.extra.at("relative_deg");
  std::cout << std::fixed << std::setprecision(4) << "selfcal (epipolar): wrote " << out
            << "\n  relative roll pitch yaw [deg] = " << d["roll"].get<double>() << " "
            << d["pitch"].get<double>() << " " << d["yaw"].get<double>()
            << "\n  right/left focal ratio = " << std::setprecision(6)
            << r.solution.x[selfcal::kEpiFocalRatio]
            << "\n  matches: " << r.info.extra.at("matches").dump()
            << "\n  timings [s]: " << nlohmann::json(r.info.timings_s).dump()
            << "\n  weak: " << r.solution.weakest_direction
            << "\n  accepted: " << (r.acceptance.accepted ? "yes" : "no") << "\n";
  return 0;
}

int PrintSre(const selfcal::SelfCalibrationResult& r, const std::string& out, bool json) {
  if (json) {
    std::cout << ToJson(r.info).dump(2) << "\n";
    return 0;
  }
  const selfcal::RigState& s = r.solution.state;
  std::cout << std::fixed << std::setprecision(4) << "selfcal: wrote " << out << "\n"
            << "  left  fx fy cx cy = " << s.left[0] << " " << s.left[1] << " " << s.left[2] << " "
            << s.left[3] << "\n  right fx fy cx cy = " << s.right[0] << " " << s.right[1] << " "
            << s.right[2] << " " << s.right[3]
            << "\n  relative roll pitch yaw [deg] = " << s.rotation[0] * selfcal::kRadToDeg << " "
            << s.rotation[1] * selfcal::kRadToDeg << " " << s.rotation[2] * selfcal::kRadToDeg
            << "\n";
  const nlohmann::json& t = r.info.extra.at("triplets");
  for (const char* c : {"sre1", "sre2"})
    if (t.contains(c)) std::cout << "  " << c << " triplets: " << t[c].dump() << "\n";
  std::cout << "  timings [s]: " << nlohmann::json(r.info.timings_s).dump() << "\n";
  for (const selfcal::ObservedDirection& w :
       selfcal::ParseObservability(r.info.observability).weakest)
    std::cout << "  weak: " << w.summary << "\n";
  return 0;
}

// --detect-scale, with 0 (the default) resolved to the method's scale: the one place it is.
double DetectScaleOf(const SelfcalArgs& a) {
  if (a.detect_scale != 0) return a.detect_scale;
  return a.method == Method::kSre ? selfcal::kSreDetectScale : selfcal::kEpipolarDetectScale;
}

int RunSelfcal(SelfcalArgs args) {
  selfcal::SelfCalibrationOptions& opt = args.options;
  opt.matching.ransac = !args.no_ransac;
  opt.whiten = !args.no_whitening;
  opt.matching.detect_scale = DetectScaleOf(args);
  CheckMethodOptions(args);
  // The options' one check, for the whole run (the library below takes them as checked); the
  // checks that need eval's stereo depth (apps/depth_checks.h) follow, so a bad session fails
  // here as it would in the run.
  opt.Check();
  if (!args.lidar_range_m.empty()) {
    args.lidar_check.lidar.fit_min_m = args.lidar_range_m[0];
    args.lidar_check.lidar.fit_max_m = args.lidar_range_m[1];
  }
  opt.independent_checks =
      SessionDepthChecks(Session::Open(opt.session, opt.pair_tolerance_ms), args.lidar_check,
                         args.target_check, ReadCalDir(opt.init).rig);
  if (args.method == Method::kEpipolar)
    return PrintEpipolar(selfcal::RunEpipolarCalibration(opt, args.epipolar), opt.out, args.json);
  return PrintSre(selfcal::RunSelfCalibration(opt), opt.out, args.json);
}

void AddMethodAndFiles(CLI::App* cmd, SelfcalArgs* a) {
  static const selfcal::OptionNames<Method> kMethodNames = {{"sre", Method::kSre},
                                                            {"epipolar", Method::kEpipolar}};
  AddEnumOption(cmd, "--method", &a->method, kMethodNames,
                "sre (scale restraints + navigation) | epipolar (stereo matches only: rotation "
                "and right/left focal ratio, no navigation needed; docs/epipolar.md)");
  a->sre_only = cmd->add_option_group("SRE only", "options --method epipolar refuses (exit 2)");
  a->epipolar_only =
      cmd->add_option_group("epipolar only", "options --method sre refuses (exit 2)");
  a->epipolar_only
      ->add_option("--max-pairs", a->epipolar.max_pairs,
                   "batch: at most N stereo pairs, evenly spaced (0: all)")
      ->capture_default_str();
  selfcal::SelfCalibrationOptions& o = a->options;
  cmd->add_option("--session", o.session, "session folder (images, nav0, session.yaml)")
      ->required();
  cmd->add_option("--init", o.init, "initial CALDIR, e.g. the onshore reference")->required();
  cmd->add_option("--out", o.out, "output CALDIR")->required();
}

void AddModelOptions(CLI::App* cmd, SelfcalArgs* a) {
  selfcal::SelfCalibrationOptions& o = a->options;
  AddEnumOption(cmd, "--features", &o.matching.features, selfcal::FeatureKindNames(),
                "feature detector");
  cmd->add_option("--detect-scale", a->detect_scale,
                  "detect features on the image resized by this factor (0.25-1; 0.75 halves the "
                  "feature time); 0: the method's default (sre 0.75, epipolar 1)")
      ->capture_default_str();
  cmd->add_option("--refine-window", o.matching.refine_window_px,
                  "window side (px) of the full-resolution Lucas-Kanade refinement of every "
                  "match; 0: keep the detector's positions")
      ->capture_default_str();
  AddEnumOption(cmd, "--mode", &o.mode, selfcal::RunModeNames(),
                "batch | incremental (per-epoch estimates in OUT/epochs.csv)");
  a->sre_only->add_option("--constellations", o.constellations, "sre1,sre2 or one of them")
      ->capture_default_str();
  cmd->add_option("--free", o.free,
                  "free parameters: default, all, intrinsics, extrinsics, distortion, left, right, "
                  "left.fx, yaw, ty, ...; the time offsets nav_dt, right_dt (or timing) only when "
                  "named (sre); the right image's saddle right.vertical_saddle (sre default); "
                  "-NAME removes")
      ->capture_default_str();
  cmd->add_option(
      "--prior", o.prior,
      "CALDIR whose values and sigmas are the Gaussian prior (default: --init), or none");
  cmd->add_option("--robust", o.robust, "cauchy:S | huber:S | none (S in sigmas)")
      ->capture_default_str();
  cmd->add_flag("--no-ransac", a->no_ransac,
                "skip the fundamental-matrix RANSAC and the epipolar check");
  a->sre_only->add_flag("--no-whitening", a->no_whitening,
                        "equal weights for all residuals of a kind (thesis-like)");
  a->sre_only
      ->add_option("--temporal-gap", o.temporal_gap,
                   "epochs between temporal partners, or auto (>= 5 m motion)")
      ->capture_default_str();
  cmd->add_option("--frames", o.frames, "use only the first N stereo pairs (0: all)");
  AddPairToleranceOption(cmd, &o.pair_tolerance_ms);
}

void AddSolveOptions(CLI::App* cmd, SelfcalArgs* a) {
  selfcal::SelfCalibrationOptions& o = a->options;
  cmd->add_option("--pixel-sigma", o.solve.pixel_sigma, "keypoint noise, px")
      ->capture_default_str();
  a->sre_only->add_option("--per-cell", o.matching.per_cell, "bucketing: triplets per 64 px cell")
      ->capture_default_str();
  cmd->add_option("--inject-outliers", o.inject_outliers,
                  "robustness test: replace this fraction of the triplets and stereo matches by "
                  "random pixels after matching (e.g. 0.2)");
  cmd->add_option("--inject-seed", o.inject_seed, "random seed of --inject-outliers")
      ->capture_default_str();
  AddEnumOption(a->sre_only, "--nav-prior", &o.solve.nav_prior, selfcal::NavPriorNames(),
                "navigation corrections' prior: gauss-markov (correlated, sigmas from nav0) | "
                "white (independent per epoch)");
  a->sre_only->add_option(
      "--nav-error", o.nav_error,
      "navigation error model beyond nav0's std columns, repeatable: "
      "position_sigma_m=S[,S,S], position_tau_s=T, attitude_sigma_deg=S[,S,S], "
      "attitude_tau_s=T (defaults 0.4,0.3,0.8 m / 60 s, 0.02,0.02,0.05 deg / 100 s)");
  AddEnumOption(a->sre_only, "--focal-prior", &o.focal_prior, selfcal::FocalPriorNames(),
                "focal lengths' prior: structured (common scale, right/left ratio, pixel "
                "aspects) | independent");
  cmd->add_flag("!--no-acceptance", o.acceptance,
                "solve on all pairs and skip the do-no-harm test (calibration.json accepted: "
                "false)");
  cmd->add_option("--systematic-px", o.solve.systematic_px,
                  "systematic keypoint error the hold-by-prior decision allows for, px RMS, "
                  "both methods; epipolar: the warp the coplanarity residuals show beyond the "
                  "model where it is larger (0: statistics only)")
      ->capture_default_str();
  cmd->add_flag("!--no-hold", o.solve.hold_unsupported,
                "do not hold what the data cannot support at the prior (both methods)");
  a->sre_only->add_flag(
      "!--no-depth-split", o.solve.depth_split,
      "do not test the common focal scale on near / far triplets (the depth split's "
      "disagreement is its systematic sigma)");
  a->sre_only
      ->add_option("--depth-split-m", o.solve.depth_split_m,
                   "stereo depth at which the depth split cuts the triplets, m (0: their median)")
      ->capture_default_str();
}

void AddCheckOptions(CLI::App* cmd, SelfcalArgs* a) {
  selfcal::SelfCalibrationOptions& o = a->options;
  cmd->add_option("--nav-scale-sigma-pct", o.nav_scale_sigma_pct,
                  "1-sigma of the navigation's own distance scale, %, in the held-out navigation "
                  "check of the depth scale (docs/selfcal.md \"Independent checks\")")
      ->capture_default_str();
  cmd->add_option("--lidar-check-frames", a->lidar_check.max_frames,
                  "sessions with lidar0/: frames of the LiDAR depth check of the depth scale and "
                  "yaw (0: no LiDAR check)")
      ->capture_default_str();
  cmd->add_option("--target-check-frames", a->target_check.max_frames,
                  "sessions with target boat GNSS (target0/ ...): frames of the target GNSS "
                  "check of the depth scale and yaw (0: no target check)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--lidar-check-range-m", a->lidar_range_m,
                  "range of the LiDAR depth check's fit, metres MIN MAX (default 10 40: nearer "
                  "points carry the LiDAR-camera parallax)")
      ->expected(2)
      ->check(CLI::PositiveNumber);
}

void AddRunFlags(CLI::App* cmd, SelfcalArgs* a) {
  selfcal::SelfCalibrationOptions& o = a->options;
  cmd->add_option("--threads", o.num_threads, "threads")->capture_default_str();
  cmd->add_flag("--force", o.force, "overwrite a non-empty --out");
  cmd->add_flag("--json", a->json, "print calibration.json to stdout");
  cmd->add_flag("-v,--verbose", o.verbose, "progress on stderr");
}

void AddSelfcalOptions(CLI::App* cmd, SelfcalArgs* args) {
  AddMethodAndFiles(cmd, args);
  AddModelOptions(cmd, args);
  AddSolveOptions(cmd, args);
  AddCheckOptions(cmd, args);
  AddRunFlags(cmd, args);
}

}  // namespace

void AddSelfcalCommand(CLI::App& root, Runner* run) {
  AddCommand<SelfcalArgs>(root, run, "selfcal",
                          "rig-free stereo self-calibration (Scale Restraint "
                          "Equations) from a sea session and its navigation",
                          AddSelfcalOptions, RunSelfcal);
}

}  // namespace stereocal::apps
