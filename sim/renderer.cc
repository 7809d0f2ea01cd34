#include "sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/lens_models.h"
#include "core/parallel.h"

namespace stereocal::sim {

namespace {

// Newton unprojection: iteration cap (warm starts converge in 2-3 steps, cold ones in ~10), the
// smallest Jacobian determinant of a point on the monotonic side, and the residual (normalised
// image coordinates) counted as converged.
constexpr int kMaxNewtonSteps = 60;
constexpr double kMinJacobianDet = 1e-12, kConvergedResidual = 1e-13;
// Tile cones are widened by this (rad) so that float round-off of the rays never culls a hit.
constexpr double kTileConeSlackRad = 1e-4;
// A camera within this factor of a bounding sphere's radius is treated as inside it.
constexpr double kInsideSphereFactor = 1.0001;
// Radiance 1 is full scale of the 8-bit sensor (before `exposure`).
constexpr double kFullScaleDn = 255.0;

// Unprojection through the true lens: Newton on core's forward distortion
// (lens::detail::DistortWithJacobian, the same model lens::Project uses), warm-started from the
// neighbouring sample's solution, which converges in 2-3 steps instead of ~10 from the distorted
// point; that matters for the millions of rays per camera. Accepts only a converged root on the
// monotonic side of the distortion map (positive Jacobian determinant), like core's Unproject.
// It is written for the OpenCV polynomial family (the registry's kOpenCVDistortion coefficients).
struct Unprojector {
  const CameraModel& cam;
  int n_dist;
  double fx, fy, cx, cy;
  explicit Unprojector(const CameraModel& c)
      : cam(c),
        n_dist(OpenCVDistortionCount(c.lens)),
        fx(c.fx()),
        fy(c.fy()),
        cx(c.cx()),
        cy(c.cy()) {
    if (n_dist < 0)
      throw InputError("simulate: the renderer has no unprojection for the lens model " +
                       LensModelName(c.lens) + " (it renders OpenCV's polynomial models)");
  }
  bool Solve(double u, double v, double* x, double* y, bool warm) const {
    const double mx = (u - cx) / fx, my = (v - cy) / fy;
    double px = warm ? *x : mx, py = warm ? *y : my;
    for (int it = 0; it < kMaxNewtonSteps; ++it) {
      double xd, yd, J[4];
      if (!lens::detail::DistortWithJacobian(n_dist, cam.intrinsics.data() + 4, px, py, &xd, &yd,
                                             J))
        return false;
      const double ex = xd - mx, ey = yd - my;
      const double det = J[0] * J[3] - J[1] * J[2];
      if (!(det > kMinJacobianDet)) return false;
      if (std::abs(ex) + std::abs(ey) < kConvergedResidual) {
        *x = px;
        *y = py;
        return true;
      }
      px -= (J[3] * ex - J[1] * ey) / det;
      py -= (-J[2] * ex + J[0] * ey) / det;
      if (!std::isfinite(px) || !std::isfinite(py)) return false;
    }
    return false;
  }
};

}  // namespace

CameraRays::CameraRays(const CameraModel& camera, int supersample, int threads,
                       double vertical_saddle)
    : w_(camera.width), h_(camera.height), ss_(supersample) {
  const size_t n = static_cast<size_t>(w_) * h_;
  const int k = ss_ * ss_;
  sub_.assign(n * k * 3, 0.f);
  center_.assign(n * 3, 0.f);
  angle_.assign(n, 0.f);
  valid_.assign(n, 0);
  const Unprojector un(camera);
  auto row = [&](int y) {
    double wx = 0, wy = 0;
    bool warm = false;
    auto unit_ray = [&](double u, double v, Eigen::Vector3d* d) {
      if (vertical_saddle != 0)
        v -= vertical_saddle * un.fy * ((u - un.cx) / un.fx) * ((v - un.cy) / un.fy);
      double x = wx, yy = wy;
      if (!un.Solve(u, v, &x, &yy, warm) && !(warm && un.Solve(u, v, &x, &yy, false))) {
        warm = false;
        return false;
      }
      wx = x;
      wy = yy;
      warm = true;
      *d = Eigen::Vector3d(x, yy, 1.0).normalized();
      return true;
    };
    for (int x = 0; x < w_; ++x) {
      const size_t i = static_cast<size_t>(y) * w_ + x;
      Eigen::Vector3d c, cx;
      if (!unit_ray(x, y, &c) || !unit_ray(x + 1, y, &cx)) continue;
      bool ok = true;
      for (int sy = 0; sy < ss_ && ok; ++sy)
        for (int sx = 0; sx < ss_ && ok; ++sx) {
          Eigen::Vector3d d;
          ok = unit_ray(x + (sx + 0.5) / ss_ - 0.5, y + (sy + 0.5) / ss_ - 0.5, &d);
          if (ok)
            for (int j = 0; j < 3; ++j)
              sub_[(i * k + sy * ss_ + sx) * 3 + j] = static_cast<float>(d[j]);
        }
      if (!ok) continue;
      for (int j = 0; j < 3; ++j) center_[i * 3 + j] = static_cast<float>(c[j]);
      angle_[i] = static_cast<float>(std::acos(std::clamp(c.dot(cx), -1.0, 1.0)));
      valid_[i] = 1;
    }
  };
  ParallelFor(h_, threads, row);
  tx_ = (w_ + kTile - 1) / kTile;
  ty_ = (h_ + kTile - 1) / kTile;
  tile_axis_.resize(static_cast<size_t>(tx_) * ty_);
  tile_half_angle_.resize(tile_axis_.size());
  for (int ty = 0; ty < ty_; ++ty)
    for (int tx = 0; tx < tx_; ++tx) {
      const int t = ty * tx_ + tx;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      const int x1 = std::min(w_, (tx + 1) * kTile), y1 = std::min(h_, (ty + 1) * kTile);
      for (int y = ty * kTile; y < y1; ++y)
        for (int x = tx * kTile; x < x1; ++x)
          if (Valid(x, y))
            sum += Eigen::Vector3d(CenterRay(x, y)[0], CenterRay(x, y)[1], CenterRay(x, y)[2]);
      const Eigen::Vector3d axis = sum.norm() > 0 ? sum.normalized() : Eigen::Vector3d::UnitZ();
      double min_cos = 1.0;
      for (int y = ty * kTile; y < y1; ++y)
        for (int x = tx * kTile; x < x1; ++x) {
          if (!Valid(x, y)) continue;
          for (int s = 0; s < k; ++s) {
            const float* d = SubRay(x, y, s);
            min_cos = std::min(min_cos, axis.dot(Eigen::Vector3d(d[0], d[1], d[2])));
          }
          const float* c = CenterRay(x, y);
          min_cos = std::min(min_cos, axis.dot(Eigen::Vector3d(c[0], c[1], c[2])));
        }
      tile_axis_[t] = axis;
      tile_half_angle_[t] = std::acos(std::clamp(min_cos, -1.0, 1.0)) + kTileConeSlackRad;
    }
}

RenderedView RenderView(const FrameScene& scene, const CameraRays& rays,
                        const Rigid3& world_from_cam, bool want_depth) {
  RenderedView out;
  out.width = rays.width();
  out.height = rays.height();
  out.radiance.assign(static_cast<size_t>(out.width) * out.height, 0.f);
  if (want_depth) out.depth.assign(out.radiance.size(), INFINITY);
  const Eigen::Matrix3d R = world_from_cam.RotationMatrix();
  const Eigen::Vector3d o = world_from_cam.translation;
  const int ss = rays.supersample(), k = ss * ss;
  const float inv_k = 1.0f / k;

  // All rectangles of this frame.
  std::vector<const Rect*> all;
  for (const Rect& r : scene.fixed->rects) all.push_back(&r);
  for (const Rect& r : scene.moving) all.push_back(&r);
  // Per rectangle: direction and angular radius of its bounding sphere as seen from the camera.
  struct Cone {
    Eigen::Vector3d dir_cam;
    double angle;
    bool always;
  };
  std::vector<Cone> cones(all.size());
  for (size_t i = 0; i < all.size(); ++i) {
    const Eigen::Vector3d w = R.transpose() * (all[i]->sphere_center - o);
    const double dist = w.norm();
    if (dist <= all[i]->sphere_radius * kInsideSphereFactor) {
      cones[i] = {Eigen::Vector3d::UnitZ(), 0, true};
    } else {
      cones[i] = {w / dist, std::asin(all[i]->sphere_radius / dist), false};
    }
  }
  RectList list;
  for (int ty = 0; ty < rays.tiles_y(); ++ty) {
    for (int tx = 0; tx < rays.tiles_x(); ++tx) {
      const int t = ty * rays.tiles_x() + tx;
      const Eigen::Vector3d& axis = rays.TileAxis(t);
      const double half = rays.TileHalfAngle(t);
      list.rects.clear();
      for (size_t i = 0; i < all.size(); ++i) {
        if (cones[i].always) {
          list.rects.push_back(all[i]);
          continue;
        }
        const double ang = std::acos(std::clamp(axis.dot(cones[i].dir_cam), -1.0, 1.0));
        if (ang <= half + cones[i].angle) list.rects.push_back(all[i]);
      }
      const int x1 = std::min(out.width, (tx + 1) * CameraRays::kTile);
      const int y1 = std::min(out.height, (ty + 1) * CameraRays::kTile);
      for (int y = ty * CameraRays::kTile; y < y1; ++y) {
        for (int x = tx * CameraRays::kTile; x < x1; ++x) {
          if (!rays.Valid(x, y)) continue;
          const size_t i = static_cast<size_t>(y) * out.width + x;
          const double fp = rays.PixelAngle(x, y) / ss;
          float sum = 0;
          for (int s = 0; s < k; ++s) {
            const float* dc = rays.SubRay(x, y, s);
            const Eigen::Vector3d d = R * Eigen::Vector3d(dc[0], dc[1], dc[2]);
            sum += Trace(scene, list, o, d, fp, true).value;
          }
          out.radiance[i] = sum * inv_k;
          if (want_depth) {
            const float* dc = rays.CenterRay(x, y);
            const Eigen::Vector3d d = R * Eigen::Vector3d(dc[0], dc[1], dc[2]);
            const double tt = Trace(scene, list, o, d, fp, false).t;
            // Unit ray: depth along the camera z axis is t * d_cam.z.
            if (std::isfinite(tt)) out.depth[i] = static_cast<float>(tt * dc[2]);
          }
        }
      }
    }
  }
  return out;
}

std::vector<uint8_t> Expose(const RenderedView& view, const ImageSpec& spec, uint64_t noise_seed) {
  cv::Mat1f img(view.height, view.width, const_cast<float*>(view.radiance.data()));
  cv::Mat1f work = img * spec.exposure * kFullScaleDn;
  if (spec.blur_sigma_px > 0)
    cv::GaussianBlur(work, work, cv::Size(0, 0), spec.blur_sigma_px, spec.blur_sigma_px,
                     cv::BORDER_REFLECT);
  if (spec.read_noise_dn > 0) {
    cv::Mat1f noise(view.height, view.width);
    cv::RNG rng(noise_seed | 1ULL);  // OpenCV's RNG: deterministic for a given state
    rng.fill(noise, cv::RNG::NORMAL, 0.0, spec.read_noise_dn);
    work += noise;
  }
  cv::Mat1b out8;
  work.convertTo(out8, CV_8U);  // rounds and saturates
  return std::vector<uint8_t>(out8.begin(), out8.end());
}

void WritePng(const std::string& path, int width, int height, const std::vector<uint8_t>& pixels,
              int compression) {
  cv::Mat1b m(height, width, const_cast<uint8_t*>(pixels.data()));
  if (!cv::imwrite(path, m, {cv::IMWRITE_PNG_COMPRESSION, compression}))
    throw RuntimeFailure(path + ": cannot write PNG");
}

}  // namespace stereocal::sim
