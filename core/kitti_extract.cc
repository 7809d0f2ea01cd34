// The "extract" (unsynced, unrectified) layout of a KITTI raw drive: which frames have both
// images, the 100-Hz OXTS packets and the Velodyne scans with their times (from their
// timestamps files, or from the assumption the user names when a file is absent), and the
// rectification of the raw images with the day's calibration (docs/kitti.md "Extract drives").
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <utility>

#include "core/error.h"
#include "core/kitti_drive.h"

namespace stereocal::kitti {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kOxtsPeriodNs = 10'000'000;  // the RT3003 writes 100 packets a second
// A scan belongs to the frame whose left image is nearest in time, within half a 10-Hz frame.
constexpr int64_t kScanToImageMaxNs = 50'000'000;
constexpr int kFrameDigits = 10;

using NumberedFile = std::pair<int, std::string>;

// FOLDER/data/NNNNNNNNNN.EXT for each of `exts`, by number.
std::vector<NumberedFile> NumberedFiles(const std::string& folder,
                                        const std::vector<std::string>& exts) {
  std::error_code ec;
  const std::string data = folder + "/data";
  if (!fs::is_directory(data, ec)) throw FileError(data, "missing folder");
  std::vector<NumberedFile> files;
  for (const fs::directory_entry& e : fs::directory_iterator(data, ec)) {
    const std::string stem = e.path().stem().string();
    const bool numbered =
        stem.size() == kFrameDigits && std::all_of(stem.begin(), stem.end(), ::isdigit);
    const std::string ext = e.path().extension().string();
    if (numbered && std::find(exts.begin(), exts.end(), ext) != exts.end())
      files.emplace_back(std::stoi(stem), e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw FileError(data, "holds no NNNNNNNNNN" + exts.front() + " file");
  return files;
}

void SelectFrames(Drive* d) {
  std::error_code ec;
  for (int i = d->first; i <= d->last; ++i) {
    const bool both = fs::is_regular_file(FrameFile(CameraFolder(*d, 0), i, "png"), ec) &&
                      fs::is_regular_file(FrameFile(CameraFolder(*d, 1), i, "png"), ec);
    (both ? d->frames : d->frames_left_out).push_back(i);
  }
  if (d->frames.empty())
    throw FileError(CameraFolder(*d, 0), "no frame of --frames has both images");
}

// The times a timestamps file gives the numbered files; InputError when a file has no line.
std::vector<int64_t> FileTimes(const std::string& path, const std::vector<NumberedFile>& files) {
  const std::vector<int64_t> times = ReadTimestamps(path);
  if (static_cast<size_t>(files.back().first) >= times.size()) {
    throw FileError(
        path, std::to_string(times.size()) + " timestamps, but there is " + files.back().second);
  }
  std::vector<int64_t> t;
  t.reserve(files.size());
  for (const NumberedFile& f : files) t.push_back(times[f.first]);
  return t;
}

// From the last packet before the first image to the first one after the last image.
std::vector<TimedFile> CoveringSpan(std::vector<TimedFile> all, int64_t begin_ns, int64_t end_ns) {
  std::sort(all.begin(), all.end(),
            [](const TimedFile& a, const TimedFile& b) { return a.t_ns < b.t_ns; });
  size_t from = 0, to = all.size();
  while (from + 1 < all.size() && all[from + 1].t_ns <= begin_ns) ++from;
  while (to > from + 1 && all[to - 2].t_ns >= end_ns) --to;
  return {all.begin() + static_cast<long>(from), all.begin() + static_cast<long>(to)};
}

std::string LoadOxts(const ImportOptions& o, Drive* d) {
  const std::vector<NumberedFile> files = NumberedFiles(d->dir + "/oxts", {".txt"});
  const std::string times_path = d->dir + "/oxts/timestamps.txt";
  std::error_code ec;
  const bool have_times = fs::is_regular_file(times_path, ec);
  if (!have_times && o.oxts_timing != "nominal") {
    throw FileError(times_path,
                    "missing: the OXTS packets have no times; --oxts-timing nominal imports them "
                    "with packet i at the first left image's time + i * 10 ms");
  }
  const std::vector<int64_t> times =
      have_times ? FileTimes(times_path, files) : std::vector<int64_t>();
  const auto offset_ns = static_cast<int64_t>(std::llround(o.oxts_offset_ms * 1e6));
  std::vector<TimedFile> all;
  for (size_t k = 0; k < files.size(); ++k) {
    const int64_t t = have_times ? times[k] : d->left_ns[0] + files[k].first * kOxtsPeriodNs;
    all.push_back({files[k].second, t + offset_ns});
  }
  const int64_t begin = std::min(d->left_ns[d->frames.front()], d->right_ns[d->frames.front()]);
  const int64_t end = std::max(d->left_ns[d->frames.back()], d->right_ns[d->frames.back()]);
  d->oxts = CoveringSpan(std::move(all), begin, end);
  std::string text = have_times ? "OXTS at oxts/timestamps.txt"
                                : "OXTS packet i at the first left image's time + i * 10 ms "
                                  "(no oxts/timestamps.txt: --oxts-timing nominal)";
  if (o.oxts_offset_ms != 0) {
    char offset[64];
    std::snprintf(offset, sizeof(offset), " %+g ms (--oxts-offset-ms)", o.oxts_offset_ms);
    text += offset;
  }
  return text;
}

// The imported frame whose left image is nearest to t_ns, or -1 beyond kScanToImageMaxNs.
int NearestFrame(const Drive& d, int64_t t_ns) {
  int best = -1;
  int64_t best_dt = kScanToImageMaxNs + 1;
  for (int f : d.frames) {
    const int64_t dt = std::abs(d.left_ns[f] - t_ns);
    if (dt < best_dt) best = f, best_dt = dt;
  }
  return best;
}

std::string LoadScans(const ImportOptions& o, Drive* d) {
  std::error_code ec;
  const std::string folder = d->dir + "/" + kVelodyne;
  if (!fs::is_directory(folder, ec)) return "no Velodyne";
  const std::vector<NumberedFile> files = NumberedFiles(folder, {".bin", ".txt"});
  const std::string times_path = folder + "/timestamps.txt";
  const bool have_times = fs::is_regular_file(times_path, ec);
  if (!have_times && o.lidar_timing != "image-index") {
    throw FileError(
        times_path,
        "missing: the Velodyne scans have no times; --lidar-timing image-index "
        "imports them with scan i at image i's time (the scanner triggers the cameras)");
  }
  const std::vector<int64_t> times =
      have_times ? FileTimes(times_path, files) : std::vector<int64_t>();
  const std::set<int> imported(d->frames.begin(), d->frames.end());
  std::vector<double> offsets_ms;
  for (size_t k = 0; k < files.size(); ++k) {
    const int frame =
        have_times ? NearestFrame(*d, times[k]) : files[k].first + o.lidar_index_offset;
    if (frame < 0 || !imported.count(frame) ||
        (!d->scans.empty() && d->scans.back().frame == frame))
      continue;
    d->scans.push_back({files[k].second, frame});
    if (have_times) offsets_ms.push_back(1e-6 * static_cast<double>(times[k] - d->left_ns[frame]));
  }
  d->lidar_minus_left_ms_median = Median(std::move(offsets_ms));
  if (have_times)
    return "Velodyne scans at the nearest left image to velodyne_points/timestamps.txt";
  const std::string image =
      o.lidar_index_offset == 0 ? "i" : "i + " + std::to_string(o.lidar_index_offset);
  return "Velodyne scan i at left image " + image +
         "'s time (no velodyne_points/timestamps.txt: --lidar-timing image-index)";
}

// Camera N's raw calibration; InputError naming the file and the first missing key.
const RawCamera& RawCameraOf(const CalibrationFiles& cal, int camera) {
  if (!cal.raw[camera]) {
    throw FileError(cal.dir + "/calib_cam_to_cam.txt",
                    "key '" + cal.raw_missing[camera] +
                        "' is missing (an extract drive's raw images are rectified with "
                        "S_0N, K_0N, D_0N, R_rect_0N and P_rect_0N)");
  }
  return *cal.raw[camera];
}

}  // namespace

void LoadExtractStreams(const ImportOptions& o, Drive* d) {
  for (int camera : PairCameras(d->pair)) RawCameraOf(d->calibration, camera);
  SelectFrames(d);
  const std::string oxts = LoadOxts(o, d);
  d->timing = oxts + "; " + LoadScans(o, d);
}

struct ExtractRectifier::Maps {
  cv::Mat x, y;
  int raw_width = 0, raw_height = 0;
  std::string raw_key;  // S_0N, for the size message
};

ExtractRectifier::ExtractRectifier(const CalibrationFiles& cal, int camera) {
  const RawCamera& raw = RawCameraOf(cal, camera);
  cv::Mat k, r, p;
  cv::eigen2cv(raw.k, k);
  cv::eigen2cv(raw.r_rect, r);
  const Eigen::Matrix3d p_rect = cal.p_rect[camera].leftCols<3>();
  cv::eigen2cv(p_rect, p);
  const cv::Mat d(1, 5, CV_64F, const_cast<double*>(raw.d.data()));
  auto maps = std::make_shared<Maps>();
  // KITTI made its sync images this way: undistort, turn by R_rect_0N, project with P_rect_0N.
  cv::initUndistortRectifyMap(k, d, r, p, cv::Size(cal.rect_width, cal.rect_height), CV_32FC1,
                              maps->x, maps->y);
  maps->raw_width = raw.width;
  maps->raw_height = raw.height;
  maps->raw_key = "S_0" + std::to_string(camera);
  maps_ = maps;
}

void ExtractRectifier::Rectify(const std::string& from, const std::string& to) const {
  const cv::Mat image = cv::imread(from, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw FileError(from, "missing or cannot be decoded as an image");
  if (image.cols != maps_->raw_width || image.rows != maps_->raw_height) {
    throw FileError(from, std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                              ", but " + maps_->raw_key + " says " +
                              std::to_string(maps_->raw_width) + " x " +
                              std::to_string(maps_->raw_height));
  }
  cv::Mat rectified;
  cv::remap(image, rectified, maps_->x, maps_->y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  if (!cv::imwrite(to, rectified)) throw FileError(to, "cannot write the rectified image");
}

}  // namespace stereocal::kitti
