// Suite file of `stereocal regress` (docs/regression.md): parsing and validation.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/error.h"
#include "core/session.h"
#include "eval/regress.h"

namespace stereocal {

namespace fs = std::filesystem;

namespace {

// Error context: "SUITE: case 'NAME': KEY: problem".
struct Where {
  std::string suite, case_name;
  InputError Error(const std::string& key, const std::string& problem) const {
    const std::string c = case_name.empty() ? "" : "case '" + case_name + "': ";
    return FileError(suite, c + key + ": " + problem);
  }
};

void CheckKeys(const YAML::Node& map, const std::set<std::string>& known, const Where& w,
               const std::string& prefix) {
  if (!map.IsMap()) throw w.Error(prefix.empty() ? "case" : prefix, "expected a mapping");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw w.Error(prefix + key, "unknown key (known: " + list + ")");
    }
  }
}

template <typename T>
T Get(const YAML::Node& map, const std::string& key, const T& fallback, const Where& w,
      const std::string& prefix = "") {
  const YAML::Node n = map[key];
  if (!n) return fallback;
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw w.Error(prefix + key, "wrong type ('" + YAML::Dump(n) + "')");
  }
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

std::map<std::string, double> ReadTolerances(const YAML::Node& node, const Where& w) {
  std::map<std::string, double> t;
  if (!node) return t;
  if (!node.IsMap())
    throw w.Error("tolerances", "expected a mapping {METRIC or MASK.METRIC: value}");
  static const std::set<std::string> masks = {"all", "nonocc", "textured", "target"};
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const size_t dot = key.find('.');
    const std::string metric = dot == std::string::npos ? key : key.substr(dot + 1);
    if (dot != std::string::npos && !masks.count(key.substr(0, dot)))
      throw w.Error("tolerances." + key, "unknown mask (all, nonocc, textured, target)");
    if (!KnownMetrics().count(metric)) throw w.Error("tolerances." + key, "unknown metric");
    const double v = Get<double>(node, key, -1, w, "tolerances.");
    if (!(v >= 0)) throw w.Error("tolerances." + key, "must be a number >= 0");
    t[key] = v;
  }
  return t;
}

SgbmOptions ReadSgbm(const YAML::Node& node, const Where& w) {
  SgbmOptions o;
  if (!node) return o;
  CheckKeys(node,
            {"min_disparity", "num_disparities", "block_size", "p1", "p2", "uniqueness_ratio",
             "speckle_window", "speckle_range", "disp12_max_diff", "pre_filter_cap", "mode"},
            w, "sgbm.");
  o.min_disparity = Get(node, "min_disparity", o.min_disparity, w, "sgbm.");
  o.num_disparities = Get(node, "num_disparities", o.num_disparities, w, "sgbm.");
  o.block_size = Get(node, "block_size", o.block_size, w, "sgbm.");
  o.p1 = Get(node, "p1", o.p1, w, "sgbm.");
  o.p2 = Get(node, "p2", o.p2, w, "sgbm.");
  o.uniqueness = Get(node, "uniqueness_ratio", o.uniqueness, w, "sgbm.");
  o.speckle_window = Get(node, "speckle_window", o.speckle_window, w, "sgbm.");
  o.speckle_range = Get(node, "speckle_range", o.speckle_range, w, "sgbm.");
  o.disp12_max_diff = Get(node, "disp12_max_diff", o.disp12_max_diff, w, "sgbm.");
  o.pre_filter_cap = Get(node, "pre_filter_cap", o.pre_filter_cap, w, "sgbm.");
  o.mode = Get(node, "mode", o.mode, w, "sgbm.");
  try {
    o.Check();
  } catch (const InputError& e) {
    throw w.Error("sgbm", e.what());
  }
  return o;
}

RegressSessionSpec ReadSessionSpec(const YAML::Node& node, const std::string& base, const Where& w,
                                   const std::string& key) {
  RegressSessionSpec s;
  if (node.IsScalar()) {
    s.dir = ResolvePath(base, node.as<std::string>());
    if (!fs::is_directory(s.dir)) throw w.Error(key, s.dir + ": not a folder");
    return s;
  }
  CheckKeys(node, {"preset", "seed", "frames"}, w, key + ".");
  s.preset = Get<std::string>(node, "preset", "", w, key + ".");
  s.seed = Get(node, "seed", 1, w, key + ".");
  s.frames = Get(node, "frames", 0, w, key + ".");
  if (s.preset.empty())
    throw w.Error(key + ".preset", "required (or give the session folder as a string)");
  for (char ch : s.preset)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_'))
      throw w.Error(key + ".preset", "'" + s.preset + "' is not a preset name");
  if (s.frames <= 0) throw w.Error(key + ".frames", "must be > 0 (keep regression sessions short)");
  if (s.seed < 0) throw w.Error(key + ".seed", "must be >= 0");
  return s;
}

void ValidatePairCase(RegressCase& c, const YAML::Node& n, const std::string& base,
                      const Where& w) {
  c.left = ResolvePath(base, Get<std::string>(n, "left", "", w));
  c.right = ResolvePath(base, Get<std::string>(n, "right", "", w));
  c.gt = ResolvePath(base, Get<std::string>(n, "gt", "", w));
  c.mask = ResolvePath(base, Get<std::string>(n, "mask", "", w));
  c.gt_scale = Get(n, "gt_scale", 0.0, w);
  c.border_px = Get(n, "border_px", 0, w);
  for (const auto& [key, path] :
       {std::pair<const char*, std::string*>{"left", &c.left}, {"right", &c.right}, {"gt", &c.gt}})
    if (path->empty()) throw w.Error(key, "required");
  for (const auto& [key, path] : {std::pair<const char*, std::string*>{"left", &c.left},
                                  {"right", &c.right},
                                  {"gt", &c.gt},
                                  {"mask", &c.mask}})
    if (!path->empty() && !fs::is_regular_file(*path)) throw w.Error(key, *path + ": no such file");
  if (!n["gt_scale"])
    throw w.Error("gt_scale", "required (stored value / gt_scale = disparity in px)");
  if (!(c.gt_scale > 0) || !std::isfinite(c.gt_scale)) throw w.Error("gt_scale", "must be > 0");
  if (c.border_px < 0) throw w.Error("border_px", "must be >= 0");
  const cv::Mat left = cv::imread(c.left, cv::IMREAD_GRAYSCALE),
                right = cv::imread(c.right, cv::IMREAD_GRAYSCALE);
  if (left.empty()) throw w.Error("left", c.left + ": cannot read the image");
  if (right.empty()) throw w.Error("right", c.right + ": cannot read the image");
  auto size_text = [](const cv::Mat& m) {
    return std::to_string(m.cols) + "x" + std::to_string(m.rows);
  };
  if (right.size() != left.size())
    throw w.Error("right",
                  "size " + size_text(right) + " differs from the left image's " + size_text(left));
  const cv::Mat gt = RegressPairGroundTruth(c, w.suite);
  if (gt.size() != left.size())
    throw w.Error("gt",
                  "size " + size_text(gt) + " differs from the left image's " + size_text(left));
  if (!c.mask.empty()) {
    const cv::Mat mask = cv::imread(c.mask, cv::IMREAD_GRAYSCALE);
    if (mask.empty()) throw w.Error("mask", c.mask + ": cannot read the image");
    if (mask.size() != left.size())
      throw w.Error(
          "mask", "size " + size_text(mask) + " differs from the left image's " + size_text(left));
  }
  // A wrong scale puts most of the ground truth outside what the matcher searches.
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
  if (known == 0) throw w.Error("gt", c.gt + ": no pixel with ground truth");
  if (outside > known / 20)
    throw w.Error("gt_scale", std::to_string(100 * outside / known) +
                                  " % of the ground truth (up to " +
                                  std::to_string(static_cast<int>(max_d)) +
                                  " px) lies outside the search range [" + std::to_string(lo) +
                                  ", " + std::to_string(hi) + ") px; is gt_scale " +
                                  std::to_string(c.gt_scale) + " right?");
}

RegressCase ReadCase(const YAML::Node& n, const std::string& base, Where w) {
  RegressCase c;
  if (!n.IsMap()) throw w.Error("cases", "each case must be a mapping");
  c.name = Get<std::string>(n, "name", "", w);
  if (c.name.empty()) throw w.Error("cases", "a case without a name");
  for (char ch : c.name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      throw w.Error("name", "'" + c.name + "' may contain only letters, digits, '-', '_' and '.'");
  w.case_name = c.name;
  c.is_session = static_cast<bool>(n["session"]);
  if (c.is_session)
    CheckKeys(n, {"name", "session", "calibration", "eval_frames", "sgbm", "tolerances"}, w, "");
  else
    CheckKeys(
        n, {"name", "left", "right", "gt", "gt_scale", "mask", "border_px", "sgbm", "tolerances"},
        w, "");
  c.sgbm = ReadSgbm(n["sgbm"], w);
  c.tolerances = ReadTolerances(n["tolerances"], w);
  if (!c.is_session) {
    ValidatePairCase(c, n, base, w);
    return c;
  }
  c.session = ReadSessionSpec(n["session"], base, w, "session");
  c.calibration = Get<std::string>(n, "calibration", "", w);
  c.eval_frames = Get(n, "eval_frames", 0, w);
  if (c.calibration.empty())
    throw w.Error("calibration", "required: truth, reference or a CALDIR path");
  if (c.eval_frames < 0) throw w.Error("eval_frames", "must be >= 0");
  if (c.calibration != "truth" && c.calibration != "reference") {
    c.calibration = ResolvePath(base, c.calibration);
    if (!fs::is_directory(c.calibration))
      throw w.Error("calibration", c.calibration + ": not a CALDIR (truth, reference or a folder)");
  }
  return c;
}

}  // namespace

// Disparity ground truth of a pair case: stored / scale, 0 (or not finite) = unknown.
cv::Mat RegressPairGroundTruth(const RegressCase& c, const std::string& suite) {
  const Where w{suite, c.name};
  cv::Mat g;
  if (fs::path(c.gt).extension() == ".pfm") {
    int width = 0, height = 0;
    std::vector<float> v;
    try {
      v = ReadPfm(c.gt, &width, &height);
    } catch (const InputError& e) {
      throw w.Error("gt", e.what());
    }
    g = cv::Mat(height, width, CV_32F, v.data()).clone();
  } else {
    const cv::Mat raw = cv::imread(c.gt, cv::IMREAD_UNCHANGED);
    if (raw.empty()) throw w.Error("gt", c.gt + ": cannot read the image");
    if (raw.channels() != 1)
      throw w.Error("gt", c.gt + ": expected a single-channel disparity image");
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
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("not valid YAML: ") + e.what());
  }
  RegressSuite s;
  s.path = path;
  const std::string base = fs::absolute(path).parent_path().string();
  Where w{path, ""};
  CheckKeys(root, {"cases", "reference", "tolerances"}, w, "");
  s.tolerances = ReadTolerances(root["tolerances"], w);
  if (root["reference"]) s.reference = ReadSessionSpec(root["reference"], base, w, "reference");
  const YAML::Node cases = root["cases"];
  if (!cases || !cases.IsSequence() || cases.size() == 0)
    throw w.Error("cases", "a non-empty list of cases is required");
  std::set<std::string> names;
  for (const auto& n : cases) {
    s.cases.push_back(ReadCase(n, base, w));
    if (!names.insert(s.cases.back().name).second)
      throw w.Error("cases", "case name '" + s.cases.back().name + "' given twice");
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

}  // namespace stereocal
