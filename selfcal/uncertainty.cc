#include "selfcal/uncertainty.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

namespace stereocal::selfcal {

bool HeldByPrior(double prior_sigma, double data_sigma, double systematic_sigma) {
  return prior_sigma > 0 && std::hypot(data_sigma, systematic_sigma) > prior_sigma;
}

double DataSigmaFromPosterior(double posterior_sigma, double prior_sigma) {
  const double info = 1.0 / std::max(1e-300, posterior_sigma * posterior_sigma) -
                      1.0 / std::max(1e-300, prior_sigma * prior_sigma);
  return info > 0 ? 1.0 / std::sqrt(info) : std::numeric_limits<double>::infinity();
}

double VarianceFactor(double chi2, int count, int num_free) {
  return count > num_free ? chi2 / (count - num_free) : 1.0;
}

Eigen::MatrixXd MarginalInformation(const Eigen::MatrixXd& H, int n) {
  const int m = static_cast<int>(H.rows());
  Eigen::MatrixXd out = H.topLeftCorner(n, n);
  if (m > n) {
    const Eigen::MatrixXd Hcc = H.bottomRightCorner(m - n, m - n);
    const Eigen::MatrixXd Hrc = H.topRightCorner(n, m - n);
    out -= Hrc * Hcc.ldlt().solve(Hrc.transpose());
  }
  return out;
}

Eigen::MatrixXd ConsiderSensitivity(const Eigen::MatrixXd& jx, const Eigen::MatrixXd& jh,
                                    const Eigen::MatrixXd& prior_information) {
  const Eigen::MatrixXd h = jx.transpose() * jx + prior_information;
  return -h.ldlt().solve(jx.transpose() * jh);
}

Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ScaledInformationEigen(
    const Eigen::MatrixXd& H, const Eigen::VectorXd& scale) {
  const Eigen::MatrixXd S = scale.asDiagonal() * H * scale.asDiagonal();
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(S);
}

}  // namespace stereocal::selfcal
