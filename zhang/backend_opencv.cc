// OpenCV refinement: cv::calibrateCamera per camera (seeded with Zhang's K, CALIB_USE_INTRINSIC_
// GUESS), then for a stereo rig cv::stereoCalibrate on the frames both cameras saw, either joint
// (intrinsics refined too) or with CALIB_FIX_INTRINSIC. OpenCV has no outlier rejection and no
// board warp. Frame poses for the reported state come from calibrateCamera (mono) or from
// solvePnP with the final left intrinsics (stereo, since stereoCalibrate does not return them).
#include <Eigen/Core>
#include <algorithm>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/error.h"
#include "core/lens_models.h"
#include "core/timer.h"
#include "zhang/problem.h"

namespace stereocal::zhang {
namespace {

// OpenCV names its lens models by the length of distCoeffs (the registry's kOpenCVDistortion);
// these are the calibrateCamera flags that fit exactly that many.
int FlagsForDistortionCount(int n) {
  if (n == 0)
    return cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
  if (n == 4) return cv::CALIB_FIX_K3;
  if (n == 8) return cv::CALIB_RATIONAL_MODEL;
  return 0;  // 5: k1 k2 p1 p2 k3, calibrateCamera's default
}

int NumDist(LensModel lens) {
  const int n = VisitLensModel(lens, [](auto model) { return decltype(model)::kOpenCVDistortion; });
  if (n < 0)
    throw InputError("opencv backend: OpenCV has no form of the lens model " + LensModelName(lens) +
                     " (use --backend mrcal)");
  return n;
}

int LensFlags(LensModel lens) { return FlagsForDistortionCount(NumDist(lens)); }

cv::Mat KMat(const CameraModel& c) {
  return (cv::Mat_<double>(3, 3) << c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1);
}

cv::Mat DistMat(const CameraModel& c, LensModel lens) {
  // OpenCV wants 5 coefficients even when k3 is held at 0, 8 for the rational model.
  const int n = std::max(5, NumDist(lens));
  cv::Mat d = cv::Mat::zeros(n, 1, CV_64F);
  const std::vector<double> dist = c.Distortion();
  for (int i = 0; i < n && i < static_cast<int>(dist.size()); ++i) d.at<double>(i) = dist[i];
  return d;
}

CameraModel FromCv(const cv::Mat& K, const cv::Mat& D, LensModel lens, int w, int h) {
  std::vector<double> p = {K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                           K.at<double>(1, 2)};
  for (int i = 0; i < NumDist(lens); ++i) p.push_back(D.at<double>(i));
  return CameraModel(lens, p, w, h);
}

Rigid3 FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  const double rt[6] = {rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2),
                        tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)};
  return Rigid3::FromRt(rt);
}

std::vector<cv::Point3f> ObjectPointsOf(const Problem& p, const std::vector<int>& ids) {
  std::vector<cv::Point3f> out;
  for (int id : ids) {
    const Eigen::Vector3d& x = p.object_points[id];
    out.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()),
                     static_cast<float>(x.z()));
  }
  return out;
}

std::vector<cv::Point2f> ToCvPixels(const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<cv::Point2f> px;
  px.reserve(pixels.size());
  for (const auto& q : pixels)
    px.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  return px;
}

// A stereo view needs this many corners seen by both cameras: fewer do not fix a board pose well
// enough to be worth stereoCalibrate's joint solve.
constexpr size_t kMinStereoViewCorners = 6;
// stereoCalibrate needs this many such views (as Zhang's closed form needs 3 views).
constexpr size_t kMinStereoViews = 3;
// stereoCalibrate's stop, tighter than OpenCV's default (30 iterations / 1e-6): the joint solve
// is run to convergence, not to the default's coarser stop.
constexpr int kStereoMaxIterations = 100;
constexpr double kStereoEpsilon = 1e-10;

// frame -> observation index, per camera
using ObservationsOfFrame = std::vector<std::map<int, int>>;

ObservationsOfFrame ObservationsByFrame(const Problem& problem) {
  ObservationsOfFrame obs_of_frame(problem.num_cameras);
  for (size_t k = 0; k < problem.observations.size(); ++k)
    obs_of_frame[problem.observations[k].camera][problem.observations[k].frame] =
        static_cast<int>(k);
  return obs_of_frame;
}

// One camera's calibrateCamera: K and D refined from the seed, a pose per view of `frames`.
struct MonoFit {
  cv::Mat K, D;
  std::vector<int> frames;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
};

MonoFit CalibrateCameraCv(const Problem& problem, int c, const std::map<int, int>& obs_of_frame,
                          const CameraModel& seed, LensModel lens, int flags_lens, Solution* sol) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  MonoFit fit;
  for (const auto& [frame, k] : obs_of_frame) {
    const Observation& o = problem.observations[k];
    object.push_back(ObjectPointsOf(problem, o.ids));
    image.push_back(ToCvPixels(o.pixels));
    fit.frames.push_back(frame);
  }
  fit.K = KMat(seed);
  fit.D = DistMat(seed, lens);
  cv::Mat std_intr, std_extr, per_view;
  const Stopwatch watch;
  try {
    fit.rms = cv::calibrateCamera(object, image, cv::Size(problem.width[c], problem.height[c]),
                                  fit.K, fit.D, fit.rvecs, fit.tvecs, std_intr, std_extr, per_view,
                                  flags_lens | cv::CALIB_USE_INTRINSIC_GUESS);
  } catch (const cv::Exception& e) {
    throw RuntimeFailure(std::string("cv::calibrateCamera failed for cam") + std::to_string(c) +
                         ": " + e.what());
  }
  const std::string stage = "solve.calibrateCamera.cam" + std::to_string(c);
  sol->stage_seconds[stage] = watch.Seconds();
  sol->stage_order.push_back(stage);
  if (!std::isfinite(fit.rms) || !cv::checkRange(fit.K) || !cv::checkRange(fit.D))
    throw RuntimeFailure("cv::calibrateCamera did not converge for cam" + std::to_string(c));
  return fit;
}

// cam0's views give the frame poses; frames seen only by cam1 are placed through the seed's
// extrinsics (refined by the stereo solve).
void PlaceFramesOfMonoFit(int c, const MonoFit& fit, const ObservationsOfFrame& obs_of_frame,
                          const Solution& seed, int num_cameras, Solution* sol) {
  if (c == 0) {
    for (size_t v = 0; v < fit.frames.size(); ++v)
      sol->ref_from_board[fit.frames[v]] = FromRvecTvec(fit.rvecs[v], fit.tvecs[v]);
  } else if (num_cameras > 1) {
    for (size_t v = 0; v < fit.frames.size(); ++v)
      if (!obs_of_frame[0].count(fit.frames[v]))
        sol->ref_from_board[fit.frames[v]] =
            seed.right_from_left.Inverse() * FromRvecTvec(fit.rvecs[v], fit.tvecs[v]);
  }
}

// The corners both cameras saw, per frame both saw the board in.
struct StereoViews {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image0, image1;
};

StereoViews CommonViews(const Problem& problem, const ObservationsOfFrame& obs_of_frame) {
  StereoViews views;
  for (const auto& [frame, k0] : obs_of_frame[0]) {
    const auto it = obs_of_frame[1].find(frame);
    if (it == obs_of_frame[1].end()) continue;
    const Observation& o0 = problem.observations[k0];
    const Observation& o1 = problem.observations[it->second];
    std::map<int, Eigen::Vector2d> px1;
    for (size_t i = 0; i < o1.ids.size(); ++i) px1[o1.ids[i]] = o1.pixels[i];
    std::vector<int> ids;
    std::vector<cv::Point2f> a, b;
    for (size_t i = 0; i < o0.ids.size(); ++i) {
      const auto j = px1.find(o0.ids[i]);
      if (j == px1.end()) continue;
      ids.push_back(o0.ids[i]);
      a.emplace_back(static_cast<float>(o0.pixels[i].x()), static_cast<float>(o0.pixels[i].y()));
      b.emplace_back(static_cast<float>(j->second.x()), static_cast<float>(j->second.y()));
    }
    if (ids.size() < kMinStereoViewCorners) continue;
    views.object.push_back(ObjectPointsOf(problem, ids));
    views.image0.push_back(a);
    views.image1.push_back(b);
  }
  if (views.object.size() < kMinStereoViews)
    throw InputError("stereo calibration needs at least " + std::to_string(kMinStereoViews) +
                     " frames where both cameras see the board; found " +
                     std::to_string(views.object.size()));
  return views;
}

// stereoCalibrate from the seed's extrinsics and the mono fits' K, D (refined in place unless
// fixed); returns its RMS and sets sol's cameras and right_from_left.
double StereoCalibrateCv(const Problem& problem, const StereoViews& views, const Solution& seed,
                         const BackendOptions& options, int flags_lens, cv::Mat K[2], cv::Mat D[2],
                         Solution* sol) {
  cv::Mat R, T, E, F, per_view;
  const Eigen::Matrix3d R0 = seed.right_from_left.RotationMatrix();
  cv::eigen2cv(R0, R);
  cv::eigen2cv(Eigen::Vector3d(seed.right_from_left.translation), T);
  int flags = flags_lens | cv::CALIB_USE_EXTRINSIC_GUESS;
  flags |= options.opencv_fix_intrinsics_in_stereo ? cv::CALIB_FIX_INTRINSIC
                                                   : cv::CALIB_USE_INTRINSIC_GUESS;
  const Stopwatch watch;
  double rms = 0;
  try {
    rms = cv::stereoCalibrate(views.object, views.image0, views.image1, K[0], D[0], K[1], D[1],
                              cv::Size(problem.width[0], problem.height[0]), R, T, E, F, per_view,
                              flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                               kStereoMaxIterations, kStereoEpsilon));
  } catch (const cv::Exception& e) {
    throw RuntimeFailure(std::string("cv::stereoCalibrate failed: ") + e.what());
  }
  sol->stage_seconds["solve.stereoCalibrate"] = watch.Seconds();
  sol->stage_order.push_back("solve.stereoCalibrate");
  if (!std::isfinite(rms) || !cv::checkRange(R) || !cv::checkRange(T))
    throw RuntimeFailure("cv::stereoCalibrate did not converge");
  for (int c = 0; c < 2; ++c)
    sol->camera[c] = FromCv(K[c], D[c], options.lens, problem.width[c], problem.height[c]);
  Eigen::Matrix3d Re;
  Eigen::Vector3d Te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(T, Te);
  sol->right_from_left = Rigid3(Re, Te);
  return rms;
}

// Frame poses with the final intrinsics and extrinsics (stereoCalibrate does not return them):
// from cam0 where it saw the board, else from cam1 through right_from_left.
void FramePosesByPnP(const Problem& problem, const ObservationsOfFrame& obs_of_frame,
                     const cv::Mat K[2], const cv::Mat D[2], Solution* sol) {
  for (size_t f = 0; f < problem.frame_t_ns.size(); ++f) {
    const int fi = static_cast<int>(f);
    const int c = obs_of_frame[0].count(fi) ? 0 : 1;
    const Observation& o = problem.observations[obs_of_frame[c].at(fi)];
    const Rigid3 guess =
        c == 0 ? sol->ref_from_board[f] : sol->right_from_left * sol->ref_from_board[f];
    double rt[6];
    guess.ToRt(rt);
    cv::Mat rvec = (cv::Mat_<double>(3, 1) << rt[0], rt[1], rt[2]);
    cv::Mat tvec = (cv::Mat_<double>(3, 1) << rt[3], rt[4], rt[5]);
    cv::solvePnP(ObjectPointsOf(problem, o.ids), ToCvPixels(o.pixels), K[c], D[c], rvec, tvec,
                 true);
    const Rigid3 cam_from_board = FromRvecTvec(rvec, tvec);
    sol->ref_from_board[f] =
        c == 0 ? cam_from_board : sol->right_from_left.Inverse() * cam_from_board;
  }
}

}  // namespace

Solution SolveOpenCv(Problem* problem, const Solution& seed, const BackendOptions& options) {
  Solution sol = seed;
  int flags_lens = LensFlags(options.lens);
  if (options.radial_only) flags_lens |= cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
  nlohmann::json per_camera = nlohmann::json::array();
  const ObservationsOfFrame obs_of_frame = ObservationsByFrame(*problem);
  cv::Mat K[2], D[2];
  for (int c = 0; c < problem->num_cameras; ++c) {
    const MonoFit fit = CalibrateCameraCv(*problem, c, obs_of_frame[c], seed.camera[c],
                                          options.lens, flags_lens, &sol);
    K[c] = fit.K;
    D[c] = fit.D;
    per_camera.push_back({{"camera", c}, {"rms_px", fit.rms}});
    sol.camera[c] = FromCv(K[c], D[c], options.lens, problem->width[c], problem->height[c]);
    if (c == 0) sol.backend_rms_px = fit.rms;
    PlaceFramesOfMonoFit(c, fit, obs_of_frame, seed, problem->num_cameras, &sol);
  }
  if (problem->num_cameras > 1) {
    const StereoViews views = CommonViews(*problem, obs_of_frame);
    const double rms = StereoCalibrateCv(*problem, views, seed, options, flags_lens, K, D, &sol);
    sol.backend_rms_px = rms;
    per_camera.push_back({{"stereo_rms_px", rms}, {"stereo_frames", views.object.size()}});
    FramePosesByPnP(*problem, obs_of_frame, K, D, &sol);
  }
  sol.backend_info["library"] = "OpenCV calibrateCamera/stereoCalibrate";
  sol.backend_info["opencv_rms"] = per_camera;
  sol.backend_info["stereo_fix_intrinsics"] = options.opencv_fix_intrinsics_in_stereo;
  sol.backend_info["radial_only"] = options.radial_only;
  return sol;
}

}  // namespace stereocal::zhang
