#include "selfcal/triplets.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "core/error.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "selfcal/triplets_internal.h"

namespace stereocal::selfcal {

const OptionNames<FeatureKind>& FeatureKindNames() {
  static const OptionNames<FeatureKind> names = {
      {"sift", FeatureKind::kSift}, {"orb", FeatureKind::kOrb}, {"akaze", FeatureKind::kAkaze}};
  return names;
}

void MatchingOptions::Check() const {
  if (!(ratio > 0 && ratio <= 1)) throw InputError("selfcal: ratio must be in (0, 1]");
  if (max_features < 10) throw InputError("selfcal: max_features must be >= 10");
  if (!(detect_scale >= 0.25 && detect_scale <= 1))
    throw InputError("--detect-scale: must be in [0.25, 1] (or 0: the method's default)");
  if (refine_window_px != 0 && (refine_window_px < 5 || refine_window_px > 61))
    throw InputError("--refine-window: must be 0 (off) or 5-61 px");
  if (bucket_px < 4 || per_cell < 1) throw InputError("selfcal: bad bucketing");
  if (!(ransac_threshold_px > 0 && epipolar_threshold_px > 0))
    throw InputError("selfcal: bad thresholds");
}

namespace {

// FLANN's accuracy/speed trade-off: 4 randomised kd-trees (SIFT) and 32 checks per query.
constexpr int kKdTrees = 4;
constexpr int kFlannChecks = 32;

}  // namespace

namespace triplets_internal {

namespace {

// Fundamental-matrix RANSAC: fewer points than this leave too few beyond the 7-point minimal set
// to tell inliers from outliers; MAGSAC's confidence and iteration cap (OpenCV's usual values).
constexpr size_t kMinFundamentalPoints = 15;
constexpr double kRansacConfidence = 0.999;
constexpr int kRansacMaxIterations = 2000;
// Lucas-Kanade refinement: iteration cap and step size at which it stops; largest accepted move
// from the detector's position, in detection-image pixels.
constexpr int kRefineIterations = 30;
constexpr double kRefineEpsilonPx = 0.005;
constexpr double kRefineMaxShiftPx = 1.5;

}  // namespace

std::vector<Match> RatioMutualMatches(const std::vector<std::vector<cv::DMatch>>& ab,
                                      const std::vector<std::vector<cv::DMatch>>& ba,
                                      const std::vector<bool>& ok_a, const std::vector<bool>& ok_b,
                                      double ratio) {
  std::vector<int> best_ba(ok_b.size(), -1);
  for (const auto& v : ba)
    if (v.size() == 2 && v[0].distance < ratio * v[1].distance)
      best_ba[v[0].queryIdx] = v[0].trainIdx;
  std::vector<Match> out;
  for (const auto& v : ab) {
    if (v.size() < 2 || !(v[0].distance < ratio * v[1].distance)) continue;
    const int i = v[0].queryIdx, j = v[0].trainIdx;
    if (best_ba[j] != i) continue;
    if (!ok_a[i] || !ok_b[j]) continue;
    out.push_back({i, j, v[0].distance});
  }
  return out;
}

Eigen::Matrix3d RigFundamental(const StereoRig& rig) {
  const Eigen::Matrix3d R = rig.right_from_left.RotationMatrix();
  const Eigen::Vector3d t = rig.right_from_left.translation;
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * R;
  return rig.right.K().inverse().transpose() * E * rig.left.K().inverse();
}

double EpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& ql,
                        const Eigen::Vector2d& qr) {
  const Eigen::Vector3d line = F * ql.homogeneous();
  return std::abs(qr.homogeneous().dot(line)) / std::max(1e-12, line.head<2>().norm());
}

std::vector<Match> EpipolarGate(const std::vector<Match>& matches, const Features& a,
                                const Features& b, const Eigen::Matrix3d& F, double threshold_px) {
  std::vector<Match> kept;
  for (const Match& x : matches)
    if (EpipolarDistance(F, a.q_und[x.i], b.q_und[x.j]) < threshold_px) kept.push_back(x);
  return kept;
}

std::vector<bool> FundamentalInliers(const std::vector<Eigen::Vector2d>& pa,
                                     const std::vector<Eigen::Vector2d>& pb,
                                     const MatchingOptions& o) {
  std::vector<bool> keep(pa.size(), false);
  if (pa.size() < kMinFundamentalPoints) return keep;
  std::vector<cv::Point2f> a, b;
  for (size_t k = 0; k < pa.size(); ++k) {
    a.emplace_back(static_cast<float>(pa[k].x()), static_cast<float>(pa[k].y()));
    b.emplace_back(static_cast<float>(pb[k].x()), static_cast<float>(pb[k].y()));
  }
  cv::Mat mask;
  cv::Mat F;
  try {
    F = cv::findFundamentalMat(a, b, cv::USAC_MAGSAC, o.ransac_threshold_px, kRansacConfidence,
                               kRansacMaxIterations, mask);
  } catch (const cv::Exception&) {
    return keep;
  }
  if (F.empty() || mask.empty()) return keep;
  for (size_t k = 0; k < pa.size(); ++k) keep[k] = mask.at<uchar>(static_cast<int>(k)) != 0;
  return keep;
}

std::vector<bool> RefineSubpixel(const cv::Mat& from, const cv::Mat& to,
                                 const std::vector<Eigen::Vector2d>& p_from,
                                 std::vector<Eigen::Vector2d>* p_to, const MatchingOptions& o) {
  std::vector<bool> ok(p_from.size(), true);
  if (o.refine_window_px == 0 || from.empty() || to.empty() || p_from.empty()) return ok;
  std::vector<cv::Point2f> a, b;
  for (size_t k = 0; k < p_from.size(); ++k) {
    a.emplace_back(static_cast<float>(p_from[k].x()), static_cast<float>(p_from[k].y()));
    b.emplace_back(static_cast<float>((*p_to)[k].x()), static_cast<float>((*p_to)[k].y()));
  }
  std::vector<uchar> status;
  std::vector<float> err;
  // OpenCV's pyramidal LK at one level: the detector's match is within a pixel or two, so no
  // pyramid is needed. Not eval's RefineMatch (bicubic, double precision): this refines every
  // verified stereo match of every pair and every triplet, and that one's bicubic
  // double-precision sampling of a 21 px window is far slower per point than the selfcal time
  // budget allows; OpenCV's fixed-point interpolation leaves a texture-dependent error small
  // beside the keypoints' own (docs/selfcal.md "Sub-pixel refinement and the detection scale").
  // 30 iterations or a step below 0.005 px, whichever comes first.
  cv::calcOpticalFlowPyrLK(from, to, a, b, status, err,
                           cv::Size(o.refine_window_px, o.refine_window_px), 0,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                            kRefineIterations, kRefineEpsilonPx),
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  // The detector's position error grows with its scale; beyond this the patch has locked onto
  // something else (a repeated texture, the other side of an edge).
  const double max_shift = kRefineMaxShiftPx / o.detect_scale;
  for (size_t k = 0; k < p_from.size(); ++k) {
    const Eigen::Vector2d q(b[k].x, b[k].y);
    ok[k] = status[k] != 0 && std::isfinite(q.x()) && std::isfinite(q.y()) &&
            (q - (*p_to)[k]).norm() <= max_shift;
    if (ok[k]) (*p_to)[k] = q;
  }
  return ok;
}

TripletImages ImagesOf(Constellation c, int k, int gap) {
  TripletImages im;
  if (c == Constellation::kSre1) {
    im.epoch[0] = im.epoch[1] = k;
    im.epoch[2] = k - gap;
    im.camera[0] = 1;
    im.camera[1] = im.camera[2] = 0;
  } else {
    im.epoch[0] = im.epoch[1] = k - gap;
    im.epoch[2] = k;
    im.camera[0] = 0;
    im.camera[1] = im.camera[2] = 1;
  }
  return im;
}

std::vector<Candidate> JoinPairMatches(Constellation c, const PairMap& stereo,
                                       const PairMap& temporal) {
  std::vector<Candidate> cand;
  const bool sre1 = c == Constellation::kSre1;
  for (const auto& [il, jr] : stereo) {
    // SRE1: a = right, b = left (joined to L_k-gap); SRE2: a = left, b = right (joined to R_k).
    auto it = temporal.find(sre1 ? il : jr.first);
    if (it == temporal.end()) continue;
    const float score = jr.second + it->second.second;
    if (sre1)
      cand.push_back({jr.first, il, it->second.first, score});
    else
      cand.push_back({il, jr.first, it->second.first, score});
  }
  return cand;
}

std::vector<Candidate> VerifyThirdPair(const std::vector<Candidate>& candidates, const Features& a,
                                       const Features& c, const MatchingOptions& o) {
  std::vector<Eigen::Vector2d> pa, pc;
  for (const Candidate& x : candidates) {
    pa.push_back(a.q_und[x.ia]);
    pc.push_back(c.q_und[x.ic]);
  }
  const std::vector<bool> keep = FundamentalInliers(pa, pc, o);
  std::vector<Candidate> kept;
  for (size_t i = 0; i < candidates.size(); ++i)
    if (keep[i]) kept.push_back(candidates[i]);
  return kept;
}

std::vector<Candidate> Bucket(std::vector<Candidate> candidates,
                              const std::vector<Eigen::Vector2d>& qb, int bucket_px, int per_cell) {
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& x, const Candidate& y) { return x.score < y.score; });
  std::map<std::pair<int, int>, int> cells;
  std::vector<Candidate> kept;
  for (const Candidate& x : candidates) {
    const Eigen::Vector2d& q = qb[x.ib];
    const auto cell =
        std::make_pair(static_cast<int>(q.x()) / bucket_px, static_cast<int>(q.y()) / bucket_px);
    if (cells[cell]++ >= per_cell) continue;
    kept.push_back(x);
  }
  return kept;
}

}  // namespace triplets_internal

namespace {

using triplets_internal::Bucket;
using triplets_internal::Candidate;
using triplets_internal::EpipolarGate;
using triplets_internal::Features;
using triplets_internal::FundamentalInliers;
using triplets_internal::ImagesOf;
using triplets_internal::JoinPairMatches;
using triplets_internal::Match;
using triplets_internal::PairMap;
using triplets_internal::RatioMutualMatches;
using triplets_internal::RefineSubpixel;
using triplets_internal::RigFundamental;
using triplets_internal::TripletImages;
using triplets_internal::VerifyThirdPair;

Features Detect(const std::string& path, const CameraModel& cam, const MatchingOptions& o) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw FileError(path, "cannot read image");
  if (img.cols != cam.width || img.rows != cam.height) {
    std::ostringstream s;
    s << "image is " << img.cols << "x" << img.rows << " but the calibration is for " << cam.width
      << "x" << cam.height;
    throw FileError(path, s.str());
  }
  cv::Ptr<cv::Feature2D> det;
  if (o.features == FeatureKind::kSift)
    det = cv::SIFT::create(o.max_features);
  else if (o.features == FeatureKind::kOrb)
    det = cv::ORB::create(o.max_features);
  else
    det = cv::AKAZE::create();
  std::vector<cv::KeyPoint> kp;
  cv::Mat desc;
  const double scale = o.detect_scale;
  if (scale < 1) {
    cv::Mat small;
    cv::resize(img, small, cv::Size(), scale, scale, cv::INTER_AREA);
    det->detectAndCompute(small, cv::noArray(), kp, desc);
    // Pixel centres: full = (small + 0.5) / scale - 0.5.
    for (cv::KeyPoint& k : kp) {
      k.pt.x = static_cast<float>((k.pt.x + 0.5) / scale - 0.5);
      k.pt.y = static_cast<float>((k.pt.y + 0.5) / scale - 0.5);
      k.size = static_cast<float>(k.size / scale);
    }
  } else {
    det->detectAndCompute(img, cv::noArray(), kp, desc);
  }
  // Deterministic keypoint order: detectors gather keypoints from parallel loops, and the order
  // decides the triplet order and the bucketing's tie-breaks (same session, same calibration).
  std::vector<int> order(kp.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const cv::KeyPoint &x = kp[a], &y = kp[b];
    return std::tie(x.pt.y, x.pt.x, x.size, x.angle, x.response, x.octave) <
           std::tie(y.pt.y, y.pt.x, y.size, y.angle, y.response, y.octave);
  });
  Features f;
  if (o.refine_window_px > 0) f.image = img;
  f.desc = cv::Mat(desc.rows, desc.cols, desc.type());
  for (int i = 0; i < static_cast<int>(order.size()); ++i) desc.row(order[i]).copyTo(f.desc.row(i));
  const Eigen::Matrix3d K = cam.K();
  for (int idx : order) {
    const cv::KeyPoint& k = kp[idx];
    const Eigen::Vector2d q(k.pt.x, k.pt.y);
    Eigen::Vector3d v;
    const bool ok = cam.Unproject(q, &v);
    f.q.push_back(q);
    f.ok.push_back(ok);
    f.q_und.push_back(ok ? Eigen::Vector2d(K(0, 0) * v.x() + K(0, 2), K(1, 1) * v.y() + K(1, 2))
                         : q);
  }
  return f;
}

std::mutex& FlannSeedMutex() {
  static std::mutex m;
  return m;
}

// FLANN index over one image's descriptors. SIFT: kd-trees (exact brute force over 3000 x 3000 x
// 128 floats per pair would dominate the time budget); binary descriptors: multi-probe LSH (6
// tables, 20-bit keys, probe level 1): brute-force Hamming was several times the ORB time budget,
// and shorter keys are slower (docs/selfcal.md "Matching and solve").
//
// Built once per image and searched by every pair the image is in (three per epoch): building
// was half of the matching time when every pair built its own two. FLANN's kd-trees and LSH
// tables are drawn from std::rand() (cvflann::rand_int), one global state: each index is built
// from a fixed seed under a lock, so an image's index, and so the approximate matches, do not
// depend on the thread timing. Searching draws no random numbers and only reads the index.
std::shared_ptr<cv::flann::Index> BuildIndex(const cv::Mat& desc, const MatchingOptions& o) {
  if (desc.rows < 2) return nullptr;
  std::lock_guard<std::mutex> lock(FlannSeedMutex());
  cvflann::seed_random(1);
  if (o.features == FeatureKind::kSift)
    return std::make_shared<cv::flann::Index>(desc, cv::flann::KDTreeIndexParams(kKdTrees));
  return std::make_shared<cv::flann::Index>(desc, cv::flann::LshIndexParams(6, 20, 1));
}

// The two nearest neighbours in `train` of every query descriptor, with distances as
// cv::FlannBasedMatcher gives them (Euclidean for SIFT, Hamming for binary descriptors).
std::vector<std::vector<cv::DMatch>> KnnMatch(cv::flann::Index& train, const cv::Mat& query) {
  cv::Mat indices, dists;
  train.knnSearch(query, indices, dists, 2, cv::flann::SearchParams(kFlannChecks));
  std::vector<std::vector<cv::DMatch>> out(query.rows);
  for (int i = 0; i < indices.rows; ++i)
    for (int j = 0; j < indices.cols; ++j) {
      const int idx = indices.at<int>(i, j);
      if (idx < 0) continue;
      const float d = dists.type() == CV_32S ? static_cast<float>(dists.at<int>(i, j))
                                             : std::sqrt(dists.at<float>(i, j));
      out[i].emplace_back(i, idx, 0, d);
    }
  return out;
}

// Ratio test in both directions and the mutual check, on the images' prebuilt indices.
std::vector<Match> MatchPair(const Features& a, const Features& b, const MatchingOptions& o) {
  if (!a.index || !b.index) return {};
  return RatioMutualMatches(KnnMatch(*b.index, a.desc), KnnMatch(*a.index, b.desc), a.ok, b.ok,
                            o.ratio);
}

// Pair matches of images a -> b after all checks: ratio test and mutual check, the epipolar gate
// against the current calibration (F_rig, stereo pairs only) and fundamental-matrix RANSAC.
PairMap VerifiedPair(const Features& a, const Features& b, const MatchingOptions& o,
                     const Eigen::Matrix3d* F_rig) {
  std::vector<Match> m = MatchPair(a, b, o);
  if (F_rig) m = EpipolarGate(m, a, b, *F_rig, o.epipolar_threshold_px);
  std::vector<bool> keep(m.size(), true);
  if (o.ransac) {
    std::vector<Eigen::Vector2d> pa, pb;
    for (const Match& x : m) {
      pa.push_back(a.q_und[x.i]);
      pb.push_back(b.q_und[x.j]);
    }
    keep = FundamentalInliers(pa, pb, o);
  }
  PairMap out;
  for (size_t k = 0; k < m.size(); ++k)
    if (keep[k]) out[m[k].i] = {m[k].j, m[k].distance};
  return out;
}

// Features once per image (2 per epoch: left, right), in parallel over images; adds their count
// to *total and the time taken to *seconds.
std::vector<Features> DetectAll(const std::vector<StereoEpoch>& epochs, const StereoRig& rig,
                                const MatchingOptions& o, int num_threads, long* total,
                                double* seconds) {
  const Stopwatch watch;
  const int n = static_cast<int>(epochs.size());
  std::vector<Features> feats(2 * n);
  ParallelForOpenCv(2 * n, num_threads, [&](int i) {
    try {
      const int e = i / 2, cam = i % 2;
      feats[i] = Detect(cam == 0 ? epochs[e].left_path : epochs[e].right_path,
                        cam == 0 ? rig.left : rig.right, o);
      feats[i].index = BuildIndex(feats[i].desc, o);
    } catch (const std::exception& ex) {
      throw InputError(ex.what());
    }
  });
  for (const Features& f : feats) *total += static_cast<long>(f.q.size());
  *seconds = watch.Seconds();
  return feats;
}

// The right points of verified stereo matches (left keypoint -> right keypoint), refined from
// the left keypoints (RefineSubpixel): left keypoint -> refined right point. Matches the
// refinement loses are not in it. Every use of a stereo match (coplanarity residual, triplets of
// both constellations, held-out test) takes its right point from here, so it has one position.
using RefinedRight = std::unordered_map<int, Eigen::Vector2d>;
RefinedRight RefineStereo(const Features& L, const Features& R, const PairMap& stereo,
                          const MatchingOptions& o) {
  std::vector<int> il;
  std::vector<Eigen::Vector2d> ql, qr;
  for (const auto& [i, j] : stereo) {
    il.push_back(i);
    ql.push_back(L.q[i]);
    qr.push_back(R.q[j.first]);
  }
  const std::vector<bool> ok = RefineSubpixel(L.image, R.image, ql, &qr, o);
  RefinedRight out;
  for (size_t m = 0; m < il.size(); ++m)
    if (ok[m]) out[il[m]] = qr[m];
  return out;
}

// The verified stereo matches of every epoch (features 2k, 2k+1), gated by F_rig when given and
// refined (RefineStereo), in left-keypoint order within an epoch so that the result does not
// depend on thread timing.
std::vector<StereoMatch> PairEpochs(const std::vector<Features>& feats, const MatchingOptions& o,
                                    const Eigen::Matrix3d* F_rig, int num_threads) {
  const int n = static_cast<int>(feats.size() / 2);
  std::vector<RefinedRight> right(n);
  ParallelForOpenCv(n, num_threads, [&](int k) {
    right[k] = RefineStereo(feats[2 * k], feats[2 * k + 1],
                            VerifiedPair(feats[2 * k], feats[2 * k + 1], o, F_rig), o);
  });
  std::vector<StereoMatch> out;
  for (int k = 0; k < n; ++k) {
    std::vector<int> il;
    for (const auto& [i, q] : right[k]) il.push_back(i);
    std::sort(il.begin(), il.end());
    for (int i : il) out.push_back({k, feats[2 * k].q[i], right[k].at(i)});
  }
  return out;
}

// The pair matches triplets are joined from.
struct TripletPairs {
  std::vector<PairMap> stereo;      // [k]: L_k -> R_k, gated by the current calibration
  std::vector<RefinedRight> right;  // [k]: the refined right points of stereo[k]
  std::vector<PairMap> temporal_l;  // [k]: L_k -> L_k-gap (SRE1)
  std::vector<PairMap> temporal_r;  // [k]: R_k-gap -> R_k (SRE2)
};

TripletPairs MatchTripletPairs(const std::vector<Features>& feats, int gap,
                               const bool (&constellations)[kNumConstellations],
                               const MatchingOptions& o, const Eigen::Matrix3d& F_rig,
                               int num_threads) {
  const int n = static_cast<int>(feats.size() / 2);
  auto L = [&](int e) -> const Features& { return feats[2 * e]; };
  auto R = [&](int e) -> const Features& { return feats[2 * e + 1]; };
  TripletPairs p{std::vector<PairMap>(n), std::vector<RefinedRight>(n), std::vector<PairMap>(n),
                 std::vector<PairMap>(n)};
  // Jobs: 0..n-1 stereo, n..2n-1 left temporal, 2n..3n-1 right temporal.
  ParallelForOpenCv(3 * n, num_threads, [&](int job) {
    const int k = job % n, kind = job / n;
    if (kind == 0) {
      p.stereo[k] = VerifiedPair(L(k), R(k), o, &F_rig);
      p.right[k] = RefineStereo(L(k), R(k), p.stereo[k], o);
    } else if (k >= gap && kind == 1 && constellations[0])
      p.temporal_l[k] = VerifiedPair(L(k), L(k - gap), o, nullptr);
    else if (k >= gap && kind == 2 && constellations[1])
      p.temporal_r[k] = VerifiedPair(R(k - gap), R(k), o, nullptr);
  });
  return p;
}

// (epoch, left keypoint, right keypoint) -> index of the stereo match in SreData, so triplets of
// both constellations that share a stereo pair add one coplanarity residual.
using StereoIndex = std::map<std::tuple<int, int, int>, int>;

// One constellation's triplets at one epoch: joined, verified on their third pair, bucketed, and
// refined: the stereo pair (a, b) has its refined right point (RefineStereo), and c is refined
// from b's point, so the three points are one place. Counts as in StageCounts.
struct RefinedTriplet {
  Candidate x;
  std::array<Eigen::Vector2d, 3> q;  // refined points in a, b, c
};
struct EpochTriplets {
  std::vector<RefinedTriplet> kept;
  long matched = 0, verified = 0;
};

EpochTriplets ConstellationTriplets(Constellation c, int k, int gap,
                                    const std::vector<Features>& feats, const TripletPairs& pairs,
                                    const MatchingOptions& o) {
  const TripletImages im = ImagesOf(c, k, gap);
  auto image = [&](int i) -> const Features& { return feats[2 * im.epoch[i] + im.camera[i]]; };
  EpochTriplets out;
  const PairMap& temporal = c == Constellation::kSre1 ? pairs.temporal_l[k] : pairs.temporal_r[k];
  std::vector<Candidate> cand = JoinPairMatches(c, pairs.stereo[im.epoch[1]], temporal);
  out.matched = static_cast<long>(cand.size());
  if (o.ransac) cand = VerifyThirdPair(cand, image(0), image(2), o);
  out.verified = static_cast<long>(cand.size());
  // The stereo pair (a, b) takes its refined right point, which for SRE2 is the common image's
  // point and so decides its bucket; c is refined from the common image b.
  const bool sre1 = c == Constellation::kSre1;
  const RefinedRight& right = pairs.right[im.epoch[1]];
  std::vector<Candidate> refined;
  std::vector<Eigen::Vector2d> sre2_qb;  // SRE2: the common image's points with refined ones
  if (!sre1) sre2_qb = image(1).q;
  for (const Candidate& x : cand) {
    const auto it = right.find(sre1 ? x.ib : x.ia);
    if (it == right.end()) continue;
    refined.push_back(x);
    if (!sre1) sre2_qb[x.ib] = it->second;  // the stereo pairs are one to one (mutual check)
  }
  const std::vector<Eigen::Vector2d>& qb = sre1 ? image(1).q : sre2_qb;
  const std::vector<Candidate> bucketed = Bucket(std::move(refined), qb, o.bucket_px, o.per_cell);
  std::vector<Eigen::Vector2d> pa, pb, pc;
  for (const Candidate& x : bucketed) {
    pa.push_back(sre1 ? right.at(x.ib) : image(0).q[x.ia]);
    pb.push_back(qb[x.ib]);
    pc.push_back(image(2).q[x.ic]);
  }
  const std::vector<bool> ok = RefineSubpixel(image(1).image, image(2).image, pb, &pc, o);
  for (size_t i = 0; i < bucketed.size(); ++i)
    if (ok[i]) out.kept.push_back({bucketed[i], {pa[i], pb[i], pc[i]}});
  return out;
}

// A triplet, and its stereo pair as a stereo match (once per keypoint pair).
void AddTriplet(const RefinedTriplet& r, Constellation c, int k, const TripletImages& im,
                const std::vector<StereoEpoch>& epochs, StereoIndex* index, SreData* data) {
  const Candidate& x = r.x;
  const std::array<Eigen::Vector2d, 3>& q = r.q;
  Triplet t;
  t.constellation = c;
  t.epoch = k;
  for (int i = 0; i < 3; ++i) {
    t.obs[i].camera = im.camera[i];
    t.obs[i].epoch = im.epoch[i];
    t.obs[i].pose = epochs[im.epoch[i]].pose;
    t.obs[i].q = q[i];
  }
  data->triplets.push_back(t);
  // a and b are the stereo pair at b's epoch (SRE1: right, left; SRE2: left, right).
  const int eb = im.epoch[1];
  const bool sre1 = c == Constellation::kSre1;
  const int il = sre1 ? x.ib : x.ia, jr = sre1 ? x.ia : x.ib;
  const auto key = std::make_tuple(eb, il, jr);
  if (index->count(key)) return;
  (*index)[key] = static_cast<int>(data->stereo_matches.size());
  StereoMatch sm;
  sm.epoch = eb;
  sm.ql = sre1 ? q[1] : q[0];
  sm.qr = sre1 ? q[0] : q[1];
  data->stereo_matches.push_back(sm);
}

}  // namespace

StereoMatchBuild BuildStereoMatches(const std::vector<StereoEpoch>& epochs, const StereoRig& rig,
                                    const MatchingOptions& o, int num_threads) {
  StereoMatchBuild out;
  const std::vector<Features> feats =
      DetectAll(epochs, rig, o, num_threads, &out.features_total, &out.features_seconds);
  const Stopwatch watch;
  const Eigen::Matrix3d F_rig = RigFundamental(rig);
  out.matches = PairEpochs(feats, o, &F_rig, num_threads);
  out.matching_seconds = watch.Seconds();
  return out;
}

std::vector<HeldOutMatch> MatchHeldOut(const std::vector<StereoEpoch>& epochs,
                                       const std::vector<int>& frame, const StereoRig& rig,
                                       const MatchingOptions& o, int num_threads, double* seconds) {
  const Stopwatch watch;
  long total = 0;
  double detect_seconds = 0;
  const std::vector<Features> feats =
      DetectAll(epochs, rig, o, num_threads, &total, &detect_seconds);
  // No gate against the rig's epipolar geometry: the held-out test compares two calibrations and
  // must not keep only the matches that one of them already explains.
  std::vector<HeldOutMatch> out;
  for (const StereoMatch& m : PairEpochs(feats, o, nullptr, num_threads))
    out.push_back({frame[m.epoch], m.ql, m.qr});
  if (seconds) *seconds = watch.Seconds();
  return out;
}

TripletBuild BuildTriplets(const std::vector<StereoEpoch>& epochs, const StereoRig& rig, int gap,
                           const bool (&constellations)[kNumConstellations],
                           const MatchingOptions& o, int num_threads) {
  TripletBuild out;
  const int n = static_cast<int>(epochs.size());
  if (gap < 1 || gap >= n) {
    std::ostringstream s;
    s << "selfcal: temporal gap " << gap << " needs more than " << gap << " stereo pairs (have "
      << n << ")";
    throw InputError(s.str());
  }
  const std::vector<Features> feats =
      DetectAll(epochs, rig, o, num_threads, &out.features_total, &out.features_seconds);
  const Stopwatch watch;
  const TripletPairs pairs =
      MatchTripletPairs(feats, gap, constellations, o, RigFundamental(rig), num_threads);
  // Each (epoch, constellation) on its own (the third pair's RANSAC and the refinement are most of
  // the work), then added in epoch order, so the triplet order does not follow thread timing.
  const int jobs = (n - gap) * kNumConstellations;
  std::vector<EpochTriplets> built(jobs);
  ParallelForOpenCv(jobs, num_threads, [&](int job) {
    const int k = gap + job / kNumConstellations, c = job % kNumConstellations;
    if (constellations[c])
      built[job] = ConstellationTriplets(static_cast<Constellation>(c), k, gap, feats, pairs, o);
  });
  StereoIndex index;
  for (int job = 0; job < jobs; ++job) {
    const int k = gap + job / kNumConstellations, c = job % kNumConstellations;
    if (!constellations[c]) continue;
    const auto constellation = static_cast<Constellation>(c);
    const TripletImages im = ImagesOf(constellation, k, gap);
    StageCounts& counts = out.counts[c];
    counts.matched += built[job].matched;
    counts.verified += built[job].verified;
    for (const RefinedTriplet& r : built[job].kept) {
      AddTriplet(r, constellation, k, im, epochs, &index, &out.data);
      ++counts.bucketed;
    }
  }
  out.matching_seconds = watch.Seconds();
  return out;
}

}  // namespace stereocal::selfcal
