#include "selfcal/triplets.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "core/error.h"

namespace stereocal::selfcal {

void MatchingOptions::Check() const {
  if (features != "sift" && features != "orb" && features != "akaze")
    throw InputError("--features: '" + features + "' is not sift, orb or akaze");
  if (!(ratio > 0 && ratio <= 1)) throw InputError("selfcal: ratio must be in (0, 1]");
  if (max_features < 10) throw InputError("selfcal: max_features must be >= 10");
  if (bucket_px < 4 || per_cell < 1) throw InputError("selfcal: bad bucketing");
  if (!(ransac_threshold_px > 0 && epipolar_threshold_px > 0))
    throw InputError("selfcal: bad thresholds");
}

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Features {
  std::vector<Eigen::Vector2d> q;  // pixels (distorted, as detected)
  std::vector<Eigen::Vector2d>
      q_und;             // undistorted pixels with the current calibration (K of that camera)
  std::vector<bool> ok;  // undistortion succeeded
  cv::Mat desc;
};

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
  if (o.features == "sift")
    det = cv::SIFT::create(o.max_features);
  else if (o.features == "orb")
    det = cv::ORB::create(o.max_features);
  else
    det = cv::AKAZE::create();
  std::vector<cv::KeyPoint> kp;
  cv::Mat desc;
  det->detectAndCompute(img, cv::noArray(), kp, desc);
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

struct Match {
  int i = 0, j = 0;
  float distance = 0;
};

std::mutex& FlannSeedMutex() {
  static std::mutex m;
  return m;
}

// Ratio test in both directions and the mutual check. SIFT: FLANN kd-trees (exact brute force
// over 3000 x 3000 x 128 floats per pair would dominate the time budget); binary descriptors:
// FLANN multi-probe LSH (see below).
std::vector<Match> MatchPair(const Features& a, const Features& b, const MatchingOptions& o) {
  std::vector<Match> out;
  if (a.desc.rows < 2 || b.desc.rows < 2) return out;
  cv::Ptr<cv::DescriptorMatcher> m;
  if (o.features == "sift")
    m = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::KDTreeIndexParams>(4),
                                           cv::makePtr<cv::flann::SearchParams>(32));
  else
    // Multi-probe LSH (FLANN; 6 tables, 20-bit keys, probe level 1): brute-force Hamming over
    // 3000 x 3000 ORB descriptors took 80 ms per direction and pair, 68 s of matching on
    // s1-apriltags (126 pairs), against the 15 s budget; 12-bit keys 19 s, 20-bit 5.8 s with 5 %
    // fewer triplets. The ratio test and the mutual check still apply.
    m = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::LshIndexParams>(6, 20, 1),
                                           cv::makePtr<cv::flann::SearchParams>(32));
  std::vector<std::vector<cv::DMatch>> ab, ba;
  // FLANN's kd-trees and LSH tables are built from std::rand() (cvflann::rand_int), one global
  // state shared by the matching threads: the trees, and so the approximate matches, followed the
  // thread timing. Each index is built from a fixed seed under a lock (the search itself draws no
  // random numbers), so a pair's matches no longer depend on the thread count.
  auto train = [&](const cv::Mat& desc) {
    std::lock_guard<std::mutex> lock(FlannSeedMutex());
    cvflann::seed_random(1);
    m->clear();
    m->add(std::vector<cv::Mat>{desc});
    m->train();
  };
  train(b.desc);
  m->knnMatch(a.desc, ab, 2);
  train(a.desc);
  m->knnMatch(b.desc, ba, 2);
  std::vector<int> best_ba(b.desc.rows, -1);
  for (const auto& v : ba)
    if (v.size() == 2 && v[0].distance < o.ratio * v[1].distance)
      best_ba[v[0].queryIdx] = v[0].trainIdx;
  for (const auto& v : ab) {
    if (v.size() < 2 || !(v[0].distance < o.ratio * v[1].distance)) continue;
    const int i = v[0].queryIdx, j = v[0].trainIdx;
    if (best_ba[j] != i) continue;
    if (!a.ok[i] || !b.ok[j]) continue;
    out.push_back({i, j, v[0].distance});
  }
  return out;
}

// Inlier mask of a fundamental matrix fitted by USAC MAGSAC on undistorted pixels.
std::vector<bool> FundamentalInliers(const std::vector<Eigen::Vector2d>& pa,
                                     const std::vector<Eigen::Vector2d>& pb,
                                     const MatchingOptions& o) {
  std::vector<bool> keep(pa.size(), false);
  if (pa.size() < 15) return keep;
  std::vector<cv::Point2f> a, b;
  for (size_t k = 0; k < pa.size(); ++k) {
    a.emplace_back(static_cast<float>(pa[k].x()), static_cast<float>(pa[k].y()));
    b.emplace_back(static_cast<float>(pb[k].x()), static_cast<float>(pb[k].y()));
  }
  cv::Mat mask;
  cv::Mat F;
  try {
    F = cv::findFundamentalMat(a, b, cv::USAC_MAGSAC, o.ransac_threshold_px, 0.999, 2000, mask);
  } catch (const cv::Exception&) {
    return keep;
  }
  if (F.empty() || mask.empty()) return keep;
  for (size_t k = 0; k < pa.size(); ++k) keep[k] = mask.at<uchar>(static_cast<int>(k)) != 0;
  return keep;
}

// Fundamental matrix of the current calibration between undistorted pixels: x_r^T F x_l = 0.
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

// Pair matches i (in image a) -> j (in image b) after all checks, as a map.
using PairMap = std::unordered_map<int, std::pair<int, float>>;

PairMap VerifiedPair(const Features& a, const Features& b, const MatchingOptions& o,
                     const Eigen::Matrix3d* F_rig) {
  std::vector<Match> m = MatchPair(a, b, o);
  if (F_rig) {
    std::vector<Match> kept;
    for (const Match& x : m)
      if (EpipolarDistance(*F_rig, a.q_und[x.i], b.q_und[x.j]) < o.epipolar_threshold_px)
        kept.push_back(x);
    m.swap(kept);
  }
  PairMap out;
  std::vector<bool> keep(m.size(), true);
  if (o.ransac) {
    std::vector<Eigen::Vector2d> pa, pb;
    for (const Match& x : m) {
      pa.push_back(a.q_und[x.i]);
      pb.push_back(b.q_und[x.j]);
    }
    keep = FundamentalInliers(pa, pb, o);
  }
  for (size_t k = 0; k < m.size(); ++k)
    if (keep[k]) out[m[k].i] = {m[k].j, m[k].distance};
  return out;
}

struct Candidate {
  int ia, ib, ic;  // keypoint indices in images a, b, c
  float score;
};

// Features once per image (2 per epoch: left, right), in parallel over images; adds their count
// to *total and the time taken to *seconds.
std::vector<Features> DetectAll(const std::vector<StereoEpoch>& epochs, const StereoRig& rig,
                                const MatchingOptions& o, long* total, double* seconds) {
  const auto t0 = Clock::now();
  const int n = static_cast<int>(epochs.size());
  std::vector<Features> feats(2 * n);
  std::mutex err_mutex;
  std::string err;
  cv::setNumThreads(o.num_threads);
  cv::parallel_for_(cv::Range(0, 2 * n), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      try {
        const int e = i / 2, cam = i % 2;
        feats[i] = Detect(cam == 0 ? epochs[e].left_path : epochs[e].right_path,
                          cam == 0 ? rig.left : rig.right, o);
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(err_mutex);
        if (err.empty()) err = ex.what();
      }
    }
  });
  if (!err.empty()) throw InputError(err);
  for (const Features& f : feats) *total += static_cast<long>(f.q.size());
  *seconds = Since(t0);
  return feats;
}

// The verified stereo matches of every epoch (features 2k, 2k+1), gated by F_rig when given, in
// keypoint order within an epoch so that the result does not depend on thread timing.
std::vector<StereoMatch> PairEpochs(const std::vector<Features>& feats, const MatchingOptions& o,
                                    const Eigen::Matrix3d* F_rig) {
  const int n = static_cast<int>(feats.size() / 2);
  std::vector<PairMap> stereo(n);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& r) {
    for (int k = r.start; k < r.end; ++k)
      stereo[k] = VerifiedPair(feats[2 * k], feats[2 * k + 1], o, F_rig);
  });
  std::vector<StereoMatch> out;
  for (int k = 0; k < n; ++k) {
    std::vector<std::pair<int, int>> ij;
    for (const auto& [i, j] : stereo[k]) ij.emplace_back(i, j.first);
    std::sort(ij.begin(), ij.end());
    for (const auto& [i, j] : ij) {
      StereoMatch m;
      m.epoch = k;
      m.ql = feats[2 * k].q[i];
      m.qr = feats[2 * k + 1].q[j];
      out.push_back(m);
    }
  }
  return out;
}

}  // namespace

StereoMatchBuild BuildStereoMatches(const std::vector<StereoEpoch>& epochs, const StereoRig& rig,
                                    const MatchingOptions& o) {
  o.Check();
  StereoMatchBuild out;
  const std::vector<Features> feats =
      DetectAll(epochs, rig, o, &out.features_total, &out.features_seconds);
  const auto t0 = Clock::now();
  const Eigen::Matrix3d F_rig = RigFundamental(rig);
  out.matches = PairEpochs(feats, o, &F_rig);
  out.matching_seconds = Since(t0);
  return out;
}

std::vector<HeldOutMatch> MatchHeldOut(const std::vector<StereoEpoch>& epochs,
                                       const std::vector<int>& frame, const StereoRig& rig,
                                       const MatchingOptions& o, double* seconds) {
  o.Check();
  const auto t0 = Clock::now();
  long total = 0;
  double detect_seconds = 0;
  const std::vector<Features> feats = DetectAll(epochs, rig, o, &total, &detect_seconds);
  // No gate against the rig's epipolar geometry: the held-out test compares two calibrations and
  // must not keep only the matches that one of them already explains.
  std::vector<HeldOutMatch> out;
  for (const StereoMatch& m : PairEpochs(feats, o, nullptr))
    out.push_back({frame[m.epoch], m.ql, m.qr});
  if (seconds) *seconds = Since(t0);
  return out;
}

TripletBuild BuildTriplets(const std::vector<StereoEpoch>& epochs, const StereoRig& rig, int gap,
                           const bool (&constellations)[kNumConstellations],
                           const MatchingOptions& o) {
  o.Check();
  TripletBuild out;
  const int n = static_cast<int>(epochs.size());
  if (gap < 1 || gap >= n) {
    std::ostringstream s;
    s << "selfcal: temporal gap " << gap << " needs more than " << gap << " stereo pairs (have "
      << n << ")";
    throw InputError(s.str());
  }
  const std::vector<Features> feats =
      DetectAll(epochs, rig, o, &out.features_total, &out.features_seconds);

  // Pair matches: stereo per epoch, temporal (k-gap -> k) per camera.
  auto t0 = Clock::now();
  const Eigen::Matrix3d F_rig = RigFundamental(rig);
  auto L = [&](int e) -> const Features& { return feats[2 * e]; };
  auto R = [&](int e) -> const Features& { return feats[2 * e + 1]; };
  std::vector<PairMap> stereo(n), temporal_l(n),
      temporal_r(n);  // temporal_x[k]: (k-gap) -> k ... see below
  // Jobs: 0..n-1 stereo; n..2n-1 left temporal L_k -> L_k-gap; 2n..3n-1 right temporal R_k-gap ->
  // R_k.
  cv::parallel_for_(cv::Range(0, 3 * n), [&](const cv::Range& r) {
    for (int job = r.start; job < r.end; ++job) {
      const int k = job % n, kind = job / n;
      if (kind == 0)
        stereo[k] = VerifiedPair(L(k), R(k), o, &F_rig);
      else if (k >= gap && kind == 1 && constellations[0])
        temporal_l[k] = VerifiedPair(L(k), L(k - gap), o, nullptr);
      else if (k >= gap && kind == 2 && constellations[1])
        temporal_r[k] = VerifiedPair(R(k - gap), R(k), o, nullptr);
    }
  });

  // Triplets. SRE1 at k: a = R_k, b = L_k (common), c = L_k-gap.
  //           SRE2 at k: a = L_k-gap, b = R_k-gap (common), c = R_k.
  std::map<std::tuple<int, int, int>, int>
      stereo_index;  // (epoch, left kp, right kp) -> stereo match
  for (int k = gap; k < n; ++k) {
    for (int c = 0; c < kNumConstellations; ++c) {
      if (!constellations[c]) continue;
      const bool sre1 = c == 0;
      const int ea = sre1 ? k : k - gap, eb = ea, ec = sre1 ? k - gap : k;
      const int cam_a = sre1 ? 1 : 0, cam_b = sre1 ? 0 : 1, cam_c = cam_b;
      const Features& fa = cam_a == 0 ? L(ea) : R(ea);
      const Features& fb = cam_b == 0 ? L(eb) : R(eb);
      const Features& fc = cam_c == 0 ? L(ec) : R(ec);
      std::vector<Candidate> cand;
      const PairMap& st = stereo[eb];  // left kp -> right kp
      if (sre1) {
        for (const auto& [il, jr] : st) {
          auto it = temporal_l[k].find(il);
          if (it == temporal_l[k].end()) continue;
          cand.push_back({jr.first, il, it->second.first, jr.second + it->second.second});
        }
      } else {
        for (const auto& [il, jr] : st) {
          auto it = temporal_r[k].find(jr.first);
          if (it == temporal_r[k].end()) continue;
          cand.push_back({il, jr.first, it->second.first, jr.second + it->second.second});
        }
      }
      out.counts[c].matched += static_cast<long>(cand.size());
      // Third pair of the triplet (a, c): fundamental-matrix RANSAC on the joined points.
      if (o.ransac) {
        std::vector<Eigen::Vector2d> pa, pc;
        for (const Candidate& x : cand) {
          pa.push_back(fa.q_und[x.ia]);
          pc.push_back(fc.q_und[x.ic]);
        }
        const std::vector<bool> keep = FundamentalInliers(pa, pc, o);
        std::vector<Candidate> kept;
        for (size_t i = 0; i < cand.size(); ++i)
          if (keep[i]) kept.push_back(cand[i]);
        cand.swap(kept);
      }
      out.counts[c].verified += static_cast<long>(cand.size());
      // Bucketing on the common image: best-scoring candidates first, at most per_cell per cell.
      std::sort(cand.begin(), cand.end(),
                [](const Candidate& x, const Candidate& y) { return x.score < y.score; });
      std::map<std::pair<int, int>, int> cells;
      for (const Candidate& x : cand) {
        const Eigen::Vector2d& qb = fb.q[x.ib];
        const auto cell = std::make_pair(static_cast<int>(qb.x()) / o.bucket_px,
                                         static_cast<int>(qb.y()) / o.bucket_px);
        if (cells[cell]++ >= o.per_cell) continue;
        Triplet t;
        t.constellation = static_cast<Constellation>(c);
        t.epoch = k;
        const int ids[3] = {x.ia, x.ib, x.ic}, cams[3] = {cam_a, cam_b, cam_c},
                  eps[3] = {ea, eb, ec};
        const Features* fs[3] = {&fa, &fb, &fc};
        for (int i = 0; i < 3; ++i) {
          t.obs[i].camera = cams[i];
          t.obs[i].epoch = eps[i];
          t.obs[i].pose = epochs[eps[i]].pose;
          t.obs[i].q = fs[i]->q[ids[i]];
        }
        out.data.triplets.push_back(t);
        ++out.counts[c].bucketed;
        const int il = sre1 ? x.ib : x.ia, jr = sre1 ? x.ia : x.ib;
        const auto key = std::make_tuple(eb, il, jr);
        if (!stereo_index.count(key)) {
          stereo_index[key] = static_cast<int>(out.data.stereo_matches.size());
          StereoMatch sm;
          sm.epoch = eb;
          sm.ql = L(eb).q[il];
          sm.qr = R(eb).q[jr];
          out.data.stereo_matches.push_back(sm);
        }
      }
    }
  }
  out.matching_seconds = Since(t0);
  return out;
}

}  // namespace stereocal::selfcal
