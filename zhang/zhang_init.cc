#include "zhang/zhang_init.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>

namespace stereocal::zhang {
namespace {

// Ratio of the 8th to the 1st singular value of the DLT system below which the points do not fix
// a homography (collinear up to rounding).
constexpr double kMinDltSingularRatio = 1e-12;
// |H(2,2)| below this leaves H / H(2,2) without a finite scale.
constexpr double kMinHomographyScale = 1e-300;

// Hartley normalisation: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d NormalisingTransform(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& x : p) c += x;
  c /= static_cast<double>(p.size());
  double d = 0;
  for (const auto& x : p) d += (x - c).norm();
  d /= static_cast<double>(p.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

// Zhang's v_ij (eq. 8) for homography columns i, j.
Eigen::Matrix<double, 1, 6> Vij(const Eigen::Matrix3d& H, int i, int j) {
  const Eigen::Vector3d hi = H.col(i), hj = H.col(j);
  Eigen::Matrix<double, 1, 6> v;
  v << hi[0] * hj[0], hi[0] * hj[1] + hi[1] * hj[0], hi[1] * hj[1], hi[2] * hj[0] + hi[0] * hj[2],
      hi[2] * hj[1] + hi[1] * hj[2], hi[2] * hj[2];
  return v;
}

}  // namespace

std::optional<Eigen::Matrix3d> FitHomography(const std::vector<Eigen::Vector2d>& from,
                                             const std::vector<Eigen::Vector2d>& to) {
  const int n = static_cast<int>(from.size());
  if (n < 4 || to.size() != from.size()) return std::nullopt;
  const Eigen::Matrix3d Tf = NormalisingTransform(from), Tt = NormalisingTransform(to);
  Eigen::MatrixXd A(2 * n, 9);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d a = Tf * from[k].homogeneous();
    const Eigen::Vector3d b = Tt * to[k].homogeneous();
    const double u = b.x() / b.z(), v = b.y() / b.z();
    A.row(2 * k) << -a.x(), -a.y(), -a.z(), 0, 0, 0, u * a.x(), u * a.y(), u * a.z();
    A.row(2 * k + 1) << 0, 0, 0, -a.x(), -a.y(), -a.z(), v * a.x(), v * a.y(), v * a.z();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  if (svd.singularValues()[7] < kMinDltSingularRatio * svd.singularValues()[0]) return std::nullopt;
  Eigen::Matrix3d Hn;
  Hn << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8];
  Eigen::Matrix3d H = Tt.inverse() * Hn * Tf;
  if (!H.allFinite() || std::abs(H(2, 2)) < kMinHomographyScale) return std::nullopt;
  return H / H(2, 2);
}

namespace {

// Zhang's alternation stops after this many undistort / re-solve rounds even if the error still
// falls: on real and simulated boards it settles in fewer than 5.
constexpr int kMaxAlternations = 20;
// ... or when a round keeps more than this fraction of the reprojection error (a 0.1 % gain).
constexpr double kSmallGainRatio = 0.999;
// Fixed-point iterations of the radial undistortion x = xd / radial(x): enough for the k1 k2 of
// a linear seed.
constexpr int kUndistortIterations = 20;
// A radial factor below this means the point is beyond the fold of the seed's polynomial: the
// fixed point is left where it is instead of running away.
constexpr double kMinRadialFactor = 0.2;

// N maps pixels to roughly [-1, 1]: a similarity, so K' = N K keeps zero skew and square pixels,
// and K = N^-1 K' exactly.
Eigen::Matrix3d PixelNormalisation(int width, int height) {
  const double s = 2.0 / (width + height);
  Eigen::Matrix3d N;
  N << s, 0, -s * (width - 1) / 2.0, 0, s, -s * (height - 1) / 2.0, 0, 0, 1;
  return N;
}

// K from the homographies (Zhang sec. 3.1 and appendix B) through b = [B11 B12 B22 B13 B23 B33];
// nullopt when B is not positive definite.
std::optional<Eigen::Matrix3d> IntrinsicsFromHomographies(
    const std::vector<Eigen::Matrix3d>& homographies, const Eigen::Matrix3d& N) {
  const int m = static_cast<int>(homographies.size());
  Eigen::MatrixXd V(2 * m + 1, 6);
  for (int k = 0; k < m; ++k) {
    Eigen::Matrix3d Hn = N * homographies[k];
    Hn /= Hn.norm();
    V.row(2 * k) = Vij(Hn, 0, 1);
    V.row(2 * k + 1) = Vij(Hn, 0, 0) - Vij(Hn, 1, 1);
  }
  V.row(2 * m) << 0, 1, 0, 0, 0, 0;  // zero skew (B12 = 0)
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(V, Eigen::ComputeFullV);
  Eigen::Matrix<double, 6, 1> b = svd.matrixV().col(5);
  if (b[0] < 0) b = -b;  // B is defined up to scale; K needs B11 > 0
  const double B11 = b[0], B12 = b[1], B22 = b[2], B13 = b[3], B23 = b[4], B33 = b[5];
  const double den = B11 * B22 - B12 * B12;
  if (!(B11 > 0) || !(den > 0)) return std::nullopt;
  const double v0 = (B12 * B13 - B11 * B23) / den;
  const double lambda = B33 - (B13 * B13 + v0 * (B12 * B13 - B11 * B23)) / B11;
  if (!(lambda / B11 > 0)) return std::nullopt;
  const double alpha = std::sqrt(lambda / B11);
  const double beta = std::sqrt(lambda * B11 / den);
  const double gamma = -B12 * alpha * alpha * beta / lambda;
  const double u0 = gamma * v0 / beta - B13 * alpha * alpha / lambda;
  Eigen::Matrix3d Kn;
  Kn << alpha, 0, u0, 0, beta, v0, 0, 0, 1;  // gamma is ~0 by the constraint row
  Eigen::Matrix3d K = N.inverse() * Kn;
  K /= K(2, 2);
  K(0, 1) = 0;
  if (!K.allFinite()) return std::nullopt;
  return K;
}

// Per-view extrinsics (Zhang sec. 3.1 and appendix C).
std::vector<Rigid3> PosesFromHomographies(const std::vector<Eigen::Matrix3d>& homographies,
                                          const Eigen::Matrix3d& K) {
  const Eigen::Matrix3d Kinv = K.inverse();
  std::vector<Rigid3> cam_from_board;
  for (const Eigen::Matrix3d& H : homographies) {
    Eigen::Vector3d r1 = Kinv * H.col(0), r2 = Kinv * H.col(1), t = Kinv * H.col(2);
    double l = 1.0 / r1.norm();
    if (t.z() < 0) l = -l;  // the board is in front of the camera
    r1 *= l;
    r2 *= l;
    t *= l;
    Eigen::Matrix3d Q;
    Q << r1, r2, r1.cross(r2);
    const Eigen::JacobiSVD<Eigen::Matrix3d> qs(Q, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d R = qs.matrixU() * qs.matrixV().transpose();
    if (R.determinant() < 0) R = -R;
    cam_from_board.emplace_back(R, t);
  }
  return cam_from_board;
}

// Radial k1 k2 by linear least squares (Zhang eq. 13) with the ideal (distortion-free)
// projections of K and the poses; nullopt when the solve is not finite.
std::optional<Eigen::Vector2d> LinearRadialDistortion(const std::vector<PlanarView>& views,
                                                      const Eigen::Matrix3d& K,
                                                      const std::vector<Rigid3>& cam_from_board) {
  int rows = 0;
  for (const auto& v : views) rows += 2 * static_cast<int>(v.pixels.size());
  Eigen::MatrixXd D(rows, 2);
  Eigen::VectorXd d(rows);
  int r = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    for (size_t i = 0; i < views[k].pixels.size(); ++i) {
      const Eigen::Vector3d p = cam_from_board[k] * Eigen::Vector3d(views[k].board_xy[i].x(),
                                                                    views[k].board_xy[i].y(), 0.0);
      const double x = p.x() / p.z(), y = p.y() / p.z(), r2 = x * x + y * y;
      const double u = K(0, 0) * x + K(0, 2), v = K(1, 1) * y + K(1, 2);
      D.row(r) << (u - K(0, 2)) * r2, (u - K(0, 2)) * r2 * r2;
      d[r++] = views[k].pixels[i].x() - u;
      D.row(r) << (v - K(1, 2)) * r2, (v - K(1, 2)) * r2 * r2;
      d[r++] = views[k].pixels[i].y() - v;
    }
  }
  const Eigen::Vector2d k12 = D.colPivHouseholderQr().solve(d);
  if (!k12.allFinite()) return std::nullopt;
  return k12;
}

std::optional<ZhangResult> ZhangOnePass(const std::vector<PlanarView>& views, int width, int height,
                                        bool estimate_distortion) {
  if (views.size() < 2 || width <= 0 || height <= 0) return std::nullopt;
  ZhangResult result;
  for (const PlanarView& view : views) {
    const auto H = FitHomography(view.board_xy, view.pixels);
    if (!H) return std::nullopt;
    result.homographies.push_back(*H);
  }
  const auto K = IntrinsicsFromHomographies(result.homographies, PixelNormalisation(width, height));
  if (!K) return std::nullopt;
  result.K = *K;
  result.cam_from_board = PosesFromHomographies(result.homographies, result.K);
  if (estimate_distortion) {
    if (const auto k12 = LinearRadialDistortion(views, result.K, result.cam_from_board)) {
      result.k1 = (*k12)[0];
      result.k2 = (*k12)[1];
    }
  }
  return result;
}

// RMS reprojection error of the closed-form model (K, k1, k2, poses) on the observed pixels.
double ClosedFormRms(const ZhangResult& z, const std::vector<PlanarView>& views) {
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < views.size(); ++k) {
    for (size_t i = 0; i < views[k].pixels.size(); ++i) {
      const Eigen::Vector3d p = z.cam_from_board[k] * Eigen::Vector3d(views[k].board_xy[i].x(),
                                                                      views[k].board_xy[i].y(), 0);
      const double x = p.x() / p.z(), y = p.y() / p.z(), r2 = x * x + y * y;
      const double f = 1 + z.k1 * r2 + z.k2 * r2 * r2;
      const Eigen::Vector2d q(z.K(0, 0) * x * f + z.K(0, 2), z.K(1, 1) * y * f + z.K(1, 2));
      sum += (q - views[k].pixels[i]).squaredNorm();
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : 0.0;
}

// The views with their pixels undistorted by the closed-form model's K, k1, k2.
std::vector<PlanarView> UndistortViews(std::vector<PlanarView> views, const ZhangResult& model) {
  const Eigen::Matrix3d& K = model.K;
  for (PlanarView& v : views) {
    for (Eigen::Vector2d& q : v.pixels) {
      const double xd = (q.x() - K(0, 2)) / K(0, 0);
      const double yd = (q.y() - K(1, 2)) / K(1, 1);
      double x = xd, y = yd;
      for (int k = 0; k < kUndistortIterations; ++k) {  // fixed point x = xd / radial(x)
        const double r2 = x * x + y * y;
        const double f = 1 + model.k1 * r2 + model.k2 * r2 * r2;
        if (!(f > kMinRadialFactor)) break;
        x = xd / f;
        y = yd / f;
      }
      q = Eigen::Vector2d(K(0, 0) * x + K(0, 2), K(1, 1) * y + K(1, 2));
    }
  }
  return views;
}

}  // namespace

std::optional<ZhangResult> ZhangClosedForm(const std::vector<PlanarView>& views, int width,
                                           int height, bool estimate_distortion) {
  std::optional<ZhangResult> best = ZhangOnePass(views, width, height, estimate_distortion);
  if (!best || !estimate_distortion) return best;
  // Distortion biases the linear K, and a biased K biases k1 k2. Zhang (sec. 3.3) alternates:
  // undistort the pixels with the current K, k1, k2, solve the linear problem again. We keep
  // the iterate with the lowest reprojection error, so the alternation can only help.
  double best_rms = ClosedFormRms(*best, views);
  ZhangResult current = *best;
  for (int iter = 0; iter < kMaxAlternations; ++iter) {
    auto next = ZhangOnePass(UndistortViews(views, current), width, height, false);
    if (!next) break;
    // k1 k2 from the original pixels with the new K and poses (Zhang eq. 13).
    const auto k12 = LinearRadialDistortion(views, next->K, next->cam_from_board);
    if (!k12) break;
    ZhangResult with_k = *next;
    with_k.k1 = (*k12)[0];
    with_k.k2 = (*k12)[1];
    with_k.homographies = best->homographies;
    const double rms = ClosedFormRms(with_k, views);
    current = with_k;
    if (rms < best_rms) {
      const bool small_gain = rms > kSmallGainRatio * best_rms;
      best_rms = rms;
      best = with_k;
      if (small_gain) break;
    }
  }
  return best;
}

}  // namespace stereocal::zhang
