#include "eval/projection_diff.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/rigid3.h"

namespace stereocal {

void ProjectionDiffOptions::Check() const {
  if (grid_width < 2) throw InputError("projection diff: grid width must be >= 2");
  if (grid_height < 0 || grid_height == 1) throw InputError("projection diff: grid height must be 0 (auto) or >= 2");
}

double Percentile(std::vector<double> values, double pct) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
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
  ImpliedRotationResidual(const Eigen::Vector3d& va, const Eigen::Vector3d& vb) : va_(va), vb_(vb) {}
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

ProjectionDiffResult ProjectionDiff(const CameraModel& a, const CameraModel& b,
                                    const ProjectionDiffOptions& options) {
  options.Check();
  if (!a.SameSize(b)) {
    throw InputError("projection diff: image sizes differ (" + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                     std::to_string(b.height) + ")");
  }
  const int W = a.width, H = a.height;
  ProjectionDiffResult r;
  r.grid_width = options.grid_width;
  r.grid_height = options.grid_height > 0
                      ? options.grid_height
                      : static_cast<int>(std::lround(static_cast<double>(H) / W * options.grid_width));
  r.grid_height = std::max(r.grid_height, 2);
  const int n = r.grid_width * r.grid_height;
  r.q.resize(n);
  std::vector<Eigen::Vector3d> va(n), vb(n);
  std::vector<bool> ok(n, false);
  const Eigen::Vector2d centre((W - 1) / 2.0, (H - 1) / 2.0);
  const double radius = options.focus_radius > 0 ? options.focus_radius : 100.0 * std::max(W, H);
  // Kabsch initialisation (closed form L2 fit), then mrcal's cost.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  std::vector<int> focus;
  for (int j = 0; j < r.grid_height; ++j) {
    for (int i = 0; i < r.grid_width; ++i) {
      const int k = j * r.grid_width + i;
      // np.linspace(0, W-1, n): the grid spans the imager corner to corner.
      r.q[k] = Eigen::Vector2d((W - 1) * static_cast<double>(i) / (r.grid_width - 1),
                               (H - 1) * static_cast<double>(j) / (r.grid_height - 1));
      Eigen::Vector3d v0, v1;
      if (!a.Unproject(r.q[k], &v0) || !b.Unproject(r.q[k], &v1)) continue;
      if (!v0.allFinite() || !v1.allFinite()) continue;
      va[k] = v0.normalized();
      vb[k] = v1.normalized();
      ok[k] = true;
      if ((r.q[k] - centre).norm() < radius) {
        focus.push_back(k);
        cov += vb[k] * va[k].transpose();
      }
    }
  }
  if (focus.size() < 3) throw RuntimeFailure("projection diff: focus region contains fewer than 3 valid grid points");
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R0 = svd.matrixU() * D * svd.matrixV().transpose();
  Eigen::Vector3d rvec = RotationVectorFromQuaternion(Eigen::Quaterniond(R0));

  ceres::Problem problem;
  const double f_scale = std::pow(5.0 * M_PI / 180.0, 2);  // mrcal: huber, f_scale (5 deg)^2
  for (int k : focus) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ImpliedRotationResidual, 1, 3>(new ImpliedRotationResidual(va[k], vb[k])),
        new ceres::HuberLoss(f_scale), rvec.data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 200;
  // th2 ~ angle^2 has a vanishing gradient at the optimum; tight tolerances (as mrcal's gtol=eps)
  // keep the solver from stopping early on nearly identical models.
  so.function_tolerance = 1e-18;
  so.gradient_tolerance = 1e-30;
  so.parameter_tolerance = 1e-16;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  r.b_from_a = QuaternionFromRotationVector(rvec).toRotationMatrix();

  r.diff_px.assign(n, std::numeric_limits<double>::quiet_NaN());
  double sum = 0;
  for (int k = 0; k < n; ++k) {
    if (!ok[k]) continue;
    Eigen::Vector2d qb;
    if (!b.Project(r.b_from_a * va[k], &qb)) continue;
    r.diff_px[k] = (qb - r.q[k]).norm();
    sum += r.diff_px[k];
    ++r.valid;
  }
  if (r.valid == 0) throw RuntimeFailure("projection diff: no grid point projects with both models");
  r.median_px = Percentile(r.diff_px, 50);
  r.p95_px = Percentile(r.diff_px, 95);
  r.max_px = Percentile(r.diff_px, 100);
  r.mean_px = sum / r.valid;
  return r;
}

void WriteProjectionDiffCsv(const std::string& path, const ProjectionDiffResult& r) {
  std::ofstream f(path);
  if (!f) throw FileError(path, "cannot write");
  f << "#u [px],v [px],diff [px]\n";
  f.precision(10);
  for (size_t k = 0; k < r.q.size(); ++k) f << r.q[k].x() << "," << r.q[k].y() << "," << r.diff_px[k] << "\n";
  if (!f) throw FileError(path, "write failed");
}

void WriteProjectionDiffPng(const std::string& path, const ProjectionDiffResult& r,
                            const std::string& title) {
  const double scale = std::max(r.p95_px, 0.01);
  cv::Mat grey(r.grid_height, r.grid_width, CV_8U), invalid(r.grid_height, r.grid_width, CV_8U);
  for (int j = 0; j < r.grid_height; ++j) {
    for (int i = 0; i < r.grid_width; ++i) {
      const double d = r.diff_px[j * r.grid_width + i];
      invalid.at<uint8_t>(j, i) = std::isfinite(d) ? 0 : 255;
      grey.at<uint8_t>(j, i) = static_cast<uint8_t>(std::clamp(std::isfinite(d) ? d / scale * 255.0 : 0.0, 0.0, 255.0));
    }
  }
  const int cell = std::max(4, 600 / r.grid_width);
  cv::Mat big, big_invalid, colour;
  cv::resize(grey, big, cv::Size(r.grid_width * cell, r.grid_height * cell), 0, 0, cv::INTER_NEAREST);
  cv::resize(invalid, big_invalid, big.size(), 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(big, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), big_invalid);
  cv::Mat canvas(colour.rows + 40, colour.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  colour.copyTo(canvas(cv::Rect(0, 40, colour.cols, colour.rows)));
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s |dq| px: median %.4f p95 %.4f max %.4f (colour 0..%.3f px)",
                title.c_str(), r.median_px, r.p95_px, r.max_px, scale);
  cv::putText(canvas, buf, cv::Point(5, 26), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!cv::imwrite(path, canvas)) throw FileError(path, "cannot write PNG");
}

}  // namespace stereocal
