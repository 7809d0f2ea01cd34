// The valid-intrinsics region mrcal-calibrate-cameras writes into its models
// (mrcal.calibration._compute_valid_intrinsics_region with the tool's
// --valid-intrinsics-region-parameters, by default 1 0.5 1.5 3 0), computed here from the suite's
// own projection uncertainty (ProjectionCovariance) so that the C++ writer needs no Python: the
// imager is sampled on a 30-wide grid; a cell is valid when the worst-direction 1-sigma at
// infinity is below the residual sigma it is scaled with and, for these lean models, the cell's
// residuals have a mean below 0.5 px, a standard deviation below 1.5 sigma and more than 3
// coordinates; the region is the largest outer contour of the valid cells (cv::findContours).
#include "zhang/valid_intrinsics_region.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "zhang/covariance.h"

namespace stereocal::zhang {
namespace {

constexpr int kGridWidth = 30;
constexpr int kMinCellCount = 5;  // at most this many coordinates: the cell has no statistics

// mrcal's observed_pixel_uncertainty (the cells' stdev threshold): the standard deviation of
// every board residual coordinate
// of the solve (outliers and unseen points count as 0, as they do in mrcal's residual vector).
double ResidualSigma(const Problem& problem, const Solution& sol) {
  const size_t grid = static_cast<size_t>(problem.board.GridWidth()) * problem.board.GridHeight();
  double sum = 0, sum2 = 0;
  for (const Observation& o : problem.observations) {
    for (size_t i = 0; i < o.ids.size(); ++i) {
      Eigen::Vector2d q;
      if (o.outlier[i] || !ProjectObservation(problem, sol, o, o.ids[i], &q)) continue;
      const Eigen::Vector2d r = q - o.pixels[i];
      sum += r.sum();
      sum2 += r.squaredNorm();
    }
  }
  const double n = 2.0 * static_cast<double>(grid * problem.observations.size());
  return std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
}

struct Grid {
  int width = kGridWidth, height = 0;
  double cell_w = 0, cell_h = 0;  // spacing of the cell centres, px
  Grid(int W, int H)
      // Python's round() and numpy's round halves to even, as std::nearbyint does (640x480:
      // 22.5 -> 22 rows).
      : height(static_cast<int>(std::nearbyint(static_cast<double>(H) / W * kGridWidth))),
        cell_w(static_cast<double>(W - 1) / (kGridWidth - 1)),
        cell_h(static_cast<double>(H - 1) / (height - 1)) {}
  Eigen::Vector2d Centre(int i, int j) const { return {i * cell_w, j * cell_h}; }
};

// Per cell: the residual coordinates of this camera's inliers whose corner lies within half a
// cell of the cell's centre pass mean, stdev and count.
cv::Mat1b ResidualMask(const Problem& problem, const Solution& sol, int camera, const Grid& grid,
                       const ValidIntrinsicsRegionParameters& parameters) {
  const double sigma = ResidualSigma(problem, sol);
  std::vector<std::vector<double>> cells(static_cast<size_t>(grid.width) * grid.height);
  for (const Observation& o : problem.observations) {
    if (o.camera != camera) continue;
    for (size_t k = 0; k < o.ids.size(); ++k) {
      Eigen::Vector2d q;
      if (o.outlier[k] || !ProjectObservation(problem, sol, o, o.ids[k], &q)) continue;
      const long i = std::lround(o.pixels[k].x() / grid.cell_w);
      const long j = std::lround(o.pixels[k].y() / grid.cell_h);
      if (i < 0 || j < 0 || i >= grid.width || j >= grid.height) continue;
      const Eigen::Vector2d d = o.pixels[k] - grid.Centre(static_cast<int>(i), static_cast<int>(j));
      if (std::abs(d.x()) >= grid.cell_w / 2 || std::abs(d.y()) >= grid.cell_h / 2) continue;
      const Eigen::Vector2d r = q - o.pixels[k];
      cells[j * grid.width + i].insert(cells[j * grid.width + i].end(), {r.x(), r.y()});
    }
  }
  cv::Mat1b mask(grid.height, grid.width, uchar{0});
  for (int j = 0; j < grid.height; ++j) {
    for (int i = 0; i < grid.width; ++i) {
      const std::vector<double>& e = cells[j * grid.width + i];
      const auto n = static_cast<double>(e.size());
      double mean = 0, var = 0;
      if (static_cast<int>(e.size()) > kMinCellCount) {
        for (double x : e) mean += x / n;
        for (double x : e) var += (x - mean) * (x - mean) / n;
      }
      mask(j, i) =
          mean < parameters.max_mean_px &&
          std::sqrt(var)<parameters.stdev_factor * sigma&& static_cast<int>(e.size())> parameters
              .min_count;
    }
  }
  return mask;
}

// The largest outer contour of the mask, closed, in imager pixels (rounded as mrcal does); empty
// when no contour of at least 4 points exists.
std::vector<Eigen::Vector2d> LargestContour(const cv::Mat1b& mask, const Grid& grid) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  int best = -1;
  double best_area = -1;
  for (size_t c = 0; c < contours.size(); ++c) {
    const double area = cv::contourArea(contours[c]);
    if (area > best_area) best = static_cast<int>(c), best_area = area;
  }
  if (best < 0) return {};
  std::vector<cv::Point> contour = contours[best];
  if (contour.front() != contour.back()) contour.push_back(contour.front());
  if (contour.size() < 4) return {};
  std::vector<Eigen::Vector2d> out;
  out.reserve(contour.size());
  for (const cv::Point& p : contour)
    out.emplace_back(std::nearbyint(p.x * grid.cell_w), std::nearbyint(p.y * grid.cell_h));
  return out;
}

}  // namespace

std::vector<Eigen::Vector2d> ValidIntrinsicsRegion(
    const Problem& problem, const Solution& sol, int camera,
    const ValidIntrinsicsRegionParameters& parameters) {
  const Grid grid(problem.width[camera], problem.height[camera]);
  cv::Mat1b mask = ResidualMask(problem, sol, camera, grid, parameters);
  std::vector<ProjectionQuery> queries;
  for (int j = 0; j < grid.height; ++j)
    for (int i = 0; i < grid.width; ++i)
      queries.push_back({camera, grid.Centre(i, j), std::numeric_limits<double>::infinity()});
  // mrcal scales its covariance by the residual sigma it compares with, so "uncertainty below
  // sigma" is a statement about the unitless covariance: compare ours with the s it is scaled by.
  double s = 0;
  const std::vector<Eigen::Matrix2d> covariance =
      ProjectionCovarianceOrNan(problem, sol, queries, &s);
  for (int j = 0; j < grid.height; ++j) {
    for (int i = 0; i < grid.width; ++i) {
      const Eigen::Matrix2d& c = covariance[j * grid.width + i];
      // (NaN: a pixel outside the lens model's domain, not valid)
      if (std::isnan(c(0, 0)) || !(WorstDirectionStdev(c) < parameters.uncertainty_factor * s))
        mask(j, i) = 0;
    }
  }
  return LargestContour(mask, grid);
}

}  // namespace stereocal::zhang
