// stereocal selfcal: SRE self-calibration of a sea session (selfcal/self_calibrator.h).
#include <iomanip>
#include <iostream>

#include "apps/commands.h"
#include "apps/pair_tolerance.h"
#include "selfcal/epipolar_calibrator.h"
#include "selfcal/self_calibrator.h"

namespace stereocal::apps {

namespace {

int RunEpipolarSelfcal(const selfcal::SelfCalibrationOptions& opt,
                       const selfcal::EpipolarRunOptions& run, bool json) {
  const selfcal::EpipolarCalibrationResult r = selfcal::RunEpipolarCalibration(opt, run);
  if (json) {
    std::cout << r.info.dump(2) << "\n";
    return 0;
  }
  const auto& d = r.info["relative_deg"];
  std::cout << std::fixed << std::setprecision(4) << "selfcal (epipolar): wrote " << opt.out
            << "\n  relative roll pitch yaw [deg] = " << d["roll"].get<double>() << " "
            << d["pitch"].get<double>() << " " << d["yaw"].get<double>()
            << "\n  right/left focal ratio = " << std::setprecision(6)
            << r.solution.x[selfcal::kEpiFocalRatio] << "\n  matches: " << r.info["matches"].dump()
            << "\n  timings [s]: " << r.info["timings_s"].dump()
            << "\n  weak: " << r.solution.weakest_direction
            << "\n  accepted: " << (r.acceptance.accepted ? "yes" : "no") << "\n";
  return 0;
}

}  // namespace

void AddSelfcalCommand(CLI::App& root, Runner* run) {
  CLI::App* cmd = root.add_subcommand("selfcal",
                                      "rig-free stereo self-calibration (Scale Restraint "
                                      "Equations) from a sea session and its navigation");
  auto opt = std::make_shared<selfcal::SelfCalibrationOptions>();
  auto json = std::make_shared<bool>(false);
  auto no_ransac = std::make_shared<bool>(false);
  auto no_whitening = std::make_shared<bool>(false);
  auto method = std::make_shared<std::string>("sre");
  cmd->add_option("--method", *method,
                  "sre (scale restraints + navigation) | epipolar (stereo matches only: rotation "
                  "and right/left focal ratio, no navigation needed; docs/epipolar.md)")
      ->check(CLI::IsMember({"sre", "epipolar"}))
      ->capture_default_str();
  auto epi = std::make_shared<selfcal::EpipolarRunOptions>();
  cmd->add_option("--max-pairs", epi->max_pairs,
                  "epipolar, batch: at most N stereo pairs, evenly spaced (0: all)")
      ->capture_default_str();
  cmd->add_option("--session", opt->session, "session folder (images, nav0, session.yaml)")
      ->required();
  cmd->add_option("--init", opt->init, "initial CALDIR, e.g. the onshore reference")->required();
  cmd->add_option("--out", opt->out, "output CALDIR")->required();
  cmd->add_option("--features", opt->matching.features, "sift | orb | akaze")
      ->capture_default_str();
  cmd->add_option("--mode", opt->mode,
                  "batch | incremental (per-epoch estimates in OUT/epochs.csv)")
      ->capture_default_str();
  cmd->add_option("--constellations", opt->constellations, "sre1,sre2 or one of them")
      ->capture_default_str();
  cmd->add_option("--free", opt->free,
                  "free parameters: default, all, intrinsics, extrinsics, distortion, left, right, "
                  "left.fx, yaw, ty, "
                  "...; -NAME removes")
      ->capture_default_str();
  cmd->add_option(
      "--prior", opt->prior,
      "CALDIR whose values and sigmas are the Gaussian prior (default: --init), or none");
  cmd->add_option("--robust", opt->robust, "cauchy:S | huber:S | none (S in sigmas)")
      ->capture_default_str();
  cmd->add_flag("--no-ransac", *no_ransac,
                "skip the fundamental-matrix RANSAC and the epipolar check");
  cmd->add_flag("--no-whitening", *no_whitening,
                "equal weights for all residuals of a kind (thesis-like)");
  cmd->add_option("--temporal-gap", opt->temporal_gap,
                  "epochs between temporal partners, or auto (>= 5 m motion)")
      ->capture_default_str();
  cmd->add_option("--frames", opt->frames, "use only the first N stereo pairs (0: all)");
  AddPairToleranceOption(cmd, &opt->pair_tolerance_ms);
  cmd->add_option("--pixel-sigma", opt->solve.pixel_sigma, "keypoint noise, px")
      ->capture_default_str();
  cmd->add_option("--per-cell", opt->matching.per_cell, "bucketing: triplets per 64 px cell")
      ->capture_default_str();
  cmd->add_option("--inject-outliers", opt->inject_outliers,
                  "robustness test: replace this fraction of the triplets and stereo matches by "
                  "random pixels after matching (e.g. 0.2)");
  cmd->add_option("--inject-seed", opt->inject_seed, "random seed of --inject-outliers")
      ->capture_default_str();
  cmd->add_option("--nav-prior", opt->solve.nav_prior,
                  "navigation corrections' prior: gauss-markov (correlated, sigmas from nav0) | "
                  "white (independent per epoch)")
      ->capture_default_str();
  cmd->add_option("--focal-prior", opt->focal_prior,
                  "focal lengths' prior: structured (common scale, right/left ratio, pixel "
                  "aspects) | independent")
      ->capture_default_str();
  cmd->add_flag("!--no-acceptance", opt->acceptance,
                "solve on all pairs and skip the do-no-harm test (calibration.json accepted: "
                "false)");
  cmd->add_flag("!--no-hold", opt->solve.hold_unsupported,
                "do not hold what the data cannot support at the prior");
  cmd->add_option("--threads", opt->matching.num_threads, "threads")->capture_default_str();
  cmd->add_flag("--force", opt->force, "overwrite a non-empty --out");
  cmd->add_flag("--json", *json, "print calibration.json to stdout");
  cmd->add_flag("-v,--verbose", opt->verbose, "progress on stderr");
  cmd->callback([run, opt, json, no_ransac, no_whitening, method, epi] {
    *run = [opt, json, no_ransac, no_whitening, method, epi] {
      opt->matching.ransac = !*no_ransac;
      opt->whiten = !*no_whitening;
      if (*method == "epipolar") return RunEpipolarSelfcal(*opt, *epi, *json);
      const selfcal::SelfCalibrationResult r = selfcal::RunSelfCalibration(*opt);
      if (*json) {
        std::cout << r.info.dump(2) << "\n";
        return 0;
      }
      const auto& s = r.solution.state;
      std::cout << std::fixed << std::setprecision(4) << "selfcal: wrote " << opt->out << "\n"
                << "  left  fx fy cx cy = " << s.left[0] << " " << s.left[1] << " " << s.left[2]
                << " " << s.left[3] << "\n  right fx fy cx cy = " << s.right[0] << " " << s.right[1]
                << " " << s.right[2] << " " << s.right[3]
                << "\n  relative roll pitch yaw [deg] = " << s.rotation[0] * selfcal::kRadToDeg
                << " " << s.rotation[1] * selfcal::kRadToDeg << " "
                << s.rotation[2] * selfcal::kRadToDeg << "\n";
      const auto& t = r.info["triplets"];
      for (const char* c : {"sre1", "sre2"})
        if (t.contains(c)) std::cout << "  " << c << " triplets: " << t[c].dump() << "\n";
      std::cout << "  timings [s]: " << r.info["timings_s"].dump() << "\n";
      for (const auto& w : r.info["observability"]["weakest"])
        std::cout << "  weak: " << w["summary"].get<std::string>() << "\n";
      return 0;
    };
  });
}

}  // namespace stereocal::apps
