#include "zhang/saddle_refine.h"

#include <ceres/jet.h>
#include <ceres/tiny_solver.h>
#include <ceres/tiny_solver_autodiff_function.h>

#include <Eigen/Core>
#include <cmath>

namespace stereocal::zhang {

namespace {

// Residuals of the blurred-corner model in one window (see saddle_refine.h). Parameters:
// cx, cy (image pixels), t1, t2 (line normal angles), s (blur scale), a (contrast), b (offset).
struct CornerModel {
  const float* values = nullptr;  // window intensities, row-major
  int x0 = 0, y0 = 0, size = 0;   // window top-left pixel and side
  int NumResiduals() const { return size * size; }
  template <typename T>
  bool operator()(const T* p, T* r) const {
    using std::cos;
    using std::erf;
    using std::sin;
    const T c1 = cos(p[2]), s1 = sin(p[2]), c2 = cos(p[3]), s2 = sin(p[3]);
    const T inv_s = T(1.0) / p[4];
    for (int j = 0; j < size; ++j) {
      const T dy = T(y0 + j) - p[1];
      for (int i = 0; i < size; ++i) {
        const T dx = T(x0 + i) - p[0];
        const T d1 = (c1 * dx + s1 * dy) * inv_s, d2 = (c2 * dx + s2 * dy) * inv_s;
        r[j * size + i] = p[6] + p[5] * erf(d1) * erf(d2) - T(values[j * size + i]);
      }
    }
    return true;
  }
};

// TinySolver's iterations per corner; a fit that needs more is not a clean corner.
constexpr int kMaxIterations = 30;
// A plausible fit: converged near the start, a blur between a fifth of a pixel and a third of the
// window, the contrast's magnitude within the window's range, lines not parallel, and the model
// explaining most of the window's variance (not a fit to noise).
constexpr double kMaxShiftPx = 1.0;
constexpr double kMinBlurPx = 0.2;
constexpr double kWindowPerMaxBlur = 3.0;
constexpr double kMinContrastOfRange = 0.25;
constexpr double kMinSineBetweenLines = 0.3;
constexpr double kMinExplainedVariance = 0.9;

// x: the fitted parameters (see CornerModel), start: the corner before the fit, range: the
// window's max - min intensity, explained: the fraction of its variance the fit explains.
bool PlausibleFit(const Eigen::Matrix<double, 7, 1>& x, const cv::Point2f& start, int size,
                  double range, double explained) {
  const double shift = std::hypot(x[0] - start.x, x[1] - start.y);
  const double sine = std::abs(std::sin(x[2] - x[3]));
  return std::isfinite(x[0]) && std::isfinite(x[1]) && shift < kMaxShiftPx &&
         std::abs(x[4]) > kMinBlurPx && std::abs(x[4]) < size / kWindowPerMaxBlur &&
         std::abs(x[5]) > kMinContrastOfRange * range && std::abs(x[5]) < range &&
         sine > kMinSineBetweenLines && explained > kMinExplainedVariance;
}

// Angle of the normal of the line through a and b.
double NormalAngle(const cv::Point2f& a, const cv::Point2f& b) {
  return std::atan2(static_cast<double>(b.x - a.x), -static_cast<double>(b.y - a.y));
}

}  // namespace

SaddleRefineStats RefineCornersSaddle(const cv::Mat& gray, int rows, int cols, int half,
                                      std::vector<cv::Point2f>* corners) {
  SaddleRefineStats stats;
  const int size = 2 * half + 1;
  std::vector<float> window(static_cast<size_t>(size * size));
  using Function = ceres::TinySolverAutoDiffFunction<CornerModel, Eigen::Dynamic, 7>;
  const std::vector<cv::Point2f> input = *corners;
  for (int row = 0; row < rows; ++row) {
    for (int col = 0; col < cols; ++col) {
      const int k = row * cols + col;
      const cv::Point2f c = input[k];
      const int ix = static_cast<int>(std::lround(c.x)), iy = static_cast<int>(std::lround(c.y));
      if (ix - half < 0 || iy - half < 0 || ix + half >= gray.cols || iy + half >= gray.rows) {
        ++stats.kept;
        continue;
      }
      double lo = 255, hi = 0, mean = 0, sum_sq = 0;
      for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
          const double v = gray.at<uint8_t>(iy - half + j, ix - half + i);
          window[j * size + i] = static_cast<float>(v);
          lo = std::min(lo, v);
          hi = std::max(hi, v);
          mean += v;
          sum_sq += v * v;
        }
      mean /= size * size;
      const double total_ss = sum_sq - size * size * mean * mean;
      // The board's lines through this corner run to the grid neighbours.
      const cv::Point2f& ra = input[row * cols + std::max(0, col - 1)];
      const cv::Point2f& rb = input[row * cols + std::min(cols - 1, col + 1)];
      const cv::Point2f& ca = input[std::max(0, row - 1) * cols + col];
      const cv::Point2f& cb = input[std::min(rows - 1, row + 1) * cols + col];
      CornerModel model;
      model.values = window.data();
      model.x0 = ix - half;
      model.y0 = iy - half;
      model.size = size;
      Eigen::Matrix<double, 7, 1> x;
      x << c.x, c.y, NormalAngle(ra, rb), NormalAngle(ca, cb), 1.0, 0.5 * (hi - lo), mean;
      // Which diagonal quadrants are dark: the sign of the contrast, from the correlation of
      // the window with the unit-contrast model at the start.
      {
        std::vector<double> r(static_cast<size_t>(size * size));
        Eigen::Matrix<double, 7, 1> unit = x;
        unit[5] = 1.0;
        unit[6] = 0.0;
        model(unit.data(), r.data());
        double corr = 0;
        for (int i = 0; i < size * size; ++i) corr += (r[i] + window[i]) * (window[i] - mean);
        if (corr < 0) x[5] = -x[5];
      }
      const Function f(model);
      ceres::TinySolver<Function> solver;
      solver.options.max_num_iterations = kMaxIterations;
      solver.Solve(f, &x);
      const double explained =
          total_ss > 0 ? 1.0 - 2.0 * solver.summary.final_cost / total_ss : 0.0;
      const bool converged =
          solver.summary.status != ceres::TinySolver<Function>::HIT_MAX_ITERATIONS;
      const bool ok = converged && PlausibleFit(x, c, size, hi - lo, explained);
      if (!ok) {
        ++stats.kept;
        continue;
      }
      (*corners)[k] = cv::Point2f(static_cast<float>(x[0]), static_cast<float>(x[1]));
      ++stats.refined;
    }
  }
  return stats;
}

}  // namespace stereocal::zhang
