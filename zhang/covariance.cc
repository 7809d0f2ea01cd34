// The reference calibration's state covariance, s^2 (J^T J)^-1 (reference_calibrator.h).
#include "zhang/covariance.h"

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/lens_models.h"
#include "zhang/reference_calibrator.h"

namespace stereocal::zhang {
namespace {

// Eigenvalues of J^T J below this fraction of the largest are at the rounding level of its sums:
// directions the data do not constrain, left out of the pseudo-inverse instead of inverted.
constexpr double kPseudoInverseTolerance = 1e-14;

// d(R(r) v) / dr for a Rodrigues vector r: forward-mode autodiff of ceres' rotation, exact also
// at r = 0.
Eigen::Matrix3d RotatedPointByRotation(const double* r, const Eigen::Vector3d& v) {
  using Jet3 = ceres::Jet<double, 3>;
  Jet3 rj[3], vj[3], out[3];
  for (int i = 0; i < 3; ++i) {
    rj[i] = Jet3(r[i], i);
    vj[i] = Jet3(v[i]);
  }
  ceres::AngleAxisRotatePoint(rj, vj, out);
  Eigen::Matrix3d d;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) d(i, j) = out[i].v[j];
  return d;
}

// d(T(rt) v) / d rt = [d(R v)/dr, I].
Eigen::Matrix<double, 3, 6> TransformedPointByRt(const double* rt, const Eigen::Vector3d& v) {
  Eigen::Matrix<double, 3, 6> d;
  d.leftCols<3>() = RotatedPointByRotation(rt, v);
  d.rightCols<3>().setIdentity();
  return d;
}

// Where each camera's, the extrinsics' and each frame's parameters sit in the state vector
// [intrinsics of each camera, right_from_left rt (stereo), frame rt..., board warp x2 y2 (when
// the solve freed it)].
struct StateLayout {
  int num_cameras = 1, num_intrinsics = 0, num_frames = 0;
  int extrinsics = 0;  // first column of right_from_left
  int frames = 0;      // first column of frame 0; also the size of the reported block
  int warp = -1;       // first column of the board warp; -1: held
  int size = 0;
  explicit StateLayout(const Problem& problem, const Solution& sol)
      : num_cameras(problem.num_cameras),
        num_intrinsics(static_cast<int>(sol.camera[0].intrinsics.size())),
        num_frames(static_cast<int>(problem.frame_t_ns.size())),
        extrinsics(num_cameras * num_intrinsics),
        frames(extrinsics + (num_cameras == 2 ? 6 : 0)),
        warp(sol.board_warp_solved ? frames + 6 * num_frames : -1),
        size(frames + 6 * num_frames + (sol.board_warp_solved ? 2 : 0)) {}
  // State column of each column of CornerJacobian, then of the two warp derivatives, for an
  // observation; -1: not in the state.
  std::vector<int> Columns(const Observation& o) const {
    const int n = num_intrinsics;
    std::vector<int> cols(n + 14);
    for (int i = 0; i < n; ++i) cols[i] = o.camera * n + i;
    for (int i = 0; i < 6; ++i) cols[n + i] = o.camera == 1 ? extrinsics + i : -1;
    for (int i = 0; i < 6; ++i) cols[n + 6 + i] = frames + 6 * o.frame + i;
    for (int i = 0; i < 2; ++i) cols[n + 12 + i] = warp < 0 ? -1 : warp + i;
    return cols;
  }
};

// CornerJacobian's columns plus dq / d(board warp x2, y2): the warp moves the board point along
// the board's z, so it acts through dq/dp_ref (the frame translation columns) and the frame's
// rotation.
Eigen::MatrixXd WithWarpColumns(const Problem& problem, int id, const double* frame_rt,
                                const Eigen::Matrix<double, 2, Eigen::Dynamic>& dq_dcorner) {
  Eigen::MatrixXd out(2, dq_dcorner.cols() + 2);
  out.leftCols(dq_dcorner.cols()) = dq_dcorner;
  const Eigen::Vector2d dq_dz =
      dq_dcorner.rightCols<3>() * Rigid3::FromRt(frame_rt).RotationMatrix().col(2);
  out.rightCols<2>() = dq_dz * BoardWarpBasis(problem, id).transpose();
  return out;
}

// J^T J of the inlier residuals, their squared sum and count (coordinates).
struct NormalEquations {
  Eigen::MatrixXd JtJ;
  double sum_r2 = 0;
  int m = 0;
};

NormalEquations AccumulateNormalEquations(const Problem& problem, const Solution& sol,
                                          const StateLayout& layout, const double* extr_rt,
                                          const std::vector<double>& frames_rt) {
  NormalEquations eq;
  eq.JtJ = Eigen::MatrixXd::Zero(layout.size, layout.size);
  Eigen::Matrix<double, 2, Eigen::Dynamic> Jl;
  for (const Observation& o : problem.observations) {
    const std::vector<int> cols = layout.Columns(o);
    const int nl = static_cast<int>(cols.size());
    for (size_t k = 0; k < o.ids.size(); ++k) {
      if (o.outlier[k]) continue;
      const Eigen::Vector3d X = WarpedBoardPoint(problem, o.ids[k], sol.board_warp);
      Eigen::Vector2d q0;
      if (!CornerJacobian(sol.camera[o.camera], o.camera, extr_rt, &frames_rt[6 * o.frame], X, &q0,
                          &Jl))
        continue;
      eq.sum_r2 += (q0 - o.pixels[k]).squaredNorm();
      eq.m += 2;
      const Eigen::MatrixXd J = WithWarpColumns(problem, o.ids[k], &frames_rt[6 * o.frame], Jl);
      const Eigen::MatrixXd JtJl = J.transpose() * J;
      for (int a = 0; a < nl; ++a) {
        if (cols[a] < 0) continue;
        for (int b = 0; b < nl; ++b)
          if (cols[b] >= 0) eq.JtJ(cols[a], cols[b]) += JtJl(a, b);
      }
    }
  }
  return eq;
}

// The top-left `keep` block of the pseudo-inverse of JtJ (the other states marginalised).
// Through the eigen decomposition: a gauge-free problem here, but a lens model that the data
// cannot constrain gives a near-singular J^T J, which must not produce NaNs.
Eigen::MatrixXd MarginalPseudoInverse(const Eigen::MatrixXd& JtJ, int keep) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(JtJ);
  const Eigen::VectorXd& ev = es.eigenvalues();
  // (a positive floor: an all-zero J^T J gives a zero covariance, not a division by zero)
  const double tol = kPseudoInverseTolerance * std::max(1e-300, ev.maxCoeff());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(ev.size());
  for (int i = 0; i < ev.size(); ++i)
    if (ev[i] > tol) inv[i] = 1.0 / ev[i];
  const Eigen::MatrixXd Vk = es.eigenvectors().topRows(keep);
  return Vk * inv.asDiagonal() * Vk.transpose();
}

}  // namespace

bool CornerJacobian(const CameraModel& camera, int camera_index, const double* extr_rt,
                    const double* frame_rt, const Eigen::Vector3d& board_point, Eigen::Vector2d* q,
                    Eigen::Matrix<double, 2, Eigen::Dynamic>* dq_dstate) {
  const int n = static_cast<int>(camera.intrinsics.size());
  const Eigen::Vector3d p_ref = Rigid3::FromRt(frame_rt) * board_point;
  Eigen::Vector3d p_cam = p_ref;
  Eigen::Matrix<double, 3, 6> dp_dextr = Eigen::Matrix<double, 3, 6>::Zero();
  Eigen::Matrix<double, 3, 6> dp_dframe = TransformedPointByRt(frame_rt, board_point);
  if (camera_index == 1) {
    const Rigid3 right_from_left = Rigid3::FromRt(extr_rt);
    p_cam = right_from_left * p_ref;
    dp_dextr = TransformedPointByRt(extr_rt, p_ref);
    dp_dframe = right_from_left.RotationMatrix() * dp_dframe;
  }
  Eigen::Matrix<double, 2, 3> dq_dp;
  Eigen::Matrix<double, 2, Eigen::Dynamic> dq_dintrinsics;
  if (!camera.Project(p_cam, q, &dq_dp, &dq_dintrinsics)) return false;
  dq_dstate->resize(2, n + 12);
  dq_dstate->leftCols(n) = dq_dintrinsics;
  dq_dstate->middleCols(n, 6) = dq_dp * dp_dextr;
  dq_dstate->rightCols(6) = dq_dp * dp_dframe;
  return true;
}

namespace {

// The solution's state as the Jacobians take it, its normal equations and the noise estimate.
struct Linearisation {
  StateLayout layout;
  std::vector<double> frames_rt;
  double extr_rt[6] = {0, 0, 0, 0, 0, 0};
  NormalEquations eq;
  double noise_sigma_px = 0;
  Linearisation(const Problem& problem, const Solution& sol) : layout(problem, sol) {
    frames_rt.resize(6 * layout.num_frames);
    for (int f = 0; f < layout.num_frames; ++f) sol.ref_from_board[f].ToRt(&frames_rt[6 * f]);
    if (layout.num_cameras == 2) sol.right_from_left.ToRt(extr_rt);
    eq = AccumulateNormalEquations(problem, sol, layout, extr_rt, frames_rt);
    noise_sigma_px = eq.m > layout.size ? std::sqrt(eq.sum_r2 / (eq.m - layout.size)) : 0.0;
  }
  // s^2 (J^T J)^-1, its top-left `keep` block.
  Eigen::MatrixXd Covariance(int keep) const {
    return noise_sigma_px * noise_sigma_px * MarginalPseudoInverse(eq.JtJ, keep);
  }
};

// d(T(rt) x) / d rt for a point (finite) or d(R(r) x) / d rt for a direction (translation
// columns zero).
Eigen::Matrix<double, 3, 6> MovedByRt(const double* rt, const Eigen::Vector3d& x, bool finite) {
  if (finite) return TransformedPointByRt(rt, x);
  Eigen::Matrix<double, 3, 6> d = Eigen::Matrix<double, 3, 6>::Zero();
  d.leftCols<3>() = RotatedPointByRotation(rt, x);
  return d;
}

// x in the frame of rt_to (x_to = T(rt_to) x_from): T^-1 x for a point, R^T x for a direction.
Eigen::Vector3d InverseMoved(const double* rt_to, const Eigen::Vector3d& x, bool finite) {
  const Rigid3 T = Rigid3::FromRt(rt_to);
  return finite ? T.Inverse() * x : T.RotationMatrix().transpose() * x;
}

// d p_ref / d frames: the point held in each frame's board coordinates, carried back through
// that frame, averaged over the frames (mrcal's mean-frames reference).
void AddFrameColumns(const Linearisation& lin, const Eigen::Vector3d& p_ref, bool finite,
                     const Eigen::Matrix<double, 2, 3>& dq_dpref, Eigen::MatrixXd* dq_dstate) {
  const StateLayout& layout = lin.layout;
  for (int f = 0; f < layout.num_frames; ++f) {
    const double* rt = &lin.frames_rt[6 * f];
    const Eigen::Vector3d p_board = InverseMoved(rt, p_ref, finite);
    dq_dstate->middleCols(layout.frames + 6 * f, 6) =
        dq_dpref * MovedByRt(rt, p_board, finite) / layout.num_frames;
  }
}

// dq / dstate of one query (2 x state size); false for a pixel outside the lens model's domain.
bool ProjectionJacobian(const Solution& sol, const Linearisation& lin, const ProjectionQuery& query,
                        Eigen::MatrixXd* J) {
  const CameraModel& camera = sol.camera[query.camera];
  const bool finite = std::isfinite(query.range_m);
  Eigen::Vector3d v;
  if (!camera.Unproject(query.pixel, &v)) return false;
  const Eigen::Vector3d p_cam = finite ? Eigen::Vector3d(v.normalized() * query.range_m) : v;
  Eigen::Vector2d q;
  Eigen::Matrix<double, 2, 3> dq_dpcam;
  Eigen::Matrix<double, 2, Eigen::Dynamic> dq_dintrinsics;
  if (!camera.Project(p_cam, &q, &dq_dpcam, &dq_dintrinsics)) return false;
  const StateLayout& layout = lin.layout;
  Eigen::MatrixXd& dq_dstate = *J;
  dq_dstate = Eigen::MatrixXd::Zero(2, layout.size);
  dq_dstate.middleCols(query.camera * layout.num_intrinsics, layout.num_intrinsics) =
      dq_dintrinsics;
  Eigen::Vector3d p_ref = p_cam;
  Eigen::Matrix<double, 2, 3> dq_dpref = dq_dpcam;
  if (query.camera == 1) {
    p_ref = InverseMoved(lin.extr_rt, p_cam, finite);
    dq_dstate.middleCols(layout.extrinsics, 6) = dq_dpcam * MovedByRt(lin.extr_rt, p_ref, finite);
    dq_dpref = dq_dpcam * Rigid3::FromRt(lin.extr_rt).RotationMatrix();
  }
  AddFrameColumns(lin, p_ref, finite, dq_dpref, &dq_dstate);
  return true;
}

}  // namespace

StateCovariance ComputeCovariance(const Problem& problem, const Solution& sol) {
  const Linearisation lin(problem, sol);
  const StateLayout& layout = lin.layout;
  StateCovariance out;
  out.noise_sigma_px = lin.noise_sigma_px;
  out.covariance = lin.Covariance(layout.frames);
  out.values.resize(layout.frames);
  const int n = layout.num_intrinsics;
  for (int c = 0; c < layout.num_cameras; ++c) {
    for (int i = 0; i < n; ++i) {
      out.names.push_back((c == 0 ? "left." : "right.") +
                          std::string(IntrinsicName(sol.camera[c].lens, i)));
      out.values[c * n + i] = sol.camera[c].intrinsics[i];
    }
  }
  if (layout.num_cameras == 2) {
    const char* en[6] = {"rx", "ry", "rz", "tx", "ty", "tz"};
    for (int i = 0; i < 6; ++i) {
      out.names.push_back(std::string("right_from_left.") + en[i]);
      out.values[layout.extrinsics + i] = lin.extr_rt[i];
    }
  }
  return out;
}

std::vector<Eigen::Matrix2d> ProjectionCovarianceOrNan(const Problem& problem, const Solution& sol,
                                                       const std::vector<ProjectionQuery>& queries,
                                                       double* noise_sigma_px) {
  const Linearisation lin(problem, sol);
  if (noise_sigma_px) *noise_sigma_px = lin.noise_sigma_px;
  const Eigen::MatrixXd covariance = lin.Covariance(lin.layout.size);
  std::vector<Eigen::Matrix2d> out;
  for (const ProjectionQuery& query : queries) {
    if (query.camera < 0 || query.camera >= problem.num_cameras)
      throw InputError("projection uncertainty: camera " + std::to_string(query.camera) +
                       " is not in this calibration");
    if (!(query.range_m > 0))
      throw InputError("projection uncertainty: range must be > 0 (or infinite), not " +
                       std::to_string(query.range_m));
    Eigen::MatrixXd J;
    if (!ProjectionJacobian(sol, lin, query, &J)) {
      out.push_back(Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN()));
      continue;
    }
    out.push_back(J * covariance * J.transpose());
  }
  return out;
}

std::vector<Eigen::Matrix2d> ProjectionCovariance(const Problem& problem, const Solution& sol,
                                                  const std::vector<ProjectionQuery>& queries) {
  std::vector<Eigen::Matrix2d> out = ProjectionCovarianceOrNan(problem, sol, queries);
  for (size_t k = 0; k < out.size(); ++k)
    if (std::isnan(out[k](0, 0)))
      throw InputError("projection uncertainty: pixel (" + std::to_string(queries[k].pixel.x()) +
                       ", " + std::to_string(queries[k].pixel.y()) +
                       ") is outside the lens model's domain");
  return out;
}

double WorstDirectionStdev(const Eigen::Matrix2d& c) {
  // Larger eigenvalue of [[a b] [b d]]: (a + d) / 2 + sqrt(((a - d) / 2)^2 + b^2).
  const double half_trace = (c(0, 0) + c(1, 1)) / 2, half_diff = (c(0, 0) - c(1, 1)) / 2;
  const double b = (c(0, 1) + c(1, 0)) / 2;
  return std::sqrt(std::max(0.0, half_trace + std::hypot(half_diff, b)));
}

}  // namespace stereocal::zhang
