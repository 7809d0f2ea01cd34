// Internal to zhang/: the per-corner Jacobian behind ComputeCovariance (reference_calibrator.h),
// exposed so tests can check it against central differences.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/camera_model.h"
#include "zhang/reference_calibrator.h"

namespace stereocal::zhang {

// Pixel of board point `board_point` seen by camera `camera_index` (0 left / reference, 1 right)
// of a rig at frame pose ref_from_board = `frame_rt` and extrinsics right_from_left = `extr_rt`
// (mrcal rt: Rodrigues rotation, translation; unused for camera 0), and its Jacobian with
// respect to [intrinsics (N), extr_rt (6), frame_rt (6)] (the extr_rt block is zero for camera
// 0). Analytic: CameraModel::Project's dq_dp and dq_dintrinsics chained with the rotations'
// derivatives. False outside the lens model's domain.
bool CornerJacobian(const CameraModel& camera, int camera_index, const double* extr_rt,
                    const double* frame_rt, const Eigen::Vector3d& board_point, Eigen::Vector2d* q,
                    Eigen::Matrix<double, 2, Eigen::Dynamic>* dq_dstate);

// ProjectionCovariance (reference_calibrator.h) with a NaN covariance for a pixel outside the lens
// model's domain instead of an error (valid_intrinsics_region.cc samples the whole imager), and
// the residual sigma s the covariance is scaled with.
std::vector<Eigen::Matrix2d> ProjectionCovarianceOrNan(const Problem& problem, const Solution& sol,
                                                       const std::vector<ProjectionQuery>& queries,
                                                       double* noise_sigma_px = nullptr);

}  // namespace stereocal::zhang
