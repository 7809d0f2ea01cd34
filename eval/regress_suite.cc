// Suite file of `stereocal regress` (docs/regression.md): parsing and validation.
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/error.h"
#include "core/pfm.h"
#include "core/session.h"
#include "core/yaml_reader.h"
#include "eval/regress.h"

namespace stereocal::eval {

namespace fs = std::filesystem;

namespace {

// Messages through core's YamlNode: "SUITE[:LINE]: case 'NAME'.KEY: problem" (a case's keys are
// prefixed with its name rather than its index, which is easier to find).

// A problem with `key` of `n` that cannot point at the key's own node (missing, or a check across
// keys): the line of the enclosing map.
[[noreturn]] void KeyFail(const YamlNode& n, const std::string& key, const std::string& what) {
  YamlNode(n.raw(), n.file(), n.Sub(key)).Fail(what);
}

std::string OptionalString(const YamlNode& n, const char* key) {
  std::string v;
  n.Get(key, &v);
  return v;
}

std::string ResolvePath(const std::string& base_dir, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  return (fs::path(base_dir) / p).lexically_normal().string();
}

const std::set<std::string>& KnownMetrics() {
  static const std::set<std::string> k = [] {
    std::set<std::string> s;
    for (const auto& [key, v] : DisparityMetrics().Named()) s.insert(key);
    s.insert("median_abs_dy_px");
    s.insert("target_depth_error_m");
    return s;
  }();
  return k;
}

// {METRIC or MASK.METRIC: value}; the keys are metric names, so they are checked here rather than
// listed.
std::map<std::string, double> ReadTolerances(const YamlNode& parent) {
  std::map<std::string, double> t;
  if (!parent.Has("tolerances")) return t;
  const YamlNode node = parent["tolerances"];
  if (!node.raw().IsMap()) node.Fail("expected a mapping {METRIC or MASK.METRIC: value}");
  static const std::set<std::string> masks = {"all", "nonocc", "textured", "target"};
  for (const auto& kv : node.raw()) {
    const std::string key = kv.first.Scalar();
    const YamlNode value(kv.second, node.file(), node.Sub(key));
    const size_t dot = key.find('.');
    const std::string metric = dot == std::string::npos ? key : key.substr(dot + 1);
    if (dot != std::string::npos && !masks.count(key.substr(0, dot)))
      value.Fail("unknown mask (all, nonocc, textured, target)");
    if (!KnownMetrics().count(metric)) value.Fail("unknown metric");
    const double v = value.Double();
    if (!(v >= 0)) value.Fail("must be a number >= 0");
    if (!t.emplace(key, v).second) value.Fail("given twice");
  }
  return t;
}

SgbmOptions ReadSgbm(const YamlNode& parent) {
  SgbmOptions o;
  if (!parent.Has("sgbm")) return o;
  const YamlNode n = parent["sgbm"];
  n.ExpectMap({"min_disparity", "num_disparities", "block_size", "p1", "p2", "uniqueness_ratio",
               "speckle_window", "speckle_range", "disp12_max_diff", "pre_filter_cap", "mode"});
  // SgbmOptions::Check() below says what each value may be; here only the type.
  constexpr long long kAnyInt = 1LL << 31;
  n.Get("min_disparity", &o.min_disparity, -kAnyInt, kAnyInt - 1);
  n.Get("num_disparities", &o.num_disparities, -kAnyInt, kAnyInt - 1);
  n.Get("block_size", &o.block_size, -kAnyInt, kAnyInt - 1);
  n.Get("p1", &o.p1, -kAnyInt, kAnyInt - 1);
  n.Get("p2", &o.p2, -kAnyInt, kAnyInt - 1);
  n.Get("uniqueness_ratio", &o.uniqueness, -kAnyInt, kAnyInt - 1);
  n.Get("speckle_window", &o.speckle_window, -kAnyInt, kAnyInt - 1);
  n.Get("speckle_range", &o.speckle_range, -kAnyInt, kAnyInt - 1);
  n.Get("disp12_max_diff", &o.disp12_max_diff, -kAnyInt, kAnyInt - 1);
  n.Get("pre_filter_cap", &o.pre_filter_cap, -kAnyInt, kAnyInt - 1);
  n.Get("mode", &o.mode);
  try {
    o.Check();
  } catch (const InputError& e) {
    n.Fail(e.what());
  }
  return o;
}

RegressSessionSpec ReadSessionSpec(const YamlNode& n, const std::string& base) {
  RegressSessionSpec s;
  if (n.raw().IsScalar()) {
    s.dir = ResolvePath(base, n.String());
    if (!fs::is_directory(s.dir)) n.Fail(s.dir + ": not a folder");
    return s;
  }
  n.ExpectMap({"preset", "seed", "frames"});
  n.Get("preset", &s.preset);
  n.Get("seed", &s.seed, 0, std::numeric_limits<int>::max());
  n.Get("frames", &s.frames, std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
  if (s.preset.empty()) KeyFail(n, "preset", "required (or give the session folder as a string)");
  for (char ch : s.preset)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_'))
      n["preset"].Fail("'" + s.preset + "' is not a preset name");
  if (s.frames <= 0) KeyFail(n, "frames", "must be > 0 (keep regression sessions short)");
  return s;
}

// At most this share of the ground truth may lie outside the search range: more means a wrong
// gt_scale.
constexpr long long kMaxOutsideFraction = 20;  // 1/20 = 5 %

void CheckGroundTruthRange(const RegressCase& c, const YamlNode& n, const cv::Mat& gt) {
  const int lo = c.sgbm.min_disparity, hi = c.sgbm.min_disparity + c.sgbm.num_disparities;
  long long known = 0, outside = 0;
  double max_d = 0;
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) {
      const float v = gt.at<float>(y, x);
      if (!std::isfinite(v)) continue;
      ++known;
      max_d = std::max(max_d, static_cast<double>(v));
      if (v < lo || v >= hi) ++outside;
    }
  if (known == 0) n["gt"].Fail(c.gt + ": no pixel with ground truth");
  if (outside > known / kMaxOutsideFraction)
    n["gt_scale"].Fail(std::to_string(100 * outside / known) + " % of the ground truth (up to " +
                       std::to_string(static_cast<int>(max_d)) +
                       " px) lies outside the search range [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + ") px; is gt_scale " + std::to_string(c.gt_scale) +
                       " right?");
}

void CheckPairImages(const RegressCase& c, const YamlNode& n, const std::string& suite) {
  const cv::Mat left = cv::imread(c.left, cv::IMREAD_GRAYSCALE),
                right = cv::imread(c.right, cv::IMREAD_GRAYSCALE);
  if (left.empty()) n["left"].Fail(c.left + ": cannot read the image");
  if (right.empty()) n["right"].Fail(c.right + ": cannot read the image");
  auto size_text = [](const cv::Mat& m) {
    return std::to_string(m.cols) + "x" + std::to_string(m.rows);
  };
  if (right.size() != left.size())
    n["right"].Fail("size " + size_text(right) + " differs from the left image's " +
                    size_text(left));
  const cv::Mat gt = RegressPairGroundTruth(c, suite);
  if (gt.size() != left.size())
    n["gt"].Fail("size " + size_text(gt) + " differs from the left image's " + size_text(left));
  if (!c.mask.empty()) {
    const cv::Mat mask = cv::imread(c.mask, cv::IMREAD_GRAYSCALE);
    if (mask.empty()) n["mask"].Fail(c.mask + ": cannot read the image");
    if (mask.size() != left.size())
      n["mask"].Fail("size " + size_text(mask) + " differs from the left image's " +
                     size_text(left));
  }
  CheckGroundTruthRange(c, n, gt);
}

void ReadPairCase(RegressCase& c, const YamlNode& n, const std::string& base) {
  for (const char* key : {"left", "right", "gt"})
    if (!n.Has(key)) KeyFail(n, key, "required");
  c.left = ResolvePath(base, n["left"].String());
  c.right = ResolvePath(base, n["right"].String());
  c.gt = ResolvePath(base, n["gt"].String());
  c.mask = ResolvePath(base, OptionalString(n, "mask"));
  for (const auto& [key, path] : {std::pair<const char*, const std::string*>{"left", &c.left},
                                  {"right", &c.right},
                                  {"gt", &c.gt},
                                  {"mask", &c.mask}})
    if (!path->empty() && !fs::is_regular_file(*path)) n[key].Fail(*path + ": no such file");
  if (!n.Has("gt_scale"))
    KeyFail(n, "gt_scale", "required (stored value / gt_scale = disparity in px)");
  c.gt_scale = n["gt_scale"].Double();
  if (!(c.gt_scale > 0)) n["gt_scale"].Fail("must be > 0");
  n.Get("border_px", &c.border_px, 0, std::numeric_limits<int>::max());
  CheckPairImages(c, n, n.file());
}

void ReadSessionCase(RegressCase& c, const YamlNode& n, const std::string& base) {
  c.session = ReadSessionSpec(n["session"], base);
  c.calibration = OptionalString(n, "calibration");
  n.Get("eval_frames", &c.eval_frames, 0, std::numeric_limits<int>::max());
  if (c.calibration.empty())
    KeyFail(n, "calibration", "required: truth, reference or a CALDIR path");
  if (c.calibration != "truth" && c.calibration != "reference") {
    c.calibration = ResolvePath(base, c.calibration);
    if (!fs::is_directory(c.calibration))
      n["calibration"].Fail(c.calibration + ": not a CALDIR (truth, reference or a folder)");
  }
}

RegressCase ReadCase(const YamlNode& listed, const std::string& base) {
  RegressCase c;
  if (!listed.raw().IsMap()) listed.Fail("each case must be a mapping");
  c.name = OptionalString(listed, "name");
  if (c.name.empty()) listed.Fail("a case without a name");
  for (char ch : c.name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      listed["name"].Fail("'" + c.name + "' may contain only letters, digits, '-', '_' and '.'");
  const YamlNode n(listed.raw(), listed.file(), "case '" + c.name + "'");
  c.is_session = n.Has("session");
  if (c.is_session)
    n.ExpectMap({"name", "session", "calibration", "eval_frames", "sgbm", "tolerances"});
  else
    n.ExpectMap(
        {"name", "left", "right", "gt", "gt_scale", "mask", "border_px", "sgbm", "tolerances"});
  c.sgbm = ReadSgbm(n);
  c.tolerances = ReadTolerances(n);
  if (c.is_session)
    ReadSessionCase(c, n, base);
  else
    ReadPairCase(c, n, base);
  return c;
}

}  // namespace

// Disparity ground truth of a pair case: stored / scale, 0 (or not finite) = unknown.
cv::Mat RegressPairGroundTruth(const RegressCase& c, const std::string& suite) {
  auto error = [&](const std::string& what) {
    return FileError(suite, "case '" + c.name + "'.gt: " + what);
  };
  cv::Mat g;
  if (fs::path(c.gt).extension() == ".pfm") {
    int width = 0, height = 0;
    std::vector<float> v;
    try {
      v = ReadPfm(c.gt, &width, &height);
    } catch (const InputError& e) {
      throw error(e.what());
    }
    g = cv::Mat(height, width, CV_32F, v.data()).clone();
  } else {
    const cv::Mat raw = cv::imread(c.gt, cv::IMREAD_UNCHANGED);
    if (raw.empty()) throw error(c.gt + ": cannot read the image");
    if (raw.channels() != 1) throw error(c.gt + ": expected a single-channel disparity image");
    raw.convertTo(g, CV_32F);
  }
  cv::Mat out(g.size(), CV_32F);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x) {
      const float v = g.at<float>(y, x);
      out.at<float>(y, x) =
          std::isfinite(v) && v != 0 ? static_cast<float>(v / c.gt_scale) : std::nanf("");
    }
  return out;
}

RegressSuite LoadRegressSuite(const std::string& path) {
  if (!fs::is_regular_file(path)) throw FileError(path, "suite file not found");
  const YamlNode root = LoadYamlFile(path);
  RegressSuite s;
  s.path = path;
  const std::string base = fs::absolute(path).parent_path().string();
  root.ExpectMap({"cases", "reference", "tolerances"});
  s.tolerances = ReadTolerances(root);
  if (root.Has("reference")) s.reference = ReadSessionSpec(root["reference"], base);
  if (!root.Has("cases") || !root["cases"].raw().IsSequence() || root["cases"].SeqSize() == 0)
    KeyFail(root, "cases", "a non-empty list of cases is required");
  const YamlNode cases = root["cases"];
  std::set<std::string> names;
  for (size_t i = 0; i < cases.SeqSize(); ++i) {
    s.cases.push_back(ReadCase(cases.At(i), base));
    if (!names.insert(s.cases.back().name).second)
      cases.At(i).Fail("case name '" + s.cases.back().name + "' given twice");
  }
  return s;
}

double RegressTolerance(const RegressSuite& suite, const RegressCase& c, const std::string& mask,
                        const std::string& metric) {
  for (const auto* t : {&c.tolerances, &suite.tolerances}) {
    if (auto it = t->find(mask + "." + metric); it != t->end()) return it->second;
    if (auto it = t->find(metric); it != t->end()) return it->second;
  }
  if (metric == "median_abs_dy_px") return 0.02;
  if (metric == "target_depth_error_m") return 0.05;
  const auto ends_with = [&](const char* suffix) {
    const std::string s(suffix);
    return metric.size() >= s.size() && metric.compare(metric.size() - s.size(), s.size(), s) == 0;
  };
  if (ends_with("_pct")) return 1.0;  // one percentage point, as OpenCV's stereo test
  return 0.25;                        // pixel errors (rms, avgerr, quantiles)
}

}  // namespace stereocal::eval
