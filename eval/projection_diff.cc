#include "eval/projection_diff.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/error.h"
#include "core/rigid3.h"
#include "eval/output_files.h"

namespace stereocal::eval {

void ProjectionDiffOptions::Check() const {
  if (grid_width < 2) throw InputError("projection diff: grid width must be >= 2");
  if (grid_height < 0 || grid_height == 1)
    throw InputError("projection diff: grid height must be 0 (auto) or >= 2");
}

double Percentile(std::vector<double> values, double pct) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = pct / 100.0 * static_cast<double>(values.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  if (i + 1 >= values.size()) return values.back();
  const double f = pos - static_cast<double>(i);
  return values[i] * (1 - f) + values[i + 1] * f;
}

namespace {

// Residual of the implied-rotation fit, the same as mrcal's implied_Rt10__from_unprojections at
// infinity: th2 = 2 (1 - <R v_a, v_b>) ~ angle^2 between the rotated ray of A and the ray of B
// (unit vectors). mrcal minimises the (Huber-robustified) sum of th2^2; matching its cost makes
// the fitted rotation, and so the reported difference, agree with mrcal.projection_diff.
struct ImpliedRotationResidual {
  ImpliedRotationResidual(const Eigen::Vector3d& va, const Eigen::Vector3d& vb)
      : va_(va), vb_(vb) {}
  template <typename T>
  bool operator()(const T* r_b_a, T* residual) const {
    const T pa[3] = {T(va_.x()), T(va_.y()), T(va_.z())};
    T pb[3];
    ceres::AngleAxisRotatePoint(r_b_a, pa, pb);
    residual[0] = T(2.0) * (T(1.0) - (pb[0] * vb_.x() + pb[1] * vb_.y() + pb[2] * vb_.z()));
    return true;
  }
  Eigen::Vector3d va_, vb_;
};

}  // namespace

namespace {

// mrcal.projection_diff: without uncertainties the fit uses a circle of min(W, H) / 6 around the
// imager centre; "the whole imager" is mrcal's max(W, H) * 100.
constexpr double kDefaultFocusRadiusFraction = 1.0 / 6.0;
constexpr double kWholeImagerRadiusFactor = 100.0;
// mrcal's robust loss of the fit: Huber with f_scale = (5 deg)^2 on th2 ~ angle^2.
constexpr double kHuberScaleDeg = 5.0;
constexpr int kMaxSolverIterations = 200;
constexpr int kMinFocusPoints = 3;  // a rotation needs three directions

// The grid of mrcal.sample_imager with both models' unit rays per point.
struct GridRays {
  int width = 0, height = 0;
  std::vector<Eigen::Vector2d> q;
  std::vector<Eigen::Vector3d> va, vb;
  std::vector<bool> ok;  // both models unproject the point
};

GridRays SampleGrid(const CameraModel& a, const CameraModel& b, const ProjectionDiffOptions& o) {
  const int W = a.width, H = a.height;
  GridRays g;
  g.width = o.grid_width;
  g.height = o.grid_height > 0
                 ? o.grid_height
                 : static_cast<int>(std::lround(static_cast<double>(H) / W * o.grid_width));
  g.height = std::max(g.height, 2);
  const int n = g.width * g.height;
  g.q.resize(n);
  g.va.resize(n);
  g.vb.resize(n);
  g.ok.assign(n, false);
  for (int j = 0; j < g.height; ++j) {
    for (int i = 0; i < g.width; ++i) {
      const int k = j * g.width + i;
      // np.linspace(0, W-1, n): the grid spans the imager corner to corner.
      g.q[k] = Eigen::Vector2d((W - 1) * static_cast<double>(i) / (g.width - 1),
                               (H - 1) * static_cast<double>(j) / (g.height - 1));
      Eigen::Vector3d v0, v1;
      if (!a.Unproject(g.q[k], &v0) || !b.Unproject(g.q[k], &v1)) continue;
      if (!v0.allFinite() || !v1.allFinite()) continue;
      g.va[k] = v0.normalized();
      g.vb[k] = v1.normalized();
      g.ok[k] = true;
    }
  }
  return g;
}

// mrcal's implied_Rt10__from_unprojections at infinity: a Kabsch initialisation (closed-form L2
// fit), then mrcal's robust cost over the focus points.
Eigen::Matrix3d FitImpliedRotation(const GridRays& g, const std::vector<int>& focus) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int k : focus) cov += g.vb[k] * g.va[k].transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R0 = svd.matrixU() * D * svd.matrixV().transpose();
  Eigen::Vector3d rvec = RotationVectorFromQuaternion(Eigen::Quaterniond(R0));

  ceres::Problem problem;
  const double f_scale = std::pow(kHuberScaleDeg * M_PI / 180.0, 2);
  for (int k : focus) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ImpliedRotationResidual, 1, 3>(
                                 new ImpliedRotationResidual(g.va[k], g.vb[k])),
                             new ceres::HuberLoss(f_scale), rvec.data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = kMaxSolverIterations;
  // th2 ~ angle^2 has a vanishing gradient at the optimum; tight tolerances (as mrcal's gtol=eps)
  // keep the solver from stopping early on nearly identical models.
  so.function_tolerance = 1e-18;
  so.gradient_tolerance = 1e-30;
  so.parameter_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  return QuaternionFromRotationVector(rvec).toRotationMatrix();
}

}  // namespace

std::optional<double> FocusRadiusFor(const ProjectionDiffOptions& o, int width, int height) {
  if (!o.focus_radius_px) return kDefaultFocusRadiusFraction * std::min(width, height);
  if (*o.focus_radius_px <= 0) return std::nullopt;
  return *o.focus_radius_px;
}

ProjectionDiffResult ProjectionDiff(const CameraModel& a, const CameraModel& b,
                                    const ProjectionDiffOptions& options) {
  options.Check();
  if (!a.SameSize(b)) {
    throw InputError("projection diff: image sizes differ (" + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                     std::to_string(b.height) + ")");
  }
  const GridRays g = SampleGrid(a, b, options);
  ProjectionDiffResult r;
  r.grid_width = g.width;
  r.grid_height = g.height;
  r.q = g.q;
  r.focus_radius_px = FocusRadiusFor(options, a.width, a.height);
  const double radius =
      r.focus_radius_px.value_or(kWholeImagerRadiusFactor * std::max(a.width, a.height));
  const Eigen::Vector2d centre((a.width - 1) / 2.0, (a.height - 1) / 2.0);
  std::vector<int> focus;
  for (size_t k = 0; k < g.q.size(); ++k)
    if (g.ok[k] && (g.q[k] - centre).norm() < radius) focus.push_back(static_cast<int>(k));
  if (static_cast<int>(focus.size()) < kMinFocusPoints) {
    throw RuntimeFailure("projection diff: focus region contains fewer than 3 valid grid points");
  }
  r.b_from_a = FitImpliedRotation(g, focus);

  r.diff_px.assign(g.q.size(), std::numeric_limits<double>::quiet_NaN());
  double sum = 0;
  for (size_t k = 0; k < g.q.size(); ++k) {
    if (!g.ok[k]) continue;
    Eigen::Vector2d qb;
    if (!b.Project(r.b_from_a * g.va[k], &qb)) continue;
    r.diff_px[k] = (qb - r.q[k]).norm();
    sum += r.diff_px[k];
    ++r.valid;
  }
  if (r.valid == 0)
    throw RuntimeFailure("projection diff: no grid point projects with both models");
  r.median_px = Percentile(r.diff_px, 50);
  r.p95_px = Percentile(r.diff_px, 95);
  r.max_px = Percentile(r.diff_px, 100);
  r.mean_px = sum / r.valid;
  return r;
}

void WriteProjectionDiffCsv(const std::string& path, const ProjectionDiffResult& r) {
  std::ostringstream f;
  f << "#u [px],v [px],diff [px]\n";
  f.precision(10);
  for (size_t k = 0; k < r.q.size(); ++k)
    f << r.q[k].x() << "," << r.q[k].y() << "," << r.diff_px[k] << "\n";
  WriteOutputText(path, f.str());
}

void WriteProjectionDiffPng(const std::string& path, const ProjectionDiffResult& r,
                            const std::string& title) {
  const double scale = std::max(r.p95_px, 0.01);
  cv::Mat grey(r.grid_height, r.grid_width, CV_8U), invalid(r.grid_height, r.grid_width, CV_8U);
  for (int j = 0; j < r.grid_height; ++j) {
    for (int i = 0; i < r.grid_width; ++i) {
      const double d = r.diff_px[j * r.grid_width + i];
      invalid.at<uint8_t>(j, i) = std::isfinite(d) ? 0 : 255;
      grey.at<uint8_t>(j, i) =
          static_cast<uint8_t>(std::clamp(std::isfinite(d) ? d / scale * 255.0 : 0.0, 0.0, 255.0));
    }
  }
  const int cell = std::max(4, 600 / r.grid_width);
  cv::Mat big, big_invalid, colour;
  cv::resize(grey, big, cv::Size(r.grid_width * cell, r.grid_height * cell), 0, 0,
             cv::INTER_NEAREST);
  cv::resize(invalid, big_invalid, big.size(), 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(big, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), big_invalid);
  cv::Mat canvas(colour.rows + 40, colour.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  colour.copyTo(canvas(cv::Rect(0, 40, colour.cols, colour.rows)));
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s |dq| px: median %.4f p95 %.4f max %.4f (colour 0..%.3f px)",
                title.c_str(), r.median_px, r.p95_px, r.max_px, scale);
  cv::putText(canvas, buf, cv::Point(5, 26), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  WriteOutputImage(path, canvas);
}

}  // namespace stereocal::eval
