// InspectSession: validate a whole session folder and summarise it (`stereocal inspect`).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/session.h"

namespace stereocal {

namespace fs = std::filesystem;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

double Seconds(int64_t ns) { return static_cast<double>(ns) * 1e-9; }

double RateHz(int n, int64_t begin_ns, int64_t end_ns) {
  return (n > 1 && end_ns > begin_ns) ? (n - 1) / Seconds(end_ns - begin_ns) : 0.0;
}

template <typename Track>
int CountCovered(const Track& track, const std::vector<StereoPairFiles>& pairs) {
  int n = 0;
  for (const StereoPairFiles& p : pairs) n += track.Covers(p.t_ns) ? 1 : 0;
  return n;
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

nlohmann::json TrackJson(const SessionInspection::TrackStats& t) {
  return {{"name", t.name},     {"samples", t.samples}, {"begin_ns", t.begin_ns},
          {"end_ns", t.end_ns}, {"rate_hz", t.rate_hz}, {"pairs_covered", t.pairs_covered}};
}

}  // namespace

namespace {

// Frame counts, spans and rates per camera; the session's span over all cameras.
void InspectCameras(const Session& session, SessionInspection* r) {
  r->begin_ns = session.frames(0).front().t_ns;
  r->end_ns = session.frames(0).back().t_ns;
  for (int c = 0; c < session.num_cameras(); ++c) {
    const std::vector<ImageFrame>& frames = session.frames(c);
    SessionInspection::CameraStats s;
    s.name = r->info.cameras[c];
    s.frames = static_cast<int>(frames.size());
    s.begin_ns = frames.front().t_ns;
    s.end_ns = frames.back().t_ns;
    s.rate_hz = RateHz(s.frames, s.begin_ns, s.end_ns);
    r->begin_ns = std::min(r->begin_ns, s.begin_ns);
    r->end_ns = std::max(r->end_ns, s.end_ns);
    r->cameras.push_back(s);
  }
}

// The stereo pairs; none at all is an error, unpaired frames a warning.
std::vector<StereoPairFiles> InspectPairs(const Session& session, SessionInspection* r) {
  if (session.num_cameras() < 2) {
    r->warnings.push_back("only one camera: no stereo pairs");
    return {};
  }
  std::vector<StereoPairFiles> pairs = session.Pairs(r->pair_tolerance_ns);
  r->pairs = static_cast<int>(pairs.size());
  for (const StereoPairFiles& p : pairs) {
    r->max_abs_pair_dt_ns =
        std::max<int64_t>(r->max_abs_pair_dt_ns, std::abs(p.right_minus_left_ns));
  }
  if (pairs.empty()) {
    throw FileError(r->dir, "no cam0/cam1 frames pair up within " + r->pair_tolerance_text +
                                " (check the timestamps in " + r->info.cameras[0] +
                                "/data.csv and " + r->info.cameras[1] + "/data.csv)");
  }
  const int unpaired = std::max(r->cameras[0].frames, r->cameras[1].frames) - r->pairs;
  if (unpaired > 0) {
    r->warnings.push_back(std::to_string(unpaired) + " frame(s) have no partner within " +
                          Fixed(r->pair_tolerance_ns * 1e-6, 3) + " ms and are not used as pairs");
  }
  return pairs;
}

template <typename Track>
SessionInspection::TrackStats TrackStatsOf(const std::string& name, const Track& track,
                                           const std::vector<StereoPairFiles>& pairs) {
  SessionInspection::TrackStats t;
  t.name = name;
  t.samples = static_cast<int>(track.samples().size());
  t.begin_ns = track.samples().front().t_ns;
  t.end_ns = track.samples().back().t_ns;
  t.rate_hz = RateHz(t.samples, t.begin_ns, t.end_ns);
  t.pairs_covered = CountCovered(track, pairs);
  return t;
}

// nav0: must cover some pair when there are pairs; partial cover is a warning.
void InspectNav(const Session& session, const std::vector<StereoPairFiles>& pairs,
                SessionInspection* r) {
  if (!session.HasNav()) return;
  const SessionInspection::TrackStats t = TrackStatsOf("nav0", session.LoadNav(), pairs);
  if (!pairs.empty() && t.pairs_covered == 0) {
    throw FileError(r->dir + "/nav0/data.csv",
                    "covers none of the " + std::to_string(pairs.size()) + " stereo pairs (nav " +
                        Fixed(Seconds(t.begin_ns), 3) + " .. " + Fixed(Seconds(t.end_ns), 3) +
                        " s, images " + Fixed(Seconds(r->begin_ns), 3) + " .. " +
                        Fixed(Seconds(r->end_ns), 3) + " s)");
  }
  if (t.pairs_covered < static_cast<int>(pairs.size())) {
    r->warnings.push_back("nav0/data.csv covers only " + std::to_string(t.pairs_covered) + " of " +
                          std::to_string(pairs.size()) + " stereo pairs");
  }
  r->nav = t;
}

// targetN folders (each needs a data.csv) against session.yaml's target_boats.
void InspectTargets(const Session& session, const std::vector<StereoPairFiles>& pairs,
                    SessionInspection* r) {
  const std::string& dir = r->dir;
  for (const std::string& name : session.TargetNames()) {
    const std::string csv = dir + "/" + name + "/data.csv";
    std::error_code ec;
    if (!fs::exists(csv, ec))
      throw FileError(csv, "file does not exist (folder " + name + " has no data.csv)");
    const SessionInspection::TrackStats t = TrackStatsOf(name, session.LoadTarget(name), pairs);
    if (t.pairs_covered < static_cast<int>(pairs.size())) {
      r->warnings.push_back(name + "/data.csv covers only " + std::to_string(t.pairs_covered) +
                            " of " + std::to_string(pairs.size()) + " stereo pairs");
    }
    if (!session.TargetBoat(name)) {
      r->warnings.push_back(
          name + " has no entry in session.yaml target_boats (hull size and antenna unknown)");
    }
    if (!session.HasNav())
      r->warnings.push_back(name + " present but no nav0: target depth cannot be evaluated");
    r->targets.push_back(t);
  }
  for (const TargetBoatSpec& b : r->info.target_boats) {
    std::error_code ec;
    if (!fs::is_directory(dir + "/" + b.name, ec)) {
      r->warnings.push_back("session.yaml lists target_boats." + b.name +
                            " but there is no folder " + b.name);
    }
  }
}

// truth/: its entries, cam0's depth maps, and the truth cameras.
void InspectTruth(const Session& session, SessionInspection* r) {
  r->has_truth = session.HasTruth();
  if (!r->has_truth) return;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(session.TruthDir(), ec)) {
    r->truth_files.push_back(e.path().filename().string());
  }
  std::sort(r->truth_files.begin(), r->truth_files.end());
  const std::string depth = session.TruthDir() + "/depth/" + r->info.cameras[0];
  if (fs::is_directory(depth, ec)) {
    for (const auto& e : fs::directory_iterator(depth, ec)) {
      if (e.path().extension() == ".pfm") ++r->truth_depth_maps;
    }
  }
  for (const char* f : {"left.cameramodel", "right.cameramodel"}) {
    if (!fs::exists(session.TruthDir() + "/" + f, ec))
      r->warnings.push_back(std::string("truth/") + f + " missing");
  }
}

// lidar0/: lidar.yaml, the scan list, the first depth map's size; scans at no image time are a
// warning (the format puts each at its image's timestamp).
void InspectLidar(const Session& session, SessionInspection* r) {
  if (!session.HasLidar()) return;
  SessionInspection::LidarStats l;
  l.info = session.LoadLidar();
  const std::vector<LidarScan> scans = session.LidarScans();
  if (scans.empty()) throw FileError(r->dir + "/lidar0/data.csv", "lists no depth maps");
  l.scans = static_cast<int>(scans.size());
  l.begin_ns = scans.front().timestamp_ns;
  l.end_ns = scans.back().timestamp_ns;
  const auto& names = r->info.cameras;
  const int camera =
      static_cast<int>(std::find(names.begin(), names.end(), l.info.frame) - names.begin());
  std::set<int64_t> times;
  for (const ImageFrame& f : session.frames(camera)) times.insert(f.t_ns);
  for (const LidarScan& s : scans) l.scans_at_frames += times.count(s.timestamp_ns) ? 1 : 0;
  const cv::Mat first = Session::LoadLidarDepth(scans.front().path);
  if (first.cols != r->info.width || first.rows != r->info.height) {
    throw FileError(scans.front().path, "is " + std::to_string(first.cols) + " x " +
                                            std::to_string(first.rows) + ", the images " +
                                            std::to_string(r->info.width) + " x " +
                                            std::to_string(r->info.height));
  }
  if (l.scans_at_frames < l.scans) {
    r->warnings.push_back("lidar0: " + std::to_string(l.scans - l.scans_at_frames) + " of " +
                          std::to_string(l.scans) + " depth maps are at no " + l.info.frame +
                          " image time");
  }
  r->lidar = l;
}

}  // namespace

SessionInspection InspectSession(const std::string& dir,
                                 std::optional<double> pair_tolerance_ms_override) {
  const Session session = Session::Open(dir, pair_tolerance_ms_override);
  SessionInspection r;
  r.dir = dir;
  r.info = session.info();
  r.pair_tolerance_ns = session.PairToleranceNs();
  r.pair_tolerance_text = session.PairToleranceText();
  InspectCameras(session, &r);
  const std::vector<StereoPairFiles> pairs = InspectPairs(session, &r);
  InspectNav(session, pairs, &r);
  InspectTargets(session, pairs, &r);
  if (session.HasTags()) r.tags = static_cast<int>(session.LoadTags().size());
  InspectTruth(session, &r);
  InspectLidar(session, &r);
  return r;
}

std::string SessionInspection::ToText() const {
  std::ostringstream o;
  o << "session " << dir << "\n";
  o << "  format " << info.format << ", image " << info.width << " x " << info.height;
  if (!info.rig.empty()) o << ", rig " << info.rig;
  if (!info.source.empty()) o << ", source " << info.source;
  o << "\n";
  if (info.baseline_m) o << "  nominal baseline " << Fixed(*info.baseline_m, 3) << " m\n";
  if (info.body_from_cam0) {
    const Eigen::Vector3d t = info.body_from_cam0->translation;
    const Eigen::Vector3d rpy = info.body_from_cam0->RollPitchYaw() * kDegPerRad;
    o << "  body_from_cam0 t [" << Fixed(t.x(), 3) << ", " << Fixed(t.y(), 3) << ", "
      << Fixed(t.z(), 3) << "] m, rpy [" << Fixed(rpy.x(), 3) << ", " << Fixed(rpy.y(), 3) << ", "
      << Fixed(rpy.z(), 3) << "] deg\n";
  }
  if (info.target) {
    const BoardTarget& t = *info.target;
    if (t.type == "chessboard") {
      o << "  target chessboard " << t.cols << " x " << t.rows << " inner corners, square "
        << Fixed(t.square_m, 4) << " m\n";
    } else {
      o << "  target apriltag-grid " << t.cols << " x " << t.rows << " " << t.family << ", tag "
        << Fixed(t.square_m, 4) << " m, spacing " << Fixed(t.tag_spacing, 3) << "\n";
    }
  }
  for (const CameraStats& c : cameras) {
    o << "  " << c.name << ": " << c.frames << " frames, " << Fixed(Seconds(c.begin_ns), 3)
      << " .. " << Fixed(Seconds(c.end_ns), 3) << " s, " << Fixed(c.rate_hz, 2) << " Hz\n";
  }
  o << "  stereo pairs: " << pairs << " (tolerance " << pair_tolerance_text << ", max |dt| "
    << Fixed(max_abs_pair_dt_ns * 1e-6, 3) << " ms)\n";
  if (info.source_bag) {
    const SourceBag& b = *info.source_bag;
    o << "  source bag: " << b.name << ", " << b.size_bytes << " bytes, sha256 of the first MiB "
      << b.sha256_first_mib << "\n  converter: " << b.converter << "\n  topics:";
    for (const auto& [role, topic] : b.topics) o << " " << role << "=" << topic;
    o << "\n  import pairing:";
    for (const auto& [key, value] : b.pairing) o << " " << key << "=" << FormatDouble(value);
    o << "\n";
  }
  o << "  time span: " << Fixed(Seconds(end_ns - begin_ns), 3) << " s\n";
  auto track = [&](const TrackStats& t) {
    o << "  " << t.name << ": " << t.samples << " samples, " << Fixed(t.rate_hz, 2) << " Hz, "
      << Fixed(Seconds(t.begin_ns), 3) << " .. " << Fixed(Seconds(t.end_ns), 3) << " s, covers "
      << t.pairs_covered << "/" << pairs << " pairs\n";
  };
  if (nav) {
    track(*nav);
  } else {
    o << "  nav0: none\n";
  }
  for (const TrackStats& t : targets) track(t);
  if (targets.empty()) o << "  targets: none\n";
  if (tags > 0) o << "  tags.csv: " << tags << " tags\n";
  if (has_truth) {
    o << "  truth: present (";
    for (size_t i = 0; i < truth_files.size(); ++i) o << (i ? ", " : "") << truth_files[i];
    o << "), " << truth_depth_maps << " depth maps\n";
  } else {
    o << "  truth: none\n";
  }
  if (lidar) {
    o << "  lidar0: " << lidar->scans << " depth maps in " << lidar->info.frame << ", "
      << Fixed(Seconds(lidar->begin_ns), 3) << " .. " << Fixed(Seconds(lidar->end_ns), 3) << " s, "
      << lidar->scans_at_frames << " at image times";
    if (!lidar->info.sensor.empty()) o << ", sensor " << lidar->info.sensor;
    o << "\n";
  } else {
    o << "  lidar0: none\n";
  }
  for (const std::string& w : warnings) o << "  warning: " << w << "\n";
  return o.str();
}

std::string SessionInspection::ToJson() const {
  nlohmann::json j;
  j["dir"] = dir;
  j["format"] = info.format;
  j["rig"] = info.rig;
  j["source"] = info.source;
  j["image_size"] = {info.width, info.height};
  j["cameras"] = nlohmann::json::array();
  for (const CameraStats& c : cameras) {
    j["cameras"].push_back({{"name", c.name},
                            {"frames", c.frames},
                            {"begin_ns", c.begin_ns},
                            {"end_ns", c.end_ns},
                            {"rate_hz", c.rate_hz}});
  }
  j["baseline_m"] = info.baseline_m ? nlohmann::json(*info.baseline_m) : nlohmann::json(nullptr);
  j["has_body_from_cam0"] = info.body_from_cam0.has_value();
  if (info.target) {
    j["target"] = {{"type", info.target->type},
                   {"cols", info.target->cols},
                   {"rows", info.target->rows},
                   {"size_m", info.target->square_m}};
  } else {
    j["target"] = nullptr;
  }
  j["pairs"] = pairs;
  j["pair_tolerance_ns"] = pair_tolerance_ns;
  j["pair_tolerance"] = pair_tolerance_text;
  if (info.source_bag) {
    const SourceBag& b = *info.source_bag;
    nlohmann::json topics = nlohmann::json::object(), stats = nlohmann::json::object();
    for (const auto& [role, topic] : b.topics) topics[role] = topic;
    for (const auto& [key, value] : b.pairing) stats[key] = value;
    j["source_bag"] = {{"name", b.name},
                       {"size_bytes", b.size_bytes},
                       {"sha256_first_mib", b.sha256_first_mib},
                       {"converter", b.converter},
                       {"topics", topics},
                       {"pairing", stats}};
  } else {
    j["source_bag"] = nullptr;
  }
  j["max_abs_pair_dt_ns"] = max_abs_pair_dt_ns;
  j["begin_ns"] = begin_ns;
  j["end_ns"] = end_ns;
  j["span_s"] = Seconds(end_ns - begin_ns);
  j["nav"] = nav ? TrackJson(*nav) : nlohmann::json(nullptr);
  j["targets"] = nlohmann::json::array();
  for (const TrackStats& t : targets) j["targets"].push_back(TrackJson(t));
  j["tags"] = tags;
  j["has_truth"] = has_truth;
  j["truth_files"] = truth_files;
  j["truth_depth_maps"] = truth_depth_maps;
  if (lidar) {
    j["lidar"] = {{"frame", lidar->info.frame}, {"sensor", lidar->info.sensor},
                  {"scans", lidar->scans},      {"begin_ns", lidar->begin_ns},
                  {"end_ns", lidar->end_ns},    {"scans_at_frames", lidar->scans_at_frames}};
  } else {
    j["lidar"] = nullptr;
  }
  j["warnings"] = warnings;
  return j.dump(2);
}

}  // namespace stereocal
