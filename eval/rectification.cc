#include "eval/rectification.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/opencv_camera.h"
#include "eval/projection_diff.h"

namespace stereocal::eval {

RectificationMaps Rectify(const StereoRig& rig, double alpha) {
  RectificationMaps m;
  m.rect = StereoRectify(rig, alpha);
  m.size = cv::Size(m.rect.width, m.rect.height);
  cv::Mat R1, R2, P1, P2;
  cv::eigen2cv(m.rect.R1, R1);
  cv::eigen2cv(m.rect.R2, R2);
  cv::eigen2cv(m.rect.P1, P1);
  cv::eigen2cv(m.rect.P2, P2);
  cv::initUndistortRectifyMap(OpenCvCameraMatrix(rig.left),
                              OpenCvDistortionRow(rig.left, "rectification"), R1, P1, m.size,
                              CV_32FC1, m.map1x, m.map1y);
  cv::initUndistortRectifyMap(OpenCvCameraMatrix(rig.right),
                              OpenCvDistortionRow(rig.right, "rectification"), R2, P2, m.size,
                              CV_32FC1, m.map2x, m.map2y);
  return m;
}

void RectifyPair(const RectificationMaps& maps, const cv::Mat& left, const cv::Mat& right,
                 cv::Mat* left_rect, cv::Mat* right_rect) {
  cv::remap(left, *left_rect, maps.map1x, maps.map1y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, *right_rect, maps.map2x, maps.map2y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

void RectificationQualityOptions::Check() const {
  if (max_features < 10) throw InputError("rectification quality: max_features < 10");
  if (!(ratio > 0 && ratio < 1)) throw InputError("rectification quality: ratio must be in (0, 1)");
  if (refine_window < 5 || refine_window % 2 == 0)
    throw InputError("rectification quality: refine window must be odd and >= 5");
}

namespace {

// Gauss-Newton of RefineMatch: at most this many steps, done when a step is below kConvergedPx; a
// window whose smaller structure-tensor eigenvalue is below kMinEigenPerPixel x pixels has no 2D
// texture to track.
constexpr int kMaxRefineIterations = 30;
constexpr double kConvergedPx = 1e-5;
constexpr double kMinEigenPerPixel = 1e-3;
// The black remap border, eroded by this much more, carries no features.
constexpr int kBorderErodePx = 8;
// Rectified matches have positive disparity; this much negative is allowed for calibration errors.
constexpr float kMinDisparityPx = -5;
// The dy surface has 6 coefficients; fit it with at least twice as many inliers.
constexpr size_t kMinPolyMatches = 12;
// The surface's RMS over the image is sampled on this grid.
constexpr int kPolyRmsStepPx = 16;

// Bicubic (Catmull-Rom) sample in double precision. Bilinear interpolation's phase error
// (a sub-pixel shift of the interpolated signal that depends on frequency and phase) biases a
// gradient-based shift estimate by up to 0.05 px on textured images; Catmull-Rom's is far smaller.
// (cv::remap and cv::warpAffine also quantise positions to 1/32 px, too coarse here.)
inline void CubicWeights(double t, double w[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t3 + 2 * t2 - t);
  w[1] = 0.5 * (3 * t3 - 5 * t2 + 2);
  w[2] = 0.5 * (-3 * t3 + 4 * t2 + t);
  w[3] = 0.5 * (t3 - t2);
}

template <typename T>
inline double Sample(const cv::Mat& img, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  double wx[4], wy[4];
  CubicWeights(x - x0, wx);
  CubicWeights(y - y0, wy);
  double v = 0;
  for (int j = 0; j < 4; ++j) {
    const T* row = img.ptr<T>(y0 - 1 + j) + x0 - 1;
    v += wy[j] * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
  }
  return v;
}

}  // namespace

bool RefineMatch(const cv::Mat& left, const cv::Mat& right, const cv::Point2f& pl, cv::Point2f* pr,
                 int window, double max_shift_px) {
  // Lucas-Kanade (translation, Gauss-Newton, offset-normalised): minimise
  // sum_x [R(pl + s + x) - L(pl + x)]^2 over the shift s (the match is pl + s), images sampled
  // bicubically in double precision. OpenCV's calcOpticalFlowPyrLK (fixed-point interpolation)
  // and findTransformECC (1/32 px warps) were tried first: both left 0.02-0.05 px of bias on a
  // known shift, as large as the 0.05 px a good calibration leaves. A symmetric variant (both
  // windows moved by s/2) was worse (bilinear/bicubic phase errors add). On a textured pair with
  // an exact known shift this gives a mean error < 0.01 px (tests/eval/eval_unit_test.cc).
  CV_Assert(left.type() == CV_8U && right.type() == CV_8U);
  const int h = window / 2;
  const Eigen::Vector2d s0(pr->x - pl.x, pr->y - pl.y);

  Eigen::Vector2d s = s0;
  const double border = h + max_shift_px + 4;
  auto inside = [&](const cv::Mat& img, const Eigen::Vector2d& p) {
    return p.x() >= border && p.y() >= border && p.x() < img.cols - 1 - border &&
           p.y() < img.rows - 1 - border;
  };
  const int n = (2 * h + 1) * (2 * h + 1);
  std::vector<double> rv(n), lv(n), gx(n), gy(n);
  for (int iter = 0; iter < kMaxRefineIterations; ++iter) {
    const Eigen::Vector2d cl(pl.x, pl.y), cr = cl + s;
    if (!inside(left, cl) || !inside(right, cr)) return false;
    double mean_r = 0, mean_l = 0;
    int k = 0;
    for (int j = -h; j <= h; ++j) {
      for (int i = -h; i <= h; ++i, ++k) {
        const double rx = cr.x() + i, ry = cr.y() + j, lx = cl.x() + i, ly = cl.y() + j;
        rv[k] = Sample<uint8_t>(right, rx, ry);
        lv[k] = Sample<uint8_t>(left, lx, ly);
        // d/ds of R(c + s/2 + x) - L(c - s/2 + x) = (grad R + grad L) / 2 (central differences).
        gx[k] = 0.5 * (Sample<uint8_t>(right, rx + 1, ry) - Sample<uint8_t>(right, rx - 1, ry));
        gy[k] = 0.5 * (Sample<uint8_t>(right, rx, ry + 1) - Sample<uint8_t>(right, rx, ry - 1));
        mean_r += rv[k];
        mean_l += lv[k];
      }
    }
    mean_r /= n;
    mean_l /= n;
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    for (k = 0; k < n; ++k) {
      const double r = (rv[k] - mean_r) - (lv[k] - mean_l);
      A(0, 0) += gx[k] * gx[k];
      A(0, 1) += gx[k] * gy[k];
      A(1, 1) += gy[k] * gy[k];
      b.x() += gx[k] * r;
      b.y() += gy[k] * r;
    }
    A(1, 0) = A(0, 1);
    // Minimum eigenvalue: a flat or one-dimensional window gives no 2D shift.
    const double tr = A.trace(), det = A.determinant();
    const double min_eig = 0.5 * (tr - std::sqrt(std::max(0.0, tr * tr - 4 * det)));
    if (!(min_eig > kMinEigenPerPixel * n)) return false;
    const Eigen::Vector2d ds = -A.inverse() * b;
    s += ds;
    if ((s - s0).norm() > max_shift_px) return false;
    if (ds.norm() < kConvergedPx) break;
  }
  *pr = cv::Point2f(static_cast<float>(pl.x + s.x()), static_cast<float>(pl.y + s.y()));
  return true;
}

RectificationQualityMeter::RectificationQualityMeter(const RectificationQualityOptions& options)
    : options_(options) {
  options_.Check();
}

void RectificationQualityMeter::Add(const cv::Mat& left_rect, const cv::Mat& right_rect) {
  cv::Mat gl, gr;
  if (left_rect.channels() == 3)
    cv::cvtColor(left_rect, gl, cv::COLOR_BGR2GRAY);
  else
    gl = left_rect;
  if (right_rect.channels() == 3)
    cv::cvtColor(right_rect, gr, cv::COLOR_BGR2GRAY);
  else
    gr = right_rect;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options_.max_features);
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  // Mask out the black border of the rectified images (no features on the remap edge).
  cv::Mat ml = gl > 0, mr = gr > 0;
  cv::erode(ml, ml, cv::Mat(), cv::Point(-1, -1), kBorderErodePx);
  cv::erode(mr, mr, cv::Mat(), cv::Point(-1, -1), kBorderErodePx);
  sift->detectAndCompute(gl, ml, kl, dl);
  sift->detectAndCompute(gr, mr, kr, dr);
  if (kl.size() < 2 || kr.size() < 2) return;
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(dl, dr, knn, 2);
  const int h = options_.refine_window / 2 + 2;
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance >= options_.ratio * m[1].distance) continue;
    const cv::Point2f pl = kl[m[0].queryIdx].pt;
    cv::Point2f pr = kr[m[0].trainIdx].pt;
    // Coarse bound only: rectified matches lie near the same row, and disparity is positive
    // (small negative values allowed for calibration errors).
    if (std::abs(pl.y - pr.y) > options_.coarse_dy_px || pl.x - pr.x < kMinDisparityPx) continue;
    if (pl.x < h || pl.y < h || pl.x > gl.cols - 1 - h || pl.y > gl.rows - 1 - h) continue;
    ++raw_;
    if (!RefineMatch(gl, gr, pl, &pr, options_.refine_window, options_.max_refine_shift_px))
      continue;
    matches_.push_back(
        {pl.x, pl.y, static_cast<double>(pl.x - pr.x), static_cast<double>(pl.y - pr.y)});
  }
}

RectificationQuality RectificationQualityMeter::Finish(cv::Size size) const {
  RectificationQuality q;
  q.matches = matches_;
  q.raw_matches = raw_;
  if (matches_.empty()) {
    q.median_abs_dy_px = q.rms_dy_px = q.frac_dy_ge_1px = q.signed_median_dy_px = std::nan("");
    return q;
  }
  std::vector<double> abs_dy, dy;
  double ss = 0;
  int n_in = 0, n_ge1 = 0;
  for (const auto& m : matches_) {
    abs_dy.push_back(std::abs(m.dy));
    dy.push_back(m.dy);
    if (std::abs(m.dy) < options_.inlier_dy_px) {
      ss += m.dy * m.dy;
      ++n_in;
    }
    if (std::abs(m.dy) >= 1.0) ++n_ge1;
  }
  q.median_abs_dy_px = Percentile(abs_dy, 50);
  q.signed_median_dy_px = Percentile(dy, 50);
  q.rms_dy_px = n_in ? std::sqrt(ss / n_in) : std::nan("");
  q.frac_dy_ge_1px = static_cast<double>(n_ge1) / matches_.size();
  // Polynomial surface by least squares over the inliers.
  std::vector<int> idx;
  for (size_t i = 0; i < matches_.size(); ++i)
    if (std::abs(matches_[i].dy) < options_.inlier_dy_px) idx.push_back(static_cast<int>(i));
  if (idx.size() >= kMinPolyMatches) {
    const double hx = (size.width - 1) / 2.0, hy = (size.height - 1) / 2.0;
    auto basis = [&](double x, double y) {
      const double xn = (x - hx) / hx, yn = (y - hy) / hy;
      Eigen::Matrix<double, 6, 1> b;
      b << 1, xn, yn, xn * yn, xn * xn, yn * yn;
      return b;
    };
    Eigen::MatrixXd A(idx.size(), 6);
    Eigen::VectorXd bvec(idx.size());
    for (size_t k = 0; k < idx.size(); ++k) {
      A.row(k) = basis(matches_[idx[k]].x, matches_[idx[k]].y).transpose();
      bvec[k] = matches_[idx[k]].dy;
    }
    const Eigen::VectorXd c = A.colPivHouseholderQr().solve(bvec);
    q.poly.assign(c.data(), c.data() + 6);
    double s2 = 0;
    int n = 0;
    for (int y = 0; y < size.height; y += kPolyRmsStepPx) {
      for (int x = 0; x < size.width; x += kPolyRmsStepPx) {
        const double v = basis(x, y).dot(c);
        s2 += v * v;
        ++n;
      }
    }
    q.poly_rms_px = std::sqrt(s2 / std::max(n, 1));
  }
  return q;
}

}  // namespace stereocal::eval
