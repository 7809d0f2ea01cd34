// The phases both self-calibration commands share (calibration_run.h).
#include "selfcal/calibration_run.h"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/version.h"

namespace stereocal::selfcal {

namespace fs = std::filesystem;

void CheckOutputFree(const std::string& out, bool force) {
  if (fs::exists(out) && !fs::is_empty(out) && !force)
    throw OverwriteRefused(out, ExistingOutput::kNonEmptyFolder);
}

std::string PriorDir(const SelfCalibrationOptions& opt) {
  return opt.prior.empty() ? opt.init : opt.prior;
}

namespace {

Calibration ReadInitialCalibration(const SelfCalibrationOptions& opt, const SessionInfo& si) {
  Calibration init = ReadCalDir(opt.init);
  if (!init.has_right)
    throw FileError(opt.init, "is a single-camera calibration; selfcal needs a stereo rig");
  if (!init.rig.left.SameSize(init.rig.right))
    throw FileError(opt.init, "left and right cameras have different image sizes");
  if (si.width > 0 && (si.width != init.rig.left.width || si.height != init.rig.left.height)) {
    std::ostringstream s;
    s << "calibration is for " << init.rig.left.width << "x" << init.rig.left.height
      << " images but session " << opt.session << " has " << si.width << "x" << si.height;
    throw FileError(opt.init, s.str());
  }
  return init;
}

std::optional<Calibration> ReadPriorCalibration(const SelfCalibrationOptions& opt,
                                                const Calibration& init) {
  if (opt.prior == "none") return std::nullopt;
  const std::string prior_dir = PriorDir(opt);
  Calibration prior = prior_dir == opt.init ? init : ReadCalDir(prior_dir);
  if (!prior.has_right || prior.rig.left.lens != init.rig.left.lens ||
      !prior.rig.left.SameSize(init.rig.left))
    throw FileError(prior_dir,
                    "prior calibration does not match the initial one (lens model, size, stereo)");
  return prior;
}

std::vector<StereoPairFiles> SessionPairs(const SelfCalibrationOptions& opt,
                                          const Session& session) {
  std::vector<StereoPairFiles> pairs = session.Pairs();
  if (opt.frames > 0 && static_cast<int>(pairs.size()) > opt.frames) pairs.resize(opt.frames);
  if (pairs.size() < 2) {
    throw FileError(opt.session, "needs at least 2 stereo pairs, found " +
                                     std::to_string(pairs.size()) + " with pairing tolerance " +
                                     session.PairToleranceText() +
                                     " (a larger --pair-tolerance-ms may pair more frames)");
  }
  return pairs;
}

}  // namespace

RunInputs LoadRunInputs(const SelfCalibrationOptions& opt) {
  Session session = Session::Open(opt.session, opt.pair_tolerance_ms);
  Calibration init = ReadInitialCalibration(opt, session.info());
  std::optional<Calibration> prior = ReadPriorCalibration(opt, init);
  std::vector<StereoPairFiles> pairs = SessionPairs(opt, session);
  return {std::move(session), std::move(init), std::move(prior), std::move(pairs)};
}

OutlierInjector::OutlierInjector(double fraction, unsigned seed, int width, int height)
    : fraction_(fraction), width_(width), height_(height), rng_(seed) {}

Eigen::Vector2d OutlierInjector::RandomPixel() {
  return Eigen::Vector2d(uniform_(rng_) * (width_ - 1), uniform_(rng_) * (height_ - 1));
}

int OutlierInjector::Inject(std::vector<Triplet>* triplets) {
  int n = 0;
  for (Triplet& t : *triplets) {
    if (uniform_(rng_) >= fraction_) continue;
    t.obs[std::min(2, static_cast<int>(uniform_(rng_) * 3))].q = RandomPixel();
    ++n;
  }
  return n;
}

int OutlierInjector::Inject(std::vector<StereoMatch>* stereo_matches) {
  int n = 0;
  for (StereoMatch& m : *stereo_matches) {
    if (uniform_(rng_) >= fraction_) continue;
    (uniform_(rng_) < 0.5 ? m.ql : m.qr) = RandomPixel();
    ++n;
  }
  return n;
}

CalibrationInfo SelfcalInfoHeader(const std::string& method, const std::string& method_detail,
                                  LensModel lens, const SelfCalibrationOptions& opt) {
  CalibrationInfo info;
  info.method = method;
  info.method_detail = method_detail;
  info.software = CurrentSoftware();
  info.lens_model = LensModelName(lens);
  info.inputs = {{"session", opt.session}, {"init", opt.init}, {"prior", PriorDir(opt)}};
  return info;
}

nlohmann::json RelativeDegJson(const RigState& s) {
  return {{"roll", s.rotation[kRoll] * kRadToDeg},
          {"pitch", s.rotation[kPitch] * kRadToDeg},
          {"yaw", s.rotation[kYaw] * kRadToDeg}};
}

std::vector<std::vector<double>> MatrixRows(const Eigen::MatrixXd& m) {
  std::vector<std::vector<double>> rows;
  for (int r = 0; r < m.rows(); ++r) {
    rows.emplace_back();
    for (int c = 0; c < m.cols(); ++c) rows.back().push_back(m(r, c));
  }
  return rows;
}

void SetSolvedState(const std::vector<std::string>& free_params, const Eigen::MatrixXd& covariance,
                    const std::string& covariance_note, double variance_factor, double baseline_m,
                    CalibrationState* state) {
  state->free = free_params;
  state->covariance = MatrixRows(covariance);
  state->covariance_names = free_params;
  state->covariance_note = covariance_note;
  state->variance_factor = variance_factor;
  state->baseline_m = baseline_m;
}

void SetVerdict(const Acceptance& acceptance, CalibrationInfo* info) {
  info->accepted = acceptance.accepted;
  info->acceptance = acceptance.ToJson();
}

Acceptance AcceptanceSwitchedOff() {
  Acceptance a;
  a.reasons.push_back("acceptance test switched off (--no-acceptance)");
  a.AddChecks({});  // nothing was checked: say so
  return a;
}

void ReportVerdict(const Acceptance& acceptance, const std::string& init) {
  if (acceptance.accepted) {
    std::cerr << "selfcal: accepted (held-out coplanarity median " << acceptance.initial_median_px
              << " -> " << acceptance.new_median_px << " px over " << acceptance.matches
              << " matches, z " << acceptance.z << ")\n";
  } else {
    std::cerr << "selfcal: not accepted; the initial calibration " << init
              << " stays the recommendation:";
    for (const std::string& r : acceptance.reasons) std::cerr << "\n  - " << r;
    std::cerr << "\n";
  }
  for (const CheckResult& c : acceptance.checks)
    if (!c.Contradicts()) std::cerr << "selfcal: check: " << c.reason << "\n";
  for (const std::string& n : acceptance.notes) std::cerr << "selfcal: " << n << "\n";
}

std::string EpochsCsv(const std::vector<std::string>& names,
                      const std::vector<std::string>& sigma_names,
                      const std::vector<EpochRow>& rows) {
  std::ostringstream f;
  f << "#epoch,pair,t_ns,observations";
  for (const std::string& n : names) f << "," << n;
  for (const std::string& n : sigma_names) f << ",sigma." << n;
  f << "\n" << std::setprecision(12);
  for (const EpochRow& r : rows) {
    f << r.epoch << "," << r.pair << "," << r.t_ns << "," << r.observations;
    for (double v : r.values) f << "," << v;
    for (double v : r.sigma) f << "," << v;
    f << "\n";
  }
  return f.str();
}

void WriteSelfcalCalDir(const SelfCalibrationOptions& opt, const StereoRig& rig,
                        const CalibrationInfo& info, const std::string& epochs_csv) {
  Calibration out;
  out.rig = rig;
  out.has_right = true;
  out.info = ToJson(info);
  std::map<std::string, std::string> extra;
  if (!epochs_csv.empty()) extra["epochs.csv"] = epochs_csv;
  WriteCalDir(opt.out, out, opt.force, extra);
}

}  // namespace stereocal::selfcal
