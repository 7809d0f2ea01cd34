// Session folder (docs/session-format.md; EuRoC-like), the one on-disk input format:
//   SESSION/session.yaml, cam0/data.csv + cam0/data/<ns>.png, cam1/..., nav0/data.csv,
//   target0/data.csv (one folder per target), tags.csv (optional), truth/ (simulated only).
// Images are listed, not loaded (core has no OpenCV in its headers): modules read them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/navigation.h"
#include "core/rigid3.h"

// LoadLidarDepth returns a cv::Mat; core's headers do not include OpenCV (its callers do).
namespace cv {
class Mat;
}

namespace stereocal {

// Calibration target of an onshore session.
//   {type: chessboard, inner_corners: [cols, rows], square_m: 0.15}
//   {type: apriltag-grid, tags: [cols, rows], tag_size_m: 0.2, tag_spacing: 0.25, family: tag36h11}
struct BoardTarget {
  std::string type = "chessboard";  // "chessboard" | "apriltag-grid"
  int cols = 0, rows = 0;           // inner corners (chessboard) or tags (apriltag-grid)
  double square_m = 0;              // chessboard square, or AprilTag edge length
  double tag_spacing = 0;           // apriltag-grid: gap between tags as a fraction of tag size
  std::string family = "tag36h11";
};

// A target boat as its users record it: hull box size and the GNSS antenna position in the
// boat's frame (x forward, y starboard, z down; origin at the centre of the hull box).
//   target_boats: {target0: {size_m: [5.0, 2.0, 1.5], antenna_m: [0.0, 0.0, -1.2]}}
struct TargetBoatSpec {
  std::string name;  // folder name, e.g. "target0"
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d antenna_m = Eigen::Vector3d::Zero();
};

// Where an imported session came from (`source_bag` in session.yaml, written by import-bag).
struct SourceBag {
  std::string name;              // file or folder name of the bag
  int64_t size_bytes = 0;        // bag size (a ROS2 folder: all its files)
  std::string sha256_first_mib;  // hex SHA-256 of the first MiB (of the first storage file)
  std::string converter;         // converter and version
  // role (cam0, cam1, nav0_position, nav0_attitude, targetN) -> topic
  std::vector<std::pair<std::string, std::string>> topics;
  // import pairing statistics (pairs, unpaired_cam0, unpaired_cam1, max_abs_dt_ms, ...)
  std::vector<std::pair<std::string, double>> pairing;
};

struct SessionInfo {
  std::string format = "stereocal-session/1";
  std::string rig;     // optional rig name
  std::string source;  // optional: what produced it (simulator, bag2session, ...)
  int width = 0, height = 0;
  std::vector<std::string> cameras = {"cam0", "cam1"};
  std::optional<double> baseline_m;
  std::optional<Rigid3> body_from_cam0;  // {t_m: [x,y,z], rpy_deg: [r,p,y]}
  std::optional<BoardTarget> target;
  std::vector<TargetBoatSpec> target_boats;
  // Stereo pairing tolerance of every reader of this session; absent: kDefaultPairToleranceMs.
  std::optional<double> pair_tolerance_ms;
  std::optional<SourceBag> source_bag;
};

// Pairing tolerance of a session without `pair_tolerance_ms` in session.yaml.
constexpr double kDefaultPairToleranceMs = 2.0;

// Reads/writes session.yaml. Unknown top-level keys are an error (typos must not pass silently);
// messages name the file and the key.
SessionInfo ReadSessionInfo(const std::string& yaml_path);
void WriteSessionInfo(const std::string& yaml_path, const SessionInfo& info, bool force);

struct ImageFrame {
  int64_t t_ns = 0;
  std::string path;  // absolute or relative to the cwd, ready to open
};

struct StereoPairFiles {
  int64_t t_ns = 0;  // left timestamp
  std::string left_path, right_path;
  int64_t right_minus_left_ns = 0;
};

// An AprilTag board with known position (tags.csv):
// #id,family,size [m],lat0 [deg],lon0 [deg],alt0 [m],lat1,lon1,alt1,lat2,lon2,alt2,lat3,lon3,alt3
// corners in libapriltag's order (counter-clockwise starting at the tag's bottom-left as seen).
struct TagBoard {
  int id = 0;
  std::string family = "tag36h11";
  double size_m = 0;
  double corners[4][3] = {};  // lat, lon, alt per corner
};

// lidar0/ (docs/session-format.md): sparse depth maps of a LiDAR seen from one camera, in KITTI's
// depth-benchmark encoding: 16-bit PNG, value = depth along the camera's z [m] * kLidarDepthScale,
// 0 = no point, the camera's image size.
constexpr double kLidarDepthScale = 256.0;

// One depth map: lidar0/data.csv "#timestamp [ns],filename" (the timestamp is the matching
// image's).
struct LidarScan {
  int64_t timestamp_ns = 0;
  std::string path;  // absolute or relative to the cwd, ready to open
};

// lidar0/lidar.yaml: which camera the maps are in and how they were made.
struct LidarInfo {
  std::string frame = "cam0";  // a camera folder of the session
  std::string sensor;          // e.g. "Velodyne HDL-64E"
  std::string extrinsic;       // which transform put the points into the camera frame
  std::string timestamps;      // how the scan times relate to the images
};
// Strict reader (InputError naming the file, the line and the key); depth_scale must be 256.
LidarInfo ReadLidarInfo(const std::string& yaml_path);

class Session {
 public:
  // Opens and validates a session folder: session.yaml, every camera's data.csv (timestamps
  // strictly increasing, each listed image file exists). Throws InputError naming the file.
  // `pair_tolerance_ms_override` (a --pair-tolerance-ms option) replaces session.yaml's
  // pair_tolerance_ms for Pairs(); it must be finite and >= 0.
  static Session Open(const std::string& dir,
                      std::optional<double> pair_tolerance_ms_override = std::nullopt);

  const std::string& dir() const { return dir_; }
  const SessionInfo& info() const { return info_; }
  const std::vector<ImageFrame>& frames(int camera) const { return frames_.at(camera); }
  int num_cameras() const { return static_cast<int>(frames_.size()); }

  // cam0/cam1 frames paired by nearest timestamp within `tolerance_ns` (default: the session's,
  // PairToleranceNs()); unpaired frames dropped.
  std::vector<StereoPairFiles> Pairs(std::optional<int64_t> tolerance_ns = std::nullopt) const;
  // The tolerance Pairs() uses: the override given to Open, else session.yaml's
  // pair_tolerance_ms, else kDefaultPairToleranceMs.
  int64_t PairToleranceNs() const;
  // "5 ms (session.yaml pair_tolerance_ms)", "3 ms (--pair-tolerance-ms)" or "2 ms (default)",
  // for messages that say which tolerance left too few pairs.
  std::string PairToleranceText() const;

  bool HasNav() const;
  NavTrack LoadNav() const;  // nav0/data.csv; throws InputError when absent or invalid
  std::vector<std::string> TargetNames() const;  // target0, target1, ... folders that exist
  TargetTrack LoadTarget(const std::string& name) const;
  const TargetBoatSpec* TargetBoat(const std::string& name) const;  // from session.yaml, or null
  bool HasTags() const;
  std::vector<TagBoard> LoadTags() const;
  bool HasTruth() const;
  std::string TruthDir() const { return dir_ + "/truth"; }
  bool HasLidar() const;        // lidar0/data.csv exists
  LidarInfo LoadLidar() const;  // lidar0/lidar.yaml; InputError when absent or invalid
  // lidar0/data.csv, sorted by time (strictly increasing, each listed file exists); empty when the
  // session has no lidar0/; InputError naming the file and line otherwise.
  std::vector<LidarScan> LidarScans() const;
  // One depth map as CV_32F depth [m] with 0 where there is no point. InputError naming the file
  // when it is missing, not an image or not 16-bit single-channel.
  static cv::Mat LoadLidarDepth(const std::string& path);

 private:
  std::string dir_;
  SessionInfo info_;
  std::vector<std::vector<ImageFrame>> frames_;
  std::optional<double> pair_tolerance_override_ms_;
};

// Writes a session folder: the simulator and converters use it.
class SessionWriter {
 public:
  // Creates `dir` (refuses a non-empty existing one unless `force`, then clears the known parts).
  SessionWriter(const std::string& dir, const SessionInfo& info, bool force);
  // Path where the image of `camera` at `t_ns` must be written ("camN/data/<ns>.<ext>"); the frame
  // is recorded for data.csv.
  std::string AddImage(int camera, int64_t t_ns, const std::string& ext = "png");
  void WriteNav(const std::vector<NavSample>& samples);
  void WriteTarget(const std::string& name, const std::vector<TargetSample>& samples);
  void WriteTags(const std::vector<TagBoard>& tags);
  std::string TruthDir();  // creates SESSION/truth
  // Path where the depth map at `t_ns` must be written (lidar0/data/<ns>.png, 16-bit, see
  // kLidarDepthScale); Finish writes lidar0/data.csv and lidar0/lidar.yaml from `info`.
  std::string AddLidarDepth(int64_t t_ns, const LidarInfo& info);
  // Writes session.yaml and every camN/data.csv. Call once at the end.
  void Finish();

 private:
  std::string dir_;
  SessionInfo info_;
  std::vector<std::vector<ImageFrame>> frames_;
  std::vector<ImageFrame> lidar_frames_;
  LidarInfo lidar_info_;
  bool finished_ = false;
  void FinishLidar();
};

// Lists sorted by timestamp read from camN/data.csv ("#timestamp [ns],filename").
std::vector<ImageFrame> ReadFrameList(const std::string& csv_path, const std::string& data_dir);

// Checks the values of `info` (image size > 0, cameras named and distinct, target and boat sizes
// positive, format known). Throws InputError "where: key: problem".
void CheckSessionInfo(const SessionInfo& info, const std::string& where);

// Everything `stereocal inspect` reports about a session folder. InspectSession opens and validates
// the whole folder (session.yaml, frame lists, image files, nav and target CSVs, tags.csv) and
// throws InputError on the first invalid file; softer problems (nav not covering every stereo pair,
// unpaired frames, missing truth parts) become warnings.
struct SessionInspection {
  struct CameraStats {
    std::string name;
    int frames = 0;
    int64_t begin_ns = 0, end_ns = 0;
    double rate_hz = 0;  // (frames - 1) / span
  };
  struct TrackStats {
    std::string name;  // "nav0", "target0", ...
    int samples = 0;
    int64_t begin_ns = 0, end_ns = 0;
    double rate_hz = 0;
    int pairs_covered = 0;  // stereo pairs whose left time lies inside the track
  };
  std::string dir;
  SessionInfo info;
  std::vector<CameraStats> cameras;
  int pairs = 0;
  int64_t pair_tolerance_ns = 0;
  std::string pair_tolerance_text;   // value and where it came from (Session::PairToleranceText)
  int64_t max_abs_pair_dt_ns = 0;    // largest |right - left| among pairs
  int64_t begin_ns = 0, end_ns = 0;  // over all camera frames
  std::optional<TrackStats> nav;
  std::vector<TrackStats> targets;
  int tags = 0;
  bool has_truth = false;
  std::vector<std::string> truth_files;  // top-level entries of truth/ (depth/cam0: count below)
  int truth_depth_maps = 0;
  struct LidarStats {
    LidarInfo info;
    int scans = 0;
    int64_t begin_ns = 0, end_ns = 0;
    int scans_at_frames = 0;  // scans whose timestamp is a frame of info.frame's camera
  };
  std::optional<LidarStats> lidar;  // lidar0/, when present
  std::vector<std::string> warnings;

  std::string ToText() const;
  std::string ToJson() const;  // one JSON object (pretty-printed)
};

// `pair_tolerance_ms_override`: as Session::Open (default: session.yaml's, else 2 ms).
SessionInspection InspectSession(const std::string& dir,
                                 std::optional<double> pair_tolerance_ms_override = std::nullopt);

}  // namespace stereocal
