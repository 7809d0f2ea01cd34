// calibration.json 'observability': what a self-calibration's data see, one typed form for both
// methods (SRE: self_calibrator.cc, epipolar: epipolar_calibrator.cc), written by ToJson and read
// back by ParseObservability (docs/formats.md, docs/schemas/calibration.schema.json
// $defs/observability). Built from what the solvers hand over: the per-coordinate support
// (uncertainty.h) and the weakest directions of the data.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "selfcal/uncertainty.h"

namespace stereocal::selfcal {

// One weakly observed direction of the data information, in units of the coordinates' prior
// sigmas (or, without a prior, their posterior sigmas).
//   direction   the coordinates it mixes in words ("right cx against relative yaw"); may be empty
//   summary     one line for people, with the figure
//   data_sigma_in_prior_sigmas  1/sqrt(eigenvalue); > 1: the data see it less than the prior.
//               Absent when the method reports the direction in words only.
//   components  the largest signed components of the unit eigenvector (may be empty)
struct ObservedDirection {
  std::string direction, summary;
  std::optional<double> data_sigma_in_prior_sigmas;
  std::vector<std::pair<std::string, double>> components;
};

struct Observability {
  std::vector<CoordinateSupport> support;   // every free coordinate (uncertainty.h)
  std::vector<ObservedDirection> weakest;   // weakest first
  std::vector<std::string> not_observable;  // what the method cannot see at all, in words
  std::string note;                         // how the figures were computed, in words
  // The measured systematic floor (uncertainty.h StructuredResidualRms), when the method reports
  // it: the epipolar method in pixels (and the floor it used), SRE in residual sigmas.
  std::optional<double> structured_residual_px, systematic_floor_px;
  std::optional<double> structured_coplanarity_whitened;
  // SRE's depth split of the focal coordinates (sre_solver.h SreSolveOptions::depth_split), one
  // per coordinate tested; empty (not written) when it did not run.
  std::vector<CoordinateSplit> depth_split;

  // The coordinates HeldByPrior marked, in support order.
  std::vector<std::string> HeldByPrior() const;
};

// Non-finite sigmas are written as null and read back as infinity (a sigma the data or the prior
// do not bound). ParseObservability throws InputError naming the key ("'observability.support[2]
// .data_sigma' must be a number or null") on a wrong type or an unknown key.
nlohmann::json ToJson(const Observability& o);
Observability ParseObservability(const nlohmann::json& j);

}  // namespace stereocal::selfcal
