// `stereocal regress`: runs the suite's cases (in parallel, each case independent so results do
// not depend on --jobs), gates them against the baseline, writes the baseline and --out.
#include "eval/regress.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/atomic_file.h"
#include "core/calibration_io.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/session.h"
#include "core/timer.h"
#include "core/version.h"
#include "eval/compare.h"
#include "eval/rectification.h"
#include "eval/session_disparity.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

void RegressOptions::Check() const {
  if (suite.empty()) throw InputError("regress: --suite is empty");
  if (baseline.empty()) throw InputError("regress: --baseline is empty");
  if (jobs < 1) throw InputError("regress: --jobs must be >= 1");
}

bool RegressResult::pass() const { return worse.empty() && refused.empty() && errors() == 0; }

int RegressResult::errors() const {
  int n = 0;
  for (const auto& c : cases) n += c.status == "error";
  return n;
}

namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();
nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
double FromJson(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : kNan; }

void WriteBytes(const std::string& path, const std::vector<uchar>& bytes) {
  WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buf;
  if (!cv::imencode(path.substr(path.rfind('.')), image, buf))
    throw RuntimeFailure(path + ": cannot encode the image");
  WriteBytes(path, buf);
}

// --out DIR/cases/NAME: per frame k the disparity and ground truth (PFM) and the masks (PGM, 255 =
// in) the metrics were computed from, so they can be recomputed independently; for the first frame
// the colour-mapped disparity and error.
void WriteCaseFrame(const std::string& dir, int k, const cv::Mat& disparity, const cv::Mat& gt,
                    const std::vector<std::pair<std::string, cv::Mat>>& masks) {
  const std::string n = std::to_string(k);
  WritePfmMat(dir + "/disparity_" + n + ".pfm", disparity);
  WritePfmMat(dir + "/gt_" + n + ".pfm", gt);
  for (const auto& [name, mask] : masks)
    if (!mask.empty()) WritePng(dir + "/mask_" + name + "_" + n + ".pgm", mask);
  if (k != 0) return;
  double max_d = 1;
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x)
      if (std::isfinite(gt.at<float>(y, x)))
        max_d = std::max(max_d, static_cast<double>(gt.at<float>(y, x)));
  WritePng(dir + "/disparity.png", ColourDisparity(disparity, max_d));
  WritePng(dir + "/error.png", ColourError(disparity, gt, 4.0));
}

CaseMetrics ToCaseMetrics(const std::vector<std::pair<std::string, DisparityMetrics>>& masks) {
  CaseMetrics out;
  for (const auto& [mask, m] : masks) out.emplace_back(mask, m.Named());
  return out;
}

CaseMetrics RunPairCase(const RegressCase& c, const std::string& suite,
                        const std::string& out_dir) {
  const cv::Mat left = cv::imread(c.left, cv::IMREAD_GRAYSCALE),
                right = cv::imread(c.right, cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty())
    throw FileError(suite,
                    "case '" + c.name + "': cannot read " + (left.empty() ? c.left : c.right));
  cv::Mat gt = RegressPairGroundTruth(c, suite);
  const int b = c.border_px;
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x)
      if (x < b || y < b || x >= gt.cols - b || y >= gt.rows - b)
        gt.at<float>(y, x) = std::nanf("");
  const cv::Mat disparity = ComputeDisparity(left, right, c.sgbm);
  MaskedDisparityMetrics m;
  m.Add("all", disparity, gt);
  cv::Mat nonocc;
  if (!c.mask.empty()) {
    nonocc = cv::imread(c.mask, cv::IMREAD_GRAYSCALE) == 255;
    m.Add("nonocc", disparity, gt, nonocc);
  }
  if (!out_dir.empty()) WriteCaseFrame(out_dir, 0, disparity, gt, {{"nonocc", nonocc}});
  return ToCaseMetrics(m.Finish());
}

CaseMetrics RunSessionCase(const RegressCase& c, const std::string& suite,
                           const std::string& session_dir, const std::string& cal_dir,
                           const std::string& out_dir) {
  auto error = [&](const std::string& key, const std::string& what) {
    return FileError(suite, "case '" + c.name + "': " + key + ": " + what);
  };
  const Session session = Session::Open(session_dir);
  if (!session.HasTruth())
    throw error("session", session_dir + " has no truth/ (ground truth needs a simulated session)");
  const Calibration truth = ReadCalDir(session.TruthDir());
  const Calibration test = c.calibration == "truth" ? truth : ReadCalDir(cal_dir);
  const int W = truth.rig.left.width, H = truth.rig.left.height;
  if (test.rig.left.width != W || test.rig.left.height != H || test.rig.right.width != W ||
      test.rig.right.height != H)
    throw error("calibration", cal_dir + ": image size differs from the session's " +
                                   std::to_string(W) + "x" + std::to_string(H));
  const RectificationMaps maps = Rectify(test.rig);
  const SessionTruthTracks tracks = LoadSessionTruthTracks(session);
  const std::vector<StereoPairFiles> frames = SelectEvenly(session.Pairs(), c.eval_frames);
  if (frames.empty()) throw error("session", session_dir + ": no stereo pairs");
  RectificationQualityMeter meter;
  MaskedDisparityMetrics m;
  std::vector<double> depth_errors;
  for (size_t k = 0; k < frames.size(); ++k) {
    const auto& pair = frames[k];
    const cv::Mat left = cv::imread(pair.left_path, cv::IMREAD_GRAYSCALE),
                  right = cv::imread(pair.right_path, cv::IMREAD_GRAYSCALE);
    if (left.empty() || right.empty())
      throw error("session",
                  (left.empty() ? pair.left_path : pair.right_path) + ": cannot read the image");
    cv::Mat lr, rr;
    RectifyPair(maps, left, right, &lr, &rr);
    meter.Add(lr, rr);
    const cv::Mat disparity = ComputeDisparity(lr, rr, c.sgbm);
    const std::optional<cv::Mat> depth = ReadTruthDepth(session, pair.t_ns, W, H);
    if (!depth)
      throw error("session",
                  session_dir + ": no truth depth for frame " + std::to_string(pair.t_ns));
    const SessionFrameTruth ft =
        SessionFrameGroundTruth(maps, test.rig, truth.rig, *depth, lr, pair.t_ns, tracks, c.sgbm);
    AddSessionFrame(&m, disparity, ft);
    for (size_t t = 0; tracks.nav && t < tracks.targets.size(); ++t) {
      const DepthFrame f =
          MeasureTargetDepthTruth(*tracks.nav, tracks.targets[t], tracks.body_from_cam0,
                                  tracks.sizes_m[t], maps.rect, disparity, pair.t_ns);
      if (f.in_view && f.reason.empty()) depth_errors.push_back(std::abs(f.error_m));
    }
    if (!out_dir.empty())
      WriteCaseFrame(out_dir, static_cast<int>(k), disparity, ft.gt,
                     {{"textured", ft.textured}, {"target", ft.target}});
  }
  CaseMetrics out = ToCaseMetrics(m.Finish());
  const RectificationQuality q = meter.Finish(cv::Size(W, H));
  double depth_error = kNan;
  if (!depth_errors.empty()) {
    depth_error = 0;
    for (double e : depth_errors) depth_error += e / static_cast<double>(depth_errors.size());
  }
  out.front().second.emplace_back("median_abs_dy_px", q.median_abs_dy_px);
  out.front().second.emplace_back("target_depth_error_m", depth_error);
  return out;
}

// The gate for one metric: worse / better beyond the tolerance (one-sided).
bool Worse(const std::string& metric, double old_v, double new_v, double tol) {
  if (!std::isfinite(old_v)) return false;
  if (!std::isfinite(new_v)) return true;
  return HigherIsBetter(metric) ? new_v < old_v - tol : new_v > old_v + tol;
}
bool Better(const std::string& metric, double old_v, double new_v, double tol) {
  if (!std::isfinite(old_v) || !std::isfinite(new_v)) return false;
  return HigherIsBetter(metric) ? new_v > old_v + tol : new_v < old_v - tol;
}
// Any worsening at all (what --update refuses to record without --force).
bool AnyWorse(const std::string& metric, double old_v, double new_v) {
  if (!std::isfinite(old_v)) return false;
  if (!std::isfinite(new_v)) return true;
  const double eps = 1e-12 * std::max(1.0, std::abs(old_v));
  return HigherIsBetter(metric) ? new_v < old_v - eps : new_v > old_v + eps;
}

nlohmann::json BaselineCase(const RegressSuite& suite, const RegressCase& c,
                            const RegressCaseResult& r) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [mask, metrics] : r.metrics)
    for (const auto& [metric, value] : metrics)
      j[mask][metric] = {{"value", Num(value)},
                         {"tolerance", RegressTolerance(suite, c, mask, metric)}};
  return j;
}

nlohmann::json ReadBaseline(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw FileError(path, "cannot read the baseline");
  nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
  if (j.is_discarded() || !j.is_object() ||
      j.value("schema", "") != "stereocal-regress-baseline/1" || !j.contains("cases") ||
      !j["cases"].is_object())
    throw FileError(path,
                    "not a stereocal-regress-baseline/1 file (delete it to record a new one)");
  return j;
}

// Compares each case with its baseline entry; sets statuses and the worse/better lists.
void Gate(const nlohmann::json& baseline, RegressResult* r) {
  for (auto& c : r->cases) {
    if (c.status == "error") continue;
    if (!baseline.is_object() || !baseline["cases"].contains(c.name)) {
      c.status = "recorded";
      continue;
    }
    const nlohmann::json& b = baseline["cases"][c.name];
    bool worse = false, better = false;
    for (const auto& [mask, metrics] : c.metrics)
      for (const auto& [metric, value] : metrics) {
        if (!b.contains(mask) || !b[mask].contains(metric))
          continue;  // new metric: recorded by --update
        const nlohmann::json& e = b[mask][metric];
        const double old_v = FromJson(e.value("value", nlohmann::json())),
                     tol = e.value("tolerance", 0.0);
        const RegressChange ch{c.name, mask, metric, old_v, value, tol};
        if (Worse(metric, old_v, value, tol)) {
          r->worse.push_back(ch);
          worse = true;
        } else if (Better(metric, old_v, value, tol)) {
          r->better.push_back(ch);
          better = true;
        }
      }
    for (const auto& [mask, entries] : b.items())  // a mask that disappeared is worse
      for (const auto& [metric, e] : entries.items()) {
        bool present = false;
        for (const auto& [m2, metrics] : c.metrics)
          for (const auto& [k2, v2] : metrics) present = present || (m2 == mask && k2 == metric);
        if (!present && e.value("value", nlohmann::json()).is_number()) {
          r->worse.push_back(
              {c.name, mask, metric, FromJson(e["value"]), kNan, e.value("tolerance", 0.0)});
          worse = true;
        }
      }
    c.status = worse ? "worse" : better ? "better" : "pass";
  }
}

void WriteBaseline(const std::string& path, const RegressSuite& suite, const RegressResult& r,
                   nlohmann::json base) {
  if (!base.is_object()) base = nlohmann::json::object();
  base["schema"] = "stereocal-regress-baseline/1";
  base["suite"] = fs::path(suite.path).filename().string();
  base["recorded_with"] = {{"version", SoftwareVersion()}, {"git", SoftwareGit()}};
  base["note"] =
      "recorded by stereocal regress; per case, mask and metric the value and the one-sided "
      "tolerance";
  if (!base.contains("cases")) base["cases"] = nlohmann::json::object();
  for (size_t i = 0; i < r.cases.size(); ++i)
    if (r.cases[i].status != "error")
      base["cases"][r.cases[i].name] = BaselineCase(suite, suite.cases[i], r.cases[i]);
  WriteFileAtomic(path, base.dump(2) + "\n");
}

std::string Fixed(double v, int prec) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << v;
  return s.str();
}

}  // namespace

namespace {

// The folders each case reads: sessions made by the providers (cached, one after another) and
// the calibration of every session case.
struct CaseInputs {
  std::vector<std::string> session_dirs, cal_dirs;  // per case; empty for pair cases
};

CaseInputs ResolveInputs(const RegressSuite& suite, const RegressProviders& providers) {
  const size_t n = suite.cases.size();
  CaseInputs in{std::vector<std::string>(n), std::vector<std::string>(n)};
  std::string reference_dir;
  for (size_t i = 0; i < n; ++i) {
    const RegressCase& c = suite.cases[i];
    if (!c.is_session) continue;
    in.session_dirs[i] = c.session.dir.empty() ? providers.session(c.session) : c.session.dir;
    if (c.calibration == "reference") {
      if (reference_dir.empty()) reference_dir = providers.reference(suite.reference);
      in.cal_dirs[i] = reference_dir;
    } else if (c.calibration != "truth") {
      in.cal_dirs[i] = c.calibration;
    }
  }
  return in;
}

RegressCaseResult RunCase(const RegressSuite& suite, size_t i, const CaseInputs& in,
                          const std::string& out) {
  const RegressCase& c = suite.cases[i];
  RegressCaseResult res;
  res.name = c.name;
  const Stopwatch watch;
  std::string out_dir;
  if (!out.empty()) {
    out_dir = out + "/cases/" + c.name;
    fs::create_directories(out_dir);
  }
  if (c.is_session) {
    res.inputs = {
        {"session", in.session_dirs[i]},
        {"calibration", c.calibration == "truth" ? in.session_dirs[i] + "/truth" : in.cal_dirs[i]}};
  } else {
    res.inputs = {{"left", c.left},         {"right", c.right},         {"gt", c.gt},
                  {"gt_scale", c.gt_scale}, {"border_px", c.border_px}, {"mask", c.mask}};
  }
  try {
    res.metrics = c.is_session
                      ? RunSessionCase(c, suite.path, in.session_dirs[i], in.cal_dirs[i], out_dir)
                      : RunPairCase(c, suite.path, out_dir);
    res.status = "pass";
  } catch (const InputError&) {
    throw;  // exit 2: the message names the case and the key
  } catch (const std::exception& e) {
    res.status = "error";
    res.error = e.what();
  }
  res.seconds = watch.Seconds();
  return res;
}

// --update: the values worse than recorded at all (refused without --force).
std::vector<RegressChange> RefusedUpdates(const nlohmann::json& baseline, const RegressResult& r) {
  std::vector<RegressChange> refused;
  for (const auto& c : r.cases) {
    if (c.status == "error" || !baseline["cases"].contains(c.name)) continue;
    for (const auto& [mask, metrics] : c.metrics)
      for (const auto& [metric, value] : metrics) {
        const nlohmann::json e = baseline["cases"][c.name]
                                     .value(mask, nlohmann::json::object())
                                     .value(metric, nlohmann::json());
        const double old_v = e.is_object() ? FromJson(e.value("value", nlohmann::json())) : kNan;
        if (AnyWorse(metric, old_v, value))
          refused.push_back({c.name, mask, metric, old_v, value, e.value("tolerance", 0.0)});
      }
  }
  return refused;
}

// Gates the cases against the baseline and records what the mode asks for: everything without a
// baseline, everything with --update (worse values only with --force), else the new cases.
void GateAndRecord(const RegressOptions& o, const RegressSuite& suite, RegressResult* r) {
  const bool have_baseline = fs::exists(o.baseline);
  const nlohmann::json baseline = have_baseline ? ReadBaseline(o.baseline) : nlohmann::json();
  Gate(baseline, r);
  int recorded = 0;
  for (const auto& c : r->cases) recorded += c.status == "recorded";
  if (!have_baseline) {
    WriteBaseline(o.baseline, suite, *r, nlohmann::json());
    r->baseline_written = true;
    r->baseline_note = "no baseline at " + o.baseline + ": recorded " + std::to_string(recorded) +
                       " cases (record mode)";
  } else if (o.update) {
    r->refused = RefusedUpdates(baseline, *r);
    if (o.force || r->refused.empty()) {
      r->refused.clear();
      r->worse.clear();  // recorded on purpose
      for (auto& c : r->cases)
        if (c.status != "error") c.status = "recorded";
      WriteBaseline(o.baseline, suite, *r, baseline);
      r->baseline_written = true;
      r->baseline_note = "baseline updated: " + o.baseline;
    } else {
      r->baseline_note = "baseline NOT updated: " + std::to_string(r->refused.size()) +
                         " values are worse than recorded (use --update --force to record them)";
    }
  } else if (recorded > 0) {
    WriteBaseline(o.baseline, suite, *r,
                  baseline);  // adds the new cases; recorded values unchanged
    r->baseline_written = true;
    r->baseline_note = "recorded " + std::to_string(recorded) + " new cases in " + o.baseline;
  } else {
    r->baseline_note = "baseline " + o.baseline + " unchanged";
  }
}

}  // namespace

RegressResult RunRegress(const RegressOptions& o, const RegressProviders& providers) {
  o.Check();
  const Stopwatch watch;
  const RegressSuite suite = LoadRegressSuite(o.suite);
  if (!o.out.empty()) PrepareOutputDir(o.out, o.force);
  const CaseInputs inputs = ResolveInputs(suite, providers);
  RegressResult r;
  r.cases.resize(suite.cases.size());
  ParallelFor(static_cast<int>(suite.cases.size()), o.jobs,
              [&](int i) { r.cases[i] = RunCase(suite, static_cast<size_t>(i), inputs, o.out); });
  GateAndRecord(o, suite, &r);
  r.wall_seconds = watch.Seconds();
  if (!o.out.empty()) {
    WriteFileAtomic(o.out + "/regress.json", r.ToJson().dump(2) + "\n");
    WriteRegressHtml(o.out + "/index.html", suite, r);
  }
  return r;
}

nlohmann::json RegressResult::ToJson() const {
  nlohmann::json cj = nlohmann::json::array();
  for (const auto& c : cases) {
    nlohmann::json m = nlohmann::json::object();
    for (const auto& [mask, metrics] : c.metrics)
      for (const auto& [metric, value] : metrics) m[mask][metric] = Num(value);
    nlohmann::json one = {{"name", c.name},
                          {"status", c.status},
                          {"metrics", m},
                          {"inputs", c.inputs},
                          {"seconds", c.seconds}};
    if (!c.error.empty()) one["error"] = c.error;
    cj.push_back(one);
  }
  auto changes = [](const std::vector<RegressChange>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& ch : v)
      a.push_back({{"case", ch.case_name},
                   {"mask", ch.mask},
                   {"metric", ch.metric},
                   {"old", Num(ch.old_value)},
                   {"new", Num(ch.new_value)},
                   {"tolerance", ch.tolerance}});
    return a;
  };
  return {{"cases", cj},
          {"pass", pass()},
          {"worse", changes(worse)},
          {"better", changes(better)},
          {"refused", changes(refused)},
          {"baseline", baseline_note},
          {"wall_s", wall_seconds}};
}

std::string RegressReportText(const RegressResult& r) {
  std::ostringstream s;
  s << std::left << std::setw(28) << "case" << std::setw(10) << "status"
    << "all bad-2 / avgerr / density; textured bad-2\n";
  for (const auto& c : r.cases) {
    s << std::setw(28) << c.name << std::setw(10) << c.status;
    if (c.status == "error") s << c.error;
    for (const auto& [mask, metrics] : c.metrics) {
      if (mask != "all" && mask != "textured") continue;
      for (const auto& [metric, value] : metrics) {
        if (mask == "all" && (metric == "bad2_pct" || metric == "density_pct"))
          s << mask << "." << metric << " " << Fixed(value, 2) << "  ";
        if (mask == "all" && metric == "avgerr_px") s << "avgerr " << Fixed(value, 3) << "  ";
        if (mask == "textured" && metric == "bad2_pct")
          s << "textured.bad2_pct " << Fixed(value, 2);
      }
    }
    s << "\n";
  }
  auto table = [&](const char* title, const std::vector<RegressChange>& v) {
    if (v.empty()) return;
    s << title << "\n"
      << std::setw(28) << "case" << std::setw(10) << "mask" << std::setw(22) << "metric"
      << std::right << std::setw(12) << "old" << std::setw(12) << "new" << std::setw(12)
      << "tolerance" << std::left << "\n";
    for (const auto& ch : v)
      s << std::setw(28) << ch.case_name << std::setw(10) << ch.mask << std::setw(22) << ch.metric
        << std::right << std::setw(12) << Fixed(ch.old_value, 4) << std::setw(12)
        << Fixed(ch.new_value, 4) << std::setw(12) << Fixed(ch.tolerance, 3) << std::left << "\n";
  };
  table("WORSE than the baseline by more than the tolerance:", r.worse);
  table("better than the baseline by more than the tolerance (record with --update):", r.better);
  table("not recorded (worse than the baseline; --update --force records them):", r.refused);
  s << r.baseline_note << "\n";
  s << "regress: " << r.cases.size() << " cases in " << Fixed(r.wall_seconds, 1)
    << " s: " << (r.pass() ? "pass" : "FAIL") << "\n";
  return s.str();
}

}  // namespace stereocal::eval
