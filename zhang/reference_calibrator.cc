#include "zhang/reference_calibrator.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "core/calibration_json.h"
#include "core/error.h"
#include "core/lens_models.h"
#include "core/session.h"
#include "core/timer.h"
#include "core/version.h"
#include "zhang/valid_intrinsics_region.h"
#include "zhang/zhang_init.h"

namespace stereocal::zhang {
namespace {

// Image lists in error messages stop after this many paths (a session has hundreds).
constexpr size_t kMaxListedPaths = 40;
// The stereo seed keeps the per-frame extrinsics whose translation is within this fraction of the
// median's length of the median: a view whose pose is off by more stays out of the average.
constexpr double kSeedOutlierFraction = 0.1;
// ... plus this, in metres, so a (degenerate) zero median keeps the poses at it.
constexpr double kSeedOutlierFloorM = 1e-9;
// Zhang's linear k1 k2 beyond these magnitudes come from few or poorly spread views rather than
// from the lens: a worse seed than none, so the refinement then starts them at 0.
constexpr double kMaxSeedK1 = 2.0;
constexpr double kMaxSeedK2 = 5.0;

std::string ListPaths(const std::vector<std::string>& paths, size_t max_items = kMaxListedPaths) {
  std::ostringstream s;
  for (size_t i = 0; i < paths.size() && i < max_items; ++i) s << "\n  " << paths[i];
  if (paths.size() > max_items) s << "\n  ... (" << paths.size() - max_items << " more)";
  return s.str();
}

// Mean of rotations near each other (normalised quaternion average, signs aligned) and of
// translations: the stereo extrinsics seed from the per-frame estimates.
Rigid3 AverageRigid(const std::vector<Rigid3>& poses) {
  Eigen::Vector4d q = Eigen::Vector4d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  const Eigen::Quaterniond ref = poses.front().rotation;
  for (const Rigid3& p : poses) {
    Eigen::Vector4d c = p.rotation.coeffs();
    if (c.dot(ref.coeffs()) < 0) c = -c;
    q += c;
    t += p.translation;
  }
  Eigen::Quaterniond qm(q[3], q[0], q[1], q[2]);
  return Rigid3(qm.normalized(), t / static_cast<double>(poses.size()));
}

// Median of the translations is more robust than the mean against one bad view.
Rigid3 RobustStereoSeed(const std::vector<Rigid3>& poses) {
  if (poses.size() < 3) return AverageRigid(poses);
  Eigen::Vector3d med;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    v.reserve(poses.size());
    for (const auto& p : poses) v.push_back(p.translation[a]);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    med[a] = v[v.size() / 2];
  }
  std::vector<Rigid3> kept;
  for (const auto& p : poses)
    if ((p.translation - med).norm() <= kSeedOutlierFraction * med.norm() + kSeedOutlierFloorM)
      kept.push_back(p);
  return AverageRigid(kept.empty() ? poses : kept);
}

// ---- select detections ----

// The board problem from the detections: observations, frames, image sizes.
struct SelectedDetections {
  std::vector<ImageDetection> detections;  // every image of every camera (corners.vnl)
  Problem problem;
  std::vector<std::string> without_board;  // images where no board was found
};

// A chessboard's corners may come in either of two orders (180 degrees apart) and a stereo solve
// shares the board pose between the cameras: make the right image's order agree with the left's.
// Both cameras see the board with nearly the same in-plane rotation, so the first-to-last corner
// directions must point the same way.
void AlignStereoChessboardOrder(std::vector<std::vector<ImageDetection>>* cams) {
  std::map<int64_t, const ImageDetection*> left_at;
  for (const ImageDetection& d : (*cams)[0])
    if (d.found) left_at[d.t_ns] = &d;
  for (ImageDetection& d : (*cams)[1]) {
    const auto it = left_at.find(d.t_ns);
    if (!d.found || it == left_at.end()) continue;
    const Eigen::Vector2d dl = it->second->corners.back() - it->second->corners.front();
    const Eigen::Vector2d dr = d.corners.back() - d.corners.front();
    if (dl.dot(dr) < 0) std::reverse(d.corners.begin(), d.corners.end());
  }
}

// Every image of a camera has the first one's size (and session.yaml's, when given); the
// problem takes it. Returns the images without the board.
std::vector<std::string> CheckImageSizes(const std::vector<std::vector<ImageDetection>>& cams,
                                         const int* expected_size, Problem* problem) {
  std::vector<std::string> without_board;
  const int ew = expected_size ? expected_size[0] : 0, eh = expected_size ? expected_size[1] : 0;
  for (size_t c = 0; c < cams.size(); ++c) {
    const ImageDetection& first = cams[c].front();
    for (const ImageDetection& d : cams[c]) {
      if (d.width != first.width || d.height != first.height)
        throw InputError(d.path + ": image size " + std::to_string(d.width) + "x" +
                         std::to_string(d.height) + " differs from " + std::to_string(first.width) +
                         "x" + std::to_string(first.height) + " of " + first.path +
                         " (mixed image sizes in one camera)");
      if (ew > 0 && eh > 0 && (d.width != ew || d.height != eh))
        throw InputError(d.path + ": image size " + std::to_string(d.width) + "x" +
                         std::to_string(d.height) + " differs from session.yaml's " +
                         std::to_string(ew) + "x" + std::to_string(eh));
      if (!d.found) without_board.push_back(d.path);
    }
    problem->width[c] = first.width;
    problem->height[c] = first.height;
  }
  return without_board;
}

// Frames: one per distinct time stamp that shows the board in some camera.
std::map<int64_t, int> NumberFrames(const std::vector<std::vector<ImageDetection>>& cams,
                                    Problem* problem) {
  std::map<int64_t, int> frame_of_t;
  for (const auto& cam : cams)
    for (const ImageDetection& d : cam)
      if (d.found) frame_of_t.emplace(d.t_ns, 0);
  for (auto& [t, f] : frame_of_t) {
    f = static_cast<int>(problem->frame_t_ns.size());
    problem->frame_t_ns.push_back(t);
  }
  return frame_of_t;
}

// One observation per image with the board; each camera needs `min_views` of them.
void AddObservations(const std::vector<std::vector<ImageDetection>>& cams,
                     const std::map<int64_t, int>& frame_of_t, int min_views, Problem* problem) {
  for (size_t ci = 0; ci < cams.size(); ++ci) {
    const int c = static_cast<int>(ci);
    int views = 0;
    std::set<int64_t> seen;
    for (const ImageDetection& d : cams[c]) {
      if (!d.found) continue;
      if (!seen.insert(d.t_ns).second)
        throw InputError(d.path + ": two images of cam" + std::to_string(c) +
                         " with the same time stamp " + std::to_string(d.t_ns));
      Observation o;
      o.camera = c;
      o.frame = frame_of_t.at(d.t_ns);
      o.path = d.path;
      o.ids = d.ids;
      o.pixels = d.corners;
      o.outlier.assign(o.ids.size(), false);
      problem->observations.push_back(std::move(o));
      ++views;
    }
    if (views < min_views) {
      std::vector<std::string> missing;
      for (const ImageDetection& d : cams[c])
        if (!d.found) missing.push_back(d.path);
      throw InputError("cam" + std::to_string(c) + ": only " + std::to_string(views) + " of " +
                       std::to_string(cams[c].size()) + " images show the board " +
                       problem->board.ToString() + "; at least " + std::to_string(min_views) +
                       " usable views are needed. Images without the board:" + ListPaths(missing));
    }
  }
}

SelectedDetections SelectDetections(const std::vector<std::vector<ImageDetection>>& per_camera,
                                    const BoardSpec& board, const int* expected_size,
                                    const ReferenceCalibrationOptions& options) {
  board.Check();
  if (per_camera.empty() || per_camera.size() > 2)
    throw InputError("calibrate: needs images of 1 or 2 cameras");
  for (const auto& c : per_camera)
    if (c.empty()) throw InputError("calibrate: a camera has no images");
  std::vector<std::vector<ImageDetection>> cams = per_camera;
  if (cams.size() == 2 && board.type == BoardSpec::Type::kChessboard)
    AlignStereoChessboardOrder(&cams);
  SelectedDetections selected;
  for (const auto& c : cams)
    selected.detections.insert(selected.detections.end(), c.begin(), c.end());
  Problem& problem = selected.problem;
  problem.board = board;
  problem.object_points = board.ObjectPoints();
  problem.num_cameras = static_cast<int>(cams.size());
  selected.without_board = CheckImageSizes(cams, expected_size, &problem);
  if (selected.without_board.size() == selected.detections.size())
    throw InputError("no " + board.ToString() + " board found in any of the " +
                     std::to_string(selected.detections.size()) + " images (" +
                     DetectorName(options.detection.detector) +
                     " detector; check --board):" + ListPaths(selected.without_board));
  AddObservations(cams, NumberFrames(cams, &problem), options.min_views, &problem);
  return selected;
}

// ---- initialise (Zhang) ----

// One camera's closed form: its camera seed and the board pose of each frame it saw.
// clang-tidy 14 reports its implicit special members as throwing; the members are a CameraModel
// and a std::map, whose moves do not throw.
// NOLINTNEXTLINE(bugprone-exception-escape)
struct CameraSeed {
  CameraModel camera;
  std::map<int, Rigid3> cam_from_board;  // by frame
  nlohmann::json zhang;                  // calibration.json's zhang_seed.camN
};

CameraSeed ZhangCameraSeed(const Problem& problem, int c, LensModel lens) {
  std::vector<PlanarView> views;
  std::vector<int> frames;
  for (const Observation& o : problem.observations) {
    if (o.camera != c) continue;
    PlanarView v;
    for (size_t i = 0; i < o.ids.size(); ++i) {
      const Eigen::Vector3d& X = problem.object_points[o.ids[i]];
      v.board_xy.emplace_back(X.x(), X.y());
      v.pixels.push_back(o.pixels[i]);
    }
    views.push_back(std::move(v));
    frames.push_back(o.frame);
  }
  const auto z = ZhangClosedForm(views, problem.width[c], problem.height[c]);
  if (!z)
    throw RuntimeFailure("cam" + std::to_string(c) +
                         ": Zhang's closed form found no camera matrix (the board views are "
                         "degenerate, e.g. all parallel to each other)");
  std::vector<double> p(NumIntrinsics(lens), 0.0);
  p[0] = z->K(0, 0);
  p[1] = z->K(1, 1);
  p[2] = z->K(0, 2);
  p[3] = z->K(1, 2);
  if (OpenCVDistortionCount(lens) >= 4) {  // OpenCV's polynomial: k1 k2 are parameters 4, 5
    const bool sane = std::abs(z->k1) < kMaxSeedK1 && std::abs(z->k2) < kMaxSeedK2;
    p[4] = sane ? z->k1 : 0.0;
    p[5] = sane ? z->k2 : 0.0;
  }
  CameraSeed seed;
  seed.camera = CameraModel(lens, p, problem.width[c], problem.height[c]);
  for (size_t v = 0; v < frames.size(); ++v) seed.cam_from_board[frames[v]] = z->cam_from_board[v];
  seed.zhang = {{"fx", p[0]}, {"fy", p[1]},  {"cx", p[2]},
                {"cy", p[3]}, {"k1", z->k1}, {"k2", z->k2}};
  return seed;
}

// The stereo seed: robust average of cam1_from_board * board_from_cam0 over the common frames.
Rigid3 StereoSeed(const std::vector<CameraSeed>& cameras) {
  std::vector<Rigid3> rel;
  for (const auto& [f, T0] : cameras[0].cam_from_board) {
    const auto it = cameras[1].cam_from_board.find(f);
    if (it != cameras[1].cam_from_board.end()) rel.push_back(it->second * T0.Inverse());
  }
  if (rel.empty())
    throw InputError("stereo: no frame where both cameras see the board; cannot relate them");
  return RobustStereoSeed(rel);
}

struct ZhangSeed {
  Solution seed;
  nlohmann::json zhang = nlohmann::json::object();  // calibration.json's zhang_seed
};

ZhangSeed InitialiseWithZhang(const Problem& problem, LensModel lens) {
  const int ncam = problem.num_cameras;
  ZhangSeed out;
  Solution& seed = out.seed;
  seed.ref_from_board.assign(problem.frame_t_ns.size(), Rigid3());
  std::vector<CameraSeed> cameras;
  for (int c = 0; c < ncam; ++c) {
    cameras.push_back(ZhangCameraSeed(problem, c, lens));
    seed.camera[c] = cameras.back().camera;
    out.zhang["cam" + std::to_string(c)] = cameras.back().zhang;
  }
  if (ncam == 2) seed.right_from_left = StereoSeed(cameras);
  // A frame's pose from cam0 where it saw the board, else from cam1 through the stereo seed.
  for (size_t f = 0; f < problem.frame_t_ns.size(); ++f) {
    const int fi = static_cast<int>(f);
    if (cameras[0].cam_from_board.count(fi)) {
      seed.ref_from_board[f] = cameras[0].cam_from_board.at(fi);
    } else {
      seed.ref_from_board[f] = seed.right_from_left.Inverse() * cameras[1].cam_from_board.at(fi);
    }
  }
  if (ncam == 1) seed.camera[1] = seed.camera[0];
  return out;
}

// ---- solve (mrcal or OpenCV; mrcal's outlier rejection runs inside its solve) ----

Solution SolveWithBackend(Problem* problem, const Solution& seed,
                          const ReferenceCalibrationOptions& options) {
  BackendOptions bopt;
  bopt.lens = options.lens;
  bopt.outlier_rejection = options.outlier_rejection;
  bopt.optimize_board_warp = options.optimize_board_warp;
  bopt.opencv_fix_intrinsics_in_stereo = options.opencv_fix_intrinsics_in_stereo;
  bopt.radial_only = options.radial_only;
  return options.backend == Backend::kMrcal ? SolveMrcal(problem, seed, bopt)
                                            : SolveOpenCv(problem, seed, bopt);
}

// ---- residuals and the checks that the solve is a calibration ----

struct ResidualSummary {
  nlohmann::json per_view = nlohmann::json::array();
  double rms = 0, max_err = 0;
  int points = 0, outliers = 0;
};

ResidualSummary SummariseResiduals(const Problem& problem, const Solution& sol) {
  ResidualSummary out;
  double sum = 0;
  for (const Observation& o : problem.observations) {
    double s = 0;
    int n = 0, outliers = 0;
    for (size_t i = 0; i < o.ids.size(); ++i) {
      Eigen::Vector2d q;
      if (o.outlier[i] || !ProjectObservation(problem, sol, o, o.ids[i], &q)) {
        ++outliers;
        continue;
      }
      const double e2 = (q - o.pixels[i]).squaredNorm();
      s += e2;
      ++n;
      out.max_err = std::max(out.max_err, std::sqrt(e2));
    }
    sum += s;
    out.points += n;
    out.outliers += outliers;
    out.per_view.push_back({{"path", o.path},
                            {"camera", o.camera},
                            {"frame", o.frame},
                            {"t_ns", problem.frame_t_ns[o.frame]},
                            {"points", n},
                            {"outliers", outliers},
                            {"rms_px", n ? std::sqrt(s / n) : 0.0}});
  }
  out.rms = out.points ? std::sqrt(sum / out.points) : 0.0;
  return out;
}

void CheckSolution(const Problem& problem, const Solution& sol, const ResidualSummary& residuals,
                   std::optional<double> nominal_baseline_m,
                   const ReferenceCalibrationOptions& options) {
  const double rms = residuals.rms;
  if (!std::isfinite(rms) || rms > options.max_rms_px || residuals.points == 0)
    throw RuntimeFailure(
        "the " + BackendName(options.backend) +
        " solve did not converge to a calibration: RMS reprojection error " + std::to_string(rms) +
        " px > " + std::to_string(options.max_rms_px) +
        " px (wrong board spec, bad detections or a lens model that does not fit)");
  for (int c = 0; c < problem.num_cameras; ++c) {
    try {
      sol.camera[c].Check();
    } catch (const std::exception& e) {
      throw RuntimeFailure("cam" + std::to_string(c) +
                           ": solve gave an invalid camera: " + e.what());
    }
  }
  if (problem.num_cameras == 2 && nominal_baseline_m && *nominal_baseline_m > 0) {
    const double b = sol.right_from_left.translation.norm();
    if (std::abs(b - *nominal_baseline_m) > options.max_baseline_mismatch * *nominal_baseline_m)
      throw InputError("board " + problem.board.ToString() + " does not match the images: the " +
                       "solved baseline is " + std::to_string(b) + " m but session.yaml says " +
                       std::to_string(*nominal_baseline_m) + " m (wrong square size?)");
  }
}

// ---- assemble the result ----

std::string DetectorDescription(const BoardSpec& board, const DetectionOptions& detection) {
  if (board.type != BoardSpec::Type::kChessboard) return "libapriltag";
  const std::string detector = detection.detector == Detector::kSectorBased
                                   ? "opencv findChessboardCornersSB + cornerSubPix"
                                   : "opencv findChessboardCorners + cornerSubPix";
  const bool saddle =
      EffectiveRefinement(detection.detector, detection.refinement) == Refinement::kSaddle;
  return detector + (saddle ? " + saddle model fit" : "");
}

CalibrationState ReferenceState(const StateCovariance& cov) {
  CalibrationState state;
  state.names = cov.names;
  state.values.assign(cov.values.data(), cov.values.data() + cov.values.size());
  // Element-wise: row() of a column-major matrix is strided.
  for (int r = 0; r < cov.covariance.rows(); ++r) {
    state.sigma.push_back(std::sqrt(std::max(0.0, cov.covariance(r, r))));
    state.covariance.emplace_back();
    for (int c = 0; c < cov.covariance.cols(); ++c)
      state.covariance.back().push_back(cov.covariance(r, c));
  }
  state.covariance_note =
      "s^2 (J^T J)^-1 over intrinsics, right_from_left (rt: Rodrigues rx ry rz, translation "
      "tx ty tz, metres) and the frame poses and the board warp when it was solved "
      "(marginalised); "
      "s = noise_sigma_px";
  return state;
}

nlohmann::json ResidualsJson(const ResidualSummary& residuals, const Solution& sol,
                             const StateCovariance& cov) {
  return {{"rms_px", residuals.rms},
          {"rms_px_definition",
           "sqrt(mean |q_obs - q|^2) over inlier corners (OpenCV's definition); "
           "backend_rms_px is the backend's own figure (mrcal: sqrt(|x|^2 / "
           "measurements), per coordinate and including regularisation terms)"},
          {"rms_per_coordinate_px", residuals.rms / std::sqrt(2.0)},
          {"backend_rms_px", sol.backend_rms_px},
          {"max_px", residuals.max_err},
          {"noise_sigma_px", cov.noise_sigma_px},
          {"points", residuals.points},
          {"outliers", residuals.outliers}};
}

// calibration.json without timings_s; the CALDIR writer adds the cameras and right_from_left
// from the rig (core/calibration_json.h).
CalibrationInfo ReferenceInfo(const SelectedDetections& selected, const ZhangSeed& zhang,
                              const Solution& sol, const ResidualSummary& residuals,
                              const StateCovariance& cov, const std::string& source,
                              const ReferenceCalibrationOptions& options) {
  CalibrationInfo info;
  info.method = "reference";
  info.method_detail = "board detection, Zhang closed form (Zhang 2000), " +
                       BackendName(options.backend) + " refinement";
  info.software = CurrentSoftware();
  info.lens_model = LensModelName(options.lens);
  info.inputs = {{"session", source}};
  info.state = ReferenceState(cov);
  nlohmann::json& j = info.extra;
  j["backend"] = BackendName(options.backend);
  j["radial_only"] = options.radial_only;
  j["cameras"] = selected.problem.num_cameras;
  j["board"] = selected.problem.board.ToString();
  j["detector"] = DetectorDescription(selected.problem.board, options.detection);
  j["zhang_seed"] = zhang.zhang;
  j["board_warp_m"] = {sol.board_warp[0], sol.board_warp[1]};
  j["residuals"] = ResidualsJson(residuals, sol, cov);
  j["per_view"] = residuals.per_view;
  j["backend_info"] = sol.backend_info;
  int used = 0;
  for (const auto& d : selected.detections) used += d.found ? 1 : 0;
  j["images"] = {{"total", selected.detections.size()},
                 {"used", used},
                 {"rejected", selected.without_board},
                 {"frames", selected.problem.frame_t_ns.size()}};
  return info;
}

// The mrcal backend's solve and the valid-intrinsics region derived from it, recorded in both
// cameras' .cameramodel (the OpenCV backend has neither: its files say so).
void AddMrcalSolveRecords(const Problem& problem, const Solution& sol, Calibration* cal) {
  if (sol.mrcal_optimization_inputs.empty()) return;
  for (int c = 0; c < problem.num_cameras; ++c) {
    MrcalSolveRecord& record = cal->mrcal_solve[c];
    record.optimization_inputs = sol.mrcal_optimization_inputs;
    record.icam_intrinsics = c;
    record.intrinsics = sol.camera[c].intrinsics;
    record.has_valid_intrinsics_region = true;
    record.valid_intrinsics_region = ValidIntrinsicsRegion(problem, sol, c);
  }
}

ReferenceCalibration AssembleResult(SelectedDetections selected, const ZhangSeed& zhang,
                                    const Solution& sol, const ResidualSummary& residuals,
                                    const StateCovariance& cov, const std::string& source,
                                    const ReferenceCalibrationOptions& options) {
  ReferenceCalibration result;
  result.board = selected.problem.board;
  Calibration& cal = result.calibration;
  const bool stereo = selected.problem.num_cameras == 2;
  cal.rig.left = sol.camera[0];
  cal.rig.right = stereo ? sol.camera[1] : sol.camera[0];
  cal.rig.right_from_left = stereo ? sol.right_from_left : Rigid3();
  cal.has_right = stereo;
  AddMrcalSolveRecords(selected.problem, sol, &cal);
  cal.info = ToJson(ReferenceInfo(selected, zhang, sol, residuals, cov, source, options));
  result.detections = std::move(selected.detections);
  result.problem = std::move(selected.problem);
  result.solution = sol;
  return result;
}

}  // namespace

Backend BackendFromName(const std::string& name) {
  if (name == "mrcal") return Backend::kMrcal;
  if (name == "opencv") return Backend::kOpenCv;
  throw InputError("--backend " + name + ": expected mrcal or opencv");
}
std::string BackendName(Backend b) { return b == Backend::kMrcal ? "mrcal" : "opencv"; }

void ReferenceCalibrationOptions::Check() const {
  detection.Check();
  if (min_views < 3) throw InputError("calibrate: min_views must be >= 3 (Zhang needs 3 views)");
  if (!(max_rms_px > 0)) throw InputError("calibrate: max_rms_px must be > 0");
  if (board) board->Check();
}

ReferenceCalibrator::ReferenceCalibrator(ReferenceCalibrationOptions options)
    : options_(std::move(options)) {
  options_.Check();
}

ReferenceCalibration ReferenceCalibrator::CalibrateSession(const std::string& session_dir) const {
  const Session session = Session::Open(session_dir, options_.pair_tolerance_ms);
  const SessionInfo& info = session.info();
  BoardSpec board;
  if (options_.board) {
    board = *options_.board;
  } else if (info.target) {
    try {
      board = BoardSpec::FromTarget(*info.target);
    } catch (const InputError& e) {
      throw InputError(session_dir + "/session.yaml: target: " + e.what());
    }
  } else {
    throw InputError(session_dir + "/session.yaml: no calibration `target` given; pass --board");
  }
  const bool stereo = session.num_cameras() >= 2 && !options_.single;
  std::vector<CameraImages> cameras(stereo ? 2 : 1);
  for (auto& c : cameras) {
    c.expected_width = info.width;
    c.expected_height = info.height;
  }
  if (stereo) {
    // Left and right of a pair share the left time stamp, so a frame is one board pose.
    for (const StereoPairFiles& p : session.Pairs()) {
      cameras[0].images.push_back({p.left_path, p.t_ns});
      cameras[1].images.push_back({p.right_path, p.t_ns});
    }
    if (cameras[0].images.empty())
      throw InputError(session_dir +
                       ": cam0 and cam1 have no images with matching time stamps "
                       "(pairing tolerance " +
                       session.PairToleranceText() + ")");
  } else {
    for (const ImageFrame& f : session.frames(0)) cameras[0].images.push_back({f.path, f.t_ns});
    if (cameras[0].images.empty()) throw InputError(session_dir + "/cam0/data.csv: no images");
  }
  return Calibrate(cameras, board, stereo ? info.baseline_m : std::nullopt, session_dir);
}

ReferenceCalibration ReferenceCalibrator::Calibrate(const std::vector<CameraImages>& cameras,
                                                    const BoardSpec& board,
                                                    std::optional<double> nominal_baseline_m,
                                                    const std::string& source) const {
  const Stopwatch total;
  board.Check();
  if (cameras.empty() || cameras.size() > 2)
    throw InputError("calibrate: needs images of 1 or 2 cameras");
  const int ncam = static_cast<int>(cameras.size());

  // --- detection (all cameras in one parallel pass) ---
  std::vector<ImageInput> all;
  for (const auto& c : cameras) all.insert(all.end(), c.images.begin(), c.images.end());
  if (options_.verbose)
    std::cerr << "calibrate: detecting " << board.ToString() << " in " << all.size() << " images ("
              << DetectorName(options_.detection.detector) << ")\n";
  const Stopwatch detection;
  const std::vector<ImageDetection> detections = DetectBoards(all, board, options_.detection);
  const double detection_seconds = detection.Seconds();
  std::vector<std::vector<ImageDetection>> per_camera(ncam);
  {
    size_t k = 0;
    for (int c = 0; c < ncam; ++c)
      for (size_t i = 0; i < cameras[c].images.size(); ++i)
        per_camera[c].push_back(detections[k++]);
  }
  int expected_size[2] = {cameras[0].expected_width, cameras[0].expected_height};
  ReferenceCalibration result =
      CalibrateDetections(per_camera, board, nominal_baseline_m, source, expected_size);
  result.calibration.info["timings_s"]["detection"] = detection_seconds;
  result.calibration.info["timings_s"]["total"] = total.Seconds();
  return result;
}

ReferenceCalibration ReferenceCalibrator::CalibrateDetections(
    const std::vector<std::vector<ImageDetection>>& per_camera, const BoardSpec& board,
    std::optional<double> nominal_baseline_m, const std::string& source,
    const int* expected_size) const {
  const Stopwatch total;
  SelectedDetections selected = SelectDetections(per_camera, board, expected_size, options_);
  nlohmann::json timings = nlohmann::json::object();
  Stopwatch phase;
  const ZhangSeed zhang = InitialiseWithZhang(selected.problem, options_.lens);
  timings["zhang_closed_form"] = phase.Lap();
  // mrcal's outlier rejection and its refit without the outliers run inside its solve
  // (BackendOptions::outlier_rejection, marking Observation::outlier); OpenCV has none.
  const Solution sol = SolveWithBackend(&selected.problem, zhang.seed, options_);
  timings["solve"] = phase.Lap();
  for (const std::string& s : sol.stage_order) timings[s] = sol.stage_seconds.at(s);
  const ResidualSummary residuals = SummariseResiduals(selected.problem, sol);
  CheckSolution(selected.problem, sol, residuals, nominal_baseline_m, options_);
  phase.Restart();
  const StateCovariance cov = ComputeCovariance(selected.problem, sol);
  timings["covariance"] = phase.Seconds();
  ReferenceCalibration result =
      AssembleResult(std::move(selected), zhang, sol, residuals, cov, source, options_);
  timings["total"] = total.Seconds();
  result.calibration.info["timings_s"] = timings;
  return result;
}

void WriteReferenceCalibration(const std::string& caldir, const ReferenceCalibration& result,
                               bool force) {
  WriteCalDir(caldir, result.calibration, force);
  WriteCornersVnl(caldir + "/corners.vnl", result.board, result.detections,
                  "board " + result.board.ToString() + ", detector " +
                      result.calibration.info.value("detector", std::string()));
}

}  // namespace stereocal::zhang
