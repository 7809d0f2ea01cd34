// The reference covariance uses the analytic Jacobian (CameraModel::Project's dq_dp and
// dq_dintrinsics chained with the rotations' derivatives): per corner it matches central
// differences, and the covariance matches the central-difference one it replaced.
#include "zhang/covariance.h"

#include <Eigen/Dense>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "core/timer.h"
#include "tests/test_util.h"
#include "tests/zhang/synthetic.h"
#include "zhang/problem.h"
#include "zhang/reference_calibrator.h"

using namespace stereocal;
using namespace stereocal::zhang;

namespace {

const BoardSpec kBoard = BoardSpec::Parse("chessboard:9x6:0.03");

CameraModel LeftCamera(LensModel lens) {
  std::vector<double> p = {802.0, 799.0, 322.5, 238.0, -0.21, 0.05, 0.0008, -0.0005, 0.01};
  if (lens == LensModel::kOpenCV8) p.insert(p.end(), {0.02, -0.01, 0.005});
  return CameraModel(lens, p, 640, 480);
}

CameraModel RightCamera() {
  return CameraModel(LensModel::kOpenCV5,
                     {805.0, 803.0, 317.0, 243.5, -0.19, 0.04, -0.0004, 0.0006, 0.0}, 640, 480);
}

Rigid3 RightFromLeft() {
  return Rigid3(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.1, 1, 0.05).normalized())),
      Eigen::Vector3d(-0.06, 0.002, 0.001));
}

// The covariance as reference_calibrator.cc computed it before the analytic Jacobian: each
// corner's Jacobian by central differences of the whole projection (step 1e-6 relative).
StateCovariance CentralDifferenceCovariance(const Problem& problem, const Solution& sol) {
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
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(JtJ);
  const Eigen::VectorXd ev = es.eigenvalues();
  const double tol = 1e-14 * std::max(1e-300, ev.maxCoeff());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(ev.size());
  for (int i = 0; i < ev.size(); ++i)
    if (ev[i] > tol) inv[i] = 1.0 / ev[i];
  const Eigen::MatrixXd Vk = es.eigenvectors().topRows(i_frames);
  out.covariance =
      out.noise_sigma_px * out.noise_sigma_px * (Vk * inv.asDiagonal() * Vk.transpose());
  return out;
}

// A stereo board problem with 0.3 px noise and its solution at the truth.
struct NoisyStereoProblem {
  Problem problem;
  Solution truth;
};

NoisyStereoProblem MakeNoisyStereoProblem(int views) {
  NoisyStereoProblem out;
  Problem& p = out.problem;
  p.board = kBoard;
  p.object_points = kBoard.ObjectPoints();
  p.num_cameras = 2;
  Solution& s = out.truth;
  s.camera[0] = LeftCamera(LensModel::kOpenCV5);
  s.camera[1] = RightCamera();
  s.right_from_left = RightFromLeft();
  const std::vector<Rigid3> left_from_board = test::BoardPoses(views, 0.75, kBoard, 5, 0.03);
  std::vector<Rigid3> right_from_board;
  for (const Rigid3& T : left_from_board) right_from_board.push_back(s.right_from_left * T);
  const std::vector<ImageDetection> dets[2] = {
      test::SyntheticDetections(s.camera[0], left_from_board, kBoard, 0.3, 1, "left"),
      test::SyntheticDetections(s.camera[1], right_from_board, kBoard, 0.3, 2, "right")};
  std::map<int64_t, int> frame_of_t;
  for (int c = 0; c < 2; ++c)
    for (const ImageDetection& d : dets[c])
      if (d.found) frame_of_t.emplace(d.t_ns, 0);
  for (auto& [t, f] : frame_of_t) {
    f = static_cast<int>(p.frame_t_ns.size());
    p.frame_t_ns.push_back(t);
    s.ref_from_board.push_back(left_from_board[t / 1000 - 1]);
  }
  for (int c = 0; c < 2; ++c)
    for (const ImageDetection& d : dets[c]) {
      if (!d.found) continue;
      Observation o;
      o.camera = c;
      o.frame = frame_of_t.at(d.t_ns);
      o.path = d.path;
      o.ids = d.ids;
      o.pixels = d.corners;
      o.outlier.assign(o.ids.size(), false);
      p.observations.push_back(std::move(o));
    }
  return out;
}

}  // namespace

TEST_CASE("Covariance: a corner's analytic Jacobian matches central differences", "[zhang]") {
  const Eigen::Vector3d X(0.12, 0.09, 0.001);
  double frame_rt[6];
  Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, -1, 0.2).normalized())),
         Eigen::Vector3d(-0.1, -0.05, 0.6))
      .ToRt(frame_rt);
  double extr_rt[6];
  RightFromLeft().ToRt(extr_rt);
  const double zero_rt[6] = {0, 0, 0, -0.06, 0, 0};  // rotation exactly 0: ceres' Taylor branch
  struct Case {
    CameraModel camera;
    int camera_index;
    const double* extr;
  };
  const Case cases[] = {{LeftCamera(LensModel::kOpenCV5), 0, extr_rt},
                        {LeftCamera(LensModel::kOpenCV8), 0, extr_rt},
                        {RightCamera(), 1, extr_rt},
                        {RightCamera(), 1, zero_rt}};
  for (const Case& c : cases) {
    const int n = static_cast<int>(c.camera.intrinsics.size());
    INFO("camera " << c.camera_index << ", " << n << " intrinsics, extrinsic rx " << c.extr[0]);
    Eigen::VectorXd x(n + 12);
    for (int i = 0; i < n; ++i) x[i] = c.camera.intrinsics[i];
    for (int i = 0; i < 6; ++i) x[n + i] = c.extr[i];
    for (int i = 0; i < 6; ++i) x[n + 6 + i] = frame_rt[i];
    const auto project = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      CameraModel cam = c.camera;
      for (int i = 0; i < n; ++i) cam.intrinsics[i] = v[i];
      Eigen::Vector3d p = Rigid3::FromRt(&v[n + 6]) * X;
      if (c.camera_index == 1) p = Rigid3::FromRt(&v[n]) * p;
      Eigen::Vector2d q;
      REQUIRE(cam.Project(p, &q));
      return q;
    };
    const Eigen::MatrixXd numeric = test::NumericJacobian(project, x);
    Eigen::Vector2d q;
    Eigen::Matrix<double, 2, Eigen::Dynamic> analytic;
    REQUIRE(CornerJacobian(c.camera, c.camera_index, c.extr, frame_rt, X, &q, &analytic));
    CHECK((q - project(x)).norm() < 1e-12);
    REQUIRE(analytic.cols() == n + 12);
    if (c.camera_index == 0) CHECK(analytic.middleCols(n, 6).norm() == 0.0);
    // Measured: 2e-11 of the largest entry (central differences' rounding with a 1e-6 step).
    CHECK((analytic - numeric).cwiseAbs().maxCoeff() < 1e-9 * numeric.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("Covariance: the analytic sigmas agree with the central-difference ones", "[zhang]") {
  const NoisyStereoProblem p = MakeNoisyStereoProblem(25);
  Stopwatch watch;
  const StateCovariance analytic = ComputeCovariance(p.problem, p.truth);
  const double analytic_seconds = watch.Lap();
  const StateCovariance numeric = CentralDifferenceCovariance(p.problem, p.truth);
  const double numeric_seconds = watch.Lap();
  INFO("analytic " << analytic_seconds << " s, central differences " << numeric_seconds << " s");
  CHECK(analytic.noise_sigma_px == Approx(numeric.noise_sigma_px).epsilon(1e-12));
  CHECK(analytic.noise_sigma_px == Approx(0.3).epsilon(0.1));
  REQUIRE(analytic.covariance.rows() == numeric.covariance.rows());
  REQUIRE(analytic.names.size() == static_cast<size_t>(analytic.covariance.rows()));
  double worst = 0;
  std::string worst_name;
  for (int i = 0; i < analytic.covariance.rows(); ++i) {
    const double sa = std::sqrt(analytic.covariance(i, i));
    const double sn = std::sqrt(numeric.covariance(i, i));
    REQUIRE(sn > 0);
    if (std::abs(sa / sn - 1) > worst) {
      worst = std::abs(sa / sn - 1);
      worst_name = analytic.names[i];
    }
  }
  INFO("largest relative sigma difference " << worst << " (" << worst_name << ")");
  // Measured 1.1e-5 (left.cx), for central-difference steps from 1e-7 to 1e-3 alike: the floor
  // of s^2 (J^T J)^-1 itself in double, not the steps' error (J^T J is ill-conditioned: summing
  // the same corners in reverse order moves this sigma by 3e-6).
  CHECK(worst < 1e-4);
  const double scale = numeric.covariance.cwiseAbs().maxCoeff();
  CHECK((analytic.covariance - numeric.covariance).cwiseAbs().maxCoeff() < 1e-4 * scale);
}
