// The report opens in headless Chromium and its screenshot shows the plots (label `browser`).
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "tests/eval/synthetic_session.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;

TEST_CASE("report renders in headless Chromium with its plots", "[eval][browser]") {
  REQUIRE(fs::exists("/usr/bin/chromium"));
  test::TempDir tmp("browser");
  test::WriteSyntheticSession(tmp / "session");
  WriteCalDir(tmp / "reference", test::PerturbedCalibration(test::SyntheticTruthRig()), false);
  auto res = test::RunCli("eval --session " + (tmp / "session") +
                          " --cal reference=" + (tmp / "reference") + " --out " + (tmp / "eval") +
                          " --num-disparities 64");
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  res = test::RunCli("report --eval " + (tmp / "eval") + " --out " + (tmp / "report.html"));
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  const std::string shot = fs::absolute(tmp / "screenshot.png").string();
  fs::create_directories(tmp / "chromium-profile");
  res = test::Run(
      "timeout 120 /usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic "
      "--no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync --user-data-dir=" +
      fs::absolute(tmp / "chromium-profile").string() + " --screenshot=" + shot +
      " --window-size=1400,3000 file://" + fs::absolute(tmp / "report.html").string());
  INFO(res.output);
  REQUIRE(res.exit_code == 0);
  CHECK(res.output.find("Uncaught") == std::string::npos);
  const cv::Mat img = cv::imread(shot, cv::IMREAD_COLOR);
  REQUIRE(!img.empty());
  CHECK(img.cols == 1400);
  CHECK(img.rows == 3000);
  // Plots are there: many distinct colours (turbo maps, histograms) and a good share of
  // non-white pixels; a page of text alone has few colours.
  std::set<int> colours;
  long long non_white = 0;
  for (int y = 0; y < img.rows; y += 2)
    for (int x = 0; x < img.cols; x += 2) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      colours.insert((p[0] >> 3) << 10 | (p[1] >> 3) << 5 | (p[2] >> 3));
      if (p[0] < 240 || p[1] < 240 || p[2] < 240) ++non_white;
    }
  CHECK(colours.size() > 500);
  CHECK(non_white > static_cast<long long>(0.06 * img.total() / 4));
  if (const char* keep = std::getenv("STEREOCAL_SCREENSHOT"))
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
}
