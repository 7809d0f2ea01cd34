#include "zhang/detection.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "zhang/saddle_refine.h"

namespace stereocal::zhang {

Detector DetectorFromName(const std::string& name) {
  if (name == "sb") return Detector::kSectorBased;
  if (name == "classic") return Detector::kClassic;
  throw InputError("--detector " + name + ": expected sb or classic");
}

std::string DetectorName(Detector d) { return d == Detector::kSectorBased ? "sb" : "classic"; }

Refinement RefinementFromName(const std::string& name) {
  if (name == "auto") return Refinement::kAuto;
  if (name == "cornersubpix") return Refinement::kCornerSubPix;
  if (name == "saddle") return Refinement::kSaddle;
  throw InputError("--refine " + name + ": expected auto, cornersubpix or saddle");
}

Refinement EffectiveRefinement(Detector d, Refinement r) {
  if (r != Refinement::kAuto) return r;
  return d == Detector::kSectorBased ? Refinement::kSaddle : Refinement::kCornerSubPix;
}

void DetectionOptions::Check() const {
  if (threads < 0) throw InputError("detection: threads must be >= 0");
  if (subpix_half_window < 1 || subpix_iterations < 1 || !(subpix_eps > 0))
    throw InputError("detection: bad cornerSubPix settings");
  if (apriltag_min_tags < 1) throw InputError("detection: apriltag_min_tags must be >= 1");
}

namespace {

// The detectors may report a chessboard's corners in either of two orders 180 degrees apart.
// We put the first corner on the upper-left side (first-to-last diagonal pointing down-right)
// so a camera's views look alike; stereo pairs are made consistent with each other later
// (reference_calibrator.cc), where both images of a pair are known.
void CanonicalChessboardOrder(std::vector<cv::Point2f>* corners) {
  const cv::Point2f d = corners->back() - corners->front();
  if (d.x + d.y < 0) std::reverse(corners->begin(), corners->end());
}

// cornerSubPix window half-size: the configured one, but at most this fraction of the smallest
// corner spacing in the image, so the window never reaches a neighbouring corner of a small board.
constexpr double kMaxSubPixWindowOfSpacing = 0.4;
// ... and at least this, so a tiny board still gets a window with a gradient to work on.
constexpr int kMinSubPixHalfWindow = 2;

int SubPixHalfWindow(const std::vector<cv::Point2f>& c, const BoardSpec& board, int configured) {
  double spacing = std::numeric_limits<int>::max();
  for (int i = 0; i < board.rows; ++i)
    for (int j = 0; j < board.cols; ++j) {
      const cv::Point2f& p = c[i * board.cols + j];
      if (j + 1 < board.cols) spacing = std::min(spacing, cv::norm(p - c[i * board.cols + j + 1]));
      if (i + 1 < board.rows)
        spacing = std::min(spacing, cv::norm(p - c[(i + 1) * board.cols + j]));
    }
  return std::max(kMinSubPixHalfWindow,
                  std::min(configured, static_cast<int>(kMaxSubPixWindowOfSpacing * spacing)));
}

bool DetectChessboard(const cv::Mat& gray, const BoardSpec& board, const DetectionOptions& opt,
                      std::vector<cv::Point2f>* corners) {
  const cv::Size pattern(board.cols, board.rows);
  bool found = false;
  if (opt.detector == Detector::kSectorBased) {
    // Default flags: on the OpenCV and BoofCV sets NORMALIZE_IMAGE gave larger residuals and
    // EXHAUSTIVE found fewer boards; ACCURACY is 3x slower and still biased (below).
    found = cv::findChessboardCornersSB(gray, pattern, *corners, 0);
  } else {
    found = cv::findChessboardCorners(gray, pattern, *corners,
                                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  }
  if (found && static_cast<int>(corners->size()) != board.NumPoints()) found = false;
  if (found) {
    // Both detectors' corners are refined by cornerSubPix. For the classic detector this is
    // OpenCV's own recipe; for SB it removes a bias (SB's own corners have a mean offset from the
    // true projections, docs/reference-calibration.md), while SB still finds boards the classic
    // detector misses.
    const int half = SubPixHalfWindow(*corners, board, opt.subpix_half_window);
    cv::cornerSubPix(gray, *corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                      opt.subpix_iterations, opt.subpix_eps));
    // Then the model fit (saddle_refine.h: cornerSubPix's error follows the board's pose), in
    // the same window, on the grid order the detectors report.
    if (EffectiveRefinement(opt.detector, opt.refinement) == Refinement::kSaddle)
      RefineCornersSaddle(gray, board.rows, board.cols, half, corners);
    CanonicalChessboardOrder(corners);
  }
  return found;
}

// Decoded tags with more corrected bits than this are dropped: each corrected bit makes a false
// decode of background texture more likely, and a board shows many tags anyway.
constexpr int kMaxTagBitErrors = 1;
// Where libapriltag puts a pixel's centre (see Detect below).
constexpr double kAprilTagPixelCentre = 0.5;

// libapriltag detector for one worker thread.
class AprilTagDetector {
 public:
  explicit AprilTagDetector(const std::string& family) {
    if (family == "tag36h11") {
      family_ = tag36h11_create();
      destroy_ = tag36h11_destroy;
    } else if (family == "tag25h9") {
      family_ = tag25h9_create();
      destroy_ = tag25h9_destroy;
    } else if (family == "tag16h5") {
      family_ = tag16h5_create();
      destroy_ = tag16h5_destroy;
    } else {
      family_ = tagStandard41h12_create();
      destroy_ = tagStandard41h12_destroy;
    }
    detector_ = apriltag_detector_create();
    apriltag_detector_add_family(detector_, family_);
    detector_->nthreads = 1;
    detector_->quad_decimate = 1.0f;  // full resolution: corners are measurements here
    detector_->refine_edges = 1;
  }
  ~AprilTagDetector() {
    apriltag_detector_destroy(detector_);
    destroy_(family_);
  }
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  // Returns (tag id, corners) for every decoded tag.
  std::vector<std::pair<int, std::array<cv::Point2d, 4>>> Detect(const cv::Mat& gray) {
    image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]),
                  const_cast<uint8_t*>(gray.ptr<uint8_t>(0))};
    zarray_t* detections = apriltag_detector_detect(detector_, &im);
    std::vector<std::pair<int, std::array<cv::Point2d, 4>>> out;
    for (int i = 0; i < zarray_size(detections); ++i) {
      apriltag_detection_t* det = nullptr;
      zarray_get(detections, i, &det);
      if (det->hamming > kMaxTagBitErrors) continue;
      std::array<cv::Point2d, 4> p;
      // libapriltag 3.3 reports corners in pixel-corner coordinates (pixel centres at +0.5, as the
      // simulator's tests measure against truth: docs/simulator-notes.md). The session
      // convention, OpenCV's and mrcal's put pixel centres at integers: shift by half a pixel.
      for (int k = 0; k < 4; ++k)
        p[k] =
            cv::Point2d(det->p[k][0] - kAprilTagPixelCentre, det->p[k][1] - kAprilTagPixelCentre);
      out.emplace_back(det->id, p);
    }
    apriltag_detections_destroy(detections);
    return out;
  }

 private:
  apriltag_family_t* family_ = nullptr;
  void (*destroy_)(apriltag_family_t*) = nullptr;
  apriltag_detector_t* detector_ = nullptr;
};

// One libapriltag detector per concurrent worker, reused across images (creating one builds the
// family's decode table); none for chessboards.
class AprilTagDetectorPool {
 public:
  explicit AprilTagDetectorPool(const BoardSpec& board)
      : family_(board.type == BoardSpec::Type::kAprilTagGrid ? board.family : "") {}
  std::unique_ptr<AprilTagDetector> Acquire() {
    if (family_.empty()) return nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        std::unique_ptr<AprilTagDetector> d = std::move(free_.back());
        free_.pop_back();
        return d;
      }
    }
    return std::make_unique<AprilTagDetector>(family_);
  }
  void Release(std::unique_ptr<AprilTagDetector> detector) {
    if (!detector) return;
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(detector));
  }

 private:
  std::string family_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<AprilTagDetector>> free_;
};

void DetectAprilTags(const cv::Mat& gray, const BoardSpec& board, const DetectionOptions& options,
                     AprilTagDetector* tags, ImageDetection* det) {
  int num_tags = 0;
  for (const auto& [id, p] : tags->Detect(gray)) {
    if (id < 0 || id >= board.cols * board.rows) continue;  // another board's tag
    ++num_tags;
    for (int k = 0; k < 4; ++k) {
      det->ids.push_back(4 * id + k);
      det->corners.emplace_back(p[k].x, p[k].y);
    }
  }
  det->found = num_tags >= options.apriltag_min_tags;
  if (!det->found) {
    det->ids.clear();
    det->corners.clear();
  }
}

// The board in one image; an unreadable image leaves `error` set (and the detection empty).
ImageDetection DetectImage(const ImageInput& image, const BoardSpec& board,
                           const DetectionOptions& options, AprilTagDetectorPool* tag_detectors,
                           std::string* error) {
  const Stopwatch watch;
  ImageDetection det;
  det.path = image.path;
  det.t_ns = image.t_ns;
  const cv::Mat gray = cv::imread(image.path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    *error = image.path + ": cannot read the image";
    return det;
  }
  det.width = gray.cols;
  det.height = gray.rows;
  if (board.type == BoardSpec::Type::kChessboard) {
    std::vector<cv::Point2f> corners;
    det.found = DetectChessboard(gray, board, options, &corners);
    if (det.found) {
      for (size_t k = 0; k < corners.size(); ++k) {
        det.ids.push_back(static_cast<int>(k));
        det.corners.emplace_back(corners[k].x, corners[k].y);
      }
    }
  } else {
    std::unique_ptr<AprilTagDetector> tags = tag_detectors->Acquire();
    DetectAprilTags(gray, board, options, tags.get(), &det);
    tag_detectors->Release(std::move(tags));
  }
  det.seconds = watch.Seconds();
  return det;
}

}  // namespace

std::vector<ImageDetection> DetectBoards(const std::vector<ImageInput>& images,
                                         const BoardSpec& board, const DetectionOptions& options) {
  options.Check();
  board.Check();
  std::vector<ImageDetection> out(images.size());
  std::vector<std::string> errors(images.size());
  const int num_threads =
      std::max(1, std::min<int>(ThreadCount(options.threads), static_cast<int>(images.size())));
  AprilTagDetectorPool tag_detectors(board);
  {
    // OpenCV's own parallel loops inside the detector would compete with ours.
    const OpenCvSerialScope cv_threads(/*serial=*/num_threads > 1);
    ParallelFor(static_cast<int>(images.size()), num_threads, [&](int i) {
      out[i] = DetectImage(images[i], board, options, &tag_detectors, &errors[i]);
    });
  }
  // The first unreadable image in input order, whichever thread met it first.
  for (const std::string& error : errors)
    if (!error.empty()) throw InputError(error);
  return out;
}

void WriteCornersVnl(const std::string& path, const BoardSpec& board,
                     const std::vector<ImageDetection>& detections, const std::string& comment) {
  std::ofstream f(path);
  if (!f) throw InputError(path + ": cannot write");
  f << "# filename x y level\n";
  f << "## written by stereocal calibrate: " << comment << "\n";
  f << "## board " << board.ToString() << ", grid " << board.GridWidth() << "x"
    << board.GridHeight() << " points spacing " << board.GridSpacing() << "\n";
  if (!board.IsRegularGrid())
    f << "## not a regular grid: points in the board's own order, not usable by mrcal\n";
  char buf[128];
  const int n = board.IsRegularGrid() ? board.GridWidth() * board.GridHeight() : board.NumPoints();
  for (const ImageDetection& det : detections) {
    if (!det.found) {
      f << det.path << " - - -\n";
      continue;
    }
    std::vector<const Eigen::Vector2d*> grid(n, nullptr);
    for (size_t k = 0; k < det.ids.size(); ++k) {
      const int g = board.IsRegularGrid() ? board.GridIndex(det.ids[k]) : det.ids[k];
      if (g >= 0 && g < n) grid[g] = &det.corners[k];
    }
    for (int g = 0; g < n; ++g) {
      if (grid[g]) {
        std::snprintf(buf, sizeof(buf), " %.6f %.6f 0\n", grid[g]->x(), grid[g]->y());
        f << det.path << buf;
      } else {
        f << det.path << " - - -\n";
      }
    }
  }
  if (!f) throw InputError(path + ": write failed");
}

}  // namespace stereocal::zhang
