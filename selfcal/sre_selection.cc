#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // see sre_cost.cc
#include <algorithm>
#include <cmath>
#include <sstream>

#include "selfcal/sre_internal.h"

namespace stereocal::selfcal::sre_internal {

int NumEpochs(const SreData& data) {
  int n = 0;
  for (const Triplet& t : data.triplets)
    for (const ObsGeometry& g : t.obs) n = std::max(n, g.epoch + 1);
  return n;
}

LeftFrameMotion MotionOf(const SreData& data, int epoch) {
  return epoch >= 0 && epoch < static_cast<int>(data.epoch_poses.size())
             ? LeftFrameMotion::Of(data.epoch_poses[epoch])
             : LeftFrameMotion{};
}

// The triplets' epipolar gates (SreSolveOptions::epipolar_gate): before the first solve, at the
// initial rig and the raw navigation, loose and no residual gate (FirstSolveGates); later, with
// the navigation corrections estimated, as tight as the coplanarity residuals' gate
// (reject_threshold sigmas of a pixel difference) and gross outliers out (LaterSolveGates).
SelectionGates FirstSolveGates(const SreSolveOptions& o, int max_epoch) {
  return {max_epoch, 0.0, o.epipolar_gate ? o.initial_epipolar_gate_px : 0.0};
}
SelectionGates LaterSolveGates(const SreSolveOptions& o, int max_epoch) {
  return {max_epoch, o.stages.reject_threshold,
          o.epipolar_gate ? o.stages.reject_threshold * o.pixel_sigma * std::sqrt(2.0) : 0.0};
}

Selection Select(const SreData& data, const RigState& s, const Corrections& corr,
                 const SreSolveOptions& o, const SelectionGates& gates) {
  const int max_epoch = gates.max_epoch;
  const double reject = gates.reject_sigmas, epipolar_gate_px = gates.epipolar_gate_px;
  Selection sel;
  for (size_t i = 0; i < data.triplets.size(); ++i) {
    const Triplet& t = data.triplets[i];
    if (t.epoch > max_epoch) continue;
    double r, sigma, range[2];
    if (!SreSigma(s, t.obs, o.pixel_sigma, o.motion_sigma, corr[t.obs[1].epoch].data(),
                  corr[t.obs[2].epoch].data(), &r, &sigma, range))
      continue;
    if (!(range[0] > o.min_range && range[0] < o.max_range)) continue;
    if (!(range[1] > o.min_range && range[1] < o.max_range)) continue;
    // sigma is that of a log ratio, i.e. a relative range error: large for near-parallel rays.
    if (sigma > o.max_relative_sigma) continue;
    if (reject > 0 && std::abs(r) > reject * sigma) continue;
    if (epipolar_gate_px > 0) {
      double ab_px, cb_px;
      if (!TripletEpipolarPx(s, t.obs, corr[t.obs[1].epoch].data(), corr[t.obs[2].epoch].data(),
                             &ab_px, &cb_px))
        continue;
      if (ab_px > epipolar_gate_px || cb_px > o.temporal_epipolar_gate_px) continue;
    }
    sel.sre.push_back({static_cast<int>(i), sigma, r});
    ++sel.used[static_cast<int>(t.constellation)];
  }
  if (o.use_coplanarity) {
    for (size_t i = 0; i < data.stereo_matches.size(); ++i) {
      const StereoMatch& m = data.stereo_matches[i];
      if (m.epoch > max_epoch) continue;
      double r, sigma;
      if (!CoplanaritySigma(s, m.ql, m.qr, MotionOf(data, m.epoch), o.pixel_sigma, &r, &sigma))
        continue;
      if (reject > 0 && std::abs(r) > reject * sigma) continue;
      sel.cop.push_back({static_cast<int>(i), sigma, r});
    }
  }
  if (!o.whiten) {
    // Thesis-like: all residuals of a kind weigh the same (the median sigma keeps the scale of
    // the robust loss and of the priors comparable with the whitened run).
    for (auto* v : {&sel.sre, &sel.cop}) {
      std::vector<double> sig;
      for (const Weighted& w : *v) sig.push_back(w.sigma);
      const double med = UpperMedian(sig);
      for (Weighted& w : *v) w.sigma = med;
    }
  }
  return sel;
}

ResidualStats Stats(const std::vector<Weighted>& w) {
  ResidualStats st;
  st.count = static_cast<int>(w.size());
  if (w.empty()) return st;
  std::vector<double> aw, ar;
  double sw = 0, sr = 0;
  for (const Weighted& x : w) {
    const double wh = x.raw / x.sigma;
    sw += wh * wh;
    sr += x.raw * x.raw;
    aw.push_back(std::abs(wh));
    ar.push_back(std::abs(x.raw));
  }
  st.rms_whitened = std::sqrt(sw / w.size());
  st.rms_raw = std::sqrt(sr / w.size());
  st.median_abs_whitened = UpperMedian(aw);
  st.median_abs_raw = UpperMedian(ar);
  return st;
}

void CheckCounts(const Selection& sel, const SreData& data) {
  int present[kNumConstellations] = {0, 0};
  for (const Triplet& t : data.triplets) ++present[static_cast<int>(t.constellation)];
  for (int c = 0; c < kNumConstellations; ++c) {
    if (present[c] > 0 && sel.used[c] < kMinUsableTriplets) {
      std::ostringstream s;
      s << "selfcal: too few usable triplets in constellation "
        << ConstellationName(static_cast<Constellation>(c)) << " (" << sel.used[c] << " of "
        << present[c] << " pass the range and parallax gates; need >= " << kMinUsableTriplets
        << ")";
      throw InsufficientData(s.str());
    }
  }
  if (sel.sre.empty()) throw InsufficientData("selfcal: no usable triplet");
}

}  // namespace stereocal::selfcal::sre_internal
