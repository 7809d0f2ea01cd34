// The phases of triplet and stereo-match building (triplets.h), for triplets.cc and its unit
// tests: features, pair matching (ratio test, mutual check, epipolar gate, fundamental-matrix
// RANSAC), triplet formation from the pair matches, bucketing. Not a public header: OpenCV types
// appear here, and nothing outside selfcal/triplets.cc and tests/selfcal includes it.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/flann.hpp>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/camera_model.h"
#include "selfcal/triplets.h"

namespace stereocal::selfcal::triplets_internal {

// Keypoints of one image in a deterministic order, with their descriptors (row i = keypoint i).
struct Features {
  std::vector<Eigen::Vector2d> q;      // pixels (distorted, as detected)
  std::vector<Eigen::Vector2d> q_und;  // undistorted with the current calibration (that camera's K)
  std::vector<bool> ok;                // undistortion succeeded
  cv::Mat desc;
  cv::Mat image;  // the full-resolution grey image, kept for the sub-pixel refinement
  std::shared_ptr<cv::flann::Index> index;  // over desc, built once (triplets.cc BuildIndex)
};

// Keypoint i of image a matched to keypoint j of image b.
struct Match {
  int i = 0, j = 0;
  float distance = 0;  // descriptor distance
};

// Pair matches after all checks, keyed by the keypoint in the first image: i -> (j, distance).
using PairMap = std::unordered_map<int, std::pair<int, float>>;

// A landmark seen in the three images of a triplet: keypoint indices in a, b (the common image)
// and c; score = the two pair matches' descriptor distances (lower is better).
struct Candidate {
  int ia = 0, ib = 0, ic = 0;
  float score = 0;
};

// Lowe's ratio test in both directions and the mutual check, from the two nearest neighbours of
// every descriptor of a in b (ab) and of b in a (ba); matches of keypoints whose undistortion
// failed (ok_a, ok_b) are dropped. In ab's order.
std::vector<Match> RatioMutualMatches(const std::vector<std::vector<cv::DMatch>>& ab,
                                      const std::vector<std::vector<cv::DMatch>>& ba,
                                      const std::vector<bool>& ok_a, const std::vector<bool>& ok_b,
                                      double ratio);

// Fundamental matrix of the current calibration between undistorted pixels: x_r^T F x_l = 0.
Eigen::Matrix3d RigFundamental(const StereoRig& rig);
// Distance (px) of qr from the epipolar line of ql.
double EpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& ql,
                        const Eigen::Vector2d& qr);
// The matches whose undistorted pixels are closer than threshold_px to their epipolar lines.
std::vector<Match> EpipolarGate(const std::vector<Match>& matches, const Features& a,
                                const Features& b, const Eigen::Matrix3d& F, double threshold_px);

// Inlier mask of a fundamental matrix fitted by USAC MAGSAC to pa[k] <-> pb[k] (undistorted
// pixels); all false when there are too few points or the fit fails.
std::vector<bool> FundamentalInliers(const std::vector<Eigen::Vector2d>& pa,
                                     const std::vector<Eigen::Vector2d>& pb,
                                     const MatchingOptions& options);

// Where the three images of a constellation's triplet at epoch k come from (sre_solver.h):
// SRE1 (a, b, c) = (R_k, L_k, L_k-gap), SRE2 = (L_k-gap, R_k-gap, R_k).
struct TripletImages {
  int epoch[3] = {0, 0, 0};
  int camera[3] = {0, 0, 0};  // 0 left, 1 right
};
TripletImages ImagesOf(Constellation c, int k, int gap);

// Candidates of one constellation and epoch: the stereo matches of the common epoch (left ->
// right keypoint) joined with the temporal matches, SRE1 through the left keypoint
// (L_k -> L_k-gap), SRE2 through the right one (R_k-gap -> R_k). In the stereo map's order.
std::vector<Candidate> JoinPairMatches(Constellation c, const PairMap& stereo,
                                       const PairMap& temporal);

// Sub-pixel refinement: the points p_from of image `from` are fixed; *p_to (the matched points in
// `to`, distorted pixels) move to where Lucas-Kanade at full resolution puts them. ok[i] is false
// where the patch is too flat to track, the iteration left the image, or the point moved by more
// than max_shift_px (then it was not the same place). Empty `from` or `to` images: unchanged.
std::vector<bool> RefineSubpixel(const cv::Mat& from, const cv::Mat& to,
                                 const std::vector<Eigen::Vector2d>& p_from,
                                 std::vector<Eigen::Vector2d>* p_to,
                                 const MatchingOptions& options);

// The candidates whose (a, c) pair, the triplet's third, passes FundamentalInliers.
std::vector<Candidate> VerifyThirdPair(const std::vector<Candidate>& candidates, const Features& a,
                                       const Features& c, const MatchingOptions& options);

// Spatial bucketing on the common image b: best-scoring candidates first, at most per_cell in
// each bucket_px cell of qb. In score order.
std::vector<Candidate> Bucket(std::vector<Candidate> candidates,
                              const std::vector<Eigen::Vector2d>& qb, int bucket_px, int per_cell);

}  // namespace stereocal::selfcal::triplets_internal
