#include "selfcal/acceptance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "core/epipolar_plane.h"
#include "core/error.h"

namespace stereocal::selfcal {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double med = v[m];
  if (v.size() % 2 == 0) med = 0.5 * (med + *std::max_element(v.begin(), v.begin() + m));
  return med;
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / v.size());
}

}  // namespace

void ClusteredMean(const std::vector<double>& d, const std::vector<int>& cluster, double* mean,
                   double* se) {
  double sum = 0;
  for (double x : d) sum += x;
  *mean = sum / d.size();
  std::map<int, double> per_cluster;
  for (size_t i = 0; i < d.size(); ++i) per_cluster[cluster[i]] += d[i] - *mean;
  double ss = 0;
  for (const auto& [g, s] : per_cluster) ss += s * s;
  const double groups = static_cast<double>(per_cluster.size());
  *se = groups > 1 ? std::sqrt(groups / (groups - 1) * ss) / d.size() : 0;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

bool IsHeldOut(int pair_index, int every) { return pair_index % every == every - 1; }

FrameSplit SplitFrames(int num_pairs, int every) {
  if (every < 2)
    throw InputError("held-out split: every must be >= 2, got " + std::to_string(every));
  FrameSplit split;
  for (int i = 0; i < num_pairs; ++i)
    (IsHeldOut(i, every) ? split.held_out : split.solve).push_back(i);
  return split;
}

double DataSupportedMoveSigma(double prior_sigma, double posterior_sigma) {
  if (!(prior_sigma > 0) || std::isinf(prior_sigma)) return std::numeric_limits<double>::infinity();
  return std::sqrt(std::max(prior_sigma * prior_sigma - posterior_sigma * posterior_sigma, 0.0));
}

void AcceptanceOptions::Check() const {
  auto bad = [](const std::string& what) { return InputError("acceptance options: " + what); };
  if (!(min_z >= 0) || !std::isfinite(min_z)) throw bad("min_z must be finite and >= 0");
  if (!(min_relative_drop >= 0 && min_relative_drop < 1))
    throw bad("min_relative_drop must be in [0, 1)");
  if (!(max_move_sigmas > 0)) throw bad("max_move_sigmas must be > 0");
  if (!(residual_cap_px > 0)) throw bad("residual_cap_px must be > 0");
  if (min_matches < 2 || min_frames < 1) throw bad("min_matches must be >= 2, min_frames >= 1");
}

std::vector<double> HeldOutResidualsPx(const std::vector<HeldOutMatch>& matches,
                                       const StereoRig& rig, double px_per_rad) {
  const Eigen::Matrix3d R = rig.right_from_left.RotationMatrix();
  // Left camera centre in the right frame: the baseline direction seen from the right camera.
  const Eigen::Vector3d t = rig.right_from_left.translation;
  std::vector<double> r(matches.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < matches.size(); ++i) {
    Eigen::Vector3d vl, vr;
    if (!rig.left.Unproject(matches[i].left, &vl) || !rig.right.Unproject(matches[i].right, &vr))
      continue;
    // The epipolar plane in the right frame: the baseline and the left ray (NaN when parallel).
    r[i] = OffPlaneAngle<double>(t, R * vl, vr.normalized()) * px_per_rad;
  }
  return r;
}

namespace {

// Rule 1 on the residuals of both calibrations; fills the held-out figures of `a`.
void CheckImprovement(const std::vector<HeldOutMatch>& matches, const std::vector<double>& r0,
                      const std::vector<double>& r1, const AcceptanceOptions& o, Acceptance* a) {
  std::vector<double> abs0, abs1, d;
  std::vector<int> frame;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (!std::isfinite(r0[i]) || !std::isfinite(r1[i])) continue;
    abs0.push_back(std::min(std::abs(r0[i]), o.residual_cap_px));
    abs1.push_back(std::min(std::abs(r1[i]), o.residual_cap_px));
    d.push_back(abs0.back() - abs1.back());
    frame.push_back(matches[i].frame);
  }
  a->matches = static_cast<int>(d.size());
  std::vector<int> frames = frame;
  std::sort(frames.begin(), frames.end());
  a->frames = static_cast<int>(std::unique(frames.begin(), frames.end()) - frames.begin());
  a->required_z = o.min_z;
  a->required_relative_drop = o.min_relative_drop;
  if (a->matches < o.min_matches || a->frames < o.min_frames) {
    a->reasons.push_back(
        "too few held-out matches to test the new calibration: " + std::to_string(a->matches) +
        " in " + std::to_string(a->frames) + " frames (need " + std::to_string(o.min_matches) +
        " in " + std::to_string(o.min_frames) + ")");
    return;
  }
  a->initial_rms_px = Rms(abs0);
  a->new_rms_px = Rms(abs1);
  a->initial_median_px = Median(abs0);
  a->new_median_px = Median(abs1);
  a->relative_drop = a->initial_median_px > 0
                         ? (a->initial_median_px - a->new_median_px) / a->initial_median_px
                         : 0;
  ClusteredMean(d, frame, &a->mean_drop_px, &a->se_px);
  a->z = a->se_px > 0 ? a->mean_drop_px / a->se_px : (a->mean_drop_px > 0 ? 1e9 : 0);
  const std::string figures = "held-out median |residual| " + Fixed(a->initial_median_px, 4) +
                              " -> " + Fixed(a->new_median_px, 4) + " px (" +
                              Fixed(100 * a->relative_drop, 1) + " % drop), paired z " +
                              Fixed(a->z, 2);
  if (a->z < o.min_z || a->relative_drop < o.min_relative_drop)
    a->reasons.push_back("no significant improvement on held-out frames: " + figures +
                         "; need z >= " + Fixed(o.min_z, 2) +
                         " and a drop >= " + Fixed(100 * o.min_relative_drop, 1) + " %");
}

}  // namespace

Acceptance TestAcceptance(const std::vector<HeldOutMatch>& matches, const StereoRig& initial,
                          const StereoRig& updated, const std::vector<ParameterMove>& moves,
                          const AcceptanceOptions& options) {
  options.Check();
  for (const ParameterMove& m : moves)
    if (!(m.sigma >= 0) || !std::isfinite(m.move))
      throw InputError("acceptance: parameter '" + m.name + "' has move " + std::to_string(m.move) +
                       " and sigma " + std::to_string(m.sigma) +
                       " (need a finite move and sigma >= 0)");
  Acceptance a;
  a.max_move_sigmas = options.max_move_sigmas;
  const double px_per_rad = 0.5 * (initial.left.fy() + initial.right.fy());
  CheckImprovement(matches, HeldOutResidualsPx(matches, initial, px_per_rad),
                   HeldOutResidualsPx(matches, updated, px_per_rad), options, &a);
  for (const ParameterMove& m : moves) {
    ParameterMoveCheck c;
    c.name = m.name;
    c.move = m.move;
    c.sigma = m.sigma;
    c.ratio = m.move == 0 ? 0 : std::abs(m.move) / m.sigma;  // +inf when sigma is 0
    c.ok = c.ratio <= options.max_move_sigmas;
    if (!c.ok)
      a.reasons.push_back("parameter " + m.name + " moved " + std::to_string(m.move) + ", " +
                          (std::isinf(c.ratio) ? std::string("but the data support no move")
                                               : Fixed(c.ratio, 1) + " sigma of the move the data "
                                                                     "support") +
                          " (limit " + Fixed(options.max_move_sigmas, 1) + " sigma)");
    a.moves.push_back(c);
  }
  a.accepted = a.reasons.empty();
  return a;
}

void Acceptance::AddChecks(std::vector<CheckResult> rows) {
  for (CheckResult& c : rows) {
    if (c.Contradicts()) reasons.push_back(c.reason);
    checks.push_back(std::move(c));
  }
  untested.clear();
  notes.clear();
  for (const char* quantity : {"depth_scale", "yaw"}) {
    const bool decided = std::any_of(checks.begin(), checks.end(), [&](const CheckResult& c) {
      return c.quantity == quantity && c.Decisive();
    });
    if (decided) continue;
    untested.push_back(quantity);
    notes.push_back(std::string("no independent check decided the ") + quantity +
                    (checks.empty() ? " (no independent check ran)"
                                    : " (every check that measured it was too uncertain)") +
                    ": the acceptance did not test it");
  }
  accepted = reasons.empty();
}

bool Acceptance::RequireCheckedMove(const std::string& quantity, double move, double tolerance,
                                    const std::string& unit, const std::string& why) {
  if (!(std::abs(move) > tolerance)) return false;
  if (std::find(untested.begin(), untested.end(), quantity) == untested.end()) return false;
  reasons.push_back(quantity + " moved " + Fixed(move, 4) + " " + unit + " (beyond " +
                    Fixed(tolerance, 4) + " " + unit + ") and no independent check decided the " +
                    quantity + ": " + why);
  accepted = false;
  return true;
}

void Acceptance::Recommend(const std::string& init) {
  recommendation = accepted ? "this calibration" : "the initial calibration (" + init + ")";
}

nlohmann::json Acceptance::ToJson() const {
  // JSON has no infinity: an unbounded sigma or ratio is written as null.
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json params = nlohmann::json::array(), rows = nlohmann::json::array();
  for (const ParameterMoveCheck& c : moves)
    params.push_back({{"name", c.name},
                      {"move", c.move},
                      {"sigma", num(c.sigma)},
                      {"ratio", num(c.ratio)},
                      {"ok", c.ok}});
  for (const CheckResult& c : checks) rows.push_back(c.ToJson());
  nlohmann::json j = {{"accepted", accepted},
                      {"reasons", reasons},
                      {"held_out",
                       {{"matches", matches},
                        {"frames", frames},
                        {"initial_rms_px", initial_rms_px},
                        {"new_rms_px", new_rms_px},
                        {"initial_median_px", initial_median_px},
                        {"new_median_px", new_median_px},
                        {"relative_drop", relative_drop},
                        {"mean_drop_px", mean_drop_px},
                        {"se_px", se_px},
                        {"z", z}}},
                      {"rule",
                       {{"min_z", required_z},
                        {"min_relative_drop", required_relative_drop},
                        {"max_move_sigmas", max_move_sigmas}}},
                      {"parameters", params},
                      {"checks", rows},
                      {"untested", untested},
                      {"notes", notes},
                      {"recommendation", recommendation}};
  if (held_out_pairs >= 0) j["held_out_pairs"] = held_out_pairs;
  return j;
}

}  // namespace stereocal::selfcal
