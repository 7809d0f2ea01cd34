// The focal coordinates (common scale, right/left ratio, pixel aspects; selfcal/focal_prior.h)
// against explicit formulas and central differences, the solve with a held coordinate, and the
// depth split of the common scale (SreSolveOptions::depth_split) on hand values and on synthetic
// voyages with and without a planted depth-dependent focal error.
// Ceres pulls in glog, whose CHECK macro would shadow Catch's: include it first and drop it.
#include "selfcal/sre_cost.h"
#undef CHECK

#include <catch2/catch.hpp>
#include <cmath>

#include "selfcal/focal_prior.h"
#include "selfcal/uncertainty.h"
#include "tests/selfcal/synthetic.h"

using namespace stereocal;
using namespace stereocal::selfcal;
using namespace stereocal::selfcal::test;

namespace {

// The coordinates written out, independent of FocalCoordMatrix.
Eigen::Vector4d Explicit(const RigState& s, const RigState& r) {
  const double lx = std::log(s.left[0] / r.left[0]), ly = std::log(s.left[1] / r.left[1]),
               rx = std::log(s.right[0] / r.right[0]), ry = std::log(s.right[1] / r.right[1]);
  return Eigen::Vector4d((lx + ly) / 2, (rx + ry) / 2 - (lx + ly) / 2, ly - lx, ry - rx);
}

double* Focal(RigState* s, int i) { return i < 2 ? &s->left[i] : &s->right[i - 2]; }

SreSolveOptions Options(const RigState& prior) {
  SreSolveOptions o;
  o.free_params = ParseFreeParams(prior.lens, "default");
  o.prior.mean = prior;
  for (const std::string& n : o.free_params) o.prior.sigma[n] = DefaultDriftSigma(n, prior);
  o.prior.focal = MakeFocalPrior(prior, {0, 0, 0, 0});
  o.nav_prior = NavPriorForm::kWhite;
  o.nav_position_sigma = 0.02;
  o.nav_attitude_sigma_deg = 0.005;
  o.pixel_sigma = 0.3;
  o.motion_sigma = 0.015;
  return o;
}

// The synthetic landmarks are 20-100 m away: the cut of the planted error.
constexpr double kPlantBelowM = 60.0;

// Options with the split alone deciding the systematic share, cut where the error is planted.
SreSolveOptions SplitOptions(const RigState& prior) {
  SreSolveOptions o = Options(prior);
  o.systematic_px = 0;
  o.depth_split_m = kPlantBelowM;
  return o;
}

// The noisy synthetic voyage of these tests (0.3 px, 1 cm / 0.003 deg navigation noise).
SyntheticOptions Voyage(int per_epoch = 60) {
  SyntheticOptions so;
  so.epochs = 24;
  so.gap = 4;
  so.per_epoch = per_epoch;
  so.pixel_noise = 0.3;
  so.nav_position_noise = 0.01;
  so.nav_attitude_noise_deg = 0.003;
  return so;
}

StereoRig ScaledFocal(StereoRig rig, double scale) {
  for (CameraModel* c : {&rig.left, &rig.right})
    for (int i = 0; i < 2; ++i) c->intrinsics[i] *= scale;
  return rig;
}

// Stereo depth of a triplet at the state its observations were made with (no corrections).
double Depth(const RigState& s, const Triplet& t) {
  double r, sigma, range[2];
  return SreSigma(s, t.obs, 0.3, 0.015, nullptr, nullptr, &r, &sigma, range) ? range[0] : -1;
}

// The triplets nearer than kPlantBelowM observed by the rig with its focal lengths x
// near_scale, the others by the true rig (same landmarks, same noise draws).
SreData Planted(const StereoRig& rig, double near_scale) {
  const SyntheticOptions so = Voyage();
  SreData data = MakeSynthetic(rig, so).data;
  if (near_scale == 1) return data;
  const StereoRig scaled_rig = ScaledFocal(rig, near_scale);
  const SreData scaled = MakeSynthetic(scaled_rig, so).data;
  const RigState truth = RigState::FromRig(rig), truth_scaled = RigState::FromRig(scaled_rig);
  std::vector<Triplet> mixed;
  for (const Triplet& t : scaled.triplets)
    if (const double z = Depth(truth_scaled, t); z > 0 && z < kPlantBelowM) mixed.push_back(t);
  for (const Triplet& t : data.triplets)
    if (Depth(truth, t) >= kPlantBelowM) mixed.push_back(t);
  data.triplets = mixed;
  return data;
}

CoordinateSupport FocalScale(const SreSolution& s) {
  for (const CoordinateSupport& c : s.support)
    if (c.name == "focal.scale") return c;
  FAIL("no focal.scale support");
  return {};
}

}  // namespace

TEST_CASE("Focal coordinates, their gradients and directions", "[selfcal][focal]") {
  const RigState r = RigState::FromRig(TrueRig());
  RigState s = r;
  s.left[0] *= 1.002;
  s.left[1] *= 0.999;
  s.right[0] *= 1.004;
  s.right[1] *= 1.0015;
  const Eigen::Vector4d z = FocalCoords(s, r), e = Explicit(s, r);
  for (int h = 0; h < 4; ++h) CHECK(z[h] == Approx(e[h]).margin(1e-12));
  for (int h = 0; h < 4; ++h) {
    const Eigen::Vector4d g = FocalCoordGradient(s, h), d = FocalCoordDirection(s, h);
    for (int i = 0; i < 4; ++i) {
      RigState p = s, m = s;
      const double step = 1e-3 * *Focal(&p, i);
      *Focal(&p, i) += step;
      *Focal(&m, i) -= step;
      CHECK(g[i] == Approx((Explicit(p, r)[h] - Explicit(m, r)[h]) / (2 * step)).epsilon(1e-6));
    }
    // Moving along the direction of h changes h alone, by one unit (to first order).
    for (int k = 0; k < 4; ++k)
      CHECK(g.dot(FocalCoordDirection(s, k)) == Approx(h == k ? 1 : 0).margin(1e-12));
    (void)d;
  }
}

TEST_CASE("A held common focal scale stays at the prior while the ratio is recovered",
          "[selfcal][focal]") {
  const StereoRig rig = TrueRig();
  const RigState truth = RigState::FromRig(rig);
  // The prior: the right camera's focal lengths 0.3 % off (a ratio change); the left camera,
  // which carries the common scale, is right. Held, the scale must stay on the left camera and
  // the whole ratio change go to the right one.
  RigState prior = truth;
  prior.right[0] *= 0.997;
  prior.right[1] *= 0.997;
  const SyntheticOptions so = Voyage(40);
  const Synthetic syn = MakeSynthetic(rig, so);
  SreSolveOptions o = Options(prior);
  o.hold_unsupported = false;
  o.prior.focal.held[0] = true;  // focal.scale
  const SreSolution sol = SolveSre(syn.data, prior, o, 1);
  const Eigen::Vector4d est = FocalCoords(sol.state, prior), tru = FocalCoords(truth, prior);
  INFO("est " << est.transpose() << " truth " << tru.transpose());
  CHECK(std::abs(est[0]) < 1e-6);                                 // scale held at the prior
  CHECK(std::abs(sol.state.left[0] / truth.left[0] - 1) < 5e-5);  // the left camera untouched
  CHECK(std::abs(sol.state.right[0] / truth.right[0] - 1) < 0.0006);
  CHECK(std::abs(est[1] - tru[1]) < 0.2 * tru[1]);  // ratio: the 0.3 % change found
  CHECK(std::abs(est[2]) < 2e-4);                   // aspects stay (their prior is tight)
  CHECK(std::abs(est[3]) < 2e-4);
}

TEST_CASE("What the data cannot see is held at the prior and reported with the prior's sigma",
          "[selfcal][focal]") {
  const StereoRig rig = TrueRig();
  const RigState truth = RigState::FromRig(rig);
  const RigState prior = RigState::FromRig(PerturbedRig(rig));
  const SyntheticOptions so = Voyage(40);
  const Synthetic syn = MakeSynthetic(rig, so);
  const SreSolveOptions o = Options(prior);
  const SreSolution sol = SolveSre(syn.data, prior, o, 1);
  REQUIRE(!sol.support.empty());
  int held = 0;
  for (const CoordinateSupport& c : sol.support) {
    INFO(c.name << " prior " << c.prior_sigma << " posterior " << c.posterior_sigma << " data "
                << c.data_sigma);
    // The posterior is scaled by max(1, variance factor): at most a few percent above the prior.
    CHECK(c.posterior_sigma <= c.prior_sigma * 1.1);
    if (!c.held_by_prior) continue;
    ++held;
    const auto p = FindParam(prior.lens, c.name);
    if (!p) continue;  // a focal coordinate
    CHECK(GetParam(sol.state, *p) == GetParam(prior, *p));
    CHECK(sol.sigma.at(c.name) >= c.prior_sigma * (1 - 1e-6));
  }
  // The principal points trade against the relative yaw and pitch (rig_state.h): not all of
  // them can be supported by the data.
  CHECK(held > 0);
  (void)truth;
}

TEST_CASE("The systematic keypoint floor does not average out and holds what only it decides",
          "[selfcal][focal]") {
  const StereoRig rig = TrueRig();
  const RigState prior = RigState::FromRig(PerturbedRig(rig));
  auto solve = [&](int per_epoch, double systematic_px) {
    const SyntheticOptions so = Voyage(per_epoch);
    SreSolveOptions o = Options(prior);
    o.systematic_px = systematic_px;
    o.depth_split = false;  // the floor alone (the split has its own tests below)
    return SolveSre(MakeSynthetic(rig, so).data, prior, o, 1);
  };
  auto find = [](const SreSolution& s, const std::string& name) {
    for (const CoordinateSupport& c : s.support)
      if (c.name == name) return c;
    FAIL("no support entry " << name);
    return CoordinateSupport{};
  };
  const SreSolution off = solve(40, 0.0), few = solve(40, 0.01), many = solve(160, 0.01);
  const double n_few = few.information.data_rows, n_many = many.information.data_rows;
  REQUIRE(n_many > 3 * n_few);
  int held_only_by_floor = 0;
  for (const CoordinateSupport& c : few.support) {
    INFO(c.name << " data " << c.data_sigma << " systematic " << c.systematic_sigma << " prior "
                << c.prior_sigma);
    if (!std::isfinite(c.data_sigma)) continue;
    CHECK(c.systematic_sigma > 0);
    // The data's own rows are part of what determines the data-only sigma: a systematic error
    // of e px moves the answer by at most e / pixel_sigma * sqrt(rows) data sigmas (equal when
    // neither the navigation nor another prior helps).
    CHECK(c.systematic_sigma <= c.data_sigma * 0.01 / 0.3 * std::sqrt(n_few) * (1 + 1e-9));
    CHECK(c.held_by_prior == (std::hypot(c.data_sigma, c.systematic_sigma) > c.prior_sigma));
    const CoordinateSupport o = find(off, c.name);
    CHECK(o.systematic_sigma == 0);
    CHECK(o.held_by_prior == (o.data_sigma > o.prior_sigma));
    if (c.held_by_prior && !o.held_by_prior) ++held_only_by_floor;
    // Four times the observations: the systematic sigma does not shrink (it grows towards the
    // data's own limit as the navigation and the priors weigh less), unlike the noise sigma.
    const CoordinateSupport m = find(many, c.name);
    CHECK(m.systematic_sigma > 0.9 * c.systematic_sigma);
  }
  // Something the statistics alone would estimate is held once a 0.01 px floor is allowed for
  // (the synthetic rig moves along its baseline, as the sideways voyages do).
  CHECK(held_only_by_floor > 0);
}

TEST_CASE("The depth split's systematic sigma is the halves' difference beyond their sigmas",
          "[selfcal][focal]") {
  // Hand values: 1.5 % apart with sigmas 0.3 % and 0.4 %: sqrt(1.5^2 - 0.3^2 - 0.4^2) = sqrt(2).
  CHECK(SplitSystematicSigma({10, 0.015, 0.003}, {10, 0.0, 0.004}) ==
        Approx(std::sqrt(2.0) * 0.01).epsilon(1e-12));
  // Within the sigmas: nothing beyond the noise.
  CHECK(SplitSystematicSigma({10, 0.004, 0.003}, {10, 0.0, 0.004}) == 0.0);
  // A half that does not determine the coordinate cannot disagree.
  CHECK(SplitSystematicSigma({10, 0.05, INFINITY}, {10, 0.0, 0.004}) == 0.0);
}

TEST_CASE("The depth split finds a planted depth-dependent focal error and holds the scale",
          "[selfcal][focal]") {
  const StereoRig rig = TrueRig();
  const RigState prior = RigState::FromRig(PerturbedRig(rig));
  const RigState truth = RigState::FromRig(rig);
  // focal.scale of the true rig relative to the prior (what an unbiased half should find).
  const double true_scale = FocalCoords(truth, prior)[0];
  constexpr double kPlant = 0.03;  // near triplets made with focal lengths 3 % long
  const SreSolution clean = SolveSre(Planted(rig, 1.0), prior, SplitOptions(prior), 1);
  const SreSolution planted = SolveSre(Planted(rig, 1 + kPlant), prior, SplitOptions(prior), 1);
  for (const SreSolution* s : {&clean, &planted}) {
    REQUIRE(s->depth_split.size() == kNumFocalCoords);  // every focal coordinate tested
    const CoordinateSplit& d = s->depth_split[0];
    INFO(d.note);
    REQUIRE(d.coordinate == "focal.scale");
    REQUIRE(d.threshold == kPlantBelowM);
    REQUIRE(std::isfinite(d.below.sigma));
    REQUIRE(std::isfinite(d.above.sigma));
    // The far half was made with the true rig in both runs.
    CHECK(std::abs(d.above.estimate - true_scale) < 3 * d.above.sigma);
  }
  const CoordinateSplit& c = clean.depth_split[0];
  const CoordinateSplit& p = planted.depth_split[0];
  {
    INFO(c.note);
    CHECK(std::abs(c.below.estimate - true_scale) < 3 * c.below.sigma);
    // Nothing planted: the halves agree within their sigmas, no systematic share beyond them.
    CHECK(c.systematic_sigma < std::hypot(c.below.sigma, c.above.sigma));
    CHECK_FALSE(FocalScale(clean).held_by_prior);
  }
  INFO(p.note);
  // Planted: the near half moves towards the plant (not all the way: its stereo matches, which
  // every half keeps, were made with the true rig), the systematic sigma is the difference less
  // the noise, and it holds the common scale at the prior with the reason.
  const double plant = std::log(1 + kPlant);
  CHECK(p.below.estimate - true_scale > 0.5 * plant);
  CHECK(p.below.estimate - true_scale < plant + 3 * p.below.sigma);
  CHECK(p.systematic_sigma > 0.5 * plant);
  const CoordinateSupport f = FocalScale(planted);
  CHECK(f.systematic_sigma == p.systematic_sigma);
  CHECK(f.held_by_prior);
  CHECK(f.held_reason.find("depth split") != std::string::npos);
  CHECK(std::abs(FocalCoords(planted.state, prior)[0]) < 1e-3);
}
