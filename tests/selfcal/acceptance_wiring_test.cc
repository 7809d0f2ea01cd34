// The do-no-harm test as the SRE self-calibration uses it (AcceptanceMoves + TestAcceptance on
// held-out stereo matches): the same data with a correct navigation are accepted, and a 2 %
// navigation scale error does not reach the common focal scale (docs/selfcal.md "Acceptance").
#include <catch2/catch.hpp>
#include <cmath>

#include "selfcal/acceptance.h"
#include "selfcal/self_calibrator.h"
#include "tests/selfcal/synthetic.h"

using namespace stereocal;
using namespace stereocal::selfcal;
using namespace stereocal::selfcal::test;

namespace {

Acceptance Run(double nav_scale) {
  const StereoRig rig = TrueRig();
  // The perturbed reference, with the true pixel aspects (fy / fx does not drift; the structured
  // focal prior holds it tightly).
  const RigState truth = RigState::FromRig(rig);
  RigState init = RigState::FromRig(PerturbedRig(rig));
  init.left[1] = init.left[0] * truth.left[1] / truth.left[0];
  init.right[1] = init.right[0] * truth.right[1] / truth.right[0];
  SyntheticOptions so;
  so.epochs = 24;
  so.gap = 4;
  so.per_epoch = 40;
  so.pixel_noise = 0.3;
  so.nav_position_noise = 0.01;
  so.nav_attitude_noise_deg = 0.003;
  so.nav_scale = nav_scale;
  const Synthetic syn = MakeSynthetic(rig, so);
  SreSolveOptions o;
  o.free_params = ParseFreeParams(init.lens, "default");
  o.prior.mean = init;
  for (const std::string& n : o.free_params) o.prior.sigma[n] = DefaultDriftSigma(n, init);
  o.prior.focal = MakeFocalPrior(init, {0, 0, 0, 0});
  o.nav_prior = NavPriorForm::kGaussMarkov;
  o.nav_error.position_sigma_m = {0.1, 0.1, 0.1};
  o.pixel_sigma = 0.3;
  o.motion_sigma = 0.015;
  // What the corrections absorb, by statistics alone: with the systematic floor the common scale
  // of this sideways synthetic rig is held at the prior either way (focal_prior_test.cc).
  o.systematic_px = 0;
  const SreSolution sol = SolveSre(syn.data, init, o, 1);
  // Held out: stereo matches of other landmarks (another seed), never seen by the solve.
  so.seed = 77;
  const Synthetic other = MakeSynthetic(rig, so);
  std::vector<HeldOutMatch> held;
  for (const StereoMatch& m : other.data.stereo_matches) held.push_back({m.epoch, m.ql, m.qr});
  return TestAcceptance(held, init.ToRig(), sol.state.ToRig(), AcceptanceMoves(sol, init));
}

}  // namespace

TEST_CASE("A 2 percent navigation scale error does not move the common focal scale",
          "[selfcal][acceptance]") {
  const Acceptance good = Run(1.0);
  INFO(good.ToJson().dump());
  CHECK(good.accepted);
  auto move = [](const Acceptance& a, const std::string& name, double* sigma) {
    for (const ParameterMoveCheck& m : a.moves)
      if (m.name == name) {
        *sigma = m.sigma;
        return m.move;
      }
    *sigma = 0;
    return std::nan("");
  };
  const Acceptance bad = Run(1.02);
  INFO(bad.ToJson().dump());
  // Both start from the same perturbed reference, so the scale moves in both (towards the
  // truth); what the 2 % error adds is the difference. Measured: the Gauss-Markov navigation
  // corrections take the scale error (12 cm over a 6 m temporal gap), and focal.scale moves
  // 0.13 data-supported sigmas more than with the correct navigation (0.04 % of focal length,
  // against the 2 % a scale restraint without the corrections would carry). The held-out
  // coplanarity cannot see a common scale, so this is what keeps such a session from doing harm
  // (docs/selfcal.md "Acceptance").
  double sigma_good = 0, sigma_bad = 0;
  const double m_good = move(good, "focal.scale", &sigma_good);
  const double m_bad = move(bad, "focal.scale", &sigma_bad);
  INFO("focal.scale move " << m_good << " (sigma " << sigma_good
                           << ") with the correct navigation, " << m_bad << " (sigma " << sigma_bad
                           << ") with a 2 % scale error");
  REQUIRE(std::isfinite(m_good));
  REQUIRE(std::isfinite(m_bad));
  REQUIRE(sigma_good > 0);
  CHECK(std::abs(m_bad - m_good) < 0.25 * sigma_good);
  CHECK(std::abs(m_bad - m_good) < 0.001);  // 0.1 % of focal length, against 2 % of scale
}
