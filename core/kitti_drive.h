// The streams of one KITTI raw drive as import-kitti reads them, whichever the layout: the frames
// to import, the OXTS packets with their times, the Velodyne scans with the frame each belongs
// to. core/kitti_import.cc loads a sync drive and writes the session; core/kitti_extract.cc loads
// an extract drive and rectifies its images. Internal to core.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/kitti.h"

namespace stereocal::kitti {

enum class Layout { kSync, kExtract };

struct TimedFile {
  std::string path;
  int64_t t_ns = 0;
};

struct ScanFile {
  std::string path;
  int frame = 0;  // the KITTI frame whose left-image time the depth map takes
};

struct Drive {
  std::string dir;
  Pair pair = Pair::kGrey;
  Layout layout = Layout::kSync;
  CalibrationFiles calibration;
  std::vector<int64_t> left_ns, right_ns;  // per KITTI frame
  int first = 0, last = 0;                 // --frames, both included
  std::vector<int> frames;                 // imported: within --frames, both images present
  std::vector<int> frames_left_out;        // within --frames, an image missing (extract)
  std::vector<TimedFile> oxts;             // in time order
  std::vector<ScanFile> scans;             // in frame order; empty without velodyne_points/
  std::string timing;                      // how OXTS and Velodyne were timed, for the source
  double nav_minus_left_ms_max_abs = 0;    // sync: oxts timestamps.txt against the left images
  double lidar_minus_left_ms_median = 0;   // velodyne timestamps.txt against the left images
};

extern const char* const kVelodyne;  // "velodyne_points"

// FOLDER/data/NNNNNNNNNN.EXT
std::string FrameFile(const std::string& folder, int frame, const char* ext);
// image_0N of the pair's left (side 0) or right (side 1) camera.
std::string CameraFolder(const Drive& d, int side);

// The extract drive's frames, OXTS packets and scans (d: folder, pair, calibration, image times
// and --frames already read). InputError naming the file for a missing timestamps file without
// the option that says how to time the stream.
void LoadExtractStreams(const ImportOptions& o, Drive* d);
// The raw image of camera `camera` rectified to S_rect_00 with K_0N, D_0N, R_rect_0N and P_rect_0N
// and written to `to`.
class ExtractRectifier {
 public:
  ExtractRectifier(const CalibrationFiles& cal, int camera);
  void Rectify(const std::string& from, const std::string& to) const;

 private:
  struct Maps;
  std::shared_ptr<const Maps> maps_;
};

}  // namespace stereocal::kitti
