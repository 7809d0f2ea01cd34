// A camera: lens model, its intrinsics (mrcal order) and the image size. The one runtime dispatch
// point over lens models is NumIntrinsics(); the projection itself is generic (lens_model.h).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/lens_model.h"
#include "core/rigid3.h"

namespace stereocal {

struct CameraModel {
  LensModel lens = LensModel::kPinhole;
  std::vector<double> intrinsics;  // NumIntrinsics(lens) values, mrcal order
  int width = 0;
  int height = 0;

  CameraModel() = default;
  CameraModel(LensModel l, std::vector<double> p, int w, int h);

  // Throws std::invalid_argument naming the problem (wrong count, non-finite, bad size).
  void Check() const;

  double fx() const { return intrinsics[0]; }
  double fy() const { return intrinsics[1]; }
  double cx() const { return intrinsics[2]; }
  double cy() const { return intrinsics[3]; }
  // Distortion in OpenCV's order (k1 k2 p1 p2 [k3 [k4 k5 k6]]).
  std::vector<double> Distortion() const { return {intrinsics.begin() + 4, intrinsics.end()}; }
  // The distortion vector OpenCV's functions and files take: Distortion(), at least 4 entries
  // (PINHOLE as 4 zeros: OpenCV has no empty-D convention that every reader accepts).
  // InputError "<what>: OpenCV has no form of the lens model ..." for a model OpenCV cannot hold.
  std::vector<double> OpenCvDistortion(const std::string& what) const;
  Eigen::Matrix3d K() const;

  // Camera-frame point -> pixel. dq_dp (2x3) and dq_dintrinsics (2 x NumIntrinsics, row-major
  // as Eigen's default column-major matrix of that shape) are computed when non-null.
  // Returns false outside the valid domain (lens_model.h).
  bool Project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* q,
               Eigen::Matrix<double, 2, 3>* dq_dp = nullptr,
               Eigen::Matrix<double, 2, Eigen::Dynamic>* dq_dintrinsics = nullptr) const;

  // Pixel -> ray (x, y, 1) in the camera frame (not normalised; z = 1).
  // dv_dq (3x2, last row 0) and dv_dintrinsics (3 x N, last row 0) by implicit differentiation.
  bool Unproject(const Eigen::Vector2d& q, Eigen::Vector3d* v,
                 Eigen::Matrix<double, 3, 2>* dv_dq = nullptr,
                 Eigen::Matrix<double, 3, Eigen::Dynamic>* dv_dintrinsics = nullptr) const;

  bool SameSize(const CameraModel& other) const {
    return width == other.width && height == other.height;
  }
};

// Left camera (cam0) is the reference; right_from_left is the rig's extrinsics.
struct StereoRig {
  CameraModel left;
  CameraModel right;
  Rigid3 right_from_left;
  double Baseline() const { return right_from_left.translation.norm(); }
};

}  // namespace stereocal
