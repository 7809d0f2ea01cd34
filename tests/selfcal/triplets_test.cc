// Triplet building (selfcal/triplets.h) phase by phase on synthetic input: the ratio test and
// mutual check on hand-made nearest neighbours, the epipolar gate and fundamental-matrix RANSAC on
// points projected through a known rig (with outliers), the images of each constellation, the join
// of stereo and temporal matches into triplets, the bucketing, and the whole build on images
// rendered from a two-plane scene (OpenCV remap of random textures; independent of the code under
// test).
#include "selfcal/triplets.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/rigid3.h"
#include "selfcal/triplets_internal.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::selfcal;
using namespace stereocal::selfcal::triplets_internal;

namespace {

// A pinhole rig: the right camera 1.8 m to the right, toed in by 1 degree.
StereoRig PinholeRig(int width = 400, int height = 300) {
  StereoRig rig;
  rig.left = CameraModel(LensModel::kPinhole, {400, 400, width / 2.0, height / 2.0}, width, height);
  rig.right = CameraModel(LensModel::kPinhole, {402, 401, width / 2.0 + 3, height / 2.0 - 2}, width,
                          height);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(-1.0 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d right_centre(1.8, 0.02, -0.01);
  rig.right_from_left = Rigid3(R, Eigen::Vector3d(-(R * right_centre)));
  return rig;
}

Eigen::Vector2d PinholePixel(const CameraModel& cam, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = cam.K() * p;
  return q.head<2>() / q.z();
}

// Features with keypoints only (no descriptors): undistorted = detected for a pinhole camera.
Features FeaturesAt(const std::vector<Eigen::Vector2d>& q) {
  Features f;
  f.q = q;
  f.q_und = q;
  f.ok.assign(q.size(), true);
  return f;
}

// n stereo correspondences of landmarks 5-60 m away, undistorted pixels; the first `outliers`
// right pixels replaced by uniform random ones.
void StereoPoints(const StereoRig& rig, int n, int outliers, unsigned seed,
                  std::vector<Eigen::Vector2d>* left, std::vector<Eigen::Vector2d>* right) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  while (static_cast<int>(left->size()) < n) {
    const Eigen::Vector2d ql(20 + uni(rng) * (rig.left.width - 40),
                             20 + uni(rng) * (rig.left.height - 40));
    const Eigen::Vector3d ray = rig.left.K().inverse() * ql.homogeneous();
    const Eigen::Vector3d p_right = rig.right_from_left * (ray * (5 + 55 * uni(rng)));
    if (p_right.z() <= 0) continue;
    Eigen::Vector2d qr = PinholePixel(rig.right, p_right);
    if (static_cast<int>(left->size()) < outliers)
      qr = Eigen::Vector2d(uni(rng) * rig.right.width, uni(rng) * rig.right.height);
    left->push_back(ql);
    right->push_back(qr);
  }
}

}  // namespace

TEST_CASE("ratio test and mutual check keep unambiguous mutual nearest neighbours",
          "[selfcal][triplets]") {
  // a has 4 keypoints, b 4; (query, train, distance), two nearest neighbours each.
  const std::vector<std::vector<cv::DMatch>> ab = {
      {cv::DMatch(0, 0, 1.0f), cv::DMatch(0, 1, 10.0f)},  // clear, mutual: kept
      {cv::DMatch(1, 1, 8.0f), cv::DMatch(1, 2, 9.0f)},   // ambiguous: 8 >= 0.8 x 9
      {cv::DMatch(2, 2, 1.0f), cv::DMatch(2, 0, 5.0f)},   // clear, but b2's best is a1
      {cv::DMatch(3, 3, 1.0f), cv::DMatch(3, 0, 9.0f)}};  // clear, mutual
  const std::vector<std::vector<cv::DMatch>> ba = {
      {cv::DMatch(0, 0, 1.0f), cv::DMatch(0, 2, 10.0f)},
      {cv::DMatch(1, 1, 8.0f), cv::DMatch(1, 3, 30.0f)},
      {cv::DMatch(2, 1, 1.0f), cv::DMatch(2, 0, 5.0f)},
      {cv::DMatch(3, 3, 1.0f), cv::DMatch(3, 1, 9.0f)}};
  std::vector<bool> ok_a(4, true), ok_b(4, true);
  std::vector<Match> m = RatioMutualMatches(ab, ba, ok_a, ok_b, 0.8);
  REQUIRE(m.size() == 2);
  CHECK(m[0].i == 0);
  CHECK(m[0].j == 0);
  CHECK(m[0].distance == 1.0f);
  CHECK(m[1].i == 3);
  CHECK(m[1].j == 3);
  // A keypoint whose undistortion failed never matches.
  ok_a[3] = false;
  m = RatioMutualMatches(ab, ba, ok_a, ok_b, 0.8);
  REQUIRE(m.size() == 1);
  CHECK(m[0].i == 0);
  // A looser ratio lets the ambiguous pair through (it is mutual: b1's best is a1).
  ok_a[3] = true;
  CHECK(RatioMutualMatches(ab, ba, ok_a, ok_b, 0.95).size() == 3);
  // A single neighbour is no ratio test: dropped.
  CHECK(RatioMutualMatches({{cv::DMatch(0, 0, 1.0f)}}, ba, ok_a, ok_b, 0.8).empty());
}

TEST_CASE("epipolar gate of the current calibration and fundamental-matrix RANSAC",
          "[selfcal][triplets]") {
  const StereoRig rig = PinholeRig();
  std::vector<Eigen::Vector2d> left, right;
  StereoPoints(rig, 80, 16, 3, &left, &right);
  const Eigen::Matrix3d F = RigFundamental(rig);
  for (int k = 16; k < 80; ++k) CHECK(EpipolarDistance(F, left[k], right[k]) < 1e-6);
  // A pixel moved perpendicular to its epipolar line by 3 px is 3 px from it.
  const Eigen::Vector3d line = F * left[20].homogeneous();
  const Eigen::Vector2d normal = line.head<2>().normalized();
  CHECK(EpipolarDistance(F, left[20], right[20] + 3 * normal) == Approx(3).epsilon(1e-6));

  // The gate keeps the true correspondences and drops the outliers farther than 2 px.
  const Features a = FeaturesAt(left), b = FeaturesAt(right);
  std::vector<Match> all;
  for (int k = 0; k < 80; ++k) all.push_back({k, k, 1.0f});
  const std::vector<Match> gated = EpipolarGate(all, a, b, F, 2.0);
  std::set<int> kept;
  for (const Match& m : gated) kept.insert(m.i);
  for (int k = 16; k < 80; ++k) CHECK(kept.count(k) == 1);
  for (int k = 0; k < 16; ++k)
    if (EpipolarDistance(F, left[k], right[k]) >= 2.0) CHECK(kept.count(k) == 0);

  // RANSAC without the calibration: the outliers go, nearly all inliers stay.
  MatchingOptions o;
  const std::vector<bool> inlier = FundamentalInliers(left, right, o);
  REQUIRE(inlier.size() == 80);
  int true_kept = 0;
  for (int k = 16; k < 80; ++k) true_kept += inlier[k];
  CHECK(true_kept >= 58);  // of 64
  for (int k = 0; k < 16; ++k)
    if (EpipolarDistance(F, left[k], right[k]) > 5.0) CHECK_FALSE(inlier[k]);
  // Too few points to tell inliers from outliers: none kept.
  const std::vector<Eigen::Vector2d> few_l(left.begin() + 16, left.begin() + 26),
      few_r(right.begin() + 16, right.begin() + 26);
  const std::vector<bool> few = FundamentalInliers(few_l, few_r, o);
  CHECK(std::count(few.begin(), few.end(), true) == 0);
}

TEST_CASE("the three images of each constellation", "[selfcal][triplets]") {
  // SRE1 at epoch k: (R_k, L_k, L_k-gap); SRE2: (L_k-gap, R_k-gap, R_k).
  const TripletImages s1 = ImagesOf(Constellation::kSre1, 7, 3);
  CHECK(std::vector<int>(s1.epoch, s1.epoch + 3) == std::vector<int>{7, 7, 4});
  CHECK(std::vector<int>(s1.camera, s1.camera + 3) == std::vector<int>{1, 0, 0});
  const TripletImages s2 = ImagesOf(Constellation::kSre2, 7, 3);
  CHECK(std::vector<int>(s2.epoch, s2.epoch + 3) == std::vector<int>{4, 4, 7});
  CHECK(std::vector<int>(s2.camera, s2.camera + 3) == std::vector<int>{0, 1, 1});
}

TEST_CASE("triplets join stereo and temporal matches through the common image",
          "[selfcal][triplets]") {
  // Stereo of the common epoch: left keypoint -> (right keypoint, distance).
  const PairMap stereo = {{0, {5, 1.0f}}, {1, {6, 2.0f}}, {2, {7, 0.5f}}};
  auto sorted = [](std::vector<Candidate> c) {
    std::vector<std::tuple<int, int, int, float>> t;
    for (const Candidate& x : c) t.emplace_back(x.ia, x.ib, x.ic, x.score);
    std::sort(t.begin(), t.end());
    return t;
  };
  // SRE1: the left keypoint continues to L_k-gap; a = right, b = left, c = L_k-gap.
  const PairMap temporal_left = {{0, {10, 0.25f}}, {2, {12, 1.0f}}, {9, {13, 0.1f}}};
  CHECK(sorted(JoinPairMatches(Constellation::kSre1, stereo, temporal_left)) ==
        std::vector<std::tuple<int, int, int, float>>{{5, 0, 10, 1.25f}, {7, 2, 12, 1.5f}});
  // SRE2: the right keypoint (R_k-gap) continues to R_k; a = left, b = right, c = R_k.
  const PairMap temporal_right = {{5, {20, 0.5f}}, {7, {21, 0.5f}}, {8, {22, 0.1f}}};
  CHECK(sorted(JoinPairMatches(Constellation::kSre2, stereo, temporal_right)) ==
        std::vector<std::tuple<int, int, int, float>>{{0, 5, 20, 1.5f}, {2, 7, 21, 1.0f}});
  CHECK(JoinPairMatches(Constellation::kSre1, stereo, {}).empty());
}

TEST_CASE("the third pair's RANSAC drops triplets whose a-c pair is inconsistent",
          "[selfcal][triplets]") {
  const StereoRig rig = PinholeRig();
  std::vector<Eigen::Vector2d> qa, qc;
  StereoPoints(rig, 60, 10, 5, &qa, &qc);
  const Features a = FeaturesAt(qa), c = FeaturesAt(qc);
  std::vector<Candidate> cand;
  for (int k = 0; k < 60; ++k) cand.push_back({k, 100 + k, k, static_cast<float>(k)});
  MatchingOptions o;
  const std::vector<Candidate> kept = VerifyThirdPair(cand, a, c, o);
  const Eigen::Matrix3d F = RigFundamental(rig);
  int inliers = 0;
  for (const Candidate& x : kept) {
    CHECK(x.ib == 100 + x.ia);  // candidates are kept whole, in order
    if (x.ia >= 10) ++inliers;
    if (x.ia < 10) CHECK(EpipolarDistance(F, qa[x.ia], qc[x.ic]) < 5.0);
  }
  CHECK(inliers >= 45);  // of 50
}

TEST_CASE("bucketing keeps the best-scoring candidates per cell of the common image",
          "[selfcal][triplets]") {
  // Keypoints of the common image b: 0-2 in cell (0, 0), 3 in cell (1, 0), 4 in cell (0, 1).
  const std::vector<Eigen::Vector2d> qb = {{10, 10}, {50, 20}, {63.9, 63.9}, {64, 0}, {0, 64}};
  const std::vector<Candidate> cand = {
      {0, 0, 0, 3.0f}, {1, 1, 1, 1.0f}, {2, 2, 2, 2.0f}, {3, 3, 3, 5.0f}, {4, 4, 4, 0.5f}};
  auto ids = [](const std::vector<Candidate>& c) {
    std::vector<int> out;
    for (const Candidate& x : c) out.push_back(x.ib);
    return out;
  };
  CHECK(ids(Bucket(cand, qb, 64, 1)) == std::vector<int>{4, 1, 3});
  CHECK(ids(Bucket(cand, qb, 64, 2)) == std::vector<int>{4, 1, 2, 3});
  CHECK(ids(Bucket(cand, qb, 8, 1)) == std::vector<int>{4, 1, 2, 0, 3});
}

namespace {

// A scene of two textured planes: x < 0 at z = 8 m, the rest at z = 14 m (world frame = the left
// camera's at epoch 0), each with its own blurred-noise texture at 100 px per metre (30 m wide,
// more than any camera here sees).
class TwoPlaneScene {
 public:
  explicit TwoPlaneScene(unsigned seed) {
    cv::RNG rng(seed);
    for (cv::Mat* t : {&near_, &far_}) {
      *t = cv::Mat(3000, 3000, CV_8UC1);
      rng.fill(*t, cv::RNG::UNIFORM, 0, 256);
      cv::GaussianBlur(*t, *t, cv::Size(0, 0), 2.0);
      cv::normalize(*t, *t, 0, 255, cv::NORM_MINMAX);
    }
  }

  // The image of a pinhole camera with cam_from_world rotation R and centre C.
  cv::Mat Render(const CameraModel& cam, const Eigen::Matrix3d& R, const Eigen::Vector3d& C) const {
    cv::Mat near_x(cam.height, cam.width, CV_32F), near_y = near_x.clone();
    cv::Mat far_x = near_x.clone(), far_y = near_x.clone();
    cv::Mat use_near(cam.height, cam.width, CV_8UC1);
    const Eigen::Matrix3d ray_from_pixel = R.transpose() * cam.K().inverse();
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const Eigen::Vector3d ray = ray_from_pixel * Eigen::Vector3d(u, v, 1);
        const Eigen::Vector3d pn = C + ray * ((8 - C.z()) / ray.z());
        const Eigen::Vector3d pf = C + ray * ((14 - C.z()) / ray.z());
        near_x.at<float>(v, u) = static_cast<float>(1500 + 100 * pn.x());
        near_y.at<float>(v, u) = static_cast<float>(1500 + 100 * pn.y());
        far_x.at<float>(v, u) = static_cast<float>(1500 + 100 * pf.x());
        far_y.at<float>(v, u) = static_cast<float>(1500 + 100 * pf.y());
        use_near.at<uchar>(v, u) = pn.x() < 0 ? 255 : 0;
      }
    cv::Mat img, near_img;
    cv::remap(far_, img, far_x, far_y, cv::INTER_LINEAR);
    cv::remap(near_, near_img, near_x, near_y, cv::INTER_LINEAR);
    near_img.copyTo(img, use_near);
    return img;
  }

 private:
  cv::Mat near_, far_;
};

}  // namespace

TEST_CASE("triplets and stereo matches from images of a two-plane scene", "[selfcal][triplets]") {
  test::TempDir tmp("triplets");
  const StereoRig rig = PinholeRig();
  const TwoPlaneScene scene(11);
  const Eigen::Matrix3d R_right = rig.right_from_left.RotationMatrix();
  const Eigen::Vector3d right_centre = -(R_right.transpose() * rig.right_from_left.translation);
  std::vector<StereoEpoch> epochs;
  for (int k = 0; k < 4; ++k) {
    // The rig moves 0.5 m to the right per epoch.
    const Eigen::Vector3d left_centre(0.5 * k - 1.0, 0, 0);
    StereoEpoch e;
    e.left_path = tmp / ("l" + std::to_string(k) + ".png");
    e.right_path = tmp / ("r" + std::to_string(k) + ".png");
    REQUIRE(
        cv::imwrite(e.left_path, scene.Render(rig.left, Eigen::Matrix3d::Identity(), left_centre)));
    REQUIRE(
        cv::imwrite(e.right_path, scene.Render(rig.right, R_right, left_centre + right_centre)));
    e.pose.left_in_nav = left_centre;
    epochs.push_back(e);
  }
  MatchingOptions o;
  o.max_features = 1000;
  const bool both[kNumConstellations] = {true, true};
  const int gap = 1;
  const TripletBuild tb = BuildTriplets(epochs, rig, gap, both, o, 2);
  for (int c = 0; c < kNumConstellations; ++c) {
    INFO("constellation " << c);
    CHECK(tb.counts[c].bucketed > 30);
    CHECK(tb.counts[c].matched >= tb.counts[c].verified);
    CHECK(tb.counts[c].verified >= tb.counts[c].bucketed);
  }
  REQUIRE(!tb.data.triplets.empty());
  const Eigen::Matrix3d F = RigFundamental(rig);
  using Pixels = std::tuple<int, double, double, double, double>;  // epoch, left, right
  std::multiset<Pixels> stereo;
  for (const StereoMatch& m : tb.data.stereo_matches) {
    stereo.insert({m.epoch, m.ql.x(), m.ql.y(), m.qr.x(), m.qr.y()});
    CHECK(EpipolarDistance(F, m.ql, m.qr) < o.epipolar_threshold_px);
  }
  std::set<Pixels> triplet_stereo;
  std::set<std::tuple<int, int, int, int>> cells;  // constellation, epoch, common-image cell
  for (const Triplet& t : tb.data.triplets) {
    const TripletImages im = ImagesOf(t.constellation, t.epoch, gap);
    for (int i = 0; i < 3; ++i) {
      CHECK(t.obs[i].epoch == im.epoch[i]);
      CHECK(t.obs[i].camera == im.camera[i]);
      CHECK(t.obs[i].pose.left_in_nav == epochs[im.epoch[i]].pose.left_in_nav);
    }
    // Its stereo pair (a, b) is a stereo match of the common epoch.
    const bool sre1 = t.constellation == Constellation::kSre1;
    const Eigen::Vector2d ql = sre1 ? t.obs[1].q : t.obs[0].q, qr = sre1 ? t.obs[0].q : t.obs[1].q;
    const Pixels p{t.obs[1].epoch, ql.x(), ql.y(), qr.x(), qr.y()};
    CHECK(stereo.count(p) >= 1);
    triplet_stereo.insert(p);
    // per_cell = 1: one triplet per bucket of the common image.
    const int cx = static_cast<int>(t.obs[1].q.x()) / o.bucket_px,
              cy = static_cast<int>(t.obs[1].q.y()) / o.bucket_px;
    CHECK(cells.insert({static_cast<int>(t.constellation), t.epoch, cx, cy}).second);
  }
  // Every stereo match belongs to a triplet, and triplets sharing a stereo pair share one (SIFT
  // may put two keypoints at one pixel, so pixels alone may repeat).
  CHECK(std::set<Pixels>(stereo.begin(), stereo.end()) == triplet_stereo);
  CHECK(tb.data.stereo_matches.size() <= tb.data.triplets.size());
  // Deterministic: another thread count gives the same triplets in the same order.
  const TripletBuild again = BuildTriplets(epochs, rig, gap, both, o, 1);
  REQUIRE(again.data.triplets.size() == tb.data.triplets.size());
  for (size_t i = 0; i < tb.data.triplets.size(); ++i)
    for (int k = 0; k < 3; ++k)
      CHECK(again.data.triplets[i].obs[k].q == tb.data.triplets[i].obs[k].q);

  // Stereo matches alone: every epoch, in epoch order, gated by the calibration.
  const StereoMatchBuild mb = BuildStereoMatches(epochs, rig, o, 1);
  REQUIRE(mb.matches.size() > 100);
  for (size_t i = 1; i < mb.matches.size(); ++i)
    CHECK(mb.matches[i - 1].epoch <= mb.matches[i].epoch);
  CHECK(mb.matches.back().epoch == 3);

  // --detect-scale: features found on the half-size images, positions mapped back to full
  // resolution. The matches keep the rig's epipolar geometry and see the same scene: the
  // median disparity equals the full-size one (without the mapping it would be half of it).
  o.detect_scale = 0.5;
  const StereoMatchBuild half = BuildStereoMatches(epochs, rig, o, 1);
  REQUIRE(half.matches.size() > 50);
  CHECK(half.features_total < mb.features_total);
  auto median_disparity = [](const std::vector<StereoMatch>& m) {
    std::vector<double> d;
    for (const StereoMatch& x : m) d.push_back(x.ql.x() - x.qr.x());
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  };
  for (const StereoMatch& h : half.matches)
    CHECK(EpipolarDistance(F, h.ql, h.qr) < o.epipolar_threshold_px);
  const double full_d = median_disparity(mb.matches), half_d = median_disparity(half.matches);
  INFO("median disparity " << full_d << " px (full size), " << half_d << " px (half size)");
  CHECK(std::abs(half_d - full_d) < 0.05 * std::abs(full_d) + 1.0);
}

TEST_CASE("sub-pixel refinement finds a known sub-pixel shift and drops what it cannot track",
          "[selfcal][triplets]") {
  // A texture of random Gaussian blobs rendered exactly, and the same moved by a known sub-pixel
  // shift (rendered again at the shifted centres, not resampled: an image warp's interpolation
  // has its own few-hundredths-of-a-pixel error). The right part of both images is flat.
  struct Blob {
    double x, y, sigma, amplitude;
  };
  std::mt19937 blob_rng(7);
  std::uniform_real_distribution<double> ux(0, 180), uy(0, 240), us(1.5, 4), ua(-60, 60);
  std::vector<Blob> blobs;
  for (int i = 0; i < 1000; ++i)
    blobs.push_back({ux(blob_rng), uy(blob_rng), us(blob_rng), ua(blob_rng)});
  auto render = [&](const Eigen::Vector2d& move) {
    cv::Mat1d sum(240, 320, 128.0);
    for (const Blob& b : blobs) {
      const int r = static_cast<int>(4 * b.sigma) + 1;
      const int x0 = static_cast<int>(b.x + move.x()), y0 = static_cast<int>(b.y + move.y());
      for (int y = std::max(0, y0 - r); y <= std::min(239, y0 + r); ++y)
        for (int x = std::max(0, x0 - r); x <= std::min(199, x0 + r); ++x) {
          const double dx = x - b.x - move.x(), dy = y - b.y - move.y();
          sum(y, x) += b.amplitude * std::exp(-(dx * dx + dy * dy) / (2 * b.sigma * b.sigma));
        }
    }
    cv::Mat image;
    sum.convertTo(image, CV_8U);  // rounds and saturates
    return image;
  };
  const Eigen::Vector2d shift(0.37, -0.21);
  const cv::Mat from = render(Eigen::Vector2d::Zero()), to = render(shift);

  MatchingOptions o;
  std::vector<Eigen::Vector2d> p_from, p_to;
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> detector_error(-0.6, 0.6);
  for (int y = 40; y <= 200; y += 40)
    for (int x = 30; x <= 150; x += 30) {
      p_from.emplace_back(x + 0.25, y - 0.4);
      p_to.push_back(p_from.back() + shift +
                     Eigen::Vector2d(detector_error(gen), detector_error(gen)));
    }
  const size_t textured = p_from.size();
  p_from.emplace_back(260, 120);  // flat: nothing to track
  p_to.push_back(p_from.back() + shift);
  p_from.emplace_back(90, 120);  // started 4 px off: tracks, but moves further than allowed
  p_to.push_back(p_from.back() + shift + Eigen::Vector2d(4, 0));

  std::vector<Eigen::Vector2d> refined = p_to;
  const std::vector<bool> ok = RefineSubpixel(from, to, p_from, &refined, o);
  REQUIRE(ok.size() == p_from.size());
  for (size_t i = 0; i < textured; ++i) {
    INFO("point " << i << " at " << p_from[i].transpose());
    REQUIRE(ok[i]);
    CHECK((refined[i] - (p_from[i] + shift)).norm() < 0.03);
  }
  CHECK_FALSE(ok[textured]);
  CHECK_FALSE(ok[textured + 1]);
  CHECK(refined[textured + 1] == p_to[textured + 1]);  // a dropped point keeps its position

  // Off: positions unchanged, all kept.
  o.refine_window_px = 0;
  std::vector<Eigen::Vector2d> unchanged = p_to;
  const std::vector<bool> all = RefineSubpixel(from, to, p_from, &unchanged, o);
  CHECK(std::all_of(all.begin(), all.end(), [](bool b) { return b; }));
  CHECK(unchanged == p_to);
  o.refine_window_px = 3;
  CHECK_THROWS_AS(o.Check(), InputError);
}

TEST_CASE("a temporal gap needs more stereo pairs than it spans", "[selfcal][triplets]") {
  const StereoRig rig = PinholeRig();
  const std::vector<StereoEpoch> epochs(3);
  const bool both[kNumConstellations] = {true, true};
  CHECK_THROWS_AS(BuildTriplets(epochs, rig, 3, both, MatchingOptions(), 1), InputError);
  CHECK_THROWS_AS(BuildTriplets(epochs, rig, 0, both, MatchingOptions(), 1), InputError);
}
