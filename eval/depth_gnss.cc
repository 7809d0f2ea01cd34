#include "eval/depth_gnss.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "eval/projection_diff.h"

namespace stereocal::eval {

void DepthVsGnssOptions::Check() const {
  if (!(sigma_d_px > 0)) throw InputError("depth vs GNSS: sigma_d must be positive");
  if (bin_edges_m.size() < 2) throw InputError("depth vs GNSS: need at least two bin edges");
  if (!(registration_gate > 0 && registration_gate < 1))
    throw InputError("depth vs GNSS: registration_gate must lie in (0, 1)");
}

namespace {

// Ray (origin o, direction d) against the axis-aligned box |x_i| <= h_i (slab method): entry
// distance, or -1 when missed.
double RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h) {
  double t0 = -std::numeric_limits<double>::infinity(),
         t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (std::abs(o[i]) > h[i]) return -1;
      continue;
    }
    double a = (-h[i] - o[i]) / d[i], b = (h[i] - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t1 <= 0) return -1;
  return t0 > 0 ? t0 : -1;  // camera inside the box: no measurement
}

// The sample nearest to `t` (the earlier one on a tie) in a time-sorted track.
template <typename Sample>
const Sample& Nearest(const std::vector<Sample>& s, int64_t t) {
  auto it = std::lower_bound(s.begin(), s.end(), t,
                             [](const Sample& a, int64_t b) { return a.t_ns < b; });
  if (it == s.end()) return s.back();
  if (it != s.begin() && (t - std::prev(it)->t_ns) < (it->t_ns - t)) return *std::prev(it);
  return *it;
}

}  // namespace

namespace {

// Nearer than this the hull box is behind or at the camera for the pinhole projection.
constexpr double kMinCornerDepthM = 0.5;
// Registration search: a coarse grid on every 4th pixel, then 1 px within +-7 px of its best.
constexpr int kCoarseStepPx = 8;
constexpr int kCoarsePixelStride = 4;
constexpr int kFineRadiusPx = 7;
constexpr int kMaxShiftPx = 300;  // the search never goes further, whatever the GNSS sigma
// A stereo depth within max(3 band, 5 % of the range) of the hull's counts as on the hull.
constexpr double kOnHullBands = 3.0;

struct HullPixel {
  int u, v;
  double z;  // hull depth along the rectified z axis
};

// The hull box's silhouette in the rectified left image (eroded against disparity bleeding at its
// edges) with the ray-cast hull depth of each pixel, independent of the stereo data. Sets the box,
// in_view or the reason in `fr`.
std::vector<HullPixel> HullSilhouette(const Rigid3& rect_from_boat, const Eigen::Vector3d& h,
                                      const Rectification& rect, const cv::Size& size,
                                      const DepthVsGnssOptions& o, DepthFrame& fr) {
  const double f = rect.f_px, cx = rect.cx1, cy = rect.cy;
  std::vector<cv::Point> corners;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c((k & 1 ? 1 : -1) * h.x(), (k & 2 ? 1 : -1) * h.y(),
                            (k & 4 ? 1 : -1) * h.z());
    const Eigen::Vector3d p = rect_from_boat * c;
    if (p.z() < kMinCornerDepthM) {
      fr.reason = "target behind or at the camera";
      return {};
    }
    corners.emplace_back(static_cast<int>(std::lround(f * p.x() / p.z() + cx)),
                         static_cast<int>(std::lround(f * p.y() / p.z() + cy)));
  }
  std::vector<cv::Point> hull;
  cv::convexHull(corners, hull);
  fr.box = cv::boundingRect(hull) & cv::Rect(0, 0, size.width, size.height);
  if (fr.box.area() == 0) {
    fr.reason = "target outside the image";
    return {};
  }
  fr.in_view = true;
  cv::Mat mask = cv::Mat::zeros(size, CV_8U);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  if (o.erode_px > 0) cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), o.erode_px);
  const Rigid3 boat_from_rect = rect_from_boat.Inverse();
  std::vector<HullPixel> hull_px;
  for (int v = fr.box.y; v < fr.box.y + fr.box.height; ++v) {
    for (int u = fr.box.x; u < fr.box.x + fr.box.width; ++u) {
      if (!mask.at<uint8_t>(v, u)) continue;
      const Eigen::Vector3d ray((u - cx) / f, (v - cy) / f, 1.0);
      const double t = RayBox(boat_from_rect.translation, boat_from_rect.rotation * ray, h);
      if (t > 0) hull_px.push_back({u, v, t});  // ray has z = 1: t is the depth along rectified z
    }
  }
  return hull_px;
}

// Registration: GNSS errors (metres, vertical worst) move the silhouette by tens to hundreds of
// pixels at short range while changing the range little. The silhouette is shifted over
// +-registration_sigmas of the relative GNSS error (sigma_h horizontal, sigma_v vertical) to where
// most pixels have a stereo depth near the hull depth (the "disparity blob"); coarse grid, then
// 1 px. Returns the shift (du, dv).
cv::Point RegisterSilhouette(const std::vector<HullPixel>& hull_px, double sigma_h, double sigma_v,
                             const Rectification& rect, const cv::Mat& disparity,
                             const DepthVsGnssOptions& o, double* registered_fraction) {
  const double f = rect.f_px;
  const double z_hull = hull_px[hull_px.size() / 2].z;
  const double band = std::hypot(z_hull * z_hull / (f * rect.baseline_m) * o.sigma_d_px, sigma_h);
  const double tol = std::max(kOnHullBands * band, o.registration_gate * z_hull);
  const int mu = std::min(
      kMaxShiftPx, static_cast<int>(std::ceil(f * o.registration_sigmas * sigma_h / z_hull)));
  const int mv = std::min(
      kMaxShiftPx, static_cast<int>(std::ceil(f * o.registration_sigmas * sigma_v / z_hull)));
  auto score = [&](int du, int dv, int stride) {
    int n = 0;
    for (size_t i = 0; i < hull_px.size(); i += stride) {
      const int u = hull_px[i].u + du, v = hull_px[i].v + dv;
      if (u < 0 || v < 0 || u >= disparity.cols || v >= disparity.rows) continue;
      const float d = disparity.at<float>(v, u);
      if (!std::isfinite(d) || d <= 0) continue;
      if (std::abs(rect.DepthFromDisparity(d) - hull_px[i].z) < tol) ++n;
    }
    return n;
  };
  int best_du = 0, best_dv = 0, best = score(0, 0, kCoarsePixelStride);
  if (mu > kCoarseStepPx || mv > kCoarseStepPx) {
    for (int dv = -mv; dv <= mv; dv += kCoarseStepPx)
      for (int du = -mu; du <= mu; du += kCoarseStepPx) {
        const int sc = score(du, dv, kCoarsePixelStride);
        if (sc > best ||
            (sc == best && std::abs(du) + std::abs(dv) < std::abs(best_du) + std::abs(best_dv))) {
          best = sc;
          best_du = du;
          best_dv = dv;
        }
      }
  }
  // 1 px refinement, never beyond the search range.
  const int cu = best_du, cv = best_dv;
  best = score(cu, cv, 1);
  for (int dv = std::max(-mv, cv - kFineRadiusPx); dv <= std::min(mv, cv + kFineRadiusPx); ++dv)
    for (int du = std::max(-mu, cu - kFineRadiusPx); du <= std::min(mu, cu + kFineRadiusPx); ++du) {
      const int sc = score(du, dv, 1);
      if (sc > best) {
        best = sc;
        best_du = du;
        best_dv = dv;
      }
    }
  *registered_fraction = static_cast<double>(best) / static_cast<double>(hull_px.size());
  return {best_du, best_dv};
}

// Per-pixel stereo depth minus hull depth over the registered silhouette, after the disparity-blob
// refinement (stereo data only: keep the pixels near the median stereo depth, which drops sea or
// background leaking through the silhouette).
void CompareWithHull(const std::vector<HullPixel>& hull_px, cv::Point shift,
                     const Rectification& rect, const cv::Mat& disparity,
                     const DepthVsGnssOptions& o, DepthFrame& fr) {
  std::vector<double> zm, zs;
  for (const auto& hp : hull_px) {
    const int u = hp.u + shift.x, v = hp.v + shift.y;
    if (u < 0 || v < 0 || u >= disparity.cols || v >= disparity.rows) continue;
    const float d = disparity.at<float>(v, u);
    if (!std::isfinite(d) || d <= 0) continue;
    zm.push_back(hp.z);
    zs.push_back(rect.DepthFromDisparity(d));
  }
  if (static_cast<int>(zs.size()) < o.min_pixels) {
    fr.reason = "fewer than " + std::to_string(o.min_pixels) + " valid disparities on the target";
    fr.in_view = true;
    fr.pixels = static_cast<int>(zs.size());
    return;
  }
  const double zs_med = Percentile(zs, 50);
  std::vector<double> err, zm_kept, zs_kept;
  for (size_t i = 0; i < zs.size(); ++i) {
    if (std::abs(zs[i] - zs_med) > o.blob_tolerance * zs_med) continue;
    err.push_back(zs[i] - zm[i]);
    zm_kept.push_back(zm[i]);
    zs_kept.push_back(zs[i]);
  }
  fr.pixels = static_cast<int>(err.size());
  if (fr.pixels < o.min_pixels) {
    fr.reason = "disparity blob too small";
    return;
  }
  fr.range_m = Percentile(zm_kept, 50);
  fr.stereo_range_m = Percentile(zs_kept, 50);
  fr.error_m = Percentile(err, 50);
  fr.sigma_z_m = fr.range_m * fr.range_m / (rect.f_px * rect.baseline_m) * o.sigma_d_px;
}

// The hull box (half sizes h, pose rect_from_boat) against the disparity map: silhouette,
// registration within the position uncertainty (sigma_h horizontal, sigma_v vertical), per-pixel
// error. `fr` carries t_ns and heading_from_course in, the rest out.
void MeasureHull(const Rigid3& rect_from_boat, const Eigen::Vector3d& h, double sigma_h,
                 double sigma_v, const Rectification& rect, const cv::Mat& disparity,
                 const DepthVsGnssOptions& o, DepthFrame& fr,
                 const std::optional<cv::Point>& registration = std::nullopt) {
  if (!(h.minCoeff() > 0)) {
    fr.reason = "target hull size missing in session.yaml";
    return;
  }
  const std::vector<HullPixel> hull_px =
      HullSilhouette(rect_from_boat, h, rect, disparity.size(), o, fr);
  if (!fr.reason.empty()) return;
  if (static_cast<int>(hull_px.size()) < o.min_pixels) {
    fr.reason = "target silhouette too small";
    return;
  }
  fr.sigma_gnss_m = sigma_h;
  fr.registered_fraction = 1;
  const cv::Point shift = registration ? *registration
                                       : RegisterSilhouette(hull_px, sigma_h, sigma_v, rect,
                                                            disparity, o, &fr.registered_fraction);
  fr.shift_u = shift.x;
  fr.shift_v = shift.y;
  fr.box.x += shift.x;
  fr.box.y += shift.y;
  CompareWithHull(hull_px, shift, rect, disparity, o, fr);
}

}  // namespace

TargetDepthInputs LoadTargetDepthInputs(const Session& session) {
  TargetDepthInputs d;
  if (!session.HasNav()) {
    d.unavailable = "session has no own-ship navigation (nav0/)";
  } else if (session.TargetNames().empty()) {
    d.unavailable = "session has no target boat GNSS track (target0/)";
  } else if (!session.info().body_from_cam0) {
    d.unavailable = "session.yaml has no body_from_cam0 (camera mounting)";
  }
  if (!d.unavailable.empty()) return d;
  d.nav = session.LoadNav();
  for (const auto& name : session.TargetNames()) {
    const TargetBoatSpec* spec = session.TargetBoat(name);
    if (!spec) {
      d.warnings.push_back(name + " has no entry in session.yaml target_boats; skipped");
      continue;
    }
    d.targets.emplace_back(name, session.LoadTarget(name));
    d.specs.push_back(*spec);
  }
  if (d.targets.empty())
    d.unavailable = "no target boat has a size/antenna entry in session.yaml target_boats";
  return d;
}

DepthFrame MeasureTargetDepth(const DepthContext& ctx, const Rectification& rect,
                              const cv::Mat& disparity, int64_t t_ns, const DepthVsGnssOptions& o,
                              const std::optional<cv::Point>& registration) {
  DepthFrame fr;
  fr.t_ns = t_ns;
  if (!ctx.nav->Covers(t_ns)) {
    fr.reason = "own-ship nav does not cover the frame";
    return fr;
  }
  if (!ctx.target->Covers(t_ns)) {
    fr.reason = "target GNSS does not cover the frame";
    return fr;
  }
  const LocalNed& ned = ctx.nav->frame();
  const Eigen::Vector3d antenna_ned = ctx.target->PositionNed(ned, t_ns);
  // Heading = course over ground from +-0.5 s of the track (clamped to its coverage).
  constexpr int64_t kCourseHalfWindowNs = 500'000'000;
  const auto& ts = ctx.target->samples();
  const int64_t ta = std::max(ts.front().t_ns, t_ns - kCourseHalfWindowNs);
  const int64_t tb = std::min(ts.back().t_ns, t_ns + kCourseHalfWindowNs);
  double yaw = 0;
  fr.heading_from_course = false;
  if (tb > ta) {
    const Eigen::Vector3d dp = ctx.target->PositionNed(ned, tb) - ctx.target->PositionNed(ned, ta);
    const double speed = dp.head<2>().norm() / ((tb - ta) * 1e-9);
    if (speed >= o.min_speed_mps) {
      yaw = std::atan2(dp.y(), dp.x());
      fr.heading_from_course = true;
    }
  }
  // Level boat: nav_from_boat = Rz(yaw); hull-box centre = antenna - R * antenna offset.
  const Rigid3 nav_from_boat_rot = Rigid3::FromRollPitchYaw(0, 0, yaw);
  const Eigen::Vector3d centre_ned = antenna_ned - nav_from_boat_rot.rotation * ctx.spec.antenna_m;
  const Rigid3 nav_from_boat(nav_from_boat_rot.rotation, centre_ned);
  const Rigid3 nav_from_cam0 = ctx.nav->NavFromBody(t_ns) * ctx.body_from_cam0;
  const Rigid3 rect_from_cam0(rect.R1, Eigen::Vector3d::Zero());
  const Rigid3 rect_from_boat = rect_from_cam0 * nav_from_cam0.Inverse() * nav_from_boat;
  const TargetSample& tsn = Nearest(ts, t_ns);
  const NavSample& ns = Nearest(ctx.nav->samples(), t_ns);
  const double sigma_h = std::sqrt(tsn.std_h * tsn.std_h +
                                   0.5 * (ns.std_north * ns.std_north + ns.std_east * ns.std_east));
  const double sigma_v = std::sqrt(tsn.std_v * tsn.std_v + ns.std_down * ns.std_down);
  MeasureHull(rect_from_boat, 0.5 * ctx.spec.size_m, sigma_h, sigma_v, rect, disparity, o, fr,
              registration);
  return fr;
}

Rigid3 PoseTrack::At(int64_t t) const {
  auto it = std::upper_bound(t_ns.begin(), t_ns.end(), t);
  if (it == t_ns.begin()) return nav_from_x.front();
  if (it == t_ns.end()) return nav_from_x.back();
  const size_t i = static_cast<size_t>(it - t_ns.begin()) - 1;
  const double a = static_cast<double>(t - t_ns[i]) / static_cast<double>(t_ns[i + 1] - t_ns[i]);
  return InterpolatePose(nav_from_x[i], nav_from_x[i + 1], a);
}

namespace {
// A truth pose CSV: timestamp in column 0, NED position at `ned_col`..+2 and roll pitch yaw at
// `rpy_col`..+2; `names` are the six column names used in error messages.
PoseTrack ReadPoseCsv(const std::string& path, size_t columns, size_t ned_col, size_t rpy_col,
                      const char* const (&names)[6]) {
  PoseTrack p;
  for (const CsvRow& r : ReadCsvRows(path, columns)) {
    p.t_ns.push_back(CsvInt64(path, r, 0, "timestamp"));
    const Eigen::Vector3d ned(CsvDouble(path, r, ned_col, names[0]),
                              CsvDouble(path, r, ned_col + 1, names[1]),
                              CsvDouble(path, r, ned_col + 2, names[2]));
    p.nav_from_x.push_back(Rigid3::FromRollPitchYaw(
        CsvDouble(path, r, rpy_col, names[3]), CsvDouble(path, r, rpy_col + 1, names[4]),
        CsvDouble(path, r, rpy_col + 2, names[5]), ned));
  }
  if (p.t_ns.size() < 2) throw FileError(path, "fewer than 2 samples");
  return p;
}
}  // namespace

PoseTrack ReadTruthNav(const std::string& path) {
  static const char* const kNames[6] = {"north", "east", "down", "roll", "pitch", "yaw"};
  return ReadPoseCsv(path, 10, 7, 4, kNames);
}

PoseTrack ReadTruthTarget(const std::string& path) {
  static const char* const kNames[6] = {"hull north", "hull east", "hull down",
                                        "roll",       "pitch",     "yaw"};
  return ReadPoseCsv(path, 13, 7, 10, kNames);
}

DepthFrame MeasureTargetDepthTruth(const PoseTrack& nav_from_body, const PoseTrack& nav_from_boat,
                                   const Rigid3& body_from_cam0, const Eigen::Vector3d& size_m,
                                   const Rectification& rect, const cv::Mat& disparity,
                                   int64_t t_ns, const DepthVsGnssOptions& o) {
  DepthFrame fr;
  fr.t_ns = t_ns;
  if (!nav_from_body.Covers(t_ns) || !nav_from_boat.Covers(t_ns)) {
    fr.reason = "truth tracks do not cover the frame";
    return fr;
  }
  const Rigid3 rect_from_cam0(rect.R1, Eigen::Vector3d::Zero());
  const Rigid3 rect_from_boat =
      rect_from_cam0 * (nav_from_body.At(t_ns) * body_from_cam0).Inverse() * nav_from_boat.At(t_ns);
  // True poses: a few centimetres of search for the silhouette's edge rounding only.
  constexpr double kTruePoseSearchSigmaM = 0.02;
  MeasureHull(rect_from_boat, 0.5 * size_m, kTruePoseSearchSigmaM, kTruePoseSearchSigmaM, rect,
              disparity, o, fr);
  fr.sigma_gnss_m = 0;
  return fr;
}

std::vector<DepthBin> BinDepthFrames(const std::vector<DepthFrame>& frames,
                                     const DepthVsGnssOptions& o) {
  std::vector<DepthBin> bins;
  for (size_t b = 0; b + 1 < o.bin_edges_m.size(); ++b) {
    DepthBin bin;
    bin.range_min_m = o.bin_edges_m[b];
    bin.range_max_m = o.bin_edges_m[b + 1];
    std::vector<double> e, ae, r, sg;
    for (const auto& f : frames) {
      if (!f.in_view || f.pixels == 0 || !f.reason.empty()) continue;
      if (f.range_m < bin.range_min_m || f.range_m >= bin.range_max_m) continue;
      e.push_back(f.error_m);
      ae.push_back(std::abs(f.error_m));
      r.push_back(f.range_m);
      sg.push_back(f.sigma_gnss_m);
    }
    bin.count = static_cast<int>(e.size());
    if (bin.count > 0) {
      double s = 0;
      for (double x : e) s += x;
      bin.bias_m = s / bin.count;
      bin.median_abs_error_m = Percentile(ae, 50);
      bin.p95_abs_error_m = Percentile(ae, 95);
      bin.median_range_m = Percentile(r, 50);
      bin.sigma_gnss_m = Percentile(sg, 50);
      // sigma_Z needs f and B: frames carry it per frame; take the value at the median range.
      std::vector<double> sz;
      for (const auto& f : frames)
        if (f.reason.empty() && f.in_view && f.range_m >= bin.range_min_m &&
            f.range_m < bin.range_max_m)
          sz.push_back(f.sigma_z_m);
      bin.sigma_z_m = Percentile(sz, 50);
      const double band = std::hypot(bin.sigma_z_m, bin.sigma_gnss_m);
      bin.within_2sigma = bin.median_abs_error_m <= 2 * band;
      bin.unbiased_1sigma = std::abs(bin.bias_m) <= band;
    } else {
      bin.bias_m = bin.median_abs_error_m = bin.p95_abs_error_m = std::nan("");
    }
    bins.push_back(bin);
  }
  return bins;
}

}  // namespace stereocal::eval
