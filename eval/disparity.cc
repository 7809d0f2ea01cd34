#include "eval/disparity.h"

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/pfm.h"
#include "core/session.h"

namespace stereocal::eval {

namespace {
int SgbmMode(const std::string& mode) {
  if (mode == "sgbm") return cv::StereoSGBM::MODE_SGBM;
  if (mode == "sgbm_3way") return cv::StereoSGBM::MODE_SGBM_3WAY;
  if (mode == "hh") return cv::StereoSGBM::MODE_HH;
  if (mode == "hh4") return cv::StereoSGBM::MODE_HH4;
  throw InputError("sgbm: mode '" + mode + "' is not one of sgbm, sgbm_3way, hh, hh4");
}
}  // namespace

void SgbmOptions::Check() const {
  if (num_disparities <= 0 || num_disparities % 16 != 0)
    throw InputError("sgbm: num_disparities must be a positive multiple of 16");
  if (block_size < 1 || block_size % 2 == 0) throw InputError("sgbm: block_size must be odd");
  if (p1 < 0 || p2 < 0 || (p2 > 0 && p2 <= p1))
    throw InputError("sgbm: p1 and p2 must be >= 0 with p2 > p1 (0: the defaults)");
  if (uniqueness < 0 || speckle_window < 0 || speckle_range < 0 || pre_filter_cap < 0)
    throw InputError(
        "sgbm: uniqueness_ratio, speckle_window, speckle_range and pre_filter_cap must be >= 0");
  SgbmMode(mode);
}

cv::Mat ComputeDisparity(const cv::Mat& left_rect, const cv::Mat& right_rect,
                         const SgbmOptions& o) {
  o.Check();
  const int channels = left_rect.channels();
  const int bs2 = o.block_size * o.block_size;
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      o.min_disparity, o.num_disparities, o.block_size, o.p1 > 0 ? o.p1 : 8 * channels * bs2,
      o.p2 > 0 ? o.p2 : 32 * channels * bs2, o.disp12_max_diff, o.pre_filter_cap, o.uniqueness,
      o.speckle_window, o.speckle_range, SgbmMode(o.mode));
  cv::Mat fixed;  // CV_16S, disparity * 16; invalid = (min_disparity - 1) * 16
  sgbm->compute(left_rect, right_rect, fixed);
  cv::Mat d(fixed.size(), CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < fixed.rows; ++y) {
    const int16_t* s = fixed.ptr<int16_t>(y);
    float* t = d.ptr<float>(y);
    for (int x = 0; x < fixed.cols; ++x) t[x] = s[x] < o.min_disparity * 16 ? nan : s[x] / 16.0f;
  }
  return d;
}

void GroundTruthDisparity(const RectificationMaps& maps, const StereoRig& test,
                          const StereoRig& truth, const cv::Mat& truth_depth, cv::Mat* disparity,
                          cv::Mat* dy, cv::Mat* points) {
  CV_Assert(truth_depth.type() == CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  disparity->create(maps.size, CV_32F);
  dy->create(maps.size, CV_32F);
  disparity->setTo(nan);
  dy->setTo(nan);
  if (points) {
    points->create(maps.size, CV_32FC3);
    points->setTo(cv::Scalar::all(nan));
  }
  const Eigen::Matrix3d& R2 = maps.rect.R2;
  const double f = maps.rect.P2(0, 0), fy = maps.rect.P2(1, 1);
  const double cx2 = maps.rect.P2(0, 2), cy2 = maps.rect.P2(1, 2);
  const Eigen::Matrix3d R_true = truth.right_from_left.RotationMatrix();
  const Eigen::Vector3d t_true = truth.right_from_left.translation;
  ParallelFor(maps.size.height, ThreadCount(0), [&](int v) {
    float* dp = disparity->ptr<float>(v);
    float* dyp = dy->ptr<float>(v);
    for (int u = 0; u < maps.size.width; ++u) {
      const Eigen::Vector2d q(maps.map1x.at<float>(v, u), maps.map1y.at<float>(v, u));
      const int qi = static_cast<int>(std::lround(q.x())),
                qj = static_cast<int>(std::lround(q.y()));
      if (qi < 0 || qj < 0 || qi >= truth_depth.cols || qj >= truth_depth.rows) continue;
      const double z = truth_depth.at<float>(qj, qi);
      if (!std::isfinite(z) || z <= 0) continue;
      Eigen::Vector3d ray;
      if (!truth.left.Unproject(q, &ray)) continue;
      const Eigen::Vector3d p_left = z * ray;
      if (points)
        points->at<cv::Vec3f>(v, u) =
            cv::Vec3f(static_cast<float>(p_left.x()), static_cast<float>(p_left.y()),
                      static_cast<float>(p_left.z()));
      const Eigen::Vector3d p_right = R_true * p_left + t_true;
      Eigen::Vector2d qr;
      if (!truth.right.Project(p_right, &qr)) continue;
      Eigen::Vector3d ray_r;
      if (!test.right.Unproject(qr, &ray_r)) continue;
      const Eigen::Vector3d rr = R2 * ray_r;
      if (rr.z() <= 0) continue;
      const double ur = f * rr.x() / rr.z() + cx2, vr = fy * rr.y() / rr.z() + cy2;
      dp[u] = static_cast<float>(u - ur);
      dyp[u] = static_cast<float>(v - vr);
    }
  });
}

void WritePfmMat(const std::string& path, const cv::Mat& m) {
  CV_Assert(m.type() == CV_32F);
  std::vector<float> data(m.total());
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<float>(y), m.ptr<float>(y) + m.cols,
              data.begin() + static_cast<long>(y) * m.cols);
  WriteFileAtomicWith(path, [&](const std::string& tmp) { WritePfm(tmp, m.cols, m.rows, data); });
}

cv::Mat ColourDisparity(const cv::Mat& disparity, double max_disparity) {
  cv::Mat grey(disparity.size(), CV_8U), invalid(disparity.size(), CV_8U);
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = 0; x < disparity.cols; ++x) {
      const float d = disparity.at<float>(y, x);
      const bool ok = std::isfinite(d);
      invalid.at<uint8_t>(y, x) = ok ? 0 : 255;
      grey.at<uint8_t>(y, x) =
          static_cast<uint8_t>(ok ? std::clamp(d / max_disparity * 255.0, 0.0, 255.0) : 0);
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), invalid);
  return colour;
}

}  // namespace stereocal::eval
