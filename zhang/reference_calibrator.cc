#include "zhang/reference_calibrator.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/session.h"
#include "core/version.h"
#include "zhang/zhang_init.h"

namespace stereocal::zhang {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string ListPaths(const std::vector<std::string>& paths, size_t max_items = 40) {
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
Rigid3 RobustStereoSeed(std::vector<Rigid3> poses) {
  if (poses.size() < 3) return AverageRigid(poses);
  Eigen::Vector3d med;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    for (const auto& p : poses) v.push_back(p.translation[a]);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    med[a] = v[v.size() / 2];
  }
  std::vector<Rigid3> kept;
  for (const auto& p : poses)
    if ((p.translation - med).norm() <= 0.1 * med.norm() + 1e-9) kept.push_back(p);
  return AverageRigid(kept.empty() ? poses : kept);
}

void ResidualStats(const Problem& problem, const Solution& sol, nlohmann::json* per_view,
                   double* rms, double* max_err, int* points, int* outliers) {
  double sum = 0;
  *max_err = 0;
  *points = 0;
  *outliers = 0;
  *per_view = nlohmann::json::array();
  for (const Observation& o : problem.observations) {
    double s = 0;
    int n = 0, out = 0;
    for (size_t i = 0; i < o.ids.size(); ++i) {
      if (o.outlier[i]) {
        ++out;
        continue;
      }
      Eigen::Vector2d q;
      if (!ProjectObservation(problem, sol, o, o.ids[i], &q)) {
        ++out;
        continue;
      }
      const double e2 = (q - o.pixels[i]).squaredNorm();
      s += e2;
      ++n;
      *max_err = std::max(*max_err, std::sqrt(e2));
    }
    sum += s;
    *points += n;
    *outliers += out;
    per_view->push_back({{"path", o.path},
                         {"camera", o.camera},
                         {"frame", o.frame},
                         {"t_ns", problem.frame_t_ns[o.frame]},
                         {"points", n},
                         {"outliers", out},
                         {"rms_px", n ? std::sqrt(s / n) : 0.0}});
  }
  *rms = *points ? std::sqrt(sum / *points) : 0.0;
}

nlohmann::json CameraJson(const CameraModel& c) {
  nlohmann::json j;
  j["lens_model"] = LensModelName(c.lens);
  j["image_size"] = {c.width, c.height};
  for (size_t i = 0; i < c.intrinsics.size(); ++i) j[IntrinsicName(static_cast<int>(i))] = c.intrinsics[i];
  return j;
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
    throw InputError(session_dir +
                     "/session.yaml: no calibration `target` given; pass --board");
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
  const auto t_total = Clock::now();
  board.Check();
  if (cameras.empty() || cameras.size() > 2)
    throw InputError("calibrate: needs images of 1 or 2 cameras");
  const int ncam = static_cast<int>(cameras.size());

  // --- detection (all cameras in one parallel pass) ---
  std::vector<ImageInput> all;
  for (const auto& c : cameras) all.insert(all.end(), c.images.begin(), c.images.end());
  if (options_.verbose)
    std::cerr << "calibrate: detecting " << board.ToString() << " in " << all.size()
              << " images (" << DetectorName(options_.detection.detector) << ")\n";
  auto t0 = Clock::now();
  const std::vector<ImageDetection> detections = DetectBoards(all, board, options_.detection);
  const double detection_seconds = Seconds(t0);
  std::vector<std::vector<ImageDetection>> per_camera(ncam);
  {
    size_t k = 0;
    for (int c = 0; c < ncam; ++c)
      for (size_t i = 0; i < cameras[c].images.size(); ++i) per_camera[c].push_back(detections[k++]);
  }
  int expected_size[2] = {cameras[0].expected_width, cameras[0].expected_height};
  ReferenceCalibration result =
      CalibrateDetections(per_camera, board, nominal_baseline_m, source, expected_size);
  result.calibration.info["timings_s"]["detection"] = detection_seconds;
  result.calibration.info["timings_s"]["total"] = Seconds(t_total);
  return result;
}

ReferenceCalibration ReferenceCalibrator::CalibrateDetections(
    const std::vector<std::vector<ImageDetection>>& per_camera, const BoardSpec& board,
    std::optional<double> nominal_baseline_m, const std::string& source,
    const int* expected_size) const {
  const auto t_total = Clock::now();
  auto t0 = Clock::now();
  board.Check();
  if (per_camera.empty() || per_camera.size() > 2)
    throw InputError("calibrate: needs images of 1 or 2 cameras");
  for (const auto& c : per_camera)
    if (c.empty()) throw InputError("calibrate: a camera has no images");
  const int ncam = static_cast<int>(per_camera.size());
  nlohmann::json timings = nlohmann::json::object();
  ReferenceCalibration result;
  result.board = board;
  std::vector<std::vector<ImageDetection>> cams = per_camera;
  if (ncam == 2 && board.type == BoardSpec::Type::kChessboard) {
    // A chessboard's corners may come in either of two orders (180 degrees apart) and a stereo
    // solve shares the board pose between the cameras: make the right image's order agree with
    // the left's. Both cameras see the board with nearly the same in-plane rotation, so the
    // first-to-last corner directions must point the same way.
    std::map<int64_t, const ImageDetection*> left_at;
    for (const ImageDetection& d : cams[0])
      if (d.found) left_at[d.t_ns] = &d;
    for (ImageDetection& d : cams[1]) {
      const auto it = left_at.find(d.t_ns);
      if (!d.found || it == left_at.end()) continue;
      const Eigen::Vector2d dl = it->second->corners.back() - it->second->corners.front();
      const Eigen::Vector2d dr = d.corners.back() - d.corners.front();
      if (dl.dot(dr) < 0) std::reverse(d.corners.begin(), d.corners.end());
    }
  }
  std::vector<ImageDetection> detections;
  for (const auto& c : cams) detections.insert(detections.end(), c.begin(), c.end());
  result.detections = detections;

  // --- input checks: image sizes, boards found ---
  std::vector<const ImageDetection*> dets[2];
  for (int c = 0; c < ncam; ++c)
    for (const ImageDetection& d : cams[c]) dets[c].push_back(&d);
  Problem problem;
  problem.board = board;
  problem.object_points = board.ObjectPoints();
  problem.num_cameras = ncam;
  std::vector<std::string> without_board;
  for (int c = 0; c < ncam; ++c) {
    const ImageDetection& first = *dets[c].front();
    const int ew = expected_size ? expected_size[0] : 0, eh = expected_size ? expected_size[1] : 0;
    for (const ImageDetection* d : dets[c]) {
      if (d->width != first.width || d->height != first.height)
        throw InputError(d->path + ": image size " + std::to_string(d->width) + "x" +
                         std::to_string(d->height) + " differs from " +
                         std::to_string(first.width) + "x" + std::to_string(first.height) +
                         " of " + first.path + " (mixed image sizes in one camera)");
      if (ew > 0 && eh > 0 && (d->width != ew || d->height != eh))
        throw InputError(d->path + ": image size " + std::to_string(d->width) + "x" +
                         std::to_string(d->height) + " differs from session.yaml's " +
                         std::to_string(ew) + "x" + std::to_string(eh));
      if (!d->found) without_board.push_back(d->path);
    }
    problem.width[c] = first.width;
    problem.height[c] = first.height;
  }
  if (without_board.size() == detections.size())
    throw InputError("no " + board.ToString() + " board found in any of the " +
                     std::to_string(detections.size()) + " images (" +
                     DetectorName(options_.detection.detector) +
                     " detector; check --board):" + ListPaths(without_board));

  // Frames: one per distinct time stamp that shows the board in some camera.
  std::map<int64_t, int> frame_of_t;
  for (int c = 0; c < ncam; ++c)
    for (const ImageDetection* d : dets[c])
      if (d->found) frame_of_t.emplace(d->t_ns, 0);
  for (auto& [t, f] : frame_of_t) {
    f = static_cast<int>(problem.frame_t_ns.size());
    problem.frame_t_ns.push_back(t);
  }
  for (int c = 0; c < ncam; ++c) {
    int views = 0;
    std::set<int64_t> seen;
    for (const ImageDetection* d : dets[c]) {
      if (!d->found) continue;
      if (!seen.insert(d->t_ns).second)
        throw InputError(d->path + ": two images of cam" + std::to_string(c) +
                         " with the same time stamp " + std::to_string(d->t_ns));
      Observation o;
      o.camera = c;
      o.frame = frame_of_t.at(d->t_ns);
      o.path = d->path;
      o.ids = d->ids;
      o.pixels = d->corners;
      o.outlier.assign(o.ids.size(), false);
      problem.observations.push_back(std::move(o));
      ++views;
    }
    if (views < options_.min_views) {
      std::vector<std::string> missing;
      for (const ImageDetection* d : dets[c])
        if (!d->found) missing.push_back(d->path);
      throw InputError("cam" + std::to_string(c) + ": only " + std::to_string(views) + " of " +
                       std::to_string(dets[c].size()) + " images show the board " +
                       board.ToString() + "; at least " + std::to_string(options_.min_views) +
                       " usable views are needed. Images without the board:" +
                       ListPaths(missing));
    }
  }

  // --- Zhang's closed form per camera ---
  t0 = Clock::now();
  Solution seed;
  seed.ref_from_board.assign(problem.frame_t_ns.size(), Rigid3());
  std::vector<std::map<int, Rigid3>> cam_from_board(ncam);
  nlohmann::json zhang_json = nlohmann::json::object();
  for (int c = 0; c < ncam; ++c) {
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
    std::vector<double> p(NumIntrinsics(options_.lens), 0.0);
    p[0] = z->K(0, 0);
    p[1] = z->K(1, 1);
    p[2] = z->K(0, 2);
    p[3] = z->K(1, 2);
    if (options_.lens != LensModel::kPinhole) {
      // A wild linear k1 k2 (few or poorly spread views) is a worse seed than none.
      const bool sane = std::abs(z->k1) < 2.0 && std::abs(z->k2) < 5.0;
      p[4] = sane ? z->k1 : 0.0;
      p[5] = sane ? z->k2 : 0.0;
    }
    seed.camera[c] = CameraModel(options_.lens, p, problem.width[c], problem.height[c]);
    for (size_t v = 0; v < frames.size(); ++v) cam_from_board[c][frames[v]] = z->cam_from_board[v];
    zhang_json["cam" + std::to_string(c)] = {{"fx", p[0]}, {"fy", p[1]}, {"cx", p[2]},
                                             {"cy", p[3]}, {"k1", z->k1}, {"k2", z->k2}};
  }
  if (ncam == 2) {
    std::vector<Rigid3> rel;
    for (const auto& [f, T0] : cam_from_board[0]) {
      const auto it = cam_from_board[1].find(f);
      if (it != cam_from_board[1].end()) rel.push_back(it->second * T0.Inverse());
    }
    if (rel.size() < 1)
      throw InputError("stereo: no frame where both cameras see the board; cannot relate them");
    seed.right_from_left = RobustStereoSeed(rel);
  }
  for (size_t f = 0; f < problem.frame_t_ns.size(); ++f) {
    const int fi = static_cast<int>(f);
    if (cam_from_board[0].count(fi)) {
      seed.ref_from_board[f] = cam_from_board[0].at(fi);
    } else {
      seed.ref_from_board[f] = seed.right_from_left.Inverse() * cam_from_board[1].at(fi);
    }
  }
  if (ncam == 1) seed.camera[1] = seed.camera[0];
  timings["zhang_closed_form"] = Seconds(t0);

  // --- refinement ---
  BackendOptions bopt;
  bopt.lens = options_.lens;
  bopt.outlier_rejection = options_.outlier_rejection;
  bopt.optimize_board_warp = options_.optimize_board_warp;
  bopt.opencv_fix_intrinsics_in_stereo = options_.opencv_fix_intrinsics_in_stereo;
  bopt.radial_only = options_.radial_only;
  t0 = Clock::now();
  Solution sol = options_.backend == Backend::kMrcal ? SolveMrcal(&problem, seed, bopt)
                                                     : SolveOpenCv(&problem, seed, bopt);
  timings["solve"] = Seconds(t0);
  for (const std::string& s : sol.stage_order) timings[s] = sol.stage_seconds.at(s);

  // --- residuals, convergence, covariance ---
  nlohmann::json per_view;
  double rms = 0, max_err = 0;
  int points = 0, outliers = 0;
  ResidualStats(problem, sol, &per_view, &rms, &max_err, &points, &outliers);
  if (!std::isfinite(rms) || rms > options_.max_rms_px || points == 0)
    throw RuntimeFailure("the " + BackendName(options_.backend) +
                         " solve did not converge to a calibration: RMS reprojection error " +
                         std::to_string(rms) + " px > " + std::to_string(options_.max_rms_px) +
                         " px (wrong board spec, bad detections or a lens model that does not fit)");
  for (int c = 0; c < ncam; ++c) {
    try {
      sol.camera[c].Check();
    } catch (const std::exception& e) {
      throw RuntimeFailure("cam" + std::to_string(c) + ": solve gave an invalid camera: " +
                           e.what());
    }
  }
  if (ncam == 2 && nominal_baseline_m && *nominal_baseline_m > 0) {
    const double b = sol.right_from_left.translation.norm();
    if (std::abs(b - *nominal_baseline_m) > options_.max_baseline_mismatch * *nominal_baseline_m)
      throw InputError("board " + board.ToString() + " does not match the images: the solved " +
                       "baseline is " + std::to_string(b) + " m but session.yaml says " +
                       std::to_string(*nominal_baseline_m) + " m (wrong square size?)");
  }
  t0 = Clock::now();
  const StateCovariance cov = ComputeCovariance(problem, sol);
  timings["covariance"] = Seconds(t0);

  // --- result ---
  Calibration& cal = result.calibration;
  cal.rig.left = sol.camera[0];
  cal.rig.right = ncam == 2 ? sol.camera[1] : sol.camera[0];
  cal.rig.right_from_left = ncam == 2 ? sol.right_from_left : Rigid3();
  cal.has_right = ncam == 2;

  nlohmann::json& j = cal.info;
  j["format"] = "stereocal-calibration/1";
  j["method"] = "reference: board detection, Zhang closed form (Zhang 2000), " +
                BackendName(options_.backend) + " refinement";
  j["backend"] = BackendName(options_.backend);
  j["lens_model"] = LensModelName(options_.lens);
  j["radial_only"] = options_.radial_only;
  j["cameras"] = ncam;
  j["board"] = board.ToString();
  j["detector"] = board.type == BoardSpec::Type::kChessboard
                      ? std::string(options_.detection.detector == Detector::kSectorBased
                                        ? "opencv findChessboardCornersSB + cornerSubPix"
                                        : "opencv findChessboardCorners + cornerSubPix") +
                            (EffectiveRefinement(options_.detection.detector,
                                                 options_.detection.refinement) == Refinement::kSaddle
                                 ? " + saddle model fit"
                                 : "")
                      : std::string("libapriltag");
  j["session"] = source;
  j["software_version"] = SoftwareVersion();
  j["software_git"] = SoftwareGit();
  j["left"] = CameraJson(sol.camera[0]);
  if (ncam == 2) {
    double rt[6];
    sol.right_from_left.ToRt(rt);
    j["right"] = CameraJson(sol.camera[1]);
    j["right_from_left"] = {{"rt", std::vector<double>(rt, rt + 6)},
                            {"baseline_m", sol.right_from_left.translation.norm()}};
  }
  j["zhang_seed"] = zhang_json;
  j["board_warp_m"] = {sol.board_warp[0], sol.board_warp[1]};
  nlohmann::json state;
  state["names"] = cov.names;
  state["values"] = std::vector<double>(cov.values.data(), cov.values.data() + cov.values.size());
  std::vector<double> sigma;
  std::vector<std::vector<double>> covariance;
  for (int r = 0; r < cov.covariance.rows(); ++r) {
    sigma.push_back(std::sqrt(std::max(0.0, cov.covariance(r, r))));
    covariance.emplace_back(cov.covariance.row(r).data(),
                            cov.covariance.row(r).data() + cov.covariance.cols());
  }
  // row() of a column-major matrix is strided: copy element-wise instead.
  for (int r = 0; r < cov.covariance.rows(); ++r)
    for (int c = 0; c < cov.covariance.cols(); ++c) covariance[r][c] = cov.covariance(r, c);
  state["sigma"] = sigma;
  state["covariance"] = covariance;
  state["covariance_note"] =
      "s^2 (J^T J)^-1 over intrinsics, right_from_left (rt: Rodrigues rx ry rz, translation "
      "tx ty tz, metres) and the frame poses (marginalised); board warp held fixed; "
      "s = noise_sigma_px";
  j["state"] = state;
  j["residuals"] = {{"rms_px", rms},
                    {"rms_px_definition",
                     "sqrt(mean |q_obs - q|^2) over inlier corners (OpenCV's definition); "
                     "backend_rms_px is the backend's own figure (mrcal: sqrt(|x|^2 / "
                     "measurements), per coordinate and including regularisation terms)"},
                    {"rms_per_coordinate_px", rms / std::sqrt(2.0)},
                    {"backend_rms_px", sol.backend_rms_px},
                    {"max_px", max_err},
                    {"noise_sigma_px", cov.noise_sigma_px},
                    {"points", points},
                    {"outliers", outliers}};
  j["per_view"] = per_view;
  j["backend_info"] = sol.backend_info;
  int used = 0;
  for (const auto& d : detections) used += d.found ? 1 : 0;
  j["images"] = {{"total", detections.size()},
                 {"used", used},
                 {"rejected", without_board},
                 {"frames", problem.frame_t_ns.size()}};
  timings["total"] = Seconds(t_total);
  j["timings_s"] = timings;
  return result;
}

void WriteReferenceCalibration(const std::string& caldir, const ReferenceCalibration& result,
                               bool force) {
  WriteCalDir(caldir, result.calibration, force);
  WriteCornersVnl(caldir + "/corners.vnl", result.board, result.detections,
                  "board " + result.board.ToString() + ", detector " +
                      result.calibration.info.value("detector", std::string()));
}

StateCovariance ComputeCovariance(const Problem& problem, const Solution& sol) {
  const int ncam = problem.num_cameras;
  const int n = static_cast<int>(sol.camera[0].intrinsics.size());
  const int nframes = static_cast<int>(problem.frame_t_ns.size());
  const int i_extr = ncam * n;
  const int i_frames = i_extr + (ncam == 2 ? 6 : 0);
  const int nstate = i_frames + 6 * nframes;

  std::vector<double> frames_rt(6 * nframes);
  for (int f = 0; f < nframes; ++f) sol.ref_from_board[f].ToRt(&frames_rt[6 * f]);
  double extr_rt[6] = {0, 0, 0, 0, 0, 0};
  if (ncam == 2) sol.right_from_left.ToRt(extr_rt);

  Eigen::MatrixXd JtJ = Eigen::MatrixXd::Zero(nstate, nstate);
  double sum_r2 = 0;
  int m = 0;
  // Local parameter vector of one observation: [intrinsics (n), extrinsics (6), frame (6)].
  const int nl = n + 12;
  std::vector<double> local(nl);
  Eigen::MatrixXd Jl(2, nl);
  for (const Observation& o : problem.observations) {
    std::vector<int> cols(nl);
    for (int i = 0; i < n; ++i) cols[i] = o.camera * n + i;
    for (int i = 0; i < 6; ++i) cols[n + i] = o.camera == 1 ? i_extr + i : -1;
    for (int i = 0; i < 6; ++i) cols[n + 6 + i] = i_frames + 6 * o.frame + i;
    for (size_t k = 0; k < o.ids.size(); ++k) {
      if (o.outlier[k]) continue;
      const Eigen::Vector3d X = WarpedBoardPoint(problem, o.ids[k], sol.board_warp);
      auto project = [&](const std::vector<double>& p, Eigen::Vector2d* q) {
        CameraModel cam = sol.camera[o.camera];
        std::copy(p.begin(), p.begin() + n, cam.intrinsics.begin());
        Eigen::Vector3d x = Rigid3::FromRt(&p[n + 6]) * X;
        if (o.camera == 1) x = Rigid3::FromRt(&p[n]) * x;
        return cam.Project(x, q);
      };
      std::copy(sol.camera[o.camera].intrinsics.begin(), sol.camera[o.camera].intrinsics.end(),
                local.begin());
      std::copy(extr_rt, extr_rt + 6, local.begin() + n);
      std::copy(&frames_rt[6 * o.frame], &frames_rt[6 * o.frame] + 6, local.begin() + n + 6);
      Eigen::Vector2d q0;
      if (!project(local, &q0)) continue;
      bool ok = true;
      for (int i = 0; i < nl && ok; ++i) {
        if (cols[i] < 0) {
          Jl.col(i).setZero();
          continue;
        }
        // Central differences: the lens Jacobians are tested in core; here only their sum.
        const double h = 1e-6 * std::max(1.0, std::abs(local[i]));
        std::vector<double> lp = local, lm = local;
        lp[i] += h;
        lm[i] -= h;
        Eigen::Vector2d qp, qm;
        ok = project(lp, &qp) && project(lm, &qm);
        if (ok) Jl.col(i) = (qp - qm) / (2 * h);
      }
      if (!ok) continue;
      sum_r2 += (q0 - o.pixels[k]).squaredNorm();
      m += 2;
      const Eigen::MatrixXd JtJl = Jl.transpose() * Jl;
      for (int a = 0; a < nl; ++a) {
        if (cols[a] < 0) continue;
        for (int b = 0; b < nl; ++b)
          if (cols[b] >= 0) JtJ(cols[a], cols[b]) += JtJl(a, b);
      }
    }
  }
  StateCovariance out;
  out.noise_sigma_px = m > nstate ? std::sqrt(sum_r2 / (m - nstate)) : 0.0;
  const int nkeep = i_frames;
  // Pseudo-inverse through the eigen decomposition: a gauge-free problem here, but a lens model
  // that the data cannot constrain gives a near-singular J^T J, which must not produce NaNs.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(JtJ);
  const Eigen::VectorXd ev = es.eigenvalues();
  const double tol = 1e-14 * std::max(1e-300, ev.maxCoeff());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(ev.size());
  for (int i = 0; i < ev.size(); ++i)
    if (ev[i] > tol) inv[i] = 1.0 / ev[i];
  const Eigen::MatrixXd V = es.eigenvectors().leftCols(nstate);
  const Eigen::MatrixXd Vk = V.topRows(nkeep);
  out.covariance = out.noise_sigma_px * out.noise_sigma_px * (Vk * inv.asDiagonal() * Vk.transpose());
  out.values.resize(nkeep);
  for (int c = 0; c < ncam; ++c) {
    for (int i = 0; i < n; ++i) {
      out.names.push_back((c == 0 ? "left." : "right.") + std::string(IntrinsicName(i)));
      out.values[c * n + i] = sol.camera[c].intrinsics[i];
    }
  }
  if (ncam == 2) {
    const char* en[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
    for (int i = 0; i < 6; ++i) {
      out.names.push_back(std::string("right_from_left.") + en[i]);
      out.values[i_extr + i] = extr_rt[i];
    }
  }
  return out;
}

}  // namespace stereocal::zhang
