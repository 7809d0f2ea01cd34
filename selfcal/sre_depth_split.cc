// SRE's depth split of the common focal scale (SreSolveOptions::depth_split, docs/selfcal.md
// "The depth split"): the scale restraints cut by the stereo depth of their landmark, each half
// solved on its own, and what their disagreement says about the full estimate.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // see sre_cost.cc
#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "selfcal/estimator.h"
#include "selfcal/sre_internal.h"

namespace stereocal::selfcal::sre_internal {

namespace {

// Stereo depth (range along the common ray with its stereo partner) of the triplets the final
// solve used, at its state and navigation corrections; the others are left out (-1).
std::vector<double> TripletDepths(const SreData& data, const SreSolution& sol,
                                  const SreSolveOptions& o) {
  const Corrections& corr = sol.nav_corrections;
  const Selection sel = Select(data, sol.state, corr, o, LaterSolveGates(o));
  std::vector<double> depth(data.triplets.size(), -1.0);
  for (const Weighted& w : sel.sre) {
    const Triplet& t = data.triplets[w.index];
    double r, sigma, range[2];
    if (SreSigma(sol.state, t.obs, o.pixel_sigma, o.motion_sigma, corr[t.obs[1].epoch].data(),
                 corr[t.obs[2].epoch].data(), &r, &sigma, range))
      depth[w.index] = range[0];
  }
  return depth;
}

CoordinateSplit NotTested(const std::string& why) {
  CoordinateSplit split;
  split.coordinate = kFocalCoordNames[0];
  split.key = "stereo depth, m";
  split.note = "not tested: " + why;
  return split;
}

// The focal coordinates as the triplets `rows` (every stereo match kept) determine them: the
// solve from `start` with options `o`, each with its posterior 1-sigma; a held coordinate is not
// determined (infinite sigma).
std::array<SplitHalf, kNumFocalCoords> SolveHalf(const SreData& data, const std::vector<int>& rows,
                                                 const RigState& start, const Corrections& corr,
                                                 const SreSolveOptions& o, int num_threads) {
  SreData half = data;
  half.triplets.clear();
  for (int i : rows) half.triplets.push_back(data.triplets[i]);
  std::array<SplitHalf, kNumFocalCoords> out;
  for (SplitHalf& h : out) {
    h.rows = static_cast<int>(rows.size());
    h.sigma = std::numeric_limits<double>::infinity();
  }
  const SreSolution hs = SolveSreUnheld(half, start, o, num_threads, true, &corr);
  const Eigen::Vector4d coords = FocalCoords(hs.state, o.prior.mean);
  for (int c = 0; c < kNumFocalCoords; ++c) {
    Eigen::VectorXd g, d;
    CoordinateVectors(hs, kFocalCoordNames[c], &g, &d);
    if (o.prior.focal.held[c] || hs.covariance.rows() != g.size()) continue;
    out[c].sigma = std::sqrt(std::max(0.0, g.dot(hs.covariance * g)));
    out[c].estimate = coords[c];
  }
  return out;
}

std::string Percent(double log_value) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << 100 * log_value;
  return s.str();
}

std::string HalfWords(const char* which, const SplitHalf& h) {
  return std::string(which) + " " + std::to_string(h.rows) + " triplets " + Percent(h.estimate) +
         " +- " + (std::isfinite(h.sigma) ? Percent(h.sigma) : std::string("inf")) + " %";
}

std::string CutWords(double threshold) {
  std::ostringstream s;
  s << "stereo depth below / above " << std::fixed << std::setprecision(1) << threshold << " m";
  return s.str();
}

CoordinateSplit MakeSplit(int c, double threshold, const SplitHalf& below, const SplitHalf& above,
                          const std::string& held) {
  CoordinateSplit split;
  split.coordinate = kFocalCoordNames[c];
  split.key = "stereo depth, m";
  split.threshold = threshold;
  split.below = below;
  split.above = above;
  split.systematic_sigma = SplitSystematicSigma(below, above);
  split.note = split.coordinate + " by " + CutWords(threshold) + (held.empty() ? "" : held) + ": " +
               HalfWords("near", below) + ", " + HalfWords("far", above) + "; systematic " +
               Percent(split.systematic_sigma) + " %";
  return split;
}

// The split's systematic sigma into its coordinate's support where it exceeds the floor's, with
// split_sigmas / split and the hold decision taken again. True when the split holds it (it was
// not held before).
bool ApplySplit(const CoordinateSplit& split, std::vector<CoordinateSupport>* support) {
  for (CoordinateSupport& c : *support) {
    if (c.name != split.coordinate) continue;
    const double combined = std::hypot(split.below.sigma, split.above.sigma);
    c.split_sigmas = std::isfinite(combined)
                         ? std::abs(split.below.estimate - split.above.estimate) / combined
                         : 0.0;
    c.split_name = CutWords(split.threshold);
    // Both are estimates of what does not average out: the floor's is assumed, the split's
    // measured; the larger stands.
    const bool from_split = split.systematic_sigma > c.systematic_sigma, was = c.held_by_prior;
    if (from_split) c.systematic_sigma = split.systematic_sigma;
    c.held_reason = HoldReason(c);
    c.held_by_prior = !c.held_reason.empty();
    if (c.held_by_prior && from_split)
      c.held_reason += "; systematic from the depth split: " + split.note;
    return c.held_by_prior && !was;
  }
  return false;
}

bool HeldInSupport(const std::vector<CoordinateSupport>& support, int c) {
  for (const CoordinateSupport& s : support)
    if (s.name == kFocalCoordNames[c]) return s.held_by_prior;
  return false;
}

// The used triplets nearer than the cut (depth_split_m, or their median stereo depth) and the
// others; returns the cut.
double CutAtDepth(const SreData& data, const SreSolution& sol, const SreSolveOptions& o,
                  std::vector<int>* near, std::vector<int>* far) {
  const std::vector<double> depth = TripletDepths(data, sol, o);
  std::vector<double> used;
  for (double z : depth)
    if (z > 0) used.push_back(z);
  if (used.empty()) return 0;
  const double threshold = o.depth_split_m > 0 ? o.depth_split_m : UpperMedian(used);
  for (size_t i = 0; i < depth.size(); ++i)
    if (depth[i] > 0) (depth[i] < threshold ? near : far)->push_back(static_cast<int>(i));
  return threshold;
}

// " with focal.scale left.aspect held": the focal coordinates a round's halves held.
std::string HeldWords(const SreSolveOptions& round) {
  std::string words = " with";
  for (int c = 0; c < kNumFocalCoords; ++c)
    if (round.prior.focal.held[c]) words += std::string(" ") + kFocalCoordNames[c];
  return words + " held";
}

}  // namespace

std::vector<CoordinateSplit> FocalDepthSplits(const SreData& data, const SreSolution& sol,
                                              const SreSolveOptions& o, int num_threads,
                                              std::vector<CoordinateSupport>* support) {
  std::vector<int> near, far;
  const double threshold = CutAtDepth(data, sol, o, &near, &far);
  if (near.empty() && far.empty()) return {NotTested("no usable triplet at the solution")};
  std::vector<CoordinateSplit> splits(kNumFocalCoords);
  SreSolveOptions round = o;
  RigState start = sol.state;
  std::string held_words;
  // Each round holds at least one more coordinate or ends: at most kNumFocalCoords rounds.
  for (int r = 0; r < kNumFocalCoords; ++r) {
    std::array<SplitHalf, kNumFocalCoords> below, above;
    try {
      below = SolveHalf(data, near, start, sol.nav_corrections, round, num_threads);
      above = SolveHalf(data, far, start, sol.nav_corrections, round, num_threads);
    } catch (const RuntimeFailure& e) {  // too few triplets in a half, or its solve diverged
      if (r == 0) return {NotTested(e.what())};
      break;
    }
    // The next round holds what the support holds (as the re-solve will), and runs only when
    // this one's split held something new.
    SreSolveOptions next = round;
    bool split_held = false;
    for (int c = 0; c < kNumFocalCoords; ++c) {
      if (round.prior.focal.held[c]) continue;
      splits[c] = MakeSplit(c, threshold, below[c], above[c], held_words);
      split_held = ApplySplit(splits[c], support) || split_held;
      if (HeldInSupport(*support, c)) next.prior.focal.held[c] = true;
    }
    if (!split_held) break;
    MoveHeldFocalToPrior(round, next, &start);
    round = next;
    held_words = HeldWords(round);
  }
  std::vector<CoordinateSplit> out;
  for (const CoordinateSplit& s : splits)
    if (!s.coordinate.empty()) out.push_back(s);
  return out;
}

}  // namespace stereocal::selfcal::sre_internal
