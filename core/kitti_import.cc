// stereocal import-kitti: a KITTI raw drive -> a session folder (and optionally a CALDIR).
// Load the drive's streams -> write images, nav0 and lidar0 -> check the result and the nav.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/kitti_drive.h"
#include "core/session.h"
#include "core/version.h"

namespace stereocal::kitti {

namespace fs = std::filesystem;

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
// The session's pair_tolerance_ms: the largest left/right offset measured in the drive plus this
// margin, rounded up to a tenth of a millisecond, so every KITTI frame pairs with its partner.
constexpr double kToleranceMarginMs = 1.0;
constexpr double kToleranceStepsPerMs = 10;
// A clock offset larger than a second is a wrong day or zone, not an offset.
constexpr double kMaxOxtsOffsetMs = 1000;
const char* const kLicence = "KITTI raw data, CC BY-NC-SA 3.0";

// "A:B" -> [A, B]; both within the drive's frame count.
void ParseFrames(const std::string& text, int count, Drive* d) {
  d->first = 0;
  d->last = count - 1;
  if (text.empty()) return;
  const size_t colon = text.find(':');
  char* end_a = nullptr;
  char* end_b = nullptr;
  const std::string a = text.substr(0, colon),
                    b = colon == std::string::npos ? "" : text.substr(colon + 1);
  const long first = std::strtol(a.c_str(), &end_a, 10), last = std::strtol(b.c_str(), &end_b, 10);
  if (colon == std::string::npos || a.empty() || b.empty() || *end_a || *end_b || first < 0 ||
      last < first || last >= count) {
    throw InputError("--frames '" + text +
                     "': expected A:B with 0 <= A <= B <= " + std::to_string(count - 1) +
                     " (the drive has " + std::to_string(count) + " frames)");
  }
  d->first = static_cast<int>(first);
  d->last = static_cast<int>(last);
}

void CheckCount(const std::string& path, const std::vector<int64_t>& times, size_t count) {
  if (times.size() != count) {
    throw FileError(path, std::to_string(times.size()) + " timestamps, but the left camera has " +
                              std::to_string(count));
  }
}

double MedianOffsetMs(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                      const Drive& d) {
  std::vector<double> v;
  for (int i = d.first; i <= d.last; ++i) v.push_back(1e-6 * static_cast<double>(a[i] - b[i]));
  return Median(std::move(v));
}

double MaxAbsOffsetMs(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                      const Drive& d) {
  int64_t m = 0;
  for (int i = d.first; i <= d.last; ++i) m = std::max<int64_t>(m, std::abs(a[i] - b[i]));
  return 1e-6 * static_cast<double>(m);
}

// A sync drive: one OXTS packet and one scan per frame, each stream with its timestamps.txt.
void LoadSyncStreams(const ImportOptions& o, Drive* d) {
  if (!o.oxts_timing.empty() || !o.lidar_timing.empty())
    throw InputError("--oxts-timing / --lidar-timing: for an extract drive only (" + d->dir +
                     " is a sync drive, whose streams have their timestamps.txt)");
  std::error_code ec;
  const std::vector<int64_t> oxts_ns = ReadTimestamps(d->dir + "/oxts/timestamps.txt");
  CheckCount(d->dir + "/oxts/timestamps.txt", oxts_ns, d->left_ns.size());
  const auto offset_ns = static_cast<int64_t>(std::llround(o.oxts_offset_ms * 1e6));
  for (int i = d->first; i <= d->last; ++i) {
    d->frames.push_back(i);
    d->oxts.push_back({FrameFile(d->dir + "/oxts", i, "txt"), oxts_ns[i] + offset_ns});
  }
  d->nav_minus_left_ms_max_abs = MaxAbsOffsetMs(oxts_ns, d->left_ns, *d);
  if (!fs::is_directory(d->dir + "/" + kVelodyne, ec)) return;
  const std::string velodyne = d->dir + "/" + kVelodyne + "/timestamps.txt";
  const std::vector<int64_t> velodyne_ns = ReadTimestamps(velodyne);
  CheckCount(velodyne, velodyne_ns, d->left_ns.size());
  for (int i = d->first; i <= d->last; ++i)
    d->scans.push_back({FrameFile(d->dir + "/" + kVelodyne, i, "bin"), i});
  d->lidar_minus_left_ms_median = MedianOffsetMs(velodyne_ns, d->left_ns, *d);
}

// --layout auto: the folder's name (KITTI's downloads end in _sync / _extract), else the first
// left image's size against S_rect_00 (sync) and S_0N (extract).
Layout DetectLayout(const std::string& layout, const Drive& d) {
  if (layout == "sync") return Layout::kSync;
  if (layout == "extract") return Layout::kExtract;
  const std::string name = fs::path(d.dir).filename().string();
  if (name.size() > 5 && name.compare(name.size() - 5, 5, "_sync") == 0) return Layout::kSync;
  if (name.find("_extract") != std::string::npos) return Layout::kExtract;
  const std::string first = FrameFile(CameraFolder(d, 0), 0, "png");
  const cv::Mat image = cv::imread(first, cv::IMREAD_UNCHANGED);
  const auto& raw = d.calibration.raw[PairCameras(d.pair)[0]];
  if (image.cols == d.calibration.rect_width && image.rows == d.calibration.rect_height)
    return Layout::kSync;
  if (raw && image.cols == raw->width && image.rows == raw->height) return Layout::kExtract;
  throw FileError(d.dir, "cannot tell a sync from an extract drive (by the name or by " + first +
                             "'s size against S_rect_00 and S_0N): give --layout sync|extract");
}

Drive LoadDrive(const ImportOptions& o) {
  std::error_code ec;
  // No zip library is among the suite's packages, and unzip is one command away.
  if (fs::path(o.drive).extension() == ".zip")
    throw FileError(o.drive, "is a .zip: unzip it first and give the DATE_drive_NNNN_sync folder");
  if (!fs::is_directory(o.drive, ec))
    throw FileError(o.drive, "is not a folder (expected a KITTI raw DATE_drive_NNNN_sync folder)");
  Drive d;
  d.dir = fs::path(o.drive).lexically_normal().string();
  if (!d.dir.empty() && d.dir.back() == '/') d.dir.pop_back();
  d.pair = ParsePair(o.pair);
  d.calibration = ReadCalibration(FindCalibrationDir(d.dir));
  d.left_ns = ReadTimestamps(CameraFolder(d, 0) + "/timestamps.txt");
  d.right_ns = ReadTimestamps(CameraFolder(d, 1) + "/timestamps.txt");
  CheckCount(CameraFolder(d, 1) + "/timestamps.txt", d.right_ns, d.left_ns.size());
  ParseFrames(o.frames, static_cast<int>(d.left_ns.size()), &d);
  d.layout = DetectLayout(o.layout, d);
  if (d.layout == Layout::kSync)
    LoadSyncStreams(o, &d);
  else
    LoadExtractStreams(o, &d);
  return d;
}

// Rounded up to the step: 3.78 ms + 1 ms -> 4.8 ms.
double PairToleranceMs(double max_pair_dt_ms) {
  // Divided at the end, so that the value is the double nearest to 4.8, which prints as 4.8.
  return std::ceil((max_pair_dt_ms + kToleranceMarginMs) * kToleranceStepsPerMs - 1e-9) /
         kToleranceStepsPerMs;
}

double MaxPairDtMs(const Drive& d) {
  int64_t max_ns = 0;
  for (int i : d.frames) max_ns = std::max<int64_t>(max_ns, std::abs(d.right_ns[i] - d.left_ns[i]));
  return 1e-6 * static_cast<double>(max_ns);
}

SessionInfo MakeSessionInfo(const Drive& d, const StereoRig& rig, double tolerance_ms) {
  SessionInfo info;
  const std::string name = fs::path(d.dir).filename().string();
  info.rig = "KITTI " + name + (d.pair == Pair::kGrey ? " grey" : " colour") + " pair";
  info.source = "stereocal import-kitti " + SoftwareVersion() + " (git " + SoftwareGit() +
                ") from " + name + " (" + kLicence + "), cameras image_0" +
                std::to_string(PairCameras(d.pair)[0]) + "/image_0" +
                std::to_string(PairCameras(d.pair)[1]);
  if (d.layout == Layout::kExtract) {
    info.source +=
        "; extract layout, rectified at import with K_0N, D_0N, R_rect_0N, P_rect_0N; " + d.timing;
  }
  info.width = rig.left.width;
  info.height = rig.left.height;
  info.baseline_m = rig.Baseline();
  info.body_from_cam0 = BodyFromLeft(d.calibration, d.pair);
  info.pair_tolerance_ms = tolerance_ms;
  return info;
}

// The image is copied byte for byte; decoding it checks it is the rectified size.
void CopyImage(const std::string& from, const std::string& to, const StereoRig& rig) {
  std::error_code ec;
  if (!fs::is_regular_file(from, ec)) throw FileError(from, "missing image (cannot open)");
  const cv::Mat image = cv::imread(from, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw FileError(from, "cannot be decoded as an image");
  if (image.cols != rig.left.width || image.rows != rig.left.height) {
    throw FileError(from, std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                              ", but S_rect_00 says " + std::to_string(rig.left.width) + " x " +
                              std::to_string(rig.left.height));
  }
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw FileError(to, "cannot copy " + from + ": " + ec.message());
}

void WriteSyncImages(const Drive& d, const StereoRig& rig, SessionWriter* w) {
  for (int i : d.frames) {
    CopyImage(FrameFile(CameraFolder(d, 0), i, "png"), w->AddImage(0, d.left_ns[i]), rig);
    CopyImage(FrameFile(CameraFolder(d, 1), i, "png"), w->AddImage(1, d.right_ns[i]), rig);
  }
}

void WriteExtractImages(const Drive& d, SessionWriter* w) {
  const ExtractRectifier left(d.calibration, PairCameras(d.pair)[0]);
  const ExtractRectifier right(d.calibration, PairCameras(d.pair)[1]);
  for (int i : d.frames) {
    left.Rectify(FrameFile(CameraFolder(d, 0), i, "png"), w->AddImage(0, d.left_ns[i]));
    right.Rectify(FrameFile(CameraFolder(d, 1), i, "png"), w->AddImage(1, d.right_ns[i]));
  }
}

std::vector<OxtsPacket> ReadPackets(const Drive& d) {
  std::vector<OxtsPacket> packets;
  for (const TimedFile& f : d.oxts) packets.push_back(ReadOxtsPacket(f.path));
  return packets;
}

std::vector<NavSample> NavSamples(const Drive& d, const std::vector<OxtsPacket>& packets) {
  std::vector<NavSample> nav;
  for (size_t k = 0; k < d.oxts.size(); ++k)
    nav.push_back(NavSampleFromOxts(packets[k], d.oxts[k].t_ns));
  return nav;
}

double MaxGapMs(const std::vector<TimedFile>& oxts) {
  int64_t m = 0;
  for (size_t k = 1; k < oxts.size(); ++k) m = std::max(m, oxts[k].t_ns - oxts[k - 1].t_ns);
  return 1e-6 * static_cast<double>(m);
}

LidarInfo MakeLidarInfo(const Drive& d) {
  const int left = PairCameras(d.pair)[0];
  LidarInfo info;
  info.frame = "cam0";
  info.sensor = "Velodyne HDL-64E (KITTI velodyne_points, not motion-compensated)";
  info.extrinsic = std::string("P_rect_0") + std::to_string(left) +
                   " * R_rect_00 * T_velo_to_cam (calib_cam_to_cam.txt, calib_velo_to_cam.txt)";
  info.timestamps =
      d.layout == Layout::kSync
          ? "each scan at its frame's left-image time (the scan's camera trigger); "
            "velodyne_points/timestamps.txt is not used"
          : "each scan at its frame's left-image time (the scan's camera trigger); " + d.timing;
  return info;
}

int WriteLidar(const Drive& d, const StereoRig& rig, SessionWriter* w) {
  const Rigid3 left_from_velo = LeftFromVelo(d.calibration, d.pair);
  const LidarInfo info = MakeLidarInfo(d);
  for (const ScanFile& scan : d.scans) {
    const std::vector<Eigen::Vector3d> points = ReadVelodyneFile(scan.path);
    std::vector<uint16_t> depth = DepthImage(points, left_from_velo, rig.left);
    const cv::Mat image(rig.left.height, rig.left.width, CV_16UC1, depth.data());
    const std::string path = w->AddLidarDepth(d.left_ns[scan.frame], info);
    if (!cv::imwrite(path, image)) throw FileError(path, "cannot write the depth map");
  }
  return static_cast<int>(d.scans.size());
}

void CheckOutputsFree(const ImportOptions& o) {
  std::error_code ec;
  for (const std::string& out : {o.out, o.calib_out}) {
    if (out.empty() || o.force || !fs::exists(out, ec)) continue;
    if (!fs::is_directory(out, ec) || !fs::is_empty(out, ec))
      throw OverwriteRefused(out, ExistingOutput::kNonEmptyFolder);
  }
}

}  // namespace

const char* const kVelodyne = "velodyne_points";

std::string FrameFile(const std::string& folder, int frame, const char* ext) {
  char name[32];
  std::snprintf(name, sizeof(name), "%010d.%s", frame, ext);
  return folder + "/data/" + name;
}

std::string CameraFolder(const Drive& d, int side) {
  return d.dir + "/image_0" + std::to_string(PairCameras(d.pair)[side]);
}

void ImportOptions::Check() const {
  if (drive.empty()) throw InputError("--drive: a KITTI raw drive folder is required");
  if (out.empty()) throw InputError("--out: a session folder is required");
  ParsePair(pair);
  if (layout != "auto" && layout != "sync" && layout != "extract")
    throw InputError("--layout '" + layout + "': expected auto, sync or extract");
  if (lidar_index_offset != 0 && lidar_timing != "image-index")
    throw InputError("--lidar-index-offset: only with --lidar-timing image-index");
  if (!oxts_timing.empty() && oxts_timing != "nominal")
    throw InputError("--oxts-timing '" + oxts_timing + "': expected nominal");
  if (!lidar_timing.empty() && lidar_timing != "image-index")
    throw InputError("--lidar-timing '" + lidar_timing + "': expected image-index");
  if (!std::isfinite(oxts_offset_ms) || std::abs(oxts_offset_ms) > kMaxOxtsOffsetMs)
    throw InputError("--oxts-offset-ms: expected a finite offset of at most 1000 ms");
  if (!calib_out.empty() &&
      fs::path(calib_out).lexically_normal() == fs::path(out).lexically_normal())
    throw InputError("--calib-out " + calib_out + ": must not be the session folder --out");
}

// The figures that do not need the written session.
ImportReport DriveReport(const Drive& d) {
  ImportReport r;
  r.layout = d.layout == Layout::kSync ? "sync" : "extract";
  r.timing = d.layout == Layout::kSync ? "OXTS and Velodyne at their timestamps.txt" : d.timing;
  r.frames = static_cast<int>(d.frames.size());
  r.frames_left_out = d.frames_left_out;
  r.max_pair_dt_ms = MaxPairDtMs(d);
  r.pair_tolerance_ms = PairToleranceMs(r.max_pair_dt_ms);
  r.oxts_packets = static_cast<int>(d.oxts.size());
  r.oxts_max_gap_ms = MaxGapMs(d.oxts);
  r.nav_minus_left_ms_max_abs = d.nav_minus_left_ms_max_abs;
  r.lidar_minus_left_ms_median = d.lidar_minus_left_ms_median;
  const Rigid3 body_from_left = BodyFromLeft(d.calibration, d.pair);
  r.body_from_cam0_t_m = body_from_left.translation;
  r.body_from_cam0_rpy_deg = body_from_left.RollPitchYaw() * kDegPerRad;
  return r;
}

ImportReport Import(const ImportOptions& o) {
  o.Check();
  CheckOutputsFree(o);
  const Drive d = LoadDrive(o);
  const StereoRig rig = RectifiedRig(d.calibration, d.pair);
  ImportReport r = DriveReport(d);
  const std::vector<OxtsPacket> packets = ReadPackets(d);
  const std::vector<NavSample> nav = NavSamples(d, packets);
  SessionWriter w(o.out, MakeSessionInfo(d, rig, r.pair_tolerance_ms), o.force);
  if (d.layout == Layout::kSync)
    WriteSyncImages(d, rig, &w);
  else
    WriteExtractImages(d, &w);
  w.WriteNav(nav);
  r.lidar_scans = WriteLidar(d, rig, &w);
  w.Finish();
  Session::Open(o.out);  // what was written opens with the reader
  if (!o.calib_out.empty())
    WriteCalDir(o.calib_out, CalDirCalibration(d.calibration, d.pair), o.force);
  r.nav_check = CheckNav(nav, packets);
  return r;
}

std::string ImportReport::ToText() const {
  std::string left_out;
  for (int f : frames_left_out) left_out += (left_out.empty() ? "" : ", ") + std::to_string(f);
  char buf[2048];
  std::snprintf(
      buf, sizeof(buf),
      "import-kitti: %s layout, %d frames (left out, an image missing: %s), %d lidar depth maps\n"
      "  timing: %s\n"
      "  nav0: %d OXTS packets, largest interval %.1f ms; max |oxts - left| %.3f ms (sync)\n"
      "  pairs: max |right - left| %.3f ms -> pair_tolerance_ms %.1f\n"
      "  velodyne timestamps.txt - left, median %.3f ms\n"
      "  nav check (%d samples): |v_oxts - d(position)/dt| median %.3f m/s, |heading of track - "
      "yaw| median %.3f deg, heading-frame velocity vs (vf, -vl, -vu) median %.3f m/s\n"
      "  body_from_cam0: t [%.3f, %.3f, %.3f] m, rpy [%.3f, %.3f, %.3f] deg\n",
      layout.c_str(), frames, left_out.empty() ? "none" : left_out.c_str(), lidar_scans,
      timing.c_str(), oxts_packets, oxts_max_gap_ms, nav_minus_left_ms_max_abs, max_pair_dt_ms,
      pair_tolerance_ms, lidar_minus_left_ms_median, nav_check.samples,
      nav_check.velocity_vs_track_mps, nav_check.heading_vs_track_deg,
      nav_check.level_velocity_vs_flu_mps, body_from_cam0_t_m.x(), body_from_cam0_t_m.y(),
      body_from_cam0_t_m.z(), body_from_cam0_rpy_deg.x(), body_from_cam0_rpy_deg.y(),
      body_from_cam0_rpy_deg.z());
  return buf;
}

}  // namespace stereocal::kitti
