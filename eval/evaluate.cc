#include "eval/evaluate.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <yaml-cpp/yaml.h>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/session.h"
#include "core/version.h"
#include "eval/compare.h"
#include "eval/session_disparity.h"

namespace stereocal {

namespace fs = std::filesystem;

void EvalOptions::Check() const {
  if (session.empty()) throw InputError("eval: --session is required");
  if (out.empty()) throw InputError("eval: --out is required");
  if (frames < 0) throw InputError("eval: --frames must be >= 0");
  for (size_t i = 0; i < calibrations.size(); ++i)
    for (size_t j = i + 1; j < calibrations.size(); ++j)
      if (calibrations[i].first == calibrations[j].first) throw InputError("eval: calibration name '" + calibrations[i].first + "' given twice");
  diff.Check();
  rect.Check();
  sgbm.Check();
  depth.Check();
}

std::pair<std::string, std::string> ParseNamedCal(const std::string& arg) {
  const size_t eq = arg.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == arg.size())
    throw InputError("--cal '" + arg + "': expected NAME=CALDIR");
  const std::string name = arg.substr(0, eq);
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
      throw InputError("--cal '" + arg + "': NAME may contain only letters, digits, '_' and '-'");
  return {name, arg.substr(eq + 1)};
}

EvalThresholds LoadEvalThresholds(const std::string& path) {
  EvalThresholds t;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("cannot read the thresholds: ") + e.what());
  }
  if (!root.IsMap()) throw FileError(path, "expected a mapping of thresholds");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    double* field = key == "rect_median_abs_dy_px" ? &t.rect_median_abs_dy_px
                    : key == "depth_abs_error_sigmas" ? &t.depth_abs_error_sigmas
                    : key == "depth_bias_sigmas" ? &t.depth_bias_sigmas : nullptr;
    if (!field) throw FileError(path, key + ": unknown key (rect_median_abs_dy_px, depth_abs_error_sigmas, depth_bias_sigmas)");
    try {
      *field = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw FileError(path, key + ": not a number");
    }
    if (!(*field > 0)) throw FileError(path, key + ": must be > 0");
  }
  return t;
}

std::string EvalFailures(const nlohmann::json& s) {
  std::ostringstream out;
  const nlohmann::json& th = s["thresholds"];
  for (const auto& [name, c] : s["calibrations"].items()) {
    if (c.value("pass", true)) continue;
    out << name << ":";
    const nlohmann::json& dy = c["rectification"]["median_abs_dy_px"];
    if (!c["checks"].value("rect_median_abs_dy", true))
      out << " rectification median |dy| " << (dy.is_number() ? dy.dump() : "n/a") << " px > "
          << th["rect_median_abs_dy_px"].get<double>() << " px;";
    if (!c["checks"].value("depth_bins", true))
      for (const auto& b : c["depth_vs_gnss"]["bins"]) {
        if (b.value("pass", true)) continue;
        out << " depth vs GNSS " << b["range_min_m"].get<double>() << "-" << b["range_max_m"].get<double>()
            << " m: median |error| " << b["median_abs_error_m"].dump() << " m, bias " << b["bias_m"].dump() << " m (band "
            << std::hypot(b["sigma_z_m"].get<double>(), b["sigma_gnss_m"].get<double>()) << " m; limits "
            << th["depth_abs_error_sigmas"].get<double>() << " and " << th["depth_bias_sigmas"].get<double>() << " bands);";
      }
    out << "\n";
  }
  return out.str();
}

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

struct NamedCal {
  std::string name, dir;
  Calibration cal;
};

}  // namespace

nlohmann::json RunEval(const EvalOptions& o) {
  o.Check();
  const auto t_all = Clock::now();
  const Session session = Session::Open(o.session, o.pair_tolerance_ms);
  const SessionInfo& info = session.info();

  std::vector<NamedCal> cals;
  for (const auto& [name, dir] : o.calibrations) {
    NamedCal nc{name, dir, ReadCalDir(dir)};
    if (!nc.cal.has_right) throw FileError(dir, "not a stereo calibration (no right camera)");
    cals.push_back(std::move(nc));
  }
  std::optional<Calibration> truth;
  if (session.HasTruth()) {
    truth = ReadCalDir(session.TruthDir());
    bool named = false;
    for (const auto& c : cals) named = named || c.name == "truth";
    if (o.include_truth && !named) cals.push_back({"truth", session.TruthDir(), *truth});
  }
  if (cals.empty()) throw InputError("eval: no calibration given (--cal NAME=CALDIR) and the session has no truth/");
  const int W = info.width > 0 ? info.width : cals.front().cal.rig.left.width;
  const int H = info.height > 0 ? info.height : cals.front().cal.rig.left.height;
  for (const auto& c : cals) {
    for (const CameraModel* m : {&c.cal.rig.left, &c.cal.rig.right}) {
      if (m->width != W || m->height != H)
        throw FileError(c.dir, "calibration image size " + std::to_string(m->width) + "x" + std::to_string(m->height) +
                                   " differs from the session's " + std::to_string(W) + "x" + std::to_string(H));
    }
  }

  std::vector<StereoPairFiles> pairs = session.Pairs();
  if (pairs.empty()) {
    throw FileError(o.session, "no stereo pairs (cam0/cam1 timestamps do not pair within " +
                                   session.PairToleranceText() + ")");
  }
  const std::vector<StereoPairFiles> selected = SelectEvenly(pairs, o.frames);
  PrepareOutputDir(o.out, o.force);

  // Depth against GNSS: needs own-ship nav, a target track, its spec and the mounting.
  std::string depth_reason;
  std::optional<NavTrack> nav;
  std::vector<std::pair<std::string, TargetTrack>> targets;
  std::vector<TargetBoatSpec> specs;
  if (!session.HasNav()) depth_reason = "session has no own-ship navigation (nav0/)";
  else if (session.TargetNames().empty()) depth_reason = "session has no target boat GNSS track (target0/)";
  else if (!info.body_from_cam0) depth_reason = "session.yaml has no body_from_cam0 (camera mounting)";
  if (depth_reason.empty()) {
    nav = session.LoadNav();
    for (const auto& name : session.TargetNames()) {
      const TargetBoatSpec* spec = session.TargetBoat(name);
      if (!spec) {
        std::cerr << "eval: warning: " << name << " has no entry in session.yaml target_boats; skipped\n";
        continue;
      }
      targets.emplace_back(name, session.LoadTarget(name));
      specs.push_back(*spec);
    }
    if (targets.empty()) depth_reason = "no target boat has a size/antenna entry in session.yaml target_boats";
  }

  // Simulated sessions: true own-ship and hull poses for the stereo-only depth check.
  const SessionTruthTracks tracks = LoadSessionTruthTracks(session);

  nlohmann::json summary;
  summary["schema"] = "stereocal-summary/1";
  summary["session"] = fs::path(o.session).lexically_normal().filename().string().empty()
                           ? fs::path(o.session).lexically_normal().parent_path().filename().string()
                           : fs::path(o.session).lexically_normal().filename().string();
  summary["session_dir"] = fs::absolute(o.session).string();
  summary["software"] = {{"version", SoftwareVersion()}, {"git", SoftwareGit()}};
  summary["image_size"] = {W, H};
  summary["frames_total"] = pairs.size();
  summary["frames_selected"] = selected.size();
  nlohmann::json th = {{"rect_median_abs_dy_px", o.thresholds.rect_median_abs_dy_px},
                       {"depth_abs_error_sigmas", o.thresholds.depth_abs_error_sigmas},
                       {"depth_bias_sigmas", o.thresholds.depth_bias_sigmas},
                       {"sigma_d_px", o.depth.sigma_d_px}};
  summary["thresholds"] = th;
  summary["depth_available"] = depth_reason.empty();
  if (!depth_reason.empty()) summary["depth_note"] = depth_reason;
  nlohmann::json params = nlohmann::json::object();
  nlohmann::json timings = nlohmann::json::object();
  bool all_pass = true;
  const size_t representative = selected.size() / 2;
  int missing_frames = 0;
  bool missing_counted = false;

  for (const auto& nc : cals) {
    const auto t_cal = Clock::now();
    std::cerr << "eval: " << nc.name << " (" << nc.dir << ")\n";
    nlohmann::json cj;
    cj["dir"] = fs::absolute(nc.dir).string();
    cj["method"] = nc.cal.info.is_object() && nc.cal.info.contains("method") ? nc.cal.info["method"] : nlohmann::json(nullptr);
    // A self-calibration's do-no-harm verdict (selfcal/acceptance.h), shown beside its figures.
    if (nc.cal.info.is_object() && nc.cal.info.contains("accepted")) {
      cj["accepted"] = nc.cal.info["accepted"];
      if (nc.cal.info.contains("acceptance")) cj["acceptance"] = nc.cal.info["acceptance"];
    }
    // Parameter table.
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : ParameterTable(nc.cal))
      rows.push_back({{"name", r.name}, {"value", r.value}, {"sigma", r.sigma >= 0 ? nlohmann::json(r.sigma) : nlohmann::json(nullptr)}});
    params[nc.name] = rows;
    // Projection difference to truth.
    if (truth) {
      const ProjectionDiffResult dl = ProjectionDiff(truth->rig.left, nc.cal.rig.left, o.diff);
      const ProjectionDiffResult dr = ProjectionDiff(truth->rig.right, nc.cal.rig.right, o.diff);
      WriteProjectionDiffCsv(o.out + "/projdiff_" + nc.name + "_left.csv", dl);
      WriteProjectionDiffCsv(o.out + "/projdiff_" + nc.name + "_right.csv", dr);
      WriteProjectionDiffPng(o.out + "/projdiff_" + nc.name + "_left.png", dl, nc.name + " left vs truth");
      WriteProjectionDiffPng(o.out + "/projdiff_" + nc.name + "_right.png", dr, nc.name + " right vs truth");
      cj["projection_diff_to_truth"] = {{"left", ProjectionDiffJson(dl)}, {"right", ProjectionDiffJson(dr)}};
    } else {
      cj["projection_diff_to_truth"] = nullptr;
    }
    const Rectification rect = Rectify(nc.cal.rig, o.alpha);
    cj["rectified"] = {{"f_px", rect.f_px}, {"baseline_m", rect.baseline_m}, {"cx", rect.cx1}, {"cy", rect.cy}};
    RectificationQualityMeter meter(o.rect);
    MaskedDisparityMetrics dm;
    std::vector<double> true_abs_dy;
    std::vector<DepthFrame> depth_frames, truth_depth_frames;
    std::vector<std::string> depth_target, truth_depth_target;
    double t_rect = 0, t_sgbm = 0, t_gt = 0, t_depth = 0;
    int frames_used = 0, frames_with_gt = 0;
    for (size_t i = 0; i < selected.size(); ++i) {
      const auto& pair = selected[i];
      std::cerr << "\reval: " << nc.name << " frame " << (i + 1) << "/" << selected.size() << std::flush;
      cv::Mat left = cv::imread(pair.left_path, cv::IMREAD_GRAYSCALE);
      cv::Mat right = cv::imread(pair.right_path, cv::IMREAD_GRAYSCALE);
      if (left.empty() || right.empty()) {
        std::cerr << "\neval: warning: " << (left.empty() ? pair.left_path : pair.right_path) << ": cannot read image; frame skipped\n";
        if (!missing_counted) ++missing_frames;
        continue;
      }
      if (left.cols != W || left.rows != H || right.cols != W || right.rows != H)
        throw FileError(left.cols != W || left.rows != H ? pair.left_path : pair.right_path,
                        "image size differs from the calibration's " + std::to_string(W) + "x" + std::to_string(H));
      ++frames_used;
      auto t0 = Clock::now();
      cv::Mat lr, rr;
      RectifyPair(rect, left, right, &lr, &rr);
      meter.Add(lr, rr);
      t_rect += Seconds(t0);
      t0 = Clock::now();
      const cv::Mat disp = ComputeDisparity(lr, rr, o.sgbm);
      t_sgbm += Seconds(t0);
      cv::Mat gt, gt_dy;
      const std::optional<cv::Mat> truth_depth = truth ? ReadTruthDepth(session, pair.t_ns, W, H) : std::nullopt;
      if (truth_depth) {
        t0 = Clock::now();
        const SessionFrameTruth frame_truth =
            SessionFrameGroundTruth(rect, nc.cal.rig, truth->rig, *truth_depth, lr, pair.t_ns, tracks, o.sgbm);
        AddSessionFrame(&dm, disp, frame_truth);
        gt = frame_truth.gt;
        gt_dy = frame_truth.gt_dy;
        for (int y = 0; y < gt_dy.rows; y += 4)
          for (int x = 0; x < gt_dy.cols; x += 4) {
            const float v = gt_dy.at<float>(y, x);
            if (std::isfinite(v)) true_abs_dy.push_back(std::abs(v));
          }
        ++frames_with_gt;
        t_gt += Seconds(t0);
      }
      if (depth_reason.empty()) {
        t0 = Clock::now();
        for (size_t k = 0; k < targets.size(); ++k) {
          DepthContext ctx{&*nav, &targets[k].second, specs[k], *info.body_from_cam0};
          DepthFrame f = MeasureTargetDepth(ctx, rect, disp, pair.t_ns, o.depth);
          if (f.in_view || !f.reason.empty()) {
            depth_frames.push_back(f);
            depth_target.push_back(targets[k].first);
          }
        }
        t_depth += Seconds(t0);
      }
      if (tracks.nav) {
        for (size_t k = 0; k < tracks.targets.size(); ++k) {
          DepthFrame f = MeasureTargetDepthTruth(*tracks.nav, tracks.targets[k], tracks.body_from_cam0,
                                                 tracks.sizes_m[k], rect, disp, pair.t_ns, o.depth);
          if (f.in_view || !f.reason.empty()) {
            truth_depth_frames.push_back(f);
            truth_depth_target.push_back(tracks.target_names[k]);
          }
        }
      }
      if (i == representative) {
        double max_d = 0;
        cv::Mat ref = gt.empty() ? disp : gt;
        for (int y = 0; y < ref.rows; ++y)
          for (int x = 0; x < ref.cols; ++x) {
            const float v = ref.at<float>(y, x);
            if (std::isfinite(v)) max_d = std::max(max_d, static_cast<double>(v));
          }
        WritePfmMat(o.out + "/disparity_" + nc.name + ".pfm", disp);
        cv::imwrite(o.out + "/disparity_" + nc.name + ".png", ColourDisparity(disp, std::max(max_d, 1.0)));
        if (!gt.empty()) WritePfmMat(o.out + "/disparity_gt_" + nc.name + ".pfm", gt);
        cv::imwrite(o.out + "/rectified_" + nc.name + "_left.png", lr);
        cj["representative_frame_ns"] = pair.t_ns;
      }
    }
    std::cerr << "\n";
    missing_counted = true;
    if (frames_used == 0) throw InputError(o.session + ": no readable stereo pair among the selected frames");

    // Rectification.
    const RectificationQuality q = meter.Finish(cv::Size(W, H));
    {
      std::ofstream f(o.out + "/rect_dy_" + nc.name + ".csv");
      f << "#x [px],y [px],dx [px],dy [px]\n";
      f.precision(8);
      for (const auto& m : q.matches) f << m.x << "," << m.y << "," << m.dx << "," << m.dy << "\n";
    }
    cj["rectification"] = {{"median_abs_dy_px", Num(q.median_abs_dy_px)}, {"rms_dy_px", Num(q.rms_dy_px)},
                           {"frac_dy_ge_1px", Num(q.frac_dy_ge_1px)}, {"matches", q.matches.size()},
                           {"raw_matches", q.raw_matches}, {"signed_median_dy_px", Num(q.signed_median_dy_px)},
                           {"poly_dy", q.poly}, {"poly_rms_px", Num(q.poly_rms_px)},
                           {"true_median_abs_dy_px", Num(Percentile(true_abs_dy, 50))},
                           {"true_p95_abs_dy_px", Num(Percentile(true_abs_dy, 95))}};
    // Disparity.
    if (frames_with_gt > 0) {
      const auto masks = dm.Finish();
      const DisparityMetrics& all = masks.front().second;  // "all" is added first
      cj["disparity"] = {{"bad1_pct", Num(all.bad1_pct)}, {"bad2_pct", Num(all.bad2_pct)}, {"bad3_pct", Num(all.bad3_pct)},
                         {"avgerr_px", Num(all.avgerr_px)}, {"rms_px", Num(all.rms_px)}, {"density_pct", Num(all.density_pct)},
                         {"d1_pct", Num(all.d1_pct)}, {"frames", frames_with_gt}, {"gt_pixels", all.gt_pixels},
                         {"variant", "all: invalid estimates on ground-truth pixels count as bad"},
                         {"masks", MaskedMetricsJson(masks, true)}};
    } else {
      cj["disparity"] = nullptr;
    }
    // Depth vs GNSS (and, on simulated sessions, vs the true hull pose).
    auto depth_section = [&](const std::vector<DepthFrame>& frames, const std::vector<std::string>& names,
                             const std::string& csv, bool* ok) {
      std::ofstream f(csv);
      f << "#t [ns],target,range [m],stereo_range [m],error [m],pixels,sigma_z [m],sigma_gnss [m],heading_from_course,box_x,box_y,box_w,box_h,shift_u,shift_v,note\n";
      f.precision(10);
      int measured = 0;
      for (size_t k = 0; k < frames.size(); ++k) {
        const auto& d = frames[k];
        if (d.reason.empty()) ++measured;
        f << d.t_ns << "," << names[k] << "," << d.range_m << "," << d.stereo_range_m << "," << d.error_m << ","
          << d.pixels << "," << d.sigma_z_m << "," << d.sigma_gnss_m << "," << (d.heading_from_course ? 1 : 0) << ","
          << d.box.x << "," << d.box.y << "," << d.box.width << "," << d.box.height << "," << d.shift_u << ","
          << d.shift_v << "," << d.reason << "\n";
      }
      nlohmann::json bins = nlohmann::json::array();
      for (const auto& b : BinDepthFrames(frames, o.depth)) {
        const double band = std::hypot(b.sigma_z_m, b.sigma_gnss_m);
        const bool bin_ok = b.count == 0 || (b.median_abs_error_m <= o.thresholds.depth_abs_error_sigmas * band &&
                                             std::abs(b.bias_m) <= o.thresholds.depth_bias_sigmas * band);
        bins.push_back({{"pass", bin_ok}, {"range_min_m", b.range_min_m}, {"range_max_m", b.range_max_m}, {"count", b.count},
                        {"bias_m", Num(b.bias_m)}, {"median_abs_error_m", Num(b.median_abs_error_m)},
                        {"p95_abs_error_m", Num(b.p95_abs_error_m)}, {"median_range_m", Num(b.median_range_m)},
                        {"sigma_z_m", Num(b.sigma_z_m)}, {"sigma_gnss_m", Num(b.sigma_gnss_m)},
                        {"within_2sigma", b.within_2sigma}, {"unbiased_1sigma", b.unbiased_1sigma}});
        if (ok) *ok = *ok && bin_ok;
      }
      nlohmann::json j = {{"frames", measured}, {"bins", bins}};
      if (measured == 0) j["note"] = "target never measured in the selected frames (see the depth CSV notes)";
      return j;
    };
    bool depth_ok = true;
    if (depth_reason.empty()) {
      cj["depth_vs_gnss"] = depth_section(depth_frames, depth_target, o.out + "/depth_" + nc.name + ".csv", &depth_ok);
    } else {
      cj["depth_vs_gnss"] = {{"frames", 0}, {"bins", nlohmann::json::array()}, {"note", depth_reason}};
    }
    if (tracks.nav && !tracks.targets.empty()) {
      bool truth_ok = true;
      cj["depth_vs_truth_target"] = depth_section(truth_depth_frames, truth_depth_target,
                                                  o.out + "/depth_truthpose_" + nc.name + ".csv", &truth_ok);
      cj["depth_vs_truth_target"]["note"] = "stereo depth against the true hull pose (simulator truth): the stereo error without the GNSS error";
      cj["checks"]["depth_truth_bins"] = truth_ok;
    }
    const bool rect_ok = std::isfinite(q.median_abs_dy_px) && q.median_abs_dy_px <= o.thresholds.rect_median_abs_dy_px;
    cj["checks"]["rect_median_abs_dy"] = rect_ok;
    cj["checks"]["depth_bins"] = depth_ok;
    cj["pass"] = rect_ok && depth_ok;
    all_pass = all_pass && rect_ok && depth_ok;
    // Self-calibration convergence (incremental mode) and the calibration's own timings.
    for (const char* name : {"epochs.csv"}) {
      std::error_code ec;
      if (fs::exists(nc.dir + "/" + name)) fs::copy_file(nc.dir + "/" + name, o.out + "/epochs_" + nc.name + ".csv", fs::copy_options::overwrite_existing, ec);
    }
    if (nc.cal.info.is_object())
      for (const char* key : {"timings", "timing", "time_s", "runtime_s"})
        if (nc.cal.info.contains(key)) cj["calibration_timings"] = nc.cal.info[key];
    cj["frames_used"] = frames_used;
    timings[nc.name] = {{"rectification_quality_s", t_rect}, {"sgbm_s", t_sgbm}, {"ground_truth_s", t_gt},
                        {"depth_s", t_depth}, {"total_s", Seconds(t_cal)}};
    summary["calibrations"][nc.name] = cj;
  }
  summary["frames_missing"] = missing_frames;
  timings["total_s"] = Seconds(t_all);
  summary["timings"] = timings;
  summary["pass"] = all_pass;
  std::ofstream(o.out + "/parameters.json") << params.dump(2) << "\n";
  std::ofstream sf(o.out + "/summary.json");
  sf << summary.dump(2) << "\n";
  if (!sf) throw FileError(o.out + "/summary.json", "write failed");
  return summary;
}

}  // namespace stereocal
