#include "sim/perturb.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/calibration_io.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/session.h"
#include "core/version.h"

namespace stereocal::sim {

namespace fs = std::filesystem;

namespace {

constexpr double kRadPerDeg = M_PI / 180.0;
// A turn this large pushes most of the right image out of its frame: surely a unit mistake.
constexpr double kMaxTurnDeg = 20.0;

void RequireDistortionFree(const Calibration& cal, const std::string& dir) {
  for (const auto& [side, camera] : {std::pair{"left", &cal.rig.left}, {"right", &cal.rig.right}})
    for (double k : camera->Distortion())
      if (k != 0)
        throw FileError(dir, std::string("the ") + side + " camera has lens distortion (" +
                                 LensModelName(camera->lens) +
                                 " with non-zero coefficients); perturb warps images by a "
                                 "homography, which is exact only for distortion-free "
                                 "(rectified) sessions");
}

std::string Text(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

std::string SourceLine(const PerturbOptions& o, const std::string& old_source) {
  const Eigen::Vector3d& r = o.right_rotation_deg;
  std::string s =
      "stereocal perturb " + SoftwareVersion() + ": right camera turned about its " +
      "centre by roll " + Text(r.x()) + " pitch " + Text(r.y()) + " yaw " + Text(r.z()) +
      " deg (left_from_right' = left_from_right Ry(yaw) Rx(pitch) Rz(roll)), right "
      "focal length x " +
      Text(o.right_focal_scale) + ", from " + fs::absolute(o.session).lexically_normal().string() +
      " with " + fs::absolute(o.cal).lexically_normal().string();
  if (!old_source.empty()) s += "; its source: " + old_source;
  return s;
}

// The output folder: refused when it is the input or lies inside it; with `force`, only the
// names this command writes are removed from it.
void PrepareOut(const PerturbOptions& o, const std::set<std::string>& names) {
  std::error_code ec;
  const fs::path in = fs::weakly_canonical(o.session, ec), out = fs::weakly_canonical(o.out, ec);
  const auto mismatch = std::mismatch(in.begin(), in.end(), out.begin(), out.end());
  if (mismatch.first == in.end())
    throw FileError(o.out, "is the input session or lies inside it (" + o.session + ")");
  if (fs::exists(o.out, ec)) {
    if (!fs::is_directory(o.out, ec)) throw FileError(o.out, "exists and is not a folder");
    if (!fs::is_empty(o.out, ec) && !o.force)
      throw OverwriteRefused(o.out, ExistingOutput::kNonEmptyFolder);
    for (const std::string& name : names) fs::remove_all(fs::path(o.out) / name, ec);
  }
  fs::create_directories(o.out, ec);
  if (ec) throw FileError(o.out, "cannot create the folder: " + ec.message());
}

// A hard link keeps the output a real session without a copy; a read-only source (another
// user's files) cannot be hard-linked, then a symbolic link to it is the next best.
void LinkFile(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_hard_link(from, to, ec);
  if (!ec) return;
  fs::create_symlink(fs::canonical(from), to, ec);
  if (ec)
    throw RuntimeFailure(to.string() + ": cannot link to " + from.string() + ": " + ec.message());
}

// Links every file under `from` to the same place under `to`, except the relative paths in `skip`.
void LinkTree(const fs::path& from, const fs::path& to, const std::set<std::string>& skip = {}) {
  if (!fs::is_directory(from)) return LinkFile(from, to);
  fs::create_directories(to);
  for (const auto& e : fs::recursive_directory_iterator(from)) {
    const fs::path rel = e.path().lexically_relative(from);
    if (skip.count(rel.string())) continue;
    if (e.is_directory())
      fs::create_directories(to / rel);
    else
      LinkFile(e.path(), to / rel);
  }
}

struct WarpJob {
  const std::vector<ImageFrame>& frames;
  cv::Mat homography;
  cv::Size size;
  std::string out_dir;  // OUT/cam1/data
};

std::string WarpedName(const ImageFrame& f) {
  return std::to_string(f.t_ns) + fs::path(f.path).extension().string();
}

void WarpImage(const WarpJob& job, int i) {
  const ImageFrame& f = job.frames[i];
  const cv::Mat image = cv::imread(f.path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw FileError(f.path, "cannot read the image");
  if (image.size() != job.size)
    throw FileError(f.path, "image size differs from the calibration's");
  cv::Mat warped;
  // Bicubic: a bilinear warp would low-pass the right image only, and SGBM would see the two
  // images differ in sharpness.
  cv::warpPerspective(image, warped, job.homography, job.size, cv::INTER_CUBIC,
                      cv::BORDER_CONSTANT);
  const std::string path = job.out_dir + "/" + WarpedName(f);
  std::vector<uchar> bytes;
  if (!cv::imencode(fs::path(f.path).extension().string(), warped, bytes))
    throw RuntimeFailure(path + ": cannot encode the image");
  WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

void WriteWarpedCamera(const PerturbOptions& o, const Session& session, const cv::Mat& h,
                       const cv::Size& size) {
  const std::string cam = o.out + "/" + session.info().cameras[1];
  fs::create_directories(cam + "/data");
  const WarpJob job{session.frames(1), h, size, cam + "/data"};
  ParallelFor(static_cast<int>(job.frames.size()), ThreadCount(o.threads),
              [&](int i) { WarpImage(job, i); });
  std::ostringstream csv;
  csv << "#timestamp [ns],filename\n";
  for (const ImageFrame& f : job.frames) csv << f.t_ns << "," << WarpedName(f) << "\n";
  WriteFileAtomic(cam + "/data.csv", csv.str());
}

void WriteTruth(const PerturbOptions& o, const Session& session, const StereoRig& rig) {
  const std::string truth = o.out + "/truth";
  if (session.HasTruth())
    LinkTree(session.TruthDir(), truth, {"left.cameramodel", "right.cameramodel"});
  fs::create_directories(truth);
  WriteMrcalCameraModel(truth + "/left.cameramodel", rig.left, Rigid3(), true);
  WriteMrcalCameraModel(truth + "/right.cameramodel", rig.right, rig.right_from_left, true);
}

}  // namespace

void PerturbOptions::Check() const {
  if (session.empty()) throw InputError("perturb: --session is required");
  if (out.empty()) throw InputError("perturb: --out is required");
  if (cal.empty()) throw InputError("perturb: --cal is required (the session's CALDIR)");
  if (!right_rotation_deg.allFinite() || right_rotation_deg.cwiseAbs().maxCoeff() > kMaxTurnDeg)
    throw InputError("perturb: --right-rotation-deg: each angle must be finite and within +-" +
                     Text(kMaxTurnDeg) + " deg");
  if (!(std::isfinite(right_focal_scale) && right_focal_scale > 0))
    throw InputError("perturb: --right-focal-scale must be a finite number > 0");
  if (threads < 0) throw InputError("perturb: --threads must be >= 0");
}

Eigen::Matrix3d RightTurn(const Eigen::Vector3d& rpy) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(rpy.z(), Vector3d::UnitY()) * AngleAxisd(rpy.y(), Vector3d::UnitX()) *
          AngleAxisd(rpy.x(), Vector3d::UnitZ()))
      .toRotationMatrix();
}

StereoRig PerturbRig(const StereoRig& rig, const Eigen::Vector3d& rpy, double focal_scale) {
  StereoRig out = rig;
  const Eigen::Matrix3d new_from_old = RightTurn(rpy).transpose();
  // Turning about the centre: the translation turns with the frame, the centre stays.
  out.right_from_left = Rigid3(Eigen::Matrix3d(new_from_old * rig.right_from_left.RotationMatrix()),
                               Eigen::Vector3d(new_from_old * rig.right_from_left.translation));
  out.right.intrinsics[0] *= focal_scale;
  out.right.intrinsics[1] *= focal_scale;
  return out;
}

Eigen::Matrix3d PerturbHomography(const CameraModel& right, const Eigen::Vector3d& rpy,
                                  double focal_scale) {
  Eigen::Matrix3d k_new = right.K();
  k_new(0, 0) *= focal_scale;
  k_new(1, 1) *= focal_scale;
  return k_new * RightTurn(rpy).transpose() * right.K().inverse();
}

PerturbSummary PerturbSession(const PerturbOptions& o) {
  o.Check();
  const Session session = Session::Open(o.session);
  const Calibration cal = ReadCalDir(o.cal);
  if (!cal.has_right) throw FileError(o.cal, "not a stereo calibration (no right camera)");
  RequireDistortionFree(cal, o.cal);
  const SessionInfo& info = session.info();
  if (session.num_cameras() < 2) throw FileError(o.session, "has no right camera");
  if (cal.rig.right.width != info.width || cal.rig.right.height != info.height)
    throw FileError(o.cal, "image size differs from the session's (session.yaml image_size)");
  const Eigen::Vector3d rpy = o.right_rotation_deg * kRadPerDeg;
  PerturbSummary summary;
  summary.homography = PerturbHomography(cal.rig.right, rpy, o.right_focal_scale);
  std::set<std::string> names{"session.yaml", "truth"};
  for (const auto& e : fs::directory_iterator(o.session)) names.insert(e.path().filename());
  PrepareOut(o, names);
  for (const std::string& name : names)
    if (name != "session.yaml" && name != "truth" && name != info.cameras[1])
      LinkTree(fs::path(o.session) / name, fs::path(o.out) / name);
  cv::Mat h;
  cv::eigen2cv(summary.homography, h);
  WriteWarpedCamera(o, session, h, cv::Size(info.width, info.height));
  WriteTruth(o, session, PerturbRig(cal.rig, rpy, o.right_focal_scale));
  SessionInfo out_info = info;
  summary.source = out_info.source = SourceLine(o, info.source);
  WriteSessionInfo(o.out + "/session.yaml", out_info, true);
  summary.right_images = static_cast<int>(session.frames(1).size());
  return summary;
}

}  // namespace stereocal::sim
