// The blurred-corner model fit (zhang/saddle_refine.h) on chessboard images rendered here,
// independently of the simulator: a board seen through a strongly oblique homography, each pixel
// the mean of 8 x 8 point samples (area integration), then a Gaussian blur and read noise.
#include "zhang/saddle_refine.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

using namespace stereocal::zhang;

namespace {

struct Rendered {
  cv::Mat gray;
  std::vector<cv::Point2f> truth;  // inner corners, row-major
  int rows = 0, cols = 0;
};

// squares_x x squares_y squares of 1 unit; H maps board units to pixels.
Rendered Render(const cv::Matx33d& H, int squares_x, int squares_y, double blur_sigma,
                double noise_dn, unsigned seed) {
  Rendered r;
  r.cols = squares_x - 1;
  r.rows = squares_y - 1;
  const cv::Matx33d Hinv = H.inv();
  cv::Mat img(360, 480, CV_32F);
  const int ss = 8;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      double sum = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          // Pixel centres at integers: the pixel covers [x - 0.5, x + 0.5).
          const cv::Vec3d p =
              Hinv * cv::Vec3d(x - 0.5 + (i + 0.5) / ss, y - 0.5 + (j + 0.5) / ss, 1);
          const double u = p[0] / p[2], v = p[1] / p[2];
          double val = 230;  // white border
          if (u >= 0 && v >= 0 && u < squares_x && v < squares_y)
            val = ((static_cast<int>(u) + static_cast<int>(v)) % 2 == 0) ? 20 : 230;
          sum += val;
        }
      img.at<float>(y, x) = static_cast<float>(sum / (ss * ss));
    }
  cv::GaussianBlur(img, img, cv::Size(0, 0), blur_sigma);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, static_cast<float>(noise_dn));
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<float>(y, x) += noise(rng);
  img.convertTo(r.gray, CV_8U);  // rounds and saturates
  for (int row = 1; row < squares_y; ++row)
    for (int col = 1; col < squares_x; ++col) {
      const cv::Vec3d q = H * cv::Vec3d(col, row, 1);
      r.truth.emplace_back(static_cast<float>(q[0] / q[2]), static_cast<float>(q[1] / q[2]));
    }
  return r;
}

double Rms(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const cv::Point2f d = a[i] - b[i];
    s += d.x * d.x + d.y * d.y;
  }
  return std::sqrt(s / (2.0 * a.size()));
}

}  // namespace

TEST_CASE("Saddle fit finds blurred oblique corners to 0.02 px, better than cornerSubPix",
          "[zhang]") {
  // A board of 9 x 7 squares tilted about 50 degrees (strong perspective, sheared corners).
  const cv::Matx33d H(34.0, 6.0, 70.0,   //
                      -3.0, 30.0, 60.0,  //
                      0.012, 0.0009, 1.0);
  const Rendered r = Render(H, 9, 7, 0.7, 1.5, 3);
  REQUIRE(r.truth.size() == 48u);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> off(-0.4f, 0.4f);
  std::vector<cv::Point2f> start = r.truth;
  for (auto& p : start) p += cv::Point2f(off(rng), off(rng));
  std::vector<cv::Point2f> subpix = start;
  cv::cornerSubPix(r.gray, subpix, cv::Size(4, 4), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.1));
  std::vector<cv::Point2f> saddle = subpix;
  const SaddleRefineStats st = RefineCornersSaddle(r.gray, r.rows, r.cols, 4, &saddle);
  const double rms_subpix = Rms(subpix, r.truth), rms_saddle = Rms(saddle, r.truth);
  INFO("cornerSubPix " << rms_subpix << " px, saddle " << rms_saddle << " px RMS per coordinate");
  CHECK(st.refined == 48);
  CHECK(st.kept == 0);
  CHECK(rms_saddle < 0.02);
  CHECK(rms_saddle < 0.6 * rms_subpix);
}

TEST_CASE("Saddle fit keeps corners it cannot fit", "[zhang]") {
  const cv::Matx33d H(30.0, 0.0, 100.0, 0.0, 30.0, 80.0, 0.0, 0.0, 1.0);
  const Rendered r = Render(H, 6, 5, 0.6, 1.0, 1);
  std::vector<cv::Point2f> c = r.truth;
  // Corner 0 moved next to the image edge (window off the image), corner 1 into a flat white
  // area outside the board (no corner to fit there).
  c[0] = cv::Point2f(2.0f, 2.0f);
  c[1] = cv::Point2f(400.0f, 300.0f);
  const std::vector<cv::Point2f> before = c;
  const SaddleRefineStats st = RefineCornersSaddle(r.gray, r.rows, r.cols, 5, &c);
  CHECK(st.kept >= 2);
  CHECK(c[0] == before[0]);
  CHECK(c[1] == before[1]);
  CHECK(st.refined == static_cast<int>(c.size()) - st.kept);
  CHECK(cv::norm(c[5] - r.truth[5]) < 0.05);
}
