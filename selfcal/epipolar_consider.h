// What the epipolar self-calibration's 1-sigma must add for the parameters it holds.
//
// The epipolar solve estimates the relative rotation and the right/left focal ratio (optionally
// the right principal point) and holds everything else at the initial calibration: the left
// intrinsics, the right distortion and pixel aspect, the right principal point by default, and
// the baseline direction. Those held values are themselves uncertain (the reference calibration's
// own covariance, plus what drifts at sea), and the estimate depends on them: a vertical
// principal point offset of 0.05 px is absorbed almost exactly by 0.002 deg of pitch. A
// covariance of the free parameters alone is then too small (on joyride seed 1 the pitch error
// was 3.3 of those sigmas). The standard remedy is the "consider" covariance of estimation
// theory: with the estimate x(h) a function of the held values h,
//   G = dx/dh = -(J_x^T J_x + P)^-1 J_x^T J_h,      C_consider = G C_h G^T,
// where J_x, J_h are the whitened residuals' Jacobians at the solution (central differences of
// EpipolarResidualPx) and P the prior information; it is added to the posterior.
//
// C_h: the prior calibration's covariance (calibration.json `state`) over the held parameters in
// selfcal's names (the reference's right_from_left rotation vector and translation map to minus
// pitch, yaw, roll and minus ty, tz for small angles), plus the documented drift at sea
// (DefaultDriftSigma): each camera's focal lengths as one common scale (temperature scales fx
// and fy together; the pixel aspect is a property of the sensor and does not drift), the principal
// points (0.1 px) and any rotation angle held by --free independently. Distortion gets no drift:
// DefaultDriftSigma's distortion values are loose regularisers for a free parameter, not a
// physical change (0.002 of tangential distortion alone would claim 0.3 deg of yaw uncertainty on
// joyride), and a lens's shape does not change with temperature beyond its focal scale. The
// baseline direction gets none either: a rigid bar's cameras rotate (which the solve estimates),
// they do not translate sideways by millimetres.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/calibration_json.h"
#include "core/camera_model.h"
#include "selfcal/epipolar_cost.h"
#include "selfcal/rig_state.h"
#include "selfcal/sre_solver.h"

namespace stereocal::selfcal {

// Uncertainty of the parameters an epipolar solve holds (RigState names, rig_state.h).
struct HeldUncertainty {
  std::vector<std::string> names;
  Eigen::MatrixXd covariance;  // names order
  bool empty() const { return names.empty(); }
};

// The RigState parameters a solve with these free state indices (epipolar_cost.h offsets) holds:
// every parameter of the lens model except the free rotation angles and a free right principal
// point. (A free focal ratio still leaves the right pixel aspect held: right.fx and right.fy
// both stay in, their covariance carries the aspect's.)
std::vector<std::string> EpipolarHeldNames(LensModel lens, const std::vector<int>& free_index);

// C_h (see above) from a prior calibration's calibration.json at `mean` (the prior rig's state).
// Parameters the state does not list get the drift alone.
HeldUncertainty HeldUncertaintyFromCalibration(const CalibrationInfo& info, const RigState& mean,
                                               const std::vector<std::string>& held);

// G (free x held) at the solution x of the matches `which` (whitened by sigma_px), the prior
// information `prior_information` over the free coordinates (zero matrix: none).
Eigen::MatrixXd HeldSensitivity(const std::vector<StereoMatch>& matches,
                                const std::vector<int>& which, const StereoRig& initial,
                                const std::array<double, kEpipolarStateSize>& x,
                                const std::vector<int>& free_index,
                                const std::vector<std::string>& held, double sigma_px,
                                const Eigen::MatrixXd& prior_information);

}  // namespace stereocal::selfcal
