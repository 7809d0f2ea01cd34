// Disparity metrics on the Middlebury 2001 pairs (tests/data/middlebury): SGBM in C++, metrics in
// C++ and, from the same saved disparity file, in numpy (tests/eval/disparity_metrics.py).
#include <catch2/catch.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/pfm.h"
#include "core/session.h"
#include "eval/disparity.h"
#include "tests/test_util.h"

using namespace stereocal;
using namespace stereocal::eval;

namespace {

void CheckPair(const std::string& scene, const std::string& l, const std::string& r,
               const std::string& g, double scale) {
  const std::string dir = test::SourcePath("tests/data/middlebury/" + scene);
  const cv::Mat left = cv::imread(dir + "/" + l, cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(dir + "/" + r, cv::IMREAD_GRAYSCALE);
  const cv::Mat gt8 = cv::imread(dir + "/" + g, cv::IMREAD_UNCHANGED);
  REQUIRE(!left.empty());
  REQUIRE(!right.empty());
  REQUIRE(gt8.type() == CV_8U);
  cv::Mat gt(gt8.size(), CV_32F);
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) {
      const int v = gt8.at<uint8_t>(y, x);
      gt.at<float>(y, x) =
          v == 0 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(v / scale);
    }
  SgbmOptions o;
  o.num_disparities = 32;
  const cv::Mat disp = ComputeDisparity(left, right, o);
  const DisparityMetrics m = ComputeDisparityMetrics(disp, gt);
  test::TempDir tmp("middlebury");
  const std::string pfm = tmp / "disparity.pfm";
  std::vector<float> data(disp.begin<float>(), disp.end<float>());
  WritePfm(pfm, disp.cols, disp.rows, data);
  const auto res = test::Run(std::string(STEREOCAL_PYTHON) + " " +
                             test::SourcePath("tests/eval/disparity_metrics.py") + " " + pfm + " " +
                             dir + "/" + g + " " + std::to_string(scale));
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(res.output);
  CHECK(j["gt_pixels"].get<long long>() == m.gt_pixels);
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, double>>{{"bad1_pct", m.bad1_pct},
                                                   {"bad2_pct", m.bad2_pct},
                                                   {"bad3_pct", m.bad3_pct},
                                                   {"d1_pct", m.d1_pct},
                                                   {"avgerr_px", m.avgerr_px},
                                                   {"rms_px", m.rms_px},
                                                   {"density_pct", m.density_pct}}) {
    INFO(scene << " " << key);
    CHECK(j[key].get<double>() == Approx(value).epsilon(1e-9).margin(1e-9));
  }
  // Sanity of SGBM itself on these classic pairs (published SGBM-class results: bad-2 well below
  // 15 % on the non-occluded, larger with invalids and the left border counted).
  CHECK(m.bad2_pct < 30);
  CHECK(m.density_pct > 70);
  WARN(scene << ": bad1 " << m.bad1_pct << " % bad2 " << m.bad2_pct << " % avgerr " << m.avgerr_px
             << " px density " << m.density_pct << " %");
}

}  // namespace

TEST_CASE("Middlebury tsukuba: C++ disparity metrics equal numpy's", "[eval][data]") {
  CheckPair("tsukuba", "im3.png", "im4.png", "disp3.pgm", 16);
}

TEST_CASE("Middlebury venus: C++ disparity metrics equal numpy's", "[eval][data]") {
  CheckPair("venus", "im2.png", "im6.png", "disp2.pgm", 8);
}
