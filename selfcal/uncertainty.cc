#include "selfcal/uncertainty.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

namespace stereocal::selfcal {

bool HeldByPrior(double prior_sigma, double data_sigma, double systematic_sigma) {
  return prior_sigma > 0 && std::hypot(data_sigma, systematic_sigma) > prior_sigma;
}

std::string HoldReason(const CoordinateSupport& c) {
  if (!HeldByPrior(c.prior_sigma, c.data_sigma, c.systematic_sigma)) return "";
  std::ostringstream why;
  why.precision(3);
  why << "the data determine it less well than the prior (data 1-sigma " << c.data_sigma
      << ", systematic " << c.systematic_sigma << ", prior " << c.prior_sigma << ")";
  return why.str();
}

double WithSystematic(const CoordinateSupport& c) {
  return std::isfinite(c.systematic_sigma) ? std::hypot(c.posterior_sigma, c.systematic_sigma)
                                           : c.posterior_sigma;
}

double SystematicSigma(const Eigen::LDLT<Eigen::MatrixXd>& information,
                       const Eigen::MatrixXd& data_information, const Eigen::VectorXd& g,
                       double prior_sigma, double per_unit) {
  if (!(prior_sigma > 0) || information.info() != Eigen::Success)
    return std::numeric_limits<double>::infinity();
  Eigen::VectorXd gm = Eigen::VectorXd::Zero(data_information.rows());
  gm.head(g.size()) = g;
  const Eigen::VectorXd w = information.solve(gm);
  const double shrink = 1.0 - g.dot(w.head(g.size())) / (prior_sigma * prior_sigma);
  return shrink > 1e-12 ? per_unit * std::sqrt(std::max(0.0, w.dot(data_information * w))) / shrink
                        : std::numeric_limits<double>::infinity();
}

double SplitSystematicSigma(const SplitHalf& a, const SplitHalf& b) {
  if (!(std::isfinite(a.sigma) && std::isfinite(b.sigma) && a.sigma > 0 && b.sigma > 0)) return 0.0;
  const double d = a.estimate - b.estimate;
  return std::sqrt(std::max(0.0, d * d - a.sigma * a.sigma - b.sigma * b.sigma));
}

namespace {

// Orthonormal columns spanning a's columns (thin: rows x rank; a pivot below 1e-9 of the largest
// counts as zero, so columns the model already spans add nothing).
Eigen::MatrixXd OrthonormalBasis(const Eigen::MatrixXd& a) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-9);
  return qr.householderQ() * Eigen::MatrixXd::Identity(a.rows(), qr.rank());
}

}  // namespace

double StructuredResidualRms(const Eigen::MatrixXd& field, const Eigen::MatrixXd& jacobian,
                             const Eigen::VectorXd& residuals) {
  const Eigen::Index n = residuals.size();
  // Orthonormal bases of the model's span and of what the field adds beyond it.
  const Eigen::MatrixXd Qm = OrthonormalBasis(jacobian);
  const Eigen::MatrixXd Qb = OrthonormalBasis(field - Qm * (Qm.transpose() * field));
  const Eigen::Index k = Qb.cols();
  if (k == 0 || n <= k + Qm.cols()) return 0;
  const Eigen::VectorXd fit = Qb * (Qb.transpose() * residuals);
  const Eigen::VectorXd rest = residuals - Qm * (Qm.transpose() * residuals) - fit;
  const double noise = rest.squaredNorm() / static_cast<double>(n - k - Qm.cols());
  // Noise puts chi2(k) x noise into the fit: its mean and two of its standard deviations
  // (sqrt(2 k)) come off, so that noise alone measures no structure in 98 % of runs.
  const double kd = static_cast<double>(k);
  const double from_noise = (kd + 2 * std::sqrt(2 * kd)) * noise;
  return std::sqrt(std::max(0.0, (fit.squaredNorm() - from_noise) / static_cast<double>(n)));
}

Eigen::MatrixXd PolynomialField(const Eigen::VectorXd& x, const Eigen::VectorXd& y, int degree) {
  Eigen::MatrixXd out(x.size(), (degree + 1) * (degree + 2) / 2);
  int c = 0;
  for (int i = 0; i <= degree; ++i)
    for (int j = 0; i + j <= degree; ++j)
      out.col(c++) = (x.array().pow(i) * y.array().pow(j)).matrix();
  return out;
}

SubsetEstimate LinearisedSubsetEstimate(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                                        const std::vector<int>& rows,
                                        const Eigen::MatrixXd& prior_information,
                                        const Eigen::VectorXd& prior_gradient) {
  const Eigen::Index n = J.cols();
  SubsetEstimate e;
  e.information = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd gradient = prior_gradient;
  for (int i : rows) {
    e.information.selfadjointView<Eigen::Lower>().rankUpdate(J.row(i).transpose());
    gradient += J.row(i).transpose() * r(i);
  }
  e.information = e.information.selfadjointView<Eigen::Lower>();
  e.total.compute(e.information + prior_information);
  e.shift = -e.total.solve(gradient);
  return e;
}

DataSplit SplitAtMedian(const std::string& name, const std::vector<double>& key) {
  std::vector<int> order(key.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  DataSplit s;
  s.name = name;
  const size_t half = order.size() / 2;
  s.first.assign(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(half));
  s.second.assign(order.begin() + static_cast<std::ptrdiff_t>(half), order.end());
  return s;
}

void TestSplits(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                const Eigen::MatrixXd& prior_information, const Eigen::VectorXd& prior_gradient,
                const std::vector<DataSplit>& splits, const Eigen::MatrixXd& G,
                double variance_factor, double per_unit_rms,
                std::vector<CoordinateSupport>* coords) {
  const double scale = std::max(1.0, variance_factor);
  for (const DataSplit& s : splits) {
    const SubsetEstimate a =
        LinearisedSubsetEstimate(J, r, s.first, prior_information, prior_gradient);
    const SubsetEstimate b =
        LinearisedSubsetEstimate(J, r, s.second, prior_information, prior_gradient);
    if (a.total.info() != Eigen::Success || b.total.info() != Eigen::Success) continue;
    for (size_t i = 0; i < coords->size(); ++i) {
      CoordinateSupport& c = (*coords)[i];
      const Eigen::VectorXd g = G.col(static_cast<Eigen::Index>(i));
      double var = scale * (g.dot(a.total.solve(g)) + g.dot(b.total.solve(g)));
      for (const SubsetEstimate* e : {&a, &b}) {
        const double rows = static_cast<double>(e == &a ? s.first.size() : s.second.size());
        const double sys = SystematicSigma(e->total, e->information, g, c.prior_sigma,
                                           per_unit_rms * std::sqrt(rows));
        if (std::isfinite(sys)) var += sys * sys;
      }
      const double z = std::abs(g.dot(a.shift - b.shift)) / std::sqrt(std::max(1e-300, var));
      if (z > c.split_sigmas) {
        c.split_sigmas = z;
        c.split_name = s.name;
      }
    }
  }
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
