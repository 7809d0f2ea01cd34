// The shared uncertainty helpers (selfcal/uncertainty.h) against independent computations:
// a full inverse for the Schur complement, a re-solve of a linear least-squares problem for the
// consider sensitivity, hand-computed values for the hold rule and the data sigma.
#include "selfcal/uncertainty.h"

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

using namespace stereocal::selfcal;

namespace {

Eigen::MatrixXd RandomMatrix(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = g(rng);
  return m;
}

}  // namespace

TEST_CASE("The marginal information is the inverse of the covariance's block", "[uncertainty]") {
  const Eigen::MatrixXd J = RandomMatrix(40, 7, 1);
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::MatrixXd marginal = MarginalInformation(H, 3);
  const Eigen::MatrixXd expected = H.inverse().topLeftCorner(3, 3).inverse();
  REQUIRE(marginal.rows() == 3);
  CHECK((marginal - expected).norm() < 1e-10 * expected.norm());
  CHECK(MarginalInformation(H, 7) == H);  // nothing to marginalise
}

TEST_CASE("The consider sensitivity equals re-solving with a moved held parameter",
          "[uncertainty]") {
  // Linear problem r = Jx x + Jh h - y with prior information P on x: x(h) by normal equations.
  const Eigen::MatrixXd Jx = RandomMatrix(30, 3, 2), Jh = RandomMatrix(30, 2, 3);
  const Eigen::VectorXd y = RandomMatrix(30, 1, 4);
  const Eigen::MatrixXd P = Eigen::Vector3d(4.0, 1.0, 0.25).asDiagonal();
  auto solve = [&](const Eigen::Vector2d& h) -> Eigen::Vector3d {
    Eigen::MatrixXd A(33, 3);
    Eigen::VectorXd b(33);
    A << Jx, Eigen::MatrixXd(P.cwiseSqrt());
    b << y - Jh * h, Eigen::VectorXd::Zero(3);
    return A.colPivHouseholderQr().solve(b);  // a different factorisation than the helper's
  };
  const Eigen::MatrixXd G = ConsiderSensitivity(Jx, Jh, P);
  REQUIRE(G.rows() == 3);
  REQUIRE(G.cols() == 2);
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d dh = Eigen::Vector2d::Unit(c);
    const Eigen::Vector3d dx = solve(dh) - solve(Eigen::Vector2d::Zero());
    CHECK((G.col(c) - dx).norm() < 1e-10 * dx.norm());
  }
}

TEST_CASE("The hold rule, the data sigma and the variance factor by hand", "[uncertainty]") {
  CHECK(HeldByPrior(1.0, 0.8, 0.7));        // hypot 1.063 > 1
  CHECK_FALSE(HeldByPrior(1.0, 0.8, 0.5));  // 0.943
  CHECK_FALSE(HeldByPrior(0.0, 5.0, 0.0));  // no prior: nothing to hold at
  CHECK(HeldByPrior(1.0, INFINITY, 0.0));
  CHECK_FALSE(HeldByPrior(INFINITY, 1e6, 0.0));
  // 1/data^2 = 1/0.6^2 - 1/1^2 = 16/9
  CHECK(DataSigmaFromPosterior(0.6, 1.0) == Approx(0.75).epsilon(1e-14));
  CHECK(std::isinf(DataSigmaFromPosterior(1.0, 1.0)));
  CHECK(VarianceFactor(20.0, 12, 2) == 2.0);
  CHECK(VarianceFactor(20.0, 2, 2) == 1.0);
}

TEST_CASE("The structured residual measures a field the model lacks, not noise nor the model",
          "[uncertainty]") {
  // Rows at random image positions; the model: constant, x, y, x y (the epipolar method's pitch,
  // roll, focal ratio, yaw patterns). Planted: 0.2 x^2 + 0.1 x^2 y (not in the model's span), the
  // expected figure its RMS after projecting out the model (by the normal equations, independent
  // of the QR the code uses), and white noise of 0.5. (Not an SVD: the JacobiSVD<MatrixXd>
  // instantiated here is linked once for this test and Ceres's dense covariance, and under
  // AddressSanitizer its allocation and Ceres's own free did not match: a bad-free abort.)
  const int n = 20000;
  const Eigen::MatrixXd xy = RandomMatrix(n, 2, 11).array().tanh();  // within (-1, 1)
  const Eigen::VectorXd x = xy.col(0), y = xy.col(1);
  Eigen::MatrixXd J(n, 4);
  J << Eigen::VectorXd::Ones(n), x, y, (x.array() * y.array()).matrix();
  const Eigen::VectorXd field =
      (0.2 * x.array().square() + 0.1 * x.array().square() * y.array()).matrix();
  const Eigen::VectorXd fitted = J * (J.transpose() * J).ldlt().solve(J.transpose() * field);
  const Eigen::VectorXd beyond = field - fitted;
  const double expected = std::sqrt(beyond.squaredNorm() / n);
  const Eigen::VectorXd noise = 0.5 * RandomMatrix(n, 1, 12);
  const Eigen::MatrixXd basis = PolynomialField(x, y, kSystematicFieldDegree);
  REQUIRE(basis.cols() == 10);
  CHECK(StructuredResidualRms(basis, J, field + noise) == Approx(expected).epsilon(0.1));
  CHECK(StructuredResidualRms(basis, J, noise) < 0.01);  // noise alone: its share removed
  // A field inside the model's span (a yaw-shaped x y saddle) is the model's, not a floor.
  const Eigen::VectorXd saddle = (0.8 * x.array() * y.array()).matrix();
  CHECK(StructuredResidualRms(basis, J, saddle + noise) < 0.01);
}

TEST_CASE("The systematic sigma is the largest move a residual error of that RMS can cause",
          "[uncertainty]") {
  // Linear problem: dx = -(H + P)^-1 J^T dr for a residual error dr. The bound per_unit |J u|
  // (own prior removed) is reached by dr along J u and exceeded by no random dr of the same norm.
  const Eigen::MatrixXd J = RandomMatrix(50, 3, 13);
  const Eigen::MatrixXd H = J.transpose() * J;
  const double prior_sigma = 0.5;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(3, 3);
  P(0, 0) = 1 / (prior_sigma * prior_sigma);  // the coordinate's own prior
  P(1, 1) = 4.0;                              // another coordinate's prior stays in
  const Eigen::VectorXd g = Eigen::Vector3d(1, 0, 0);
  const double per_unit = 0.3;
  const double sys =
      SystematicSigma(Eigen::LDLT<Eigen::MatrixXd>(H + P), H, g, prior_sigma, per_unit);
  const Eigen::MatrixXd Hn = H + P - g * g.transpose() / (prior_sigma * prior_sigma);
  auto move = [&](const Eigen::VectorXd& dr) {
    return std::abs(g.dot(Hn.ldlt().solve(J.transpose() * dr)));
  };
  const Eigen::VectorXd worst = J * Hn.ldlt().solve(g);
  CHECK(move(worst.normalized() * per_unit) == Approx(sys).epsilon(1e-10));
  for (unsigned s = 0; s < 200; ++s)
    CHECK(move(RandomMatrix(50, 1, 100 + s).normalized() * per_unit) <= sys * (1 + 1e-12));
}

TEST_CASE("A linearised subset estimate equals solving the subset of a linear problem",
          "[uncertainty]") {
  // r(x) = J x - y at the full solution x0 (with prior P about mean 0): one Gauss-Newton step
  // over the subset's rows lands on the subset's exact solution of the linear problem.
  const Eigen::MatrixXd J = RandomMatrix(60, 3, 14);
  const Eigen::VectorXd y = RandomMatrix(60, 1, 15);
  const Eigen::MatrixXd P = 0.5 * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::VectorXd x0 = (J.transpose() * J + P).ldlt().solve(J.transpose() * y);
  std::vector<double> key(60);
  for (int i = 0; i < 60; ++i) key[i] = std::sin(1.7 * i);
  const DataSplit split = SplitAtMedian("test", key);
  REQUIRE(split.first.size() == 30);
  REQUIRE(split.second.size() == 30);
  for (int i : split.first)
    for (int j : split.second) REQUIRE(key[i] <= key[j]);
  const SubsetEstimate e = LinearisedSubsetEstimate(J, J * x0 - y, split.first, P, P * x0);
  Eigen::MatrixXd Js(30, 3);
  Eigen::VectorXd ys(30);
  for (int k = 0; k < 30; ++k) {
    Js.row(k) = J.row(split.first[k]);
    ys(k) = y(split.first[k]);
  }
  const Eigen::VectorXd exact = (Js.transpose() * Js + P).ldlt().solve(Js.transpose() * ys);
  CHECK((x0 + e.shift - exact).norm() < 1e-10 * exact.norm());
}
