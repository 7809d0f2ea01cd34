// `stereocal eval` in phases: load the calibrations and the session -> select the frames -> per
// calibration and frame: rectify, disparity, ground truth, depth vs GNSS -> summarise -> write.
#include "eval/evaluate.h"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/calibration_io.h"
#include "core/calibration_json.h"
#include "core/error.h"
#include "core/session.h"
#include "core/timer.h"
#include "core/version.h"
#include "core/yaml_reader.h"
#include "eval/compare.h"
#include "eval/output_files.h"
#include "eval/session_disparity.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

void EvalOptions::Check() const {
  if (session.empty()) throw InputError("eval: --session is required");
  if (out.empty()) throw InputError("eval: --out is required");
  if (frames < 0) throw InputError("eval: --frames must be >= 0");
  for (size_t i = 0; i < calibrations.size(); ++i)
    for (size_t j = i + 1; j < calibrations.size(); ++j)
      if (calibrations[i].first == calibrations[j].first)
        throw InputError("eval: calibration name '" + calibrations[i].first + "' given twice");
  diff.Check();
  rect.Check();
  sgbm.Check();
  depth.Check();
  lidar.Check();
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
  const YamlNode root = LoadYamlFile(path);
  root.ExpectMap({"rect_median_abs_dy_px", "depth_abs_error_sigmas", "depth_bias_sigmas"});
  constexpr bool kLowerBoundOpen = true;  // every threshold must be > 0
  root.Get("rect_median_abs_dy_px", &t.rect_median_abs_dy_px, 0, INFINITY, kLowerBoundOpen);
  root.Get("depth_abs_error_sigmas", &t.depth_abs_error_sigmas, 0, INFINITY, kLowerBoundOpen);
  root.Get("depth_bias_sigmas", &t.depth_bias_sigmas, 0, INFINITY, kLowerBoundOpen);
  return t;
}

std::string EvalFailures(const Summary& s) {
  std::ostringstream out;
  const SummaryThresholds& th = s.thresholds;
  for (const auto& [name, c] : s.calibrations) {
    if (c.pass) continue;
    out << name << ":";
    const double dy = c.rectification.median_abs_dy_px;
    if (!c.checks.rect_median_abs_dy)
      out << " rectification median |dy| "
          << (std::isfinite(dy) ? nlohmann::json(dy).dump() : "n/a") << " px > "
          << th.rect_median_abs_dy_px << " px;";
    if (!c.checks.depth_bins)
      for (const auto& s_bin : c.depth_vs_gnss.bins) {
        if (s_bin.pass) continue;
        const DepthBin& b = s_bin.bin;
        out << " depth vs GNSS " << b.range_min_m << "-" << b.range_max_m << " m: median |error| "
            << nlohmann::json(b.median_abs_error_m).dump() << " m, bias "
            << nlohmann::json(b.bias_m).dump() << " m (band "
            << std::hypot(b.sigma_z_m, b.sigma_gnss_m) << " m; limits " << th.depth_abs_error_sigmas
            << " and " << th.depth_bias_sigmas << " bands);";
      }
    out << "\n";
  }
  return out.str();
}

namespace {

// Every 4th pixel of the true vertical disparity map: enough for its median and 95th percentile.
constexpr int kTrueDyStride = 4;

// --- load ----------------------------------------------------------------------------------------

struct NamedCal {
  std::string name, dir;
  Calibration cal;
};

struct EvalInputs {
  Session session;
  std::vector<NamedCal> cals;
  std::optional<Calibration> truth;
  int width = 0, height = 0;
  bool has_lidar = false;                      // the session has lidar0/
  std::map<int64_t, std::string> lidar_scans;  // left image time -> depth image
};

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

EvalInputs LoadInputs(const EvalOptions& o) {
  EvalInputs in{Session::Open(o.session, o.pair_tolerance_ms), {}, std::nullopt, 0, 0, false, {}};
  for (const auto& [name, dir] : o.calibrations) {
    NamedCal nc{name, dir, ReadCalDir(dir)};
    if (!nc.cal.has_right) throw FileError(dir, "not a stereo calibration (no right camera)");
    in.cals.push_back(std::move(nc));
  }
  if (in.session.HasTruth()) {
    in.truth = ReadCalDir(in.session.TruthDir());
    bool named = false;
    for (const auto& c : in.cals) named = named || c.name == "truth";
    if (o.include_truth && !named) in.cals.push_back({"truth", in.session.TruthDir(), *in.truth});
  }
  if (in.cals.empty())
    throw InputError(
        "eval: no calibration given (--cal NAME=CALDIR) and the session has no truth/");
  in.has_lidar = fs::is_directory(o.session + "/lidar0");
  for (const LidarScan& scan : in.session.LidarScans())
    in.lidar_scans[scan.timestamp_ns] = scan.path;
  const SessionInfo& info = in.session.info();
  in.width = info.width > 0 ? info.width : in.cals.front().cal.rig.left.width;
  in.height = info.height > 0 ? info.height : in.cals.front().cal.rig.left.height;
  for (const auto& c : in.cals) {
    for (const CameraModel* m : {&c.cal.rig.left, &c.cal.rig.right}) {
      if (m->width != in.width || m->height != in.height)
        throw FileError(c.dir, "calibration image size " + SizeText(m->width, m->height) +
                                   " differs from the session's " + SizeText(in.width, in.height));
    }
  }
  return in;
}

// --- select --------------------------------------------------------------------------------------

struct FrameSelection {
  size_t total = 0;
  std::vector<StereoPairFiles> selected;
};

FrameSelection SelectFrames(const EvalOptions& o, const Session& session) {
  const std::vector<StereoPairFiles> pairs = session.Pairs();
  if (pairs.empty()) {
    throw FileError(o.session, "no stereo pairs (cam0/cam1 timestamps do not pair within " +
                                   session.PairToleranceText() + ")");
  }
  return {pairs.size(), SelectEvenly(pairs, o.frames)};
}

// --- per frame: rectify -> disparity -> ground truth -> depth ------------------------------------

// What the frames of one calibration add up to.
struct CalibrationFrames {
  explicit CalibrationFrames(const RectificationQualityOptions& o) : meter(o) {}
  RectificationQualityMeter meter;
  MaskedDisparityMetrics disparity;
  std::vector<double> true_abs_dy;
  std::vector<DepthFrame> depth, truth_depth;
  std::vector<std::string> depth_target, truth_depth_target;
  LidarDepthAccumulator lidar;
  EvalTimings timings;
  int used = 0, with_ground_truth = 0, unreadable = 0;
  std::optional<int64_t> representative_ns;
};

// Everything a frame is evaluated with.
struct FrameContext {
  const EvalOptions& o;
  const EvalInputs& in;
  const TargetDepthInputs& depth;
  const SessionTruthTracks& tracks;
  const NamedCal& cal;
  const RectificationMaps& maps;
};

// Reads and rectifies one pair and adds it to the rectification quality; false when unreadable.
bool RectifyFrame(const FrameContext& ctx, const StereoPairFiles& pair, cv::Mat* lr, cv::Mat* rr,
                  CalibrationFrames* acc) {
  const cv::Mat left = cv::imread(pair.left_path, cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(pair.right_path, cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty()) {
    std::cerr << "\neval: warning: " << (left.empty() ? pair.left_path : pair.right_path)
              << ": cannot read image; frame skipped\n";
    ++acc->unreadable;
    return false;
  }
  const int W = ctx.in.width, H = ctx.in.height;
  if (left.cols != W || left.rows != H || right.cols != W || right.rows != H)
    throw FileError(left.cols != W || left.rows != H ? pair.left_path : pair.right_path,
                    "image size differs from the calibration's " + SizeText(W, H));
  ++acc->used;
  const Stopwatch watch;
  RectifyPair(ctx.maps, left, right, lr, rr);
  acc->meter.Add(*lr, *rr);
  acc->timings.rectification_quality_s += watch.Seconds();
  return true;
}

// Simulated sessions: the ground-truth disparity of the frame (empty without truth depth).
cv::Mat AddGroundTruth(const FrameContext& ctx, const StereoPairFiles& pair, const cv::Mat& lr,
                       const cv::Mat& disparity, CalibrationFrames* acc) {
  if (!ctx.in.truth) return {};
  const std::optional<cv::Mat> truth_depth =
      ReadTruthDepth(ctx.in.session, pair.t_ns, ctx.in.width, ctx.in.height);
  if (!truth_depth) return {};
  const Stopwatch watch;
  const SessionFrameTruth frame_truth =
      SessionFrameGroundTruth(ctx.maps, ctx.cal.cal.rig, ctx.in.truth->rig, *truth_depth, lr,
                              pair.t_ns, ctx.tracks, ctx.o.sgbm);
  AddSessionFrame(&acc->disparity, disparity, frame_truth);
  const cv::Mat& gt_dy = frame_truth.gt_dy;
  for (int y = 0; y < gt_dy.rows; y += kTrueDyStride)
    for (int x = 0; x < gt_dy.cols; x += kTrueDyStride) {
      const float v = gt_dy.at<float>(y, x);
      if (std::isfinite(v)) acc->true_abs_dy.push_back(std::abs(v));
    }
  ++acc->with_ground_truth;
  acc->timings.ground_truth_s += watch.Seconds();
  return frame_truth.gt;
}

// Target depth against the GNSS track and, on simulated sessions, against the true hull pose.
void MeasureDepth(const FrameContext& ctx, int64_t t_ns, const cv::Mat& disparity,
                  CalibrationFrames* acc) {
  const Rectification& rect = ctx.maps.rect;
  if (ctx.depth.unavailable.empty()) {
    const Stopwatch watch;
    for (size_t k = 0; k < ctx.depth.targets.size(); ++k) {
      const DepthContext dc{&*ctx.depth.nav, &ctx.depth.targets[k].second, ctx.depth.specs[k],
                            *ctx.in.session.info().body_from_cam0};
      const DepthFrame f = MeasureTargetDepth(dc, rect, disparity, t_ns, ctx.o.depth);
      if (f.in_view || !f.reason.empty()) {
        acc->depth.push_back(f);
        acc->depth_target.push_back(ctx.depth.targets[k].first);
      }
    }
    acc->timings.depth_s += watch.Seconds();
  }
  const SessionTruthTracks& tracks = ctx.tracks;
  if (!tracks.nav) return;
  for (size_t k = 0; k < tracks.targets.size(); ++k) {
    const DepthFrame f =
        MeasureTargetDepthTruth(*tracks.nav, tracks.targets[k], tracks.body_from_cam0,
                                tracks.sizes_m[k], rect, disparity, t_ns, ctx.o.depth);
    if (f.in_view || !f.reason.empty()) {
      acc->truth_depth.push_back(f);
      acc->truth_depth_target.push_back(tracks.target_names[k]);
    }
  }
}

// Sessions with lidar0/: the frame's LiDAR scan (if any) against the disparity.
void MeasureLidarDepth(const FrameContext& ctx, int64_t t_ns, const cv::Mat& disparity,
                       CalibrationFrames* acc) {
  const auto scan = ctx.in.lidar_scans.find(t_ns);
  if (scan == ctx.in.lidar_scans.end()) return;
  const Stopwatch watch;
  const cv::Mat depth_m = Session::LoadLidarDepth(scan->second);
  if (depth_m.cols != ctx.in.width || depth_m.rows != ctx.in.height)
    throw FileError(scan->second, "LiDAR depth image size " + SizeText(depth_m.cols, depth_m.rows) +
                                      " differs from the images' " +
                                      SizeText(ctx.in.width, ctx.in.height));
  const Rectification& rect = ctx.maps.rect;
  acc->lidar.Add(disparity, MapLidarToRectified(depth_m, ctx.cal.cal.rig.left, rect), rect);
  acc->timings.depth_s += watch.Seconds();
}

// The representative frame's maps and rectified image, for the report.
void WriteRepresentative(const FrameContext& ctx, const cv::Mat& disparity, const cv::Mat& gt,
                         const cv::Mat& lr) {
  const std::string& out = ctx.o.out;
  const std::string& name = ctx.cal.name;
  double max_d = 0;
  const cv::Mat& ref = gt.empty() ? disparity : gt;
  for (int y = 0; y < ref.rows; ++y)
    for (int x = 0; x < ref.cols; ++x) {
      const float v = ref.at<float>(y, x);
      if (std::isfinite(v)) max_d = std::max(max_d, static_cast<double>(v));
    }
  WriteOutputPfm(out + "/disparity_" + name + ".pfm", disparity);
  WriteOutputImage(out + "/disparity_" + name + ".png",
                   ColourDisparity(disparity, std::max(max_d, 1.0)));
  if (!gt.empty()) WriteOutputPfm(out + "/disparity_gt_" + name + ".pfm", gt);
  WriteOutputImage(out + "/rectified_" + name + "_left.png", lr);
}

CalibrationFrames EvaluateFrames(const FrameContext& ctx,
                                 const std::vector<StereoPairFiles>& selected) {
  CalibrationFrames acc(ctx.o.rect);
  const size_t representative = selected.size() / 2;
  for (size_t i = 0; i < selected.size(); ++i) {
    const StereoPairFiles& pair = selected[i];
    std::cerr << "\reval: " << ctx.cal.name << " frame " << (i + 1) << "/" << selected.size()
              << std::flush;
    cv::Mat lr, rr;
    if (!RectifyFrame(ctx, pair, &lr, &rr, &acc)) continue;
    const Stopwatch watch;
    const cv::Mat disparity = ComputeDisparity(lr, rr, ctx.o.sgbm);
    acc.timings.sgbm_s += watch.Seconds();
    const cv::Mat gt = AddGroundTruth(ctx, pair, lr, disparity, &acc);
    MeasureDepth(ctx, pair.t_ns, disparity, &acc);
    MeasureLidarDepth(ctx, pair.t_ns, disparity, &acc);
    if (i == representative) {
      WriteRepresentative(ctx, disparity, gt, lr);
      acc.representative_ns = pair.t_ns;
    }
  }
  std::cerr << "\n";
  if (acc.used == 0)
    throw InputError(ctx.o.session + ": no readable stereo pair among the selected frames");
  return acc;
}

// --- summarise -----------------------------------------------------------------------------------

RectificationSummary SummarizeRectification(const FrameContext& ctx, const CalibrationFrames& acc) {
  const RectificationQuality q = acc.meter.Finish(cv::Size(ctx.in.width, ctx.in.height));
  std::ostringstream csv;
  csv << "#x [px],y [px],dx [px],dy [px]\n";
  csv.precision(8);
  for (const auto& m : q.matches) csv << m.x << "," << m.y << "," << m.dx << "," << m.dy << "\n";
  WriteOutputText(ctx.o.out + "/rect_dy_" + ctx.cal.name + ".csv", csv.str());
  RectificationSummary r;
  r.median_abs_dy_px = q.median_abs_dy_px;
  r.rms_dy_px = q.rms_dy_px;
  r.frac_dy_ge_1px = q.frac_dy_ge_1px;
  r.matches = static_cast<long long>(q.matches.size());
  r.raw_matches = q.raw_matches;
  r.signed_median_dy_px = q.signed_median_dy_px;
  r.poly_dy = q.poly;
  r.poly_rms_px = q.poly_rms_px;
  r.true_median_abs_dy_px = Percentile(acc.true_abs_dy, 50);
  r.true_p95_abs_dy_px = Percentile(acc.true_abs_dy, 95);
  return r;
}

std::optional<DisparitySummary> SummarizeDisparity(const CalibrationFrames& acc) {
  if (acc.with_ground_truth == 0) return std::nullopt;
  const auto masks = acc.disparity.Finish();
  DisparitySummary d;
  d.all = masks.front().second;  // "all" is added first
  d.frames = acc.with_ground_truth;
  d.variant = "all: invalid estimates on ground-truth pixels count as bad";
  for (const auto& [name, m] : masks) d.masks[name] = m;
  return d;
}

// Writes the frames' CSV and bins them; `ok` is false when a bin fails the thresholds.
DepthSection SummarizeDepth(const EvalOptions& o, const std::vector<DepthFrame>& frames,
                            const std::vector<std::string>& names, const std::string& csv_path,
                            bool* ok) {
  std::ostringstream f;
  f << "#t [ns],target,range [m],stereo_range [m],error [m],pixels,sigma_z [m],sigma_gnss [m],"
       "heading_from_course,box_x,box_y,box_w,box_h,shift_u,shift_v,note\n";
  f.precision(10);
  DepthSection d;
  for (size_t k = 0; k < frames.size(); ++k) {
    const DepthFrame& x = frames[k];
    if (x.reason.empty()) ++d.frames;
    f << x.t_ns << "," << names[k] << "," << x.range_m << "," << x.stereo_range_m << ","
      << x.error_m << "," << x.pixels << "," << x.sigma_z_m << "," << x.sigma_gnss_m << ","
      << (x.heading_from_course ? 1 : 0) << "," << x.box.x << "," << x.box.y << "," << x.box.width
      << "," << x.box.height << "," << x.shift_u << "," << x.shift_v << "," << x.reason << "\n";
  }
  WriteOutputText(csv_path, f.str());
  *ok = true;
  for (const DepthBin& b : BinDepthFrames(frames, o.depth)) {
    const double band = std::hypot(b.sigma_z_m, b.sigma_gnss_m);
    const bool bin_ok =
        b.count == 0 || (b.median_abs_error_m <= o.thresholds.depth_abs_error_sigmas * band &&
                         std::abs(b.bias_m) <= o.thresholds.depth_bias_sigmas * band);
    d.bins.push_back({b, bin_ok});
    *ok = *ok && bin_ok;
  }
  if (d.frames == 0)
    d.note = "target never measured in the selected frames (see the depth CSV notes)";
  return d;
}

LidarSection SummarizeLidar(const FrameContext& ctx, const CalibrationFrames& acc) {
  const LidarDepthResult r = acc.lidar.Finish(ctx.maps.rect, ctx.o.lidar);
  LidarSection l;
  l.frames = r.frames;
  l.points = r.points;
  if (r.frames > 0) {
    DisparitySummary d;
    d.all = r.disparity;
    d.frames = r.frames;
    d.variant = "LiDAR points: invalid estimates on LiDAR points count as bad";
    d.masks["all"] = r.disparity;
    l.disparity = d;
  } else {
    l.note = "no selected frame has a LiDAR scan (lidar0/data.csv lists the left image times)";
  }
  l.bins = r.bins;
  l.fit = r.fit;
  return l;
}

// calibration.json's own figures: method, a self-calibration's verdict and its timings, read
// through the one typed view of the file (core/calibration_json.h).
void CopyCalibrationInfo(const nlohmann::json& info_json, CalibrationSummary* c) {
  if (!info_json.is_object()) return;
  const CalibrationInfo info = ParseCalibrationInfo(info_json);
  if (!info.method.empty()) c->method = info.method;
  // A self-calibration's do-no-harm verdict (selfcal/acceptance.h), shown beside its figures.
  if (info.accepted) {
    c->accepted = info.accepted;
    c->acceptance = info.acceptance;
  }
  c->calibration_timings_s = info.timings_s;
}

CalibrationSummary SummarizeCalibration(const FrameContext& ctx, const CalibrationFrames& acc) {
  const EvalOptions& o = ctx.o;
  const std::string& name = ctx.cal.name;
  CalibrationSummary c;
  c.dir = fs::absolute(ctx.cal.dir).string();
  CopyCalibrationInfo(ctx.cal.cal.info, &c);
  const Rectification& rect = ctx.maps.rect;
  c.rectified = {rect.f_px, rect.baseline_m, rect.cx1, rect.cy};
  c.representative_frame_ns = acc.representative_ns;
  c.rectification = SummarizeRectification(ctx, acc);
  c.disparity = SummarizeDisparity(acc);
  if (ctx.depth.unavailable.empty()) {
    c.depth_vs_gnss = SummarizeDepth(o, acc.depth, acc.depth_target,
                                     o.out + "/depth_" + name + ".csv", &c.checks.depth_bins);
  } else {
    c.depth_vs_gnss.note = ctx.depth.unavailable;
  }
  if (ctx.tracks.nav && !ctx.tracks.targets.empty()) {
    bool truth_ok = true;
    c.depth_vs_truth_target =
        SummarizeDepth(o, acc.truth_depth, acc.truth_depth_target,
                       o.out + "/depth_truthpose_" + name + ".csv", &truth_ok);
    c.depth_vs_truth_target->note =
        "stereo depth against the true hull pose (simulator truth): the stereo error without the "
        "GNSS error";
    c.checks.depth_truth_bins = truth_ok;
  }
  if (ctx.in.has_lidar) c.depth_vs_lidar = SummarizeLidar(ctx, acc);
  const double dy = c.rectification.median_abs_dy_px;
  c.checks.rect_median_abs_dy = std::isfinite(dy) && dy <= o.thresholds.rect_median_abs_dy_px;
  c.pass = c.checks.rect_median_abs_dy && c.checks.depth_bins;
  c.frames_used = acc.used;
  // Self-calibration convergence (incremental mode), for the report's plot.
  const std::string epochs = ctx.cal.dir + "/epochs.csv";
  if (fs::exists(epochs)) CopyOutputFile(epochs, o.out + "/epochs_" + name + ".csv");
  return c;
}

ProjectionDiffToTruth DiffToTruth(const EvalOptions& o, const NamedCal& nc,
                                  const Calibration& truth) {
  const ProjectionDiffResult dl = ProjectionDiff(truth.rig.left, nc.cal.rig.left, o.diff);
  const ProjectionDiffResult dr = ProjectionDiff(truth.rig.right, nc.cal.rig.right, o.diff);
  const std::string base = o.out + "/projdiff_" + nc.name;
  WriteProjectionDiffCsv(base + "_left.csv", dl);
  WriteProjectionDiffCsv(base + "_right.csv", dr);
  WriteProjectionDiffPng(base + "_left.png", dl, nc.name + " left vs truth");
  WriteProjectionDiffPng(base + "_right.png", dr, nc.name + " right vs truth");
  return {SummarizeProjectionDiff(dl), SummarizeProjectionDiff(dr)};
}

Summary SummaryHeader(const EvalOptions& o, const EvalInputs& in, const FrameSelection& frames,
                      const TargetDepthInputs& depth) {
  Summary s;
  const fs::path session = fs::path(o.session).lexically_normal();
  s.session = session.filename().string().empty() ? session.parent_path().filename().string()
                                                  : session.filename().string();
  s.session_dir = fs::absolute(o.session).string();
  s.software = CurrentSoftware();
  s.image_width = in.width;
  s.image_height = in.height;
  s.frames_total = static_cast<long long>(frames.total);
  s.frames_selected = static_cast<long long>(frames.selected.size());
  s.thresholds = {o.thresholds.rect_median_abs_dy_px, o.thresholds.depth_abs_error_sigmas,
                  o.thresholds.depth_bias_sigmas, o.depth.sigma_d_px};
  s.depth_available = depth.unavailable.empty();
  s.depth_note = depth.unavailable;
  return s;
}

nlohmann::json ParameterRows(const Calibration& cal) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : ParameterTable(cal))
    rows.push_back({{"name", r.name},
                    {"value", r.value},
                    {"sigma", r.sigma >= 0 ? nlohmann::json(r.sigma) : nlohmann::json(nullptr)}});
  return rows;
}

}  // namespace

Summary RunEval(const EvalOptions& o) {
  o.Check();
  const Stopwatch total;
  const EvalInputs in = LoadInputs(o);
  const FrameSelection frames = SelectFrames(o, in.session);
  PrepareOutputDir(o.out, o.force);
  const TargetDepthInputs depth = LoadTargetDepthInputs(in.session);
  for (const std::string& w : depth.warnings) std::cerr << "eval: warning: " << w << "\n";
  // Simulated sessions: true own-ship and hull poses for the stereo-only depth check.
  const SessionTruthTracks tracks = LoadSessionTruthTracks(in.session);

  Summary summary = SummaryHeader(o, in, frames, depth);
  nlohmann::json parameters = nlohmann::json::object();
  bool first = true;
  for (const NamedCal& nc : in.cals) {
    const Stopwatch cal_watch;
    std::cerr << "eval: " << nc.name << " (" << nc.dir << ")\n";
    parameters[nc.name] = ParameterRows(nc.cal);
    const std::optional<ProjectionDiffToTruth> diff =
        in.truth ? std::optional(DiffToTruth(o, nc, *in.truth)) : std::nullopt;
    const RectificationMaps maps = Rectify(nc.cal.rig, o.alpha);
    const FrameContext ctx{o, in, depth, tracks, nc, maps};
    const CalibrationFrames acc = EvaluateFrames(ctx, frames.selected);
    // Every calibration reads the same frames: count the unreadable ones once.
    if (first) summary.frames_missing = acc.unreadable;
    first = false;
    CalibrationSummary c = SummarizeCalibration(ctx, acc);
    c.projection_diff_to_truth = diff;
    summary.pass = summary.pass && c.pass;
    summary.calibrations[nc.name] = std::move(c);
    summary.timings[nc.name] = acc.timings;
    summary.timings[nc.name].total_s = cal_watch.Seconds();
  }
  summary.closer_to_truth = CompareWithTruth(summary);
  summary.total_s = total.Seconds();
  WriteOutputText(o.out + "/parameters.json", parameters.dump(2) + "\n");
  WriteOutputText(o.out + "/summary.json", ToJson(summary).dump(2) + "\n");
  return summary;
}

}  // namespace stereocal::eval
