// KITTI raw drives ("sync" folders, docs/kitti.md) as session folders: the rectified stereo pair,
// OXTS as nav0, the Velodyne scans as sparse depth maps (lidar0), and the drive's rectified
// calibration as a CALDIR. Every convention of the conversion is in docs/kitti.md.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/camera_model.h"
#include "core/navigation.h"
#include "core/rigid3.h"

namespace stereocal::kitti {

// The grey pair is image_00 / image_01, the colour pair image_02 / image_03.
enum class Pair { kGrey, kColour };
Pair ParsePair(const std::string& text);  // "grey" | "colour"; InputError otherwise
// The KITTI camera numbers (image_0N) of the left and right camera.
std::array<int, 2> PairCameras(Pair pair);

// One unrectified camera of calib_cam_to_cam.txt (an extract drive's images are in its frame).
struct RawCamera {
  int width = 0, height = 0;                             // S_0N
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();       // K_0N
  std::array<double, 5> d{};                             // D_0N: k1 k2 p1 p2 k3 (OpenCV's order)
  Eigen::Matrix3d r_rect = Eigen::Matrix3d::Identity();  // R_rect_0N: rectified from raw
};

// The three calibration files of a drive, as KITTI writes them.
struct CalibrationFiles {
  std::string dir;  // where the calib_*.txt files were found
  std::string calib_time;
  int rect_width = 0, rect_height = 0;  // S_rect_00
  Eigen::Matrix3d r_rect_00 = Eigen::Matrix3d::Identity();
  std::array<Eigen::Matrix<double, 3, 4>, 4> p_rect;  // P_rect_00 .. P_rect_03
  Rigid3 cam0_from_velo;                              // calib_velo_to_cam.txt (unrectified cam0)
  Rigid3 velo_from_imu;                               // calib_imu_to_velo.txt
  // Camera N's raw calibration, when the file has all of S_0N, K_0N, D_0N and R_rect_0N; the
  // message names the first key missing otherwise (used by the extract layout only).
  std::array<std::optional<RawCamera>, 4> raw;
  std::array<std::string, 4> raw_missing;
};

// The folder holding calib_cam_to_cam.txt: the drive folder itself, else its parent (a KITTI
// download's DATE/ folder). InputError naming both places when neither has it.
std::string FindCalibrationDir(const std::string& drive_dir);
// Reads the three files; InputError naming the file and the key when one is missing or bad.
CalibrationFiles ReadCalibration(const std::string& dir);

// Camera N's rectified frame from cam0's rectified frame: a translation K^-1 * P_rect_0N[:, 3]
// (every rectified KITTI camera shares R_rect_00's orientation).
Rigid3 RectNFromRect0(const CalibrationFiles& cal, int camera);
// The left camera of `pair` (rectified, as its images are stored) from the Velodyne frame:
// RectNFromRect0 * R_rect_00 * cam0_from_velo.
Rigid3 LeftFromVelo(const CalibrationFiles& cal, Pair pair);
// The body frame (x forward, y right, z down, origin at the OXTS unit) from the OXTS IMU frame
// (x forward, y left, z up).
Rigid3 BodyFromImu();
// The session's body_from_cam0: BodyFromImu * velo_from_imu^-1 * LeftFromVelo^-1.
Rigid3 BodyFromLeft(const CalibrationFiles& cal, Pair pair);
// The rectified pinhole pair of `pair` (LENSMODEL_PINHOLE from P_rect; right_from_left the
// difference of the two RectNFromRect0 translations, no rotation).
StereoRig RectifiedRig(const CalibrationFiles& cal, Pair pair);
// The CALDIR of `pair`: RectifiedRig with calibration.json's state (names, values, the prior
// 1-sigma of docs/kitti.md "Calibration", diagonal covariance) and where it came from.
Calibration CalDirCalibration(const CalibrationFiles& cal, Pair pair);

// KITTI's time text "2011-09-26 13:04:32.351950336" as ns since the Unix epoch. The text is local
// time in Karlsruhe (CEST, UTC+2, for every raw drive: all were recorded in September and October
// 2011); kUtcOffsetS is subtracted. `where` names the file and line for the error.
constexpr int64_t kUtcOffsetS = 2 * 3600;
int64_t ParseTimestamp(const std::string& text, const std::string& where);
// Every line of a timestamps.txt; InputError naming the file and line.
std::vector<int64_t> ReadTimestamps(const std::string& path);

// One OXTS packet (oxts/data/NNNNNNNNNN.txt, the 30 values of oxts/dataformat.txt).
struct OxtsPacket {
  static constexpr int kValues = 30;
  std::array<double, kValues> v{};
  double lat() const { return v[0]; }
  double lon() const { return v[1]; }
  double alt() const { return v[2]; }
  double roll() const { return v[3]; }   // positive: left side up
  double pitch() const { return v[4]; }  // positive: front down
  double yaw() const { return v[5]; }    // from east, counter-clockwise
  Eigen::Vector3d VelocityNeu() const { return {v[6], v[7], v[10]}; }  // vn, ve, vu
  Eigen::Vector3d VelocityFlu() const { return {v[8], v[9], v[10]}; }  // vf, vl, vu
  double pos_accuracy() const { return v[23]; }
};
OxtsPacket ReadOxtsPacket(const std::string& path);  // InputError naming the file and the value
// The packet as a nav0 sample: ENU attitude of the IMU frame -> NED attitude of the body frame.
NavSample NavSampleFromOxts(const OxtsPacket& packet, int64_t t_ns);

// A Velodyne scan (velodyne_points/data/NNNNNNNNNN.bin): float32 x, y, z, reflectance per point.
std::vector<Eigen::Vector3d> ReadVelodyneScan(const std::string& path);
// The same as text (an extract download's NNNNNNNNNN.txt): "x y z reflectance" per line.
std::vector<Eigen::Vector3d> ReadVelodyneTextScan(const std::string& path);
// By the file's extension: .bin or .txt; InputError naming the file otherwise.
std::vector<Eigen::Vector3d> ReadVelodyneFile(const std::string& path);
// KITTI's depth-benchmark encoding of the scan seen from the left camera: row-major, width x
// height, value = depth along the camera's z [m] * kDepthScale (rounded), 0 where no point; of
// several points on one pixel the nearest is kept.
std::vector<uint16_t> DepthImage(const std::vector<Eigen::Vector3d>& points_velo,
                                 const Rigid3& left_from_velo, const CameraModel& left);

// The nav conversion checked against what else the OXTS packets say (docs/kitti.md "Checks").
struct NavCheck {
  // Median |(vn, ve, -vu) - d(NED position)/dt| (central differences of nav0's positions).
  double velocity_vs_track_mps = 0;
  // Median |heading of the track - nav0's yaw| where the horizontal speed is above 1 m/s.
  double heading_vs_track_deg = 0;
  // Median |Rz(yaw)^T d(NED position)/dt - (vf, -vl, -vu)|: the track in the heading frame.
  double level_velocity_vs_flu_mps = 0;
  int samples = 0;  // interior samples used
};
NavCheck CheckNav(const std::vector<NavSample>& nav, const std::vector<OxtsPacket>& packets);

// The median of the import's figures (the upper one of an even count; 0 when empty).
double Median(std::vector<double> values);

// stereocal import-kitti.
struct ImportOptions {
  std::string drive;  // the DATE_drive_NNNN_sync or DATE_drive_NNNN_extract folder
  std::string out;    // session folder
  std::string pair = "grey";
  std::string frames;     // "A:B" (KITTI frame numbers, both included) or "" for all
  std::string calib_out;  // CALDIR, or "" for none
  // "auto" (from the folder's name, else the first left image's size), "sync" or "extract".
  std::string layout = "auto";
  // Extract drives without oxts/timestamps.txt: "nominal" places packet i at the first left
  // image's time + i * 10 ms; "" refuses such a drive.
  std::string oxts_timing;
  // Extract drives without velodyne_points/timestamps.txt: "image-index" gives scan i frame i's
  // left-image time; "" refuses such a drive.
  std::string lidar_timing;
  double oxts_offset_ms = 0;  // added to every OXTS time (a measured clock offset)
  // With --lidar-timing image-index: scan i at frame i + this (a measured index offset).
  int lidar_index_offset = 0;
  bool force = false;
  void Check() const;  // InputError on a bad value
};

// What the import measured, for the command's output and docs/kitti.md.
struct ImportReport {
  std::string layout;  // "sync" | "extract"
  std::string timing;  // how the OXTS and Velodyne streams were timed (the assumptions)
  int frames = 0, lidar_scans = 0;
  std::vector<int> frames_left_out;  // extract: frames with an image missing
  int oxts_packets = 0;
  double oxts_max_gap_ms = 0;  // the largest interval between successive nav0 samples
  double max_pair_dt_ms = 0, pair_tolerance_ms = 0;
  double lidar_minus_left_ms_median = 0;  // velodyne timestamps.txt against the left images
  double nav_minus_left_ms_max_abs = 0;   // oxts timestamps.txt against the left images
  NavCheck nav_check;
  Eigen::Vector3d body_from_cam0_t_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d body_from_cam0_rpy_deg = Eigen::Vector3d::Zero();
  std::string ToText() const;
};
ImportReport Import(const ImportOptions& options);

}  // namespace stereocal::kitti
