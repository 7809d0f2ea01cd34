// The uncertainty of a self-calibration's estimate, one implementation for both methods (SRE:
// sre_solver.cc, epipolar: epipolar_solver.cc and epipolar_consider.cc): the a posteriori variance
// factor, the information of the rig parameters with nuisance parameters marginalised (Schur
// complement), the consider sensitivity of held parameters, the eigen-analysis of the data
// information in prior-sigma units, and how well the data support one coordinate, with the one
// hold rule. What the methods still do differently with these is listed in docs/selfcal.md
// ("What the two methods still do differently").
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <string>
#include <vector>

namespace stereocal::selfcal {

// How well the data alone determine one coordinate of the state: a parameter, or (SRE) a focal
// coordinate (focal_prior.h).
//   prior_sigma      the coordinate's prior 1-sigma (infinite: no prior)
//   posterior_sigma  data + prior (SRE: ceres::Covariance, scaled by max(1, variance factor);
//                    epipolar: the inverse of data + prior information, scaled the same way)
//   data_sigma       the data alone. SRE: DataSigmaFromPosterior (1/data^2 = 1/posterior^2 -
//                    1/prior^2); epipolar: the inverse of the data information, scaled by
//                    max(1, variance factor). Infinite when the data add nothing.
//   systematic_sigma how far a keypoint error of SreSolveOptions::systematic_px RMS on every
//                    observation, in the pattern worst for this coordinate, would move the
//                    data's answer (the coordinate's own prior left out; other priors and the
//                    navigation corrections in). It does not shrink with the number of
//                    observations as data_sigma does. SRE only; 0 in the epipolar method.
//   consider_sigma   the held parameters' share (epipolar_consider.h; total 1-sigma =
//                    hypot(posterior, consider)). Epipolar only; 0 in SRE.
//   split_sigmas     the largest disagreement of the coordinate's estimates from complementary
//                    halves of the data (split_name: which halves), in units of the difference's
//                    1-sigma (epipolar: data and the configured systematic floor of both
//                    halves; SRE's focal coordinates: the near / far depth split's posterior
//                    sigmas, CoordinateSplit); 0 when not tested. Epipolar: a diagnostic only
//                    (on a real drive it flagged roll, whose full estimate a symmetric warp does
//                    not bias, and passed a wrong yaw, docs/real-data.md "What the data cannot
//                    decide"); SRE's depth split enters systematic_sigma (SplitSystematicSigma).
//   held_by_prior    HoldReason(*this) is not empty; held_reason says why. Both methods then
//                    hold the coordinate at the prior and solve again (SRE:
//                    SreSolveOptions::hold_unsupported; epipolar: EpipolarSolveOptions::hold).
struct CoordinateSupport {
  std::string name;
  double prior_sigma = 0, posterior_sigma = 0, data_sigma = 0, systematic_sigma = 0;
  double consider_sigma = 0;
  double split_sigmas = 0;
  std::string split_name;
  bool held_by_prior = false;
  std::string held_reason;
};

// The data (their noise and the systematic floor together) determine the coordinate less well
// than its prior does.
bool HeldByPrior(double prior_sigma, double data_sigma, double systematic_sigma);

// The one hold rule of both methods: why the coordinate is held ("" = the data decide it):
// HeldByPrior, with the systematic sigma at the method's floor (epipolar: the larger of the
// configured one and what the residuals' structure shows, StructuredResidualRms; SRE: the
// configured one).
std::string HoldReason(const CoordinateSupport& c);

// The 1-sigma of a free coordinate with the systematic floor's share: hypot(posterior,
// systematic) (the systematic part does not shrink with more data, so it is added to what is
// reported and to the move the data support; a held coordinate has its prior's).
double WithSystematic(const CoordinateSupport& c);

// How far a systematic error of the whitened residuals, in the pattern worst for one coordinate,
// moves the data's answer (Cauchy-Schwarz): per_unit * |J u| with u = H'^-1 g, g the coordinate's
// gradient over the problem's parameters, H' the information without the coordinate's own prior
// (Sherman-Morrison from `information`, the LDLT of data + every prior), |J u|^2 = u^T H_data u;
// per_unit = RMS error (whitened) * sqrt(rows). Infinite when the data alone leave it undecided.
double SystematicSigma(const Eigen::LDLT<Eigen::MatrixXd>& information,
                       const Eigen::MatrixXd& data_information, const Eigen::VectorXd& g,
                       double prior_sigma, double per_unit);

// The RMS (residual units) of the residuals' smooth structure that the model cannot absorb: the
// least-squares fit of the columns of `field` (smooth functions of image position, e.g.
// PolynomialField) with the span of the model Jacobian `jacobian` projected out, less what noise
// alone puts into that many fitted terms (its mean and two standard deviations). ~0 when the model
// describes the data; the size of an image warp the model lacks otherwise.
double StructuredResidualRms(const Eigen::MatrixXd& field, const Eigen::MatrixXd& jacobian,
                             const Eigen::VectorXd& residuals);

// Degree of the smooth field over the left image whose fit to the coplanarity residuals beyond
// the model measures the systematic floor in both methods: 10 monomials, lens and rectification
// residuals up to third order (degrees 2-4 gave the same floor to 5 % on a real drive,
// docs/real-data.md).
constexpr int kSystematicFieldDegree = 3;

// Monomials x^i y^j (i + j <= degree) of the rows' coordinates, one column each.
Eigen::MatrixXd PolynomialField(const Eigen::VectorXd& x, const Eigen::VectorXd& y, int degree);

// One Gauss-Newton step from the solution over a subset of the rows: the estimate the subset
// alone (with the priors) gives, linearised, and its covariance. J, r: whitened data Jacobian and
// residuals at the solution; prior_information and prior_gradient (P (x - mean)) of every prior.
struct SubsetEstimate {
  Eigen::VectorXd shift;               // from the solution
  Eigen::MatrixXd information;         // the subset's data information
  Eigen::LDLT<Eigen::MatrixXd> total;  // of data + prior information
};
SubsetEstimate LinearisedSubsetEstimate(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                                        const std::vector<int>& rows,
                                        const Eigen::MatrixXd& prior_information,
                                        const Eigen::VectorXd& prior_gradient);

// A named split of the data rows into two complementary halves.
struct DataSplit {
  std::string name;
  std::vector<int> first, second;
};
// The split of `rows` at the median of key (rows with key below it first).
DataSplit SplitAtMedian(const std::string& name, const std::vector<double>& key);

// split_sigmas / split_name of each coordinate c_i = g_i^T x (gradients: the columns of G) over
// the splits: |difference| / hypot of both halves' variance-factor-scaled sigmas and systematic
// sigmas at per_unit_rms (whitened systematic RMS per residual; 0: none).
void TestSplits(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                const Eigen::MatrixXd& prior_information, const Eigen::VectorXd& prior_gradient,
                const std::vector<DataSplit>& splits, const Eigen::MatrixXd& G,
                double variance_factor, double per_unit_rms,
                std::vector<CoordinateSupport>* coords);

// One half of a split of the data (SRE's depth split, sre_solver.h SreSolveOptions::depth_split):
// a coordinate as that half determines it with the priors of the full solve, and its posterior
// 1-sigma. Not undone of the prior's pull: with the other coordinates free and correlated a
// scalar correction is wrong (on a synthetic voyage it turned a held pixel aspect's 0.0001
// posterior move into 0.57 %); a half the data hardly determine then sits at the prior with the
// prior's sigma, so it disagrees with the other half only as the prior does.
struct SplitHalf {
  int rows = 0;  // residuals of the split kind in the half (SRE: triplets)
  double estimate = 0, sigma = 0;
};

// A coordinate's estimates from two halves of the data cut by a key (e.g. the stereo depth) and
// the systematic sigma their disagreement shows.
struct CoordinateSplit {
  std::string coordinate;  // "focal.scale"
  std::string key;         // "stereo depth, m"
  double threshold = 0;    // the key's value at the cut
  SplitHalf below, above;
  double systematic_sigma = 0;  // SplitSystematicSigma(below, above)
  std::string note;             // what was done, or why the split was not tested
};

// The part of two halves' disagreement that their sigmas do not explain:
// sqrt(max(0, (a - b)^2 - sigma_a^2 - sigma_b^2)), the excess of the squared difference over
// its expectation when both halves measure the same value. 0 when either sigma is infinite or
// not positive (a half that does not determine the coordinate cannot disagree with the other).
// A model error whose effect depends on the key (near points' image motion that is not rigid)
// moves the halves apart; the full estimate then lies between them, so the difference bounds its
// bias.
double SplitSystematicSigma(const SplitHalf& a, const SplitHalf& b);

// 1-sigma of the data alone from the posterior and the prior, 1/data^2 = 1/posterior^2 -
// 1/prior^2; infinite when the posterior is not below the prior.
double DataSigmaFromPosterior(double posterior_sigma, double prior_sigma);

// A posteriori variance factor sigma0^2 = chi2 / (count - num_free) of `count` inlier whitened
// residuals; 1 without redundancy.
double VarianceFactor(double chi2, int count, int num_free);

// Information of the first n coordinates of H with the others marginalised out (Schur complement
// H_rr - H_rc H_cc^-1 H_cr); H itself when it has no other coordinates.
Eigen::MatrixXd MarginalInformation(const Eigen::MatrixXd& H, int n);

// Sensitivity of the estimate to held parameters, G = dx/dh = -(J_x^T J_x + P)^-1 J_x^T J_h, from
// the whitened residuals' Jacobians over the free (jx) and the held (jh) parameters and the prior
// information P over the free ones; the consider covariance is G C_h G^T.
Eigen::MatrixXd ConsiderSensitivity(const Eigen::MatrixXd& jx, const Eigen::MatrixXd& jh,
                                    const Eigen::MatrixXd& prior_information);

// Eigen-analysis of D H D, D = diag(scale): the information in units of each coordinate's scale
// (prior sigmas); the smallest eigenvalue first, its eigenvector the weakest direction.
Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ScaledInformationEigen(const Eigen::MatrixXd& H,
                                                                      const Eigen::VectorXd& scale);

}  // namespace stereocal::selfcal
