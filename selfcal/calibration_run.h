// What the two self-calibration commands share (self_calibrator.h: SRE, epipolar_calibrator.h):
// the checked inputs and stereo pairs, the prior calibration, outlier injection, the
// calibration.json header, the do-no-harm verdict on stderr and the CALDIR they write. Internal
// to selfcal.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/calibration_io.h"
#include "core/session.h"
#include "selfcal/acceptance.h"
#include "selfcal/self_calibrator.h"

namespace stereocal::selfcal {

// Refuses a non-empty `out` without --force, before any work.
void CheckOutputFree(const std::string& out, bool force);

// The session, the initial calibration and the stereo pairs a self-calibration starts from.
struct RunInputs {
  Session session;
  Calibration init;                    // a stereo rig with the session's image size
  std::optional<Calibration> prior;    // --prior (default: init); none: nullopt
  std::vector<StereoPairFiles> pairs;  // the first --frames pairs of the session, at least 2
};
// Opens and checks them (InputError naming the file): init must be a stereo rig of one image
// size matching the session's, the prior must match init's lens model and size.
RunInputs LoadRunInputs(const SelfCalibrationOptions& options);

// The CALDIR whose calibration.json gives the prior: --prior, or --init when not given.
std::string PriorDir(const SelfCalibrationOptions& options);

// Robustness test (SelfCalibrationOptions::inject_outliers): one observation of a fraction of the
// triplets, one side of a fraction of the stereo matches, moved to a uniform random pixel. One
// random sequence per run, so the triplets and the stereo matches draw from it in call order.
class OutlierInjector {
 public:
  OutlierInjector(double fraction, unsigned seed, int width, int height);
  int Inject(std::vector<Triplet>* triplets);  // returns how many were replaced
  int Inject(std::vector<StereoMatch>* stereo_matches);

 private:
  Eigen::Vector2d RandomPixel();
  double fraction_;
  int width_, height_;
  std::mt19937 rng_;
  std::uniform_real_distribution<double> uniform_{0, 1};
};

// calibration.json keys every self-calibration writes: format, method, method_detail, software,
// lens_model, inputs.
CalibrationInfo SelfcalInfoHeader(const std::string& method, const std::string& method_detail,
                                  LensModel lens, const SelfCalibrationOptions& options);
// 'relative_deg': the rig's roll, pitch, yaw (rig_state.h) in degrees.
nlohmann::json RelativeDegJson(const RigState& state);
// A matrix as rows, for calibration.json's 'state.covariance'.
std::vector<std::vector<double>> MatrixRows(const Eigen::MatrixXd& m);
// calibration.json 'state's keys from the solve: 'free' and 'covariance_names' (both the free
// parameters, the covariance's order), 'covariance' and its note, 'variance_factor', 'baseline_m'.
void SetSolvedState(const std::vector<std::string>& free_params, const Eigen::MatrixXd& covariance,
                    const std::string& covariance_note, double variance_factor, double baseline_m,
                    CalibrationState* state);
// 'accepted' and 'acceptance' (Acceptance::ToJson; call Acceptance::Recommend first) of `info`.
void SetVerdict(const Acceptance& acceptance, CalibrationInfo* info);
// The verdict of a run with --no-acceptance: not accepted, the reason that the test is off.
Acceptance AcceptanceSwitchedOff();
// The verdict on stderr: accepted with the held-out figures, or not with the reasons; the
// independent checks that did not contradict and what no check decided.
void ReportVerdict(const Acceptance& acceptance, const std::string& init);

// One row of OUT/epochs.csv, the incremental mode's estimate after each epoch (docs/formats.md):
// the fixed prefix epoch, pair, t_ns, observations, then the state's parameters by name, then
// the 1-sigma of the free ones (sigma.NAME) when the method tracks them per epoch.
struct EpochRow {
  int epoch = 0;     // the epoch's index among the solve's stereo pairs (held-out ones left out)
  int pair = 0;      // the stereo pair's index among the session's pairs (RunInputs::pairs)
  int64_t t_ns = 0;  // its left time stamp
  long observations = 0;       // SRE: triplets used so far; epipolar: the epoch's stereo matches
  std::vector<double> values;  // `names` order
  std::vector<double> sigma;   // `sigma_names` order (empty when sigma_names is)
};
std::string EpochsCsv(const std::vector<std::string>& names,
                      const std::vector<std::string>& sigma_names,
                      const std::vector<EpochRow>& rows);

// Writes options.out (WriteCalDir) with `info` as calibration.json and, when not empty,
// `epochs_csv` as epochs.csv in the same temporary folder, so both appear together.
void WriteSelfcalCalDir(const SelfCalibrationOptions& options, const StereoRig& rig,
                        const CalibrationInfo& info, const std::string& epochs_csv = "");

}  // namespace stereocal::selfcal
