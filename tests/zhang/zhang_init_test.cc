// Zhang's closed form (zhang/zhang_init.h) on noise-free synthetic corners, and the board specs.
#include "zhang/zhang_init.h"

#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>

#include "core/error.h"
#include "tests/zhang/synthetic.h"
#include "zhang/board.h"

using namespace stereocal;
using namespace stereocal::zhang;

namespace {

std::vector<PlanarView> ViewsOf(const std::vector<ImageDetection>& dets, const BoardSpec& board) {
  const auto X = board.ObjectPoints();
  std::vector<PlanarView> views;
  for (const auto& d : dets) {
    if (!d.found) continue;
    PlanarView v;
    for (size_t k = 0; k < d.ids.size(); ++k) {
      v.board_xy.emplace_back(X[d.ids[k]].x(), X[d.ids[k]].y());
      v.pixels.push_back(d.corners[k]);
    }
    views.push_back(v);
  }
  return views;
}

}  // namespace

TEST_CASE("Zhang closed form recovers K to 1e-6 relative on noise-free corners", "[zhang]") {
  const BoardSpec board = BoardSpec::Parse("chessboard:9x6:0.03");
  const CameraModel truth(LensModel::kPinhole, {812.5, 805.25, 331.7, 236.4}, 640, 480);
  const auto poses = test::BoardPoses(8, 0.6, board, 3);
  std::vector<int> kept;
  const auto dets = test::SyntheticDetections(truth, poses, board, 0.0, 1, "v", &kept);
  const auto views = ViewsOf(dets, board);
  REQUIRE(views.size() >= 5);
  const auto z = ZhangClosedForm(views, 640, 480);
  REQUIRE(z);
  CHECK(std::abs(z->K(0, 0) / truth.fx() - 1) < 1e-6);
  CHECK(std::abs(z->K(1, 1) / truth.fy() - 1) < 1e-6);
  CHECK(std::abs(z->K(0, 2) / truth.cx() - 1) < 1e-6);
  CHECK(std::abs(z->K(1, 2) / truth.cy() - 1) < 1e-6);
  CHECK(std::abs(z->k1) < 1e-6);
  CHECK(std::abs(z->k2) < 1e-6);
  // Per-view extrinsics are the true poses.
  for (size_t i = 0; i < kept.size(); ++i) {
    const Rigid3& est = z->cam_from_board[i];
    const Rigid3& tru = poses[kept[i]];
    CHECK(RotationAngleBetween(est.rotation, tru.rotation) < 1e-7);
    CHECK((est.translation - tru.translation).norm() < 1e-7);
  }
}

TEST_CASE("Zhang closed form with three views only and the minimum of the data", "[zhang]") {
  const BoardSpec board = BoardSpec::Parse("chessboard:7x5:0.04");
  const CameraModel truth(LensModel::kPinhole, {1238.0, 1238.0, 612.0, 511.0}, 1224, 1024);
  auto poses = test::BoardPoses(12, 0.9, board, 7);
  std::vector<int> kept;
  const auto dets = test::SyntheticDetections(truth, poses, board, 0.0, 1, "v", &kept);
  auto views = ViewsOf(dets, board);
  REQUIRE(views.size() >= 3);
  views.resize(3);
  const auto z = ZhangClosedForm(views, 1224, 1024);
  REQUIRE(z);
  CHECK(std::abs(z->K(0, 0) / truth.fx() - 1) < 1e-6);
  CHECK(std::abs(z->K(1, 2) / truth.cy() - 1) < 1e-6);
}

TEST_CASE("Zhang closed form: radial k1 k2 by linear least squares, close to the truth",
          "[zhang]") {
  // With distortion the linear K is biased, so k1 k2 are only approximate (a seed); check that
  // the linear estimate has the right sign and size for a typical barrel lens.
  const BoardSpec board = BoardSpec::Parse("chessboard:9x6:0.03");
  const CameraModel truth(LensModel::kOpenCV4, {800, 800, 320, 240, -0.25, 0.08, 0, 0}, 640, 480);
  const auto dets =
      test::SyntheticDetections(truth, test::BoardPoses(15, 0.6, board, 11), board, 0.0, 1, "v");
  const auto z = ZhangClosedForm(ViewsOf(dets, board), 640, 480);
  REQUIRE(z);
  CHECK(z->k1 < -0.1);
  CHECK(z->k1 > -0.4);
  CHECK(std::abs(z->K(0, 0) / 800 - 1) < 0.05);
}

TEST_CASE("Zhang closed form refuses degenerate views", "[zhang]") {
  const BoardSpec board = BoardSpec::Parse("chessboard:9x6:0.03");
  const CameraModel truth(LensModel::kPinhole, {800, 800, 320, 240}, 640, 480);
  // Fronto-parallel boards at different distances: K is not observable from them.
  std::vector<Rigid3> poses;
  for (int i = 0; i < 4; ++i)
    poses.emplace_back(Eigen::Quaterniond::Identity(),
                       Eigen::Vector3d(-0.12, -0.07, 0.5 + 0.1 * i));
  const auto dets = test::SyntheticDetections(truth, poses, board, 0.0, 1, "v");
  const auto views = ViewsOf(dets, board);
  REQUIRE(views.size() == 4);
  const auto z = ZhangClosedForm(views, 640, 480);
  if (z) {
    // If a K comes out it must not be presented as the truth: the solution is arbitrary.
    CHECK(std::abs(z->K(0, 0) / 800 - 1) > 1e-3);
  }
  CHECK_FALSE(ZhangClosedForm({views[0]}, 640, 480));
}

TEST_CASE("FitHomography agrees with cv::findHomography on exact data", "[zhang]") {
  std::vector<Eigen::Vector2d> a, b;
  std::vector<cv::Point2f> ca, cb;
  Eigen::Matrix3d H;
  H << 700, 20, 300, -15, 690, 250, 0.05, -0.08, 1;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector2d x(0.05 * i, 0.05 * j);
      const Eigen::Vector3d y = H * x.homogeneous();
      a.push_back(x);
      b.push_back(y.hnormalized());
      ca.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()));
      cb.emplace_back(static_cast<float>(y.hnormalized().x()),
                      static_cast<float>(y.hnormalized().y()));
    }
  const auto ours = FitHomography(a, b);
  REQUIRE(ours);
  const cv::Mat cvH = cv::findHomography(ca, cb, 0);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      CHECK((*ours)(r, c) == Approx(H(r, c)).epsilon(1e-6).margin(1e-9));
      CHECK((*ours)(r, c) == Approx(cvH.at<double>(r, c)).epsilon(1e-3).margin(1e-5));
    }
}

TEST_CASE("BoardSpec parses the --board syntax and rejects bad specs", "[zhang]") {
  const BoardSpec c = BoardSpec::Parse("chessboard:19x9:0.15");
  CHECK(c.type == BoardSpec::Type::kChessboard);
  CHECK(c.cols == 19);
  CHECK(c.rows == 9);
  CHECK(c.square_m == 0.15);
  CHECK(c.NumPoints() == 171);
  CHECK(c.ObjectPoints()[20].isApprox(Eigen::Vector3d(0.15, 0.15, 0)));
  const BoardSpec a = BoardSpec::Parse("apriltag-grid:6x4:0.2:0.25");
  CHECK(a.type == BoardSpec::Type::kAprilTagGrid);
  CHECK(a.NumPoints() == 96);
  CHECK_FALSE(a.IsRegularGrid());
  const BoardSpec r = BoardSpec::Parse("apriltag-grid:3x2:0.1:1.0:tag36h11");
  REQUIRE(r.IsRegularGrid());
  // With a gap equal to the tag the corners form a 6x4 grid of spacing 0.1.
  const auto X = r.ObjectPoints();
  for (int k = 0; k < r.NumPoints(); ++k) {
    const int g = r.GridIndex(k);
    CHECK(X[k].x() == Approx((g % 6) * 0.1).margin(1e-12));
    CHECK(X[k].y() == Approx((g / 6) * 0.1).margin(1e-12));
  }
  CHECK_THROWS_AS(BoardSpec::Parse("chessboard:9x6"), InputError);
  CHECK_THROWS_AS(BoardSpec::Parse("chessboard:9by6:0.1"), InputError);
  CHECK_THROWS_AS(BoardSpec::Parse("chessboard:9x6:-1"), InputError);
  CHECK_THROWS_AS(BoardSpec::Parse("chessboard:1x6:0.1"), InputError);
  CHECK_THROWS_AS(BoardSpec::Parse("circles:9x6:0.1"), InputError);
  CHECK_THROWS_AS(BoardSpec::Parse("apriltag-grid:6x4:0.2:0.3:tag99h1"), InputError);
}
