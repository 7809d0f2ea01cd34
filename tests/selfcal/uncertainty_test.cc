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
