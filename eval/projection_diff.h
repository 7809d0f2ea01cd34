// Projection difference between two camera models (mrcal's method, mrcal.projection_diff):
// unproject a pixel grid with model A, fit the rotation implied by the intrinsics over a focus
// region, rotate, project with model B and report |q_B - q_A| per grid point.
//
// Comparing raw parameters is misleading (different parameter sets can project almost
// identically); this compares what matters: where the two models put the same ray.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/camera_model.h"

namespace stereocal::eval {

struct ProjectionDiffOptions {
  int grid_width = 60;
  int grid_height = 0;  // 0: round(H / W * grid_width), as mrcal.sample_imager
  // Radius (px) around the imager centre over which the implied rotation is fitted. Unset:
  // min(W, H) / 6, mrcal.projection_diff's default without uncertainties (the models agree best
  // near the centre, where the calibration data were densest); <= 0: the whole imager.
  std::optional<double> focus_radius_px;
  void Check() const;
};

// The focus radius ProjectionDiff uses on a W x H imager; nothing for the whole imager.
std::optional<double> FocusRadiusFor(const ProjectionDiffOptions& options, int width, int height);

struct ProjectionDiffResult {
  int grid_width = 0, grid_height = 0;
  std::vector<Eigen::Vector2d> q;  // grid pixels, row-major (grid_height rows)
  std::vector<double> diff_px;     // |dq| per grid point; NaN where a model is invalid
  Eigen::Matrix3d b_from_a = Eigen::Matrix3d::Identity();  // fitted implied rotation
  std::optional<double> focus_radius_px;  // radius of the fit; nothing: the whole imager
  double median_px = 0, p95_px = 0, max_px = 0, mean_px = 0;
  int valid = 0;
};

// Throws InputError when the image sizes differ (the diff is defined on one imager).
ProjectionDiffResult ProjectionDiff(const CameraModel& a, const CameraModel& b,
                                    const ProjectionDiffOptions& options = {});

// Percentile with linear interpolation (numpy's default); NaNs skipped; NaN when empty.
double Percentile(std::vector<double> values, double pct);

// Writes "u,v,diff_px" rows (header "#u [px],v [px],diff [px]"). Both writers are atomic and
// throw RuntimeFailure naming the file (eval/output_files.h).
void WriteProjectionDiffCsv(const std::string& path, const ProjectionDiffResult& r);
// Heat map PNG (OpenCV turbo colour map, scale 0..max(p95, 0.01) px, NaN black), upsampled so
// each grid cell is square, with the scale written in the image.
void WriteProjectionDiffPng(const std::string& path, const ProjectionDiffResult& r,
                            const std::string& title);

}  // namespace stereocal::eval
