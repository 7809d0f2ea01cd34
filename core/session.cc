// Session folders: session.yaml, frame lists, pairing, the writer and tags.csv.
#include "core/session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/yaml_reader.h"

namespace stereocal {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi, kRadPerDeg = kPi / 180.0;
// tags.csv: id, family, size and lat/lon/alt of each of the 4 corners.
constexpr size_t kTagsColumns = 3 + 4 * 3;
// Tag ids above this are no family's (the largest, tagStandard52h13, has 48714 codes).
constexpr int64_t kMaxTagId = 1000000;
const char* const kFormat = "stereocal-session/1";
const char* const kLidarFormat = "stereocal-lidar-depth/1";
const char* const kLidarFolder = "lidar0";
const char* const kFrameHeader = "#timestamp [ns],filename";
const char* const kTagsHeader =
    "#id,family,size [m],lat0 [deg],lon0 [deg],alt0 [m],lat1 [deg],lon1 [deg],alt1 [m],"
    "lat2 [deg],lon2 [deg],alt2 [m],lat3 [deg],lon3 [deg],alt3 [m]";

// Tag families libapriltag 3.3 provides.
const std::set<std::string> kTagFamilies = {"tag36h11",         "tag25h9",         "tag16h5",
                                            "tagCircle21h7",    "tagCircle49h12",  "tagCustom48h12",
                                            "tagStandard41h12", "tagStandard52h13"};

bool IsTargetName(const std::string& name) {
  static const std::regex re("target[0-9]{1,6}");
  return std::regex_match(name, re);
}

bool IsCameraFolderName(const std::string& name) {
  static const std::regex re("[A-Za-z0-9_.-]+");
  return std::regex_match(name, re) && name != "." && name != ".." && name != "nav0" &&
         name != "truth" && name != kLidarFolder && !IsTargetName(name);
}

// ---- session.yaml reading: every access names the file, the line and the dotted key ----

constexpr const char* kChessboardShape =
    "{type: chessboard, inner_corners: [cols, rows], square_m: S}";
constexpr const char* kTagGridShape =
    "{type: apriltag-grid, tags: [cols, rows], tag_size_m: S, tag_spacing: F, family: NAME}";
constexpr const char* kColsRows = "[cols, rows]";

// A board of `type`: its [cols, rows] and its square (or tag) size, read in that order.
BoardTarget ReadBoardGrid(const std::string& type, const YamlNode& cols_rows,
                          const YamlNode& size) {
  BoardTarget t;
  t.type = type;
  const std::vector<int> n = cols_rows.Ints(2, kColsRows);
  t.cols = n[0];
  t.rows = n[1];
  t.square_m = size.Double();
  return t;
}

BoardTarget ReadChessboard(const YamlNode& node) {
  node.ExpectMap({"type", "inner_corners", "square_m"});
  const YamlNode corners = node.Required("inner_corners");
  const YamlNode square = node.Required("square_m");
  BoardTarget t = ReadBoardGrid("chessboard", corners, square);
  if (t.cols < 2 || t.rows < 2) corners.Fail("needs at least 2 x 2 inner corners");
  if (t.square_m <= 0) square.Fail("must be > 0");
  return t;
}

BoardTarget ReadTagGrid(const YamlNode& node) {
  node.ExpectMap({"type", "tags", "tag_size_m", "tag_spacing", "family"});
  const YamlNode tags = node.Required("tags");
  const YamlNode size = node.Required("tag_size_m");
  const YamlNode spacing = node.Required("tag_spacing");
  BoardTarget t = ReadBoardGrid("apriltag-grid", tags, size);
  t.tag_spacing = spacing.Double();
  node.Get("family", &t.family);
  if (t.cols < 1 || t.rows < 1) tags.Fail("needs at least 1 x 1 tags");
  if (t.square_m <= 0) size.Fail("must be > 0");
  if (t.tag_spacing < 0) spacing.Fail("must be >= 0");
  if (!kTagFamilies.count(t.family)) {
    node["family"].Fail("unknown AprilTag family '" + t.family + "'");
  }
  return t;
}

// The target's keys depend on its type, so the type is read before the keys are checked.
BoardTarget ReadTarget(const YamlNode& node) {
  if (!node.IsMap())
    node.Fail(std::string("expected a map ") + kChessboardShape + " or " + kTagGridShape);
  const YamlNode type = node.Required("type", "chessboard or apriltag-grid");
  const std::string name = type.String();
  if (name == "chessboard") return ReadChessboard(node);
  if (name == "apriltag-grid") return ReadTagGrid(node);
  type.Fail("unknown target type '" + name + "' (chessboard or apriltag-grid)");
}

// source_bag: {name, size_bytes, sha256_first_mib, converter, topics: {..}, pairing: {..}}
SourceBag ReadSourceBag(const YamlNode& node) {
  node.ExpectMap({"name", "size_bytes", "sha256_first_mib", "converter", "topics", "pairing"},
                 "{name: ..., size_bytes: N, sha256_first_mib: ..., ...}");
  SourceBag b;
  node.Get("name", &b.name);
  if (node.Has("size_bytes")) {
    // Read as a number: bag sizes beyond 2^31 are common and must not need a 64-bit int parser.
    const YamlNode size = node["size_bytes"];
    const double v = size.Double();
    if (v < 0 || v != std::floor(v)) size.Fail("must be an integer >= 0");
    b.size_bytes = static_cast<int64_t>(v);
  }
  node.Get("sha256_first_mib", &b.sha256_first_mib);
  node.Get("converter", &b.converter);
  if (node.Has("topics")) {
    for (const auto& [role, topic] : node["topics"].Entries("{role: topic, ...}"))
      b.topics.emplace_back(role, topic.String());
  }
  if (node.Has("pairing")) {
    for (const auto& [key, value] : node["pairing"].Entries("{pairs: N, ...}"))
      b.pairing.emplace_back(key, value.Double());
  }
  return b;
}

std::string ReadFormat(const YamlNode& root) {
  const YamlNode node = root.Required("format", std::string("must be ") + kFormat);
  std::string format = node.String();
  if (format != kFormat) node.Fail("'" + format + "' is not " + kFormat);
  return format;
}

std::vector<std::string> ReadCameras(const YamlNode& root) {
  const YamlNode node = root.Required("cameras", "e.g. [cam0, cam1]");
  if (!node.IsSequence() || node.SeqSize() == 0) {
    node.Fail("expected a non-empty list of camera folder names");
  }
  std::vector<std::string> cameras;
  for (size_t i = 0; i < node.SeqSize(); ++i) cameras.push_back(node.At(i).String());
  return cameras;
}

Rigid3 ReadBodyFromCam0(const YamlNode& node) {
  node.ExpectMap({"t_m", "rpy_deg"}, "{t_m: [x, y, z], rpy_deg: [roll, pitch, yaw]}");
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), rpy_deg = Eigen::Vector3d::Zero();
  if (node.Has("t_m")) t = node["t_m"].Vec3("[x, y, z] in metres");
  if (node.Has("rpy_deg")) rpy_deg = node["rpy_deg"].Vec3("[roll, pitch, yaw] in degrees");
  const Eigen::Vector3d rpy = rpy_deg * kRadPerDeg;
  return Rigid3::FromRollPitchYaw(rpy.x(), rpy.y(), rpy.z(), t);
}

std::vector<TargetBoatSpec> ReadTargetBoats(const YamlNode& node) {
  std::vector<TargetBoatSpec> boats;
  for (const auto& [name, boat] :
       node.Entries("{target0: {size_m: [L, W, H], antenna_m: [x, y, z]}, ...}")) {
    TargetBoatSpec spec;
    spec.name = name;
    if (!IsTargetName(name)) boat.Fail("name must be a target folder name (target0, target1, ...)");
    boat.ExpectMap({"size_m", "antenna_m"}, "{size_m: [L, W, H], antenna_m: [x, y, z]}");
    const YamlNode size = boat.Required("size_m");
    spec.size_m = size.Vec3("[length, width, height] in metres");
    if (spec.size_m.minCoeff() <= 0) size.Fail("sizes must be > 0");
    if (boat.Has("antenna_m")) spec.antenna_m = boat["antenna_m"].Vec3("[x, y, z] in metres");
    boats.push_back(spec);
  }
  return boats;
}

// An optional number that must be above (or, `allow_zero`, at) zero.
std::optional<double> ReadOptionalNonNegative(const YamlNode& root, const char* key,
                                              bool allow_zero) {
  if (!root.Has(key)) return std::nullopt;
  const YamlNode node = root[key];
  const double v = node.Double();
  if (allow_zero ? v < 0 : v <= 0) node.Fail(allow_zero ? "must be >= 0" : "must be > 0");
  return v;
}

// Text for session.yaml: YAML double-quoted scalar.
std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", static_cast<unsigned char>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string Vec3Text(const Eigen::Vector3d& v) {
  return "[" + FormatDouble(v.x()) + ", " + FormatDouble(v.y()) + ", " + FormatDouble(v.z()) + "]";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// session.yaml

void CheckSessionInfo(const SessionInfo& info, const std::string& where) {
  auto fail = [&](const std::string& key, const std::string& what) {
    throw InputError(where + ": key '" + key + "': " + what);
  };
  if (info.format != kFormat) fail("format", "'" + info.format + "' is not " + kFormat);
  if (info.width <= 0 || info.height <= 0) {
    fail("image_size", "must be [width, height] with both > 0 (got [" + std::to_string(info.width) +
                           ", " + std::to_string(info.height) + "])");
  }
  if (info.cameras.empty()) fail("cameras", "needs at least one camera");
  std::set<std::string> seen;
  for (const std::string& c : info.cameras) {
    if (!IsCameraFolderName(c)) fail("cameras", "'" + c + "' is not a valid camera folder name");
    if (!seen.insert(c).second) fail("cameras", "camera '" + c + "' is listed twice");
  }
  if (info.baseline_m && !(std::isfinite(*info.baseline_m) && *info.baseline_m > 0)) {
    fail("baseline_m", "must be > 0");
  }
  if (info.body_from_cam0 && !info.body_from_cam0->translation.allFinite()) {
    fail("body_from_cam0.t_m", "must be finite");
  }
  if (info.target) {
    const BoardTarget& t = *info.target;
    if (t.type == "chessboard") {
      if (t.cols < 2 || t.rows < 2) fail("target.inner_corners", "needs at least 2 x 2");
      if (!(t.square_m > 0)) fail("target.square_m", "must be > 0");
    } else if (t.type == "apriltag-grid") {
      if (t.cols < 1 || t.rows < 1) fail("target.tags", "needs at least 1 x 1");
      if (!(t.square_m > 0)) fail("target.tag_size_m", "must be > 0");
      if (!(t.tag_spacing >= 0)) fail("target.tag_spacing", "must be >= 0");
      if (!kTagFamilies.count(t.family)) fail("target.family", "unknown family '" + t.family + "'");
    } else {
      fail("target.type", "unknown target type '" + t.type + "'");
    }
  }
  std::set<std::string> boats;
  for (const TargetBoatSpec& b : info.target_boats) {
    const std::string key = "target_boats." + b.name;
    if (!IsTargetName(b.name))
      fail(key, "name must be a target folder name (target0, target1, ...)");
    if (!boats.insert(b.name).second) fail(key, "listed twice");
    if (!(b.size_m.allFinite() && b.size_m.minCoeff() > 0))
      fail(key + ".size_m", "sizes must be > 0");
    if (!b.antenna_m.allFinite()) fail(key + ".antenna_m", "must be finite");
  }
  if (info.pair_tolerance_ms &&
      !(std::isfinite(*info.pair_tolerance_ms) && *info.pair_tolerance_ms >= 0)) {
    fail("pair_tolerance_ms", "must be a finite number >= 0");
  }
}

SessionInfo ReadSessionInfo(const std::string& yaml_path) {
  std::error_code ec;
  if (!fs::exists(yaml_path, ec)) throw FileError(yaml_path, "file does not exist");
  const YamlNode root = LoadYamlFile(yaml_path, YamlKeyStyle::kQuoted);
  if (!root.IsMap()) root.Fail("expected a YAML map with the session keys");
  root.ExpectMap({"format", "rig", "source", "image_size", "cameras", "baseline_m",
                  "body_from_cam0", "target", "target_boats", "pair_tolerance_ms", "source_bag"});
  SessionInfo info;
  info.format = ReadFormat(root);
  root.Get("rig", &info.rig);
  root.Get("source", &info.source);
  const YamlNode size = root.Required("image_size", "[width, height]");
  const std::vector<int> width_height = size.Ints(2, "[width, height]");
  info.width = width_height[0];
  info.height = width_height[1];
  if (info.width <= 0 || info.height <= 0) size.Fail("width and height must be > 0");
  info.cameras = ReadCameras(root);
  info.baseline_m = ReadOptionalNonNegative(root, "baseline_m", false);
  if (root.Has("body_from_cam0")) info.body_from_cam0 = ReadBodyFromCam0(root["body_from_cam0"]);
  if (root.Has("target")) info.target = ReadTarget(root["target"]);
  if (root.Has("target_boats")) info.target_boats = ReadTargetBoats(root["target_boats"]);
  info.pair_tolerance_ms = ReadOptionalNonNegative(root, "pair_tolerance_ms", true);
  if (root.Has("source_bag")) info.source_bag = ReadSourceBag(root["source_bag"]);
  CheckSessionInfo(info, yaml_path);
  return info;
}

void WriteSessionInfo(const std::string& yaml_path, const SessionInfo& info, bool force) {
  CheckSessionInfo(info, yaml_path + " (being written)");
  std::ostringstream o;
  o << "# stereocal session (docs/session-format.md). Camera x right, y down, z forward; body x "
       "bow,\n"
       "# y starboard, z down; body_from_cam0 rotation = Rz(yaw) Ry(pitch) Rx(roll); time int64 "
       "ns.\n";
  o << "format: " << kFormat << "\n";
  if (!info.rig.empty()) o << "rig: " << Quoted(info.rig) << "\n";
  if (!info.source.empty()) o << "source: " << Quoted(info.source) << "\n";
  o << "image_size: [" << info.width << ", " << info.height << "]\n";
  o << "cameras: [";
  for (size_t i = 0; i < info.cameras.size(); ++i) o << (i ? ", " : "") << info.cameras[i];
  o << "]\n";
  if (info.baseline_m) o << "baseline_m: " << FormatDouble(*info.baseline_m) << "\n";
  if (info.body_from_cam0) {
    const Eigen::Vector3d rpy_deg = info.body_from_cam0->RollPitchYaw() * kDegPerRad;
    o << "body_from_cam0: {t_m: " << Vec3Text(info.body_from_cam0->translation)
      << ", rpy_deg: " << Vec3Text(rpy_deg) << "}\n";
  }
  if (info.target) {
    const BoardTarget& t = *info.target;
    if (t.type == "chessboard") {
      o << "target: {type: chessboard, inner_corners: [" << t.cols << ", " << t.rows
        << "], square_m: " << FormatDouble(t.square_m) << "}\n";
    } else {
      o << "target: {type: apriltag-grid, tags: [" << t.cols << ", " << t.rows
        << "], tag_size_m: " << FormatDouble(t.square_m)
        << ", tag_spacing: " << FormatDouble(t.tag_spacing) << ", family: " << t.family << "}\n";
    }
  }
  if (!info.target_boats.empty()) {
    o << "target_boats:\n";
    for (const TargetBoatSpec& b : info.target_boats) {
      o << "  " << b.name << ": {size_m: " << Vec3Text(b.size_m)
        << ", antenna_m: " << Vec3Text(b.antenna_m) << "}\n";
    }
  }
  if (info.pair_tolerance_ms)
    o << "pair_tolerance_ms: " << FormatDouble(*info.pair_tolerance_ms) << "\n";
  if (info.source_bag) {
    const SourceBag& b = *info.source_bag;
    o << "source_bag:\n  name: " << Quoted(b.name) << "\n  size_bytes: " << b.size_bytes
      << "\n  sha256_first_mib: " << Quoted(b.sha256_first_mib)
      << "\n  converter: " << Quoted(b.converter) << "\n  topics: {";
    for (size_t i = 0; i < b.topics.size(); ++i) {
      o << (i ? ", " : "") << b.topics[i].first << ": " << Quoted(b.topics[i].second);
    }
    o << "}\n  pairing: {";
    for (size_t i = 0; i < b.pairing.size(); ++i) {
      o << (i ? ", " : "") << b.pairing[i].first << ": " << FormatDouble(b.pairing[i].second);
    }
    o << "}\n";
  }
  WriteTextFileAtomic(yaml_path, o.str(), force);
}

// ---------------------------------------------------------------------------------------------
// Frame lists and sessions

std::vector<ImageFrame> ReadFrameList(const std::string& csv_path, const std::string& data_dir) {
  const std::vector<CsvRow> rows = ReadCsvRows(csv_path, 2);
  std::vector<ImageFrame> frames;
  frames.reserve(rows.size());
  for (const CsvRow& row : rows) {
    const std::string where = csv_path + ":" + std::to_string(row.line);
    ImageFrame f;
    f.t_ns = CsvInt64(csv_path, row, 0, "timestamp [ns]");
    const std::string& name = row.fields[1];
    if (name.empty()) throw InputError(where + ": empty filename");
    f.path = (!name.empty() && name[0] == '/') ? name : data_dir + "/" + name;
    if (!frames.empty() && f.t_ns <= frames.back().t_ns) {
      throw InputError(where + ": timestamp " + std::to_string(f.t_ns) +
                       " is not after the previous one (" + std::to_string(frames.back().t_ns) +
                       "); frames must be listed in strictly increasing time");
    }
    std::error_code ec;
    if (!fs::is_regular_file(f.path, ec)) {
      throw InputError(where + ": image file " + f.path + " does not exist");
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

Session Session::Open(const std::string& dir, std::optional<double> pair_tolerance_ms_override) {
  if (pair_tolerance_ms_override &&
      !(std::isfinite(*pair_tolerance_ms_override) && *pair_tolerance_ms_override >= 0)) {
    throw InputError("--pair-tolerance-ms " + FormatDouble(*pair_tolerance_ms_override) +
                     ": must be a finite number >= 0");
  }
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw FileError(dir, "session folder does not exist");
  if (!fs::is_directory(dir, ec))
    throw FileError(dir, "is not a folder (expected a session folder)");
  Session s;
  s.dir_ = dir;
  s.info_ = ReadSessionInfo(dir + "/session.yaml");
  for (const std::string& cam : s.info_.cameras) {
    const std::string csv = dir + "/" + cam + "/data.csv";
    s.frames_.push_back(ReadFrameList(csv, dir + "/" + cam + "/data"));
    if (s.frames_.back().empty()) throw FileError(csv, "lists no frames (empty session)");
  }
  s.pair_tolerance_override_ms_ = pair_tolerance_ms_override;
  return s;
}

int64_t Session::PairToleranceNs() const {
  const double ms = pair_tolerance_override_ms_.value_or(
      info_.pair_tolerance_ms.value_or(kDefaultPairToleranceMs));
  return static_cast<int64_t>(std::llround(ms * 1e6));
}

std::string Session::PairToleranceText() const {
  const char* from = pair_tolerance_override_ms_ ? "--pair-tolerance-ms"
                     : info_.pair_tolerance_ms   ? "session.yaml pair_tolerance_ms"
                                                 : "default";
  return FormatDouble(PairToleranceNs() * 1e-6) + " ms (" + from + ")";
}

std::vector<StereoPairFiles> Session::Pairs(std::optional<int64_t> tolerance) const {
  const int64_t tolerance_ns = tolerance.value_or(PairToleranceNs());
  if (frames_.size() < 2) {
    throw FileError(dir_ + "/session.yaml", "key 'cameras': stereo pairs need two cameras, found " +
                                                std::to_string(frames_.size()));
  }
  if (tolerance_ns < 0) throw InputError("pairing tolerance must be >= 0");
  const std::vector<ImageFrame>& left = frames_[0];
  const std::vector<ImageFrame>& right = frames_[1];
  // Index of the frame in `list` nearest to t (lists sorted, non-empty).
  auto nearest = [](const std::vector<ImageFrame>& list, int64_t t) {
    auto it = std::lower_bound(list.begin(), list.end(), t,
                               [](const ImageFrame& f, int64_t v) { return f.t_ns < v; });
    size_t j = static_cast<size_t>(it - list.begin());
    if (j == list.size()) return j - 1;
    if (j > 0 && t - list[j - 1].t_ns <= list[j].t_ns - t) return j - 1;
    return j;
  };
  std::vector<StereoPairFiles> pairs;
  if (left.empty() || right.empty()) return pairs;
  for (size_t i = 0; i < left.size(); ++i) {
    const size_t j = nearest(right, left[i].t_ns);
    // Mutual nearest neighbours only: a right frame is never used twice.
    if (nearest(left, right[j].t_ns) != i) continue;
    const int64_t dt = right[j].t_ns - left[i].t_ns;
    if (dt > tolerance_ns || -dt > tolerance_ns) continue;
    pairs.push_back({left[i].t_ns, left[i].path, right[j].path, dt});
  }
  return pairs;
}

bool Session::HasNav() const {
  std::error_code ec;
  return fs::exists(dir_ + "/nav0/data.csv", ec);
}

NavTrack Session::LoadNav() const { return NavTrack::Load(dir_ + "/nav0/data.csv"); }

std::vector<std::string> Session::TargetNames() const {
  std::vector<std::pair<long long, std::string>> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory(ec) && IsTargetName(name))
      found.emplace_back(std::stoll(name.substr(6)), name);
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> names;
  names.reserve(found.size());
  for (const auto& f : found) names.push_back(f.second);
  return names;
}

TargetTrack Session::LoadTarget(const std::string& name) const {
  return TargetTrack::Load(dir_ + "/" + name + "/data.csv");
}

const TargetBoatSpec* Session::TargetBoat(const std::string& name) const {
  for (const TargetBoatSpec& b : info_.target_boats) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

bool Session::HasTags() const {
  std::error_code ec;
  return fs::exists(dir_ + "/tags.csv", ec);
}

namespace {

std::vector<TagBoard> ReadTags(const std::string& path) {
  const std::vector<CsvRow> rows = ReadCsvRows(path, kTagsColumns);
  std::vector<TagBoard> tags;
  std::set<std::pair<std::string, int>> seen;
  for (const CsvRow& row : rows) {
    const std::string where = path + ":" + std::to_string(row.line);
    TagBoard t;
    const int64_t id = CsvInt64(path, row, 0, "id");
    if (id < 0 || id > kMaxTagId)
      throw InputError(where + ": column 'id': " + std::to_string(id) + " is not a tag id");
    t.id = static_cast<int>(id);
    t.family = row.fields[1];
    if (!kTagFamilies.count(t.family))
      throw InputError(where + ": column 'family': unknown AprilTag family '" + t.family + "'");
    t.size_m = CsvDouble(path, row, 2, "size [m]");
    if (t.size_m <= 0) throw InputError(where + ": column 'size [m]': must be > 0");
    for (int c = 0; c < 4; ++c) {
      const std::string k = std::to_string(c);
      t.corners[c][0] = CsvDouble(path, row, 3 + 3 * c, "lat" + k + " [deg]");
      t.corners[c][1] = CsvDouble(path, row, 4 + 3 * c, "lon" + k + " [deg]");
      t.corners[c][2] = CsvDouble(path, row, 5 + 3 * c, "alt" + k + " [m]");
      if (std::abs(t.corners[c][0]) > 90)
        throw InputError(where + ": column 'lat" + k + " [deg]': outside [-90, 90]");
    }
    if (!seen.insert({t.family, t.id}).second) {
      throw InputError(where + ": tag " + t.family + " id " + std::to_string(t.id) +
                       " is listed twice");
    }
    tags.push_back(t);
  }
  return tags;
}

}  // namespace

std::vector<TagBoard> Session::LoadTags() const { return ReadTags(dir_ + "/tags.csv"); }

bool Session::HasTruth() const {
  std::error_code ec;
  return fs::is_directory(dir_ + "/truth", ec);
}

// ---------------------------------------------------------------------------------------------
// SessionWriter

SessionWriter::SessionWriter(const std::string& dir, const SessionInfo& info, bool force)
    : dir_(dir), info_(info) {
  CheckSessionInfo(info_, dir + "/session.yaml");
  std::error_code ec;
  if (fs::exists(dir_, ec)) {
    if (!fs::is_directory(dir_, ec)) throw FileError(dir_, "exists and is not a folder");
    if (!fs::is_empty(dir_, ec)) {
      if (!force) throw OverwriteRefused(dir_, ExistingOutput::kNonEmptyFolder);
      // Clear only what a session consists of; anything else the user put there stays.
      std::set<std::string> known(info_.cameras.begin(), info_.cameras.end());
      known.insert({"session.yaml", "nav0", "tags.csv", "truth", kLidarFolder});
      static const std::regex cam_re("cam[0-9]+");
      for (const auto& entry : fs::directory_iterator(dir_, ec)) {
        const std::string name = entry.path().filename().string();
        if (known.count(name) || IsTargetName(name) || std::regex_match(name, cam_re)) {
          fs::remove_all(entry.path(), ec);
          if (ec) throw FileError(entry.path().string(), "cannot remove: " + ec.message());
        }
      }
    }
  }
  for (const std::string& cam : info_.cameras) {
    fs::create_directories(dir_ + "/" + cam + "/data", ec);
    if (ec) throw FileError(dir_ + "/" + cam + "/data", "cannot create folder: " + ec.message());
  }
  frames_.resize(info_.cameras.size());
}

std::string SessionWriter::AddImage(int camera, int64_t t_ns, const std::string& ext) {
  if (camera < 0 || camera >= static_cast<int>(frames_.size())) {
    throw InputError(dir_ + ": camera index " + std::to_string(camera) +
                     " out of range (session has " + std::to_string(frames_.size()) + " cameras)");
  }
  const std::string name = std::to_string(t_ns) + "." + ext;
  frames_[camera].push_back({t_ns, name});
  return dir_ + "/" + info_.cameras[camera] + "/data/" + name;
}

void SessionWriter::WriteNav(const std::vector<NavSample>& samples) {
  NavTrack::Save(dir_ + "/nav0/data.csv", samples, true);
}

void SessionWriter::WriteTarget(const std::string& name, const std::vector<TargetSample>& samples) {
  if (!IsTargetName(name)) {
    throw InputError(dir_ + ": target folder name '" + name + "' must be target0, target1, ...");
  }
  TargetTrack::Save(dir_ + "/" + name + "/data.csv", samples, true);
}

void SessionWriter::WriteTags(const std::vector<TagBoard>& tags) {
  std::ostringstream o;
  o << kTagsHeader << "\n";
  for (const TagBoard& t : tags) {
    if (!kTagFamilies.count(t.family))
      throw InputError(dir_ + "/tags.csv: unknown AprilTag family '" + t.family + "'");
    o << t.id << "," << t.family << "," << FormatDouble(t.size_m);
    for (const auto& c : t.corners)
      o << "," << FormatDouble(c[0]) << "," << FormatDouble(c[1]) << "," << FormatDouble(c[2]);
    o << "\n";
  }
  WriteTextFileAtomic(dir_ + "/tags.csv", o.str(), true);
}

std::string SessionWriter::TruthDir() {
  std::error_code ec;
  fs::create_directories(dir_ + "/truth", ec);
  if (ec) throw FileError(dir_ + "/truth", "cannot create folder: " + ec.message());
  return dir_ + "/truth";
}

void SessionWriter::Finish() {
  if (finished_) throw InputError(dir_ + ": SessionWriter::Finish called twice");
  for (size_t c = 0; c < frames_.size(); ++c) {
    std::vector<ImageFrame>& frames = frames_[c];
    const std::string csv = dir_ + "/" + info_.cameras[c] + "/data.csv";
    std::sort(frames.begin(), frames.end(),
              [](const ImageFrame& a, const ImageFrame& b) { return a.t_ns < b.t_ns; });
    if (frames.empty()) throw FileError(csv, "no frames were added (an empty session is invalid)");
    std::ostringstream o;
    o << kFrameHeader << "\n";
    for (size_t i = 0; i < frames.size(); ++i) {
      if (i > 0 && frames[i].t_ns == frames[i - 1].t_ns) {
        throw FileError(csv, "two frames at the same time " + std::to_string(frames[i].t_ns));
      }
      const std::string image = dir_ + "/" + info_.cameras[c] + "/data/" + frames[i].path;
      std::error_code ec;
      if (!fs::is_regular_file(image, ec))
        throw RuntimeFailure(image + ": image was added but not written");
      o << frames[i].t_ns << "," << frames[i].path << "\n";
    }
    WriteTextFileAtomic(csv, o.str(), true);
  }
  FinishLidar();
  WriteSessionInfo(dir_ + "/session.yaml", info_, true);
  finished_ = true;
}

// ---------------------------------------------------------------------------------------------
// lidar0: depth maps in KITTI's depth-benchmark encoding

LidarInfo ReadLidarInfo(const std::string& yaml_path) {
  std::error_code ec;
  if (!fs::exists(yaml_path, ec)) throw FileError(yaml_path, "file does not exist");
  const YamlNode root = LoadYamlFile(yaml_path, YamlKeyStyle::kQuoted);
  if (!root.IsMap()) root.Fail("expected a YAML map with the lidar keys");
  root.ExpectMap({"format", "frame", "depth_scale", "sensor", "extrinsic", "timestamps"});
  const YamlNode format = root.Required("format", std::string("must be ") + kLidarFormat);
  if (format.String() != kLidarFormat)
    format.Fail("'" + format.String() + "' is not " + kLidarFormat);
  const YamlNode scale = root.Required("depth_scale", "256");
  if (scale.Double() != kLidarDepthScale)
    scale.Fail("must be 256 (KITTI's depth encoding: value = depth [m] * 256)");
  LidarInfo info;
  info.frame = root.Required("frame", "the camera folder the depth maps are in").String();
  root.Get("sensor", &info.sensor);
  root.Get("extrinsic", &info.extrinsic);
  root.Get("timestamps", &info.timestamps);
  return info;
}

bool Session::HasLidar() const {
  std::error_code ec;
  return fs::exists(dir_ + "/" + kLidarFolder + "/data.csv", ec);
}

LidarInfo Session::LoadLidar() const {
  const std::string yaml = dir_ + "/" + kLidarFolder + "/lidar.yaml";
  LidarInfo info = ReadLidarInfo(yaml);
  if (std::find(info_.cameras.begin(), info_.cameras.end(), info.frame) == info_.cameras.end())
    throw FileError(yaml, "key 'frame': '" + info.frame + "' is not a camera of session.yaml");
  return info;
}

std::vector<LidarScan> Session::LidarScans() const {
  if (!HasLidar()) return {};
  const std::string folder = dir_ + "/" + kLidarFolder;
  std::vector<LidarScan> scans;
  for (const ImageFrame& f : ReadFrameList(folder + "/data.csv", folder + "/data"))
    scans.push_back({f.t_ns, f.path});
  return scans;
}

cv::Mat Session::LoadLidarDepth(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw FileError(path, "depth map does not exist");
  const cv::Mat encoded = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (encoded.empty()) throw FileError(path, "cannot be decoded as an image");
  if (encoded.type() != CV_16UC1) {
    throw FileError(path, "is not a 16-bit single-channel image (" +
                              std::to_string(encoded.channels()) + " channel(s), depth code " +
                              std::to_string(encoded.depth()) +
                              "); lidar depth maps are 16-bit PNG, depth [m] * 256");
  }
  cv::Mat depth_m;
  encoded.convertTo(depth_m, CV_32F, 1.0 / kLidarDepthScale);
  return depth_m;
}

std::string SessionWriter::AddLidarDepth(int64_t t_ns, const LidarInfo& info) {
  if (std::find(info_.cameras.begin(), info_.cameras.end(), info.frame) == info_.cameras.end())
    throw InputError(dir_ + ": lidar frame '" + info.frame + "' is not a camera of the session");
  lidar_info_ = info;
  const std::string name = std::to_string(t_ns) + ".png";
  lidar_frames_.push_back({t_ns, name});
  std::error_code ec;
  const std::string data = dir_ + "/" + kLidarFolder + "/data";
  fs::create_directories(data, ec);
  if (ec) throw FileError(data, "cannot create folder: " + ec.message());
  return data + "/" + name;
}

void SessionWriter::FinishLidar() {
  if (lidar_frames_.empty()) return;
  const std::string folder = dir_ + "/" + kLidarFolder;
  std::sort(lidar_frames_.begin(), lidar_frames_.end(),
            [](const ImageFrame& a, const ImageFrame& b) { return a.t_ns < b.t_ns; });
  std::ostringstream csv;
  csv << kFrameHeader << "\n";
  for (size_t i = 0; i < lidar_frames_.size(); ++i) {
    if (i > 0 && lidar_frames_[i].t_ns == lidar_frames_[i - 1].t_ns)
      throw FileError(folder + "/data.csv",
                      "two depth maps at " + std::to_string(lidar_frames_[i].t_ns));
    std::error_code ec;
    if (!fs::is_regular_file(folder + "/data/" + lidar_frames_[i].path, ec))
      throw RuntimeFailure(folder + "/data/" + lidar_frames_[i].path + ": added but not written");
    csv << lidar_frames_[i].t_ns << "," << lidar_frames_[i].path << "\n";
  }
  WriteTextFileAtomic(folder + "/data.csv", csv.str(), true);
  std::ostringstream y;
  y << "# stereocal lidar depth maps (docs/session-format.md): 16-bit PNG, depth along the "
       "camera's z [m] * 256,\n# 0 = no point, the camera's image size.\n";
  y << "format: " << kLidarFormat << "\nframe: " << lidar_info_.frame
    << "\ndepth_scale: " << FormatDouble(kLidarDepthScale) << "\n";
  if (!lidar_info_.sensor.empty()) y << "sensor: " << Quoted(lidar_info_.sensor) << "\n";
  if (!lidar_info_.extrinsic.empty()) y << "extrinsic: " << Quoted(lidar_info_.extrinsic) << "\n";
  if (!lidar_info_.timestamps.empty())
    y << "timestamps: " << Quoted(lidar_info_.timestamps) << "\n";
  WriteTextFileAtomic(folder + "/lidar.yaml", y.str(), true);
}

}  // namespace stereocal
