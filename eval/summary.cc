#include "eval/summary.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

#include "core/error.h"

namespace stereocal::eval {

namespace {

using Json = nlohmann::json;

const double kNan = std::numeric_limits<double>::quiet_NaN();

Json Num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// Typed reads of one JSON object; errors name the document and the key path.
class Reader {
 public:
  Reader(const Json& j, std::string where, std::string path = "")
      : j_(j), where_(std::move(where)), path_(std::move(path)) {
    if (!j_.is_object()) Fail("expected an object");
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw FileError(where_, (path_.empty() ? std::string("top level") : path_) + ": " + what);
  }
  std::string Sub(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  bool Has(const char* k) const { return j_.contains(k); }
  bool HasValue(const char* k) const { return j_.contains(k) && !j_.at(k).is_null(); }
  const Json& At(const char* k) const {
    if (!j_.contains(k)) SubFail(k, "missing");
    return j_.at(k);
  }
  Reader Object(const char* k) const { return Reader(At(k), where_, Sub(k)); }
  // A number, or NaN for null.
  double Number(const char* k) const {
    const Json& v = At(k);
    if (v.is_null()) return kNan;
    if (!v.is_number()) SubFail(k, "expected a number");
    return v.get<double>();
  }
  long long Int(const char* k) const {
    const Json& v = At(k);
    if (!v.is_number_integer()) SubFail(k, "expected an integer");
    return v.get<long long>();
  }
  bool Bool(const char* k) const {
    const Json& v = At(k);
    if (!v.is_boolean()) SubFail(k, "expected true or false");
    return v.get<bool>();
  }
  std::string String(const char* k) const {
    const Json& v = At(k);
    if (!v.is_string()) SubFail(k, "expected a string");
    return v.get<std::string>();
  }
  const Json& Array(const char* k) const {
    const Json& v = At(k);
    if (!v.is_array()) SubFail(k, "expected a list");
    return v;
  }
  const Json& raw() const { return j_; }
  const std::string& where() const { return where_; }

 private:
  [[noreturn]] void SubFail(const char* k, const std::string& what) const {
    throw FileError(where_, Sub(k) + ": " + what);
  }
  const Json& j_;
  std::string where_, path_;
};

// --- to JSON -------------------------------------------------------------------------------------

Json ToJson(const DepthSection& d) {
  Json bins = Json::array();
  for (const DepthBinSummary& s : d.bins) {
    const DepthBin& b = s.bin;
    bins.push_back({{"pass", s.pass},
                    {"range_min_m", b.range_min_m},
                    {"range_max_m", b.range_max_m},
                    {"count", b.count},
                    {"bias_m", Num(b.bias_m)},
                    {"median_abs_error_m", Num(b.median_abs_error_m)},
                    {"p95_abs_error_m", Num(b.p95_abs_error_m)},
                    {"median_range_m", Num(b.median_range_m)},
                    {"sigma_z_m", Num(b.sigma_z_m)},
                    {"sigma_gnss_m", Num(b.sigma_gnss_m)},
                    {"within_2sigma", b.within_2sigma},
                    {"unbiased_1sigma", b.unbiased_1sigma}});
  }
  Json j = {{"frames", d.frames}, {"bins", bins}};
  if (!d.note.empty()) j["note"] = d.note;
  return j;
}

Json ToJson(const RectificationSummary& r) {
  return {{"median_abs_dy_px", Num(r.median_abs_dy_px)},
          {"rms_dy_px", Num(r.rms_dy_px)},
          {"frac_dy_ge_1px", Num(r.frac_dy_ge_1px)},
          {"matches", r.matches},
          {"raw_matches", r.raw_matches},
          {"signed_median_dy_px", Num(r.signed_median_dy_px)},
          {"poly_dy", r.poly_dy},
          {"poly_rms_px", Num(r.poly_rms_px)},
          {"true_median_abs_dy_px", Num(r.true_median_abs_dy_px)},
          {"true_p95_abs_dy_px", Num(r.true_p95_abs_dy_px)}};
}

Json ToJson(const DisparitySummary& d) {
  const DisparityMetrics& a = d.all;
  Json masks = Json::object();
  for (const auto& [name, m] : d.masks) masks[name] = DisparityMetricsJson(m, true);
  // The `all` figures under the masks' key set (DisparityMetricFields), then the run's own keys.
  Json j = DisparityMetricsJson(a, true);
  j["frames"] = d.frames;
  j["variant"] = d.variant;
  j["masks"] = masks;
  return j;
}

Json ToJson(const LidarRatioFit& f) {
  Json j = {{"ok", f.ok},
            {"range_min_m", f.range_min_m},
            {"range_max_m", f.range_max_m},
            {"bins", f.bins}};
  const std::pair<const char*, double> figures[] = {
      {"s", f.s},
      {"delta_px", f.delta_px},
      {"depth_scale_error_pct", f.depth_scale_error_pct},
      {"yaw_error_deg", f.yaw_error_deg},
      {"rms_residual", f.rms_residual}};
  for (const auto& [key, v] : figures) j[key] = f.ok ? Num(v) : Json(nullptr);
  j["diagnosis"] = f.diagnosis;
  if (!f.note.empty()) j["note"] = f.note;
  return j;
}

Json ToJson(const LidarSection& l) {
  Json bins = Json::array();
  for (const LidarRatioBin& b : l.bins)
    bins.push_back({{"range_min_m", b.range_min_m},
                    {"range_max_m", b.range_max_m},
                    {"count", b.count},
                    {"median_ratio", Num(b.median_ratio)},
                    {"spread_ratio", Num(b.spread_ratio)},
                    {"median_range_m", Num(b.median_range_m)},
                    {"mean_yaw_gain", Num(b.mean_yaw_gain)}});
  Json j = {{"frames", l.frames},
            {"points", l.points},
            {"disparity", l.disparity ? ToJson(*l.disparity) : Json(nullptr)},
            {"ratio_bins", bins},
            {"fit", ToJson(l.fit)}};
  if (!l.note.empty()) j["note"] = l.note;
  return j;
}

Json ToJson(const CalibrationSummary& c) {
  Json j;
  j["dir"] = c.dir;
  j["method"] = c.method ? Json(*c.method) : Json(nullptr);
  if (c.accepted) {
    j["accepted"] = *c.accepted;
    if (!c.acceptance.is_null()) j["acceptance"] = c.acceptance;
  }
  if (c.projection_diff_to_truth) {
    j["projection_diff_to_truth"] = {{"left", ToJson(c.projection_diff_to_truth->left)},
                                     {"right", ToJson(c.projection_diff_to_truth->right)}};
  } else {
    j["projection_diff_to_truth"] = nullptr;
  }
  j["rectified"] = {{"f_px", c.rectified.f_px},
                    {"baseline_m", c.rectified.baseline_m},
                    {"cx", c.rectified.cx},
                    {"cy", c.rectified.cy}};
  if (c.representative_frame_ns) j["representative_frame_ns"] = *c.representative_frame_ns;
  j["rectification"] = ToJson(c.rectification);
  j["disparity"] = c.disparity ? ToJson(*c.disparity) : Json(nullptr);
  j["depth_vs_gnss"] = ToJson(c.depth_vs_gnss);
  if (c.depth_vs_truth_target) j["depth_vs_truth_target"] = ToJson(*c.depth_vs_truth_target);
  if (c.depth_vs_lidar) j["depth_vs_lidar"] = ToJson(*c.depth_vs_lidar);
  j["checks"] = {{"rect_median_abs_dy", c.checks.rect_median_abs_dy},
                 {"depth_bins", c.checks.depth_bins}};
  if (c.checks.depth_truth_bins) j["checks"]["depth_truth_bins"] = *c.checks.depth_truth_bins;
  j["pass"] = c.pass;
  if (!c.calibration_timings_s.empty()) j["calibration_timings"] = c.calibration_timings_s;
  j["frames_used"] = c.frames_used;
  return j;
}

// --- from JSON -----------------------------------------------------------------------------------

ProjectionDiffSummary ProjectionDiffFrom(const Reader& r) {
  ProjectionDiffSummary p;
  p.median_px = r.Number("median_px");
  p.p95_px = r.Number("p95_px");
  p.max_px = r.Number("max_px");
  p.mean_px = r.Number("mean_px");
  p.valid = static_cast<int>(r.Int("valid"));
  const Json& grid = r.Array("grid");
  if (grid.size() != 2 || !grid[0].is_number_integer() || !grid[1].is_number_integer())
    r.Fail("grid: expected [width, height]");
  p.grid_width = grid[0].get<int>();
  p.grid_height = grid[1].get<int>();
  if (r.HasValue("focus_radius_px")) p.focus_radius_px = r.Number("focus_radius_px");
  return p;
}

DepthSection DepthSectionFrom(const Reader& r) {
  DepthSection d;
  d.frames = static_cast<int>(r.Int("frames"));
  if (r.Has("note")) d.note = r.String("note");
  const Json& bins = r.Array("bins");
  for (size_t i = 0; i < bins.size(); ++i) {
    const Reader b(bins[i], r.where(), r.Sub("bins[" + std::to_string(i) + "]"));
    DepthBinSummary s;
    s.pass = b.Bool("pass");
    s.bin.range_min_m = b.Number("range_min_m");
    s.bin.range_max_m = b.Number("range_max_m");
    s.bin.count = static_cast<int>(b.Int("count"));
    s.bin.bias_m = b.Number("bias_m");
    s.bin.median_abs_error_m = b.Number("median_abs_error_m");
    s.bin.p95_abs_error_m = b.Number("p95_abs_error_m");
    s.bin.median_range_m = b.Number("median_range_m");
    s.bin.sigma_z_m = b.Number("sigma_z_m");
    s.bin.sigma_gnss_m = b.Number("sigma_gnss_m");
    s.bin.within_2sigma = b.Bool("within_2sigma");
    s.bin.unbiased_1sigma = b.Bool("unbiased_1sigma");
    d.bins.push_back(s);
  }
  return d;
}

RectificationSummary RectificationFrom(const Reader& r) {
  RectificationSummary q;
  q.median_abs_dy_px = r.Number("median_abs_dy_px");
  q.rms_dy_px = r.Number("rms_dy_px");
  q.frac_dy_ge_1px = r.Number("frac_dy_ge_1px");
  q.matches = r.Int("matches");
  q.raw_matches = r.Int("raw_matches");
  q.signed_median_dy_px = r.Number("signed_median_dy_px");
  for (const Json& c : r.Array("poly_dy")) {
    if (!c.is_number()) r.Fail("poly_dy: expected numbers");
    q.poly_dy.push_back(c.get<double>());
  }
  q.poly_rms_px = r.Number("poly_rms_px");
  q.true_median_abs_dy_px = r.Number("true_median_abs_dy_px");
  q.true_p95_abs_dy_px = r.Number("true_p95_abs_dy_px");
  return q;
}

DisparityMetrics MetricsFrom(const Reader& r, bool with_counts) {
  DisparityMetrics m;
  // The keys DisparityMetricsJson writes.
  for (const DisparityMetricField& f : DisparityMetricFields()) m.*f.field = r.Number(f.key);
  if (with_counts) {
    m.gt_pixels = r.Int("gt_pixels");
    m.valid_pixels = r.Int("valid_pixels");
  }
  return m;
}

DisparitySummary DisparityFrom(const Reader& r) {
  DisparitySummary d;
  d.all = MetricsFrom(r, true);
  d.frames = static_cast<int>(r.Int("frames"));
  d.variant = r.String("variant");
  const Reader masks = r.Object("masks");
  for (const auto& [name, m] : masks.raw().items())
    d.masks[name] = MetricsFrom(masks.Object(name.c_str()), true);
  return d;
}

LidarRatioFit LidarFitFrom(const Reader& r) {
  LidarRatioFit f;
  f.ok = r.Bool("ok");
  f.range_min_m = r.Number("range_min_m");
  f.range_max_m = r.Number("range_max_m");
  f.bins = static_cast<int>(r.Int("bins"));
  const std::pair<const char*, double*> figures[] = {
      {"s", &f.s},
      {"delta_px", &f.delta_px},
      {"depth_scale_error_pct", &f.depth_scale_error_pct},
      {"yaw_error_deg", &f.yaw_error_deg},
      {"rms_residual", &f.rms_residual}};
  for (const auto& [key, field] : figures) *field = r.Number(key);
  f.diagnosis = r.String("diagnosis");
  if (r.Has("note")) f.note = r.String("note");
  return f;
}

LidarSection LidarSectionFrom(const Reader& r) {
  LidarSection l;
  l.frames = static_cast<int>(r.Int("frames"));
  l.points = r.Int("points");
  if (r.HasValue("disparity")) l.disparity = DisparityFrom(r.Object("disparity"));
  const Json& bins = r.Array("ratio_bins");
  for (size_t i = 0; i < bins.size(); ++i) {
    const Reader b(bins[i], r.where(), r.Sub("ratio_bins[" + std::to_string(i) + "]"));
    l.bins.push_back({b.Number("range_min_m"), b.Number("range_max_m"), b.Int("count"),
                      b.Number("median_ratio"), b.Number("spread_ratio"),
                      b.Number("median_range_m"), b.Number("mean_yaw_gain")});
  }
  l.fit = LidarFitFrom(r.Object("fit"));
  if (r.Has("note")) l.note = r.String("note");
  return l;
}

CalibrationSummary CalibrationFrom(const Reader& r) {
  CalibrationSummary c;
  c.dir = r.String("dir");
  if (r.HasValue("method")) c.method = r.String("method");
  if (r.Has("accepted")) c.accepted = r.Bool("accepted");
  if (r.Has("acceptance")) c.acceptance = r.Object("acceptance").raw();
  if (r.HasValue("projection_diff_to_truth")) {
    const Reader p = r.Object("projection_diff_to_truth");
    c.projection_diff_to_truth = ProjectionDiffToTruth{ProjectionDiffFrom(p.Object("left")),
                                                       ProjectionDiffFrom(p.Object("right"))};
  }
  const Reader rect = r.Object("rectified");
  c.rectified = {rect.Number("f_px"), rect.Number("baseline_m"), rect.Number("cx"),
                 rect.Number("cy")};
  if (r.Has("representative_frame_ns"))
    c.representative_frame_ns = r.Int("representative_frame_ns");
  c.rectification = RectificationFrom(r.Object("rectification"));
  if (r.HasValue("disparity")) c.disparity = DisparityFrom(r.Object("disparity"));
  c.depth_vs_gnss = DepthSectionFrom(r.Object("depth_vs_gnss"));
  if (r.Has("depth_vs_truth_target"))
    c.depth_vs_truth_target = DepthSectionFrom(r.Object("depth_vs_truth_target"));
  if (r.Has("depth_vs_lidar")) c.depth_vs_lidar = LidarSectionFrom(r.Object("depth_vs_lidar"));
  const Reader checks = r.Object("checks");
  c.checks.rect_median_abs_dy = checks.Bool("rect_median_abs_dy");
  c.checks.depth_bins = checks.Bool("depth_bins");
  if (checks.Has("depth_truth_bins")) c.checks.depth_truth_bins = checks.Bool("depth_truth_bins");
  c.pass = r.Bool("pass");
  if (r.Has("calibration_timings")) {
    const Reader t = r.Object("calibration_timings");
    for (const auto& [key, v] : t.raw().items())
      c.calibration_timings_s[key] = t.Number(key.c_str());
  }
  c.frames_used = static_cast<int>(r.Int("frames_used"));
  return c;
}

}  // namespace

ProjectionDiffSummary SummarizeProjectionDiff(const ProjectionDiffResult& r) {
  ProjectionDiffSummary p;
  p.median_px = r.median_px;
  p.p95_px = r.p95_px;
  p.max_px = r.max_px;
  p.mean_px = r.mean_px;
  p.valid = r.valid;
  p.grid_width = r.grid_width;
  p.grid_height = r.grid_height;
  p.focus_radius_px = r.focus_radius_px;
  return p;
}

nlohmann::json ToJson(const ProjectionDiffSummary& p) {
  return {{"median_px", Num(p.median_px)},
          {"p95_px", Num(p.p95_px)},
          {"max_px", Num(p.max_px)},
          {"mean_px", Num(p.mean_px)},
          {"valid", p.valid},
          {"grid", {p.grid_width, p.grid_height}},
          {"focus_radius_px", p.focus_radius_px ? Json(*p.focus_radius_px) : Json(nullptr)}};
}

nlohmann::json ToJson(const Summary& s) {
  Json j;
  j["format"] = kSummarySchemaId;
  j["session"] = s.session;
  j["session_dir"] = s.session_dir;
  j["software"] = ToJson(s.software);
  j["image_size"] = {s.image_width, s.image_height};
  j["frames_total"] = s.frames_total;
  j["frames_selected"] = s.frames_selected;
  j["frames_missing"] = s.frames_missing;
  j["thresholds"] = {{"rect_median_abs_dy_px", s.thresholds.rect_median_abs_dy_px},
                     {"depth_abs_error_sigmas", s.thresholds.depth_abs_error_sigmas},
                     {"depth_bias_sigmas", s.thresholds.depth_bias_sigmas},
                     {"sigma_d_px", s.thresholds.sigma_d_px}};
  j["depth_available"] = s.depth_available;
  if (!s.depth_note.empty()) j["depth_note"] = s.depth_note;
  j["calibrations"] = Json::object();
  for (const auto& [name, c] : s.calibrations) j["calibrations"][name] = ToJson(c);
  Json timings = Json::object();
  for (const auto& [name, t] : s.timings) {
    timings[name] = {{"rectification_quality_s", t.rectification_quality_s},
                     {"sgbm_s", t.sgbm_s},
                     {"ground_truth_s", t.ground_truth_s},
                     {"depth_s", t.depth_s},
                     {"total_s", t.total_s}};
  }
  timings["total_s"] = s.total_s;
  j["timings"] = timings;
  j["closer_to_truth"] = Json::array();
  for (const CloserToTruth& c : s.closer_to_truth)
    j["closer_to_truth"].push_back(
        {{"figure", c.figure}, {"closer", c.closer}, {"distance_to_truth", c.distance_to_truth}});
  j["pass"] = s.pass;
  return j;
}

Summary SummaryFromJson(const nlohmann::json& j, const std::string& where) {
  const Reader r(j, where);
  // 'schema': files written before the one schema-id key of the suite's JSON files.
  const char* id_key = r.Has("format") ? "format" : "schema";
  if (r.String(id_key) != kSummarySchemaId)
    r.Fail(std::string("not a ") + kSummarySchemaId + " file (" + id_key + " '" + r.String(id_key) +
           "')");
  Summary s;
  s.session = r.String("session");
  s.session_dir = r.String("session_dir");
  const Reader sw = r.Object("software");
  if (sw.Has("name")) s.software.name = sw.String("name");  // absent before the one block
  s.software.version = sw.String("version");
  s.software.git = sw.String("git");
  const Json& size = r.Array("image_size");
  if (size.size() != 2 || !size[0].is_number_integer() || !size[1].is_number_integer())
    r.Fail("image_size: expected [width, height]");
  s.image_width = size[0].get<int>();
  s.image_height = size[1].get<int>();
  s.frames_total = r.Int("frames_total");
  s.frames_selected = r.Int("frames_selected");
  s.frames_missing = r.Int("frames_missing");
  const Reader th = r.Object("thresholds");
  s.thresholds = {th.Number("rect_median_abs_dy_px"), th.Number("depth_abs_error_sigmas"),
                  th.Number("depth_bias_sigmas"), th.Number("sigma_d_px")};
  s.depth_available = r.Bool("depth_available");
  if (r.Has("depth_note")) s.depth_note = r.String("depth_note");
  const Reader cals = r.Object("calibrations");
  for (const auto& [name, c] : cals.raw().items())
    s.calibrations[name] = CalibrationFrom(cals.Object(name.c_str()));
  const Reader timings = r.Object("timings");
  for (const auto& [name, t] : timings.raw().items()) {
    if (name == "total_s") continue;
    const Reader one = timings.Object(name.c_str());
    s.timings[name] = {one.Number("rectification_quality_s"), one.Number("sgbm_s"),
                       one.Number("ground_truth_s"), one.Number("depth_s"), one.Number("total_s")};
  }
  s.total_s = timings.Number("total_s");
  if (r.Has("closer_to_truth")) {  // written since the comparison moved into eval
    const Json& list = r.Array("closer_to_truth");
    for (size_t i = 0; i < list.size(); ++i) {
      const Reader one(list[i], where, "closer_to_truth[" + std::to_string(i) + "]");
      CloserToTruth c;
      c.figure = one.String("figure");
      c.closer = one.String("closer");
      const Reader d = one.Object("distance_to_truth");
      for (const auto& [name, v] : d.raw().items())
        c.distance_to_truth[name] = d.Number(name.c_str());
      s.closer_to_truth.push_back(std::move(c));
    }
  }
  s.pass = r.Bool("pass");
  return s;
}

namespace {

using FigureOf = std::function<std::optional<double>(const CalibrationSummary&)>;

bool IsSelfCalibration(const CalibrationSummary& c) {
  return c.accepted.has_value() || c.method == "sre" || c.method == "epipolar";
}

std::optional<double> BinBias(const std::optional<DepthSection>& d, double range_min_m) {
  if (!d) return std::nullopt;
  for (const auto& b : d->bins)
    if (b.bin.range_min_m == range_min_m && b.bin.count > 0 && std::isfinite(b.bin.bias_m))
      return b.bin.bias_m;
  return std::nullopt;
}

}  // namespace

std::vector<CloserToTruth> CompareWithTruth(const Summary& s) {
  std::vector<CloserToTruth> out;
  const auto truth_it = s.calibrations.find("truth");
  if (truth_it == s.calibrations.end()) return out;
  const CalibrationSummary& truth = truth_it->second;
  auto add = [&](const std::string& figure, const FigureOf& get) {
    CloserToTruth c;
    c.figure = figure;
    for (const auto& [name, cal] : s.calibrations) {
      if (!IsSelfCalibration(cal)) continue;
      const std::optional<double> v = get(cal);
      if (v && std::isfinite(*v)) c.distance_to_truth[name] = *v;
    }
    if (c.distance_to_truth.size() < 2) return;
    // Ties go to the first name (std::map order), so the answer never depends on the run.
    c.closer = std::min_element(c.distance_to_truth.begin(), c.distance_to_truth.end(),
                                [](const auto& a, const auto& b) { return a.second < b.second; })
                   ->first;
    out.push_back(std::move(c));
  };
  for (const bool left : {true, false}) {
    add(std::string("projection diff to truth, ") + (left ? "left" : "right") + " median [px]",
        [left](const CalibrationSummary& c) -> std::optional<double> {
          if (!c.projection_diff_to_truth) return std::nullopt;
          return (left ? c.projection_diff_to_truth->left : c.projection_diff_to_truth->right)
              .median_px;
        });
  }
  const double tdy = truth.rectification.median_abs_dy_px;
  if (std::isfinite(tdy))
    add("rect. median |dy|, distance to the truth's [px]", [tdy](const CalibrationSummary& c) {
      return std::optional<double>(std::abs(c.rectification.median_abs_dy_px - tdy));
    });
  if (!truth.depth_vs_truth_target) return out;
  for (const auto& b : truth.depth_vs_truth_target->bins) {
    if (b.bin.count == 0 || !std::isfinite(b.bin.bias_m)) continue;
    const double lo = b.bin.range_min_m, t = b.bin.bias_m;
    std::ostringstream fig;
    fig << "depth bias vs true hull " << lo << "-" << b.bin.range_max_m
        << " m, distance to the truth's [m]";
    add(fig.str(), [lo, t](const CalibrationSummary& c) -> std::optional<double> {
      const std::optional<double> bias = BinBias(c.depth_vs_truth_target, lo);
      if (!bias) return std::nullopt;
      return std::abs(*bias - t);
    });
  }
  return out;
}

Summary ReadSummary(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw FileError(path, "cannot read (run stereocal eval first)");
  const Json j = Json::parse(f, nullptr, false);
  if (j.is_discarded()) throw FileError(path, "not JSON");
  return SummaryFromJson(j, path);
}

}  // namespace stereocal::eval
