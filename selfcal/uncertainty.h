// The uncertainty of a self-calibration's estimate, one implementation for both methods (SRE:
// sre_solver.cc, epipolar: epipolar_solver.cc and epipolar_consider.cc): the a posteriori variance
// factor, the information of the rig parameters with nuisance parameters marginalised (Schur
// complement), the consider sensitivity of held parameters, the eigen-analysis of the data
// information in prior-sigma units, and how well the data support one coordinate, with the one
// hold rule. What the methods still do differently with these is listed in docs/selfcal.md
// ("What the two methods still do differently").
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <string>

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
//   held_by_prior    HeldByPrior(prior_sigma, data_sigma, systematic_sigma). SRE then holds the
//                    coordinate at the prior and solves again (SreSolveOptions::hold_unsupported);
//                    the epipolar method reports it only.
struct CoordinateSupport {
  std::string name;
  double prior_sigma = 0, posterior_sigma = 0, data_sigma = 0, systematic_sigma = 0;
  double consider_sigma = 0;
  bool held_by_prior = false;
};

// The one hold rule: the data (their noise and the systematic floor together) determine the
// coordinate less well than its prior does.
bool HeldByPrior(double prior_sigma, double data_sigma, double systematic_sigma);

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
