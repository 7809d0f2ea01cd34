// Ray-casting renderer through the true lens model.
//
// Intrinsics are constant within a session, so the unit ray direction of every subsample of every
// pixel (camera frame) is computed once per camera by unprojecting through the true distortion
// (CameraModel::Unproject) and reused for every frame; only the pose changes. Rays are grouped in
// tiles with a bounding cone, so each tile only tests the rectangles whose bounding sphere meets
// its cone.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera_model.h"
#include "sim/scene.h"

namespace stereocal::sim {

class CameraRays {
 public:
  // n x n regular subsamples per pixel at offsets ((i + 0.5) / n - 0.5) px from the centre.
  // `vertical_saddle` c: pixel (u, v) shows the ray the model gives (u, v - c fy x y), x and y
  // the pixel's normalised coordinates ((u - cx) / fx, (v - cy) / fy): the image content moves
  // down by c fy x y (ImageSpec::right_vertical_saddle).
  CameraRays(const CameraModel& camera, int supersample, int threads = 1,
             double vertical_saddle = 0);

  int width() const { return w_; }
  int height() const { return h_; }
  int supersample() const { return ss_; }

  static constexpr int kTile = 16;
  int tiles_x() const { return tx_; }
  int tiles_y() const { return ty_; }

  const float* SubRay(int x, int y, int k) const {
    return &sub_[(static_cast<size_t>(y) * w_ + x) * ss_ * ss_ * 3 + 3 * k];
  }
  const float* CenterRay(int x, int y) const {
    return &center_[(static_cast<size_t>(y) * w_ + x) * 3];
  }
  bool Valid(int x, int y) const { return valid_[static_cast<size_t>(y) * w_ + x] != 0; }
  float PixelAngle(int x, int y) const { return angle_[static_cast<size_t>(y) * w_ + x]; }
  const Eigen::Vector3d& TileAxis(int t) const { return tile_axis_[t]; }
  double TileHalfAngle(int t) const { return tile_half_angle_[t]; }

 private:
  int w_, h_, ss_, tx_, ty_;
  std::vector<float> sub_, center_, angle_;
  std::vector<uint8_t> valid_;
  std::vector<Eigen::Vector3d> tile_axis_;
  std::vector<double> tile_half_angle_;
};

// Linear radiance image (0..1 nominal) and, when requested, depth along the camera z of the ray
// through each pixel centre (+inf where the ray hits nothing, i.e. sky).
struct RenderedView {
  int width = 0, height = 0;
  std::vector<float> radiance;
  std::vector<float> depth;
};

// Renders the view of a camera at `world_from_cam`.
RenderedView RenderView(const FrameScene& scene, const CameraRays& rays,
                        const Rigid3& world_from_cam, bool want_depth);

// Sensor: exposure, Gaussian blur (optics), Gaussian read noise, 8-bit quantisation. `noise_seed`
// makes the noise a function of (seed, frame, camera) only.
std::vector<uint8_t> Expose(const RenderedView& view, const ImageSpec& spec, uint64_t noise_seed);

// 8-bit grey PNG.
void WritePng(const std::string& path, int width, int height, const std::vector<uint8_t>& pixels,
              int compression);

}  // namespace stereocal::sim
