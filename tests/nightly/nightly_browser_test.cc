// index.html in headless Chromium (label `browser`): markup in session names and error texts
// stays text, the trend plots are there.
#include <catch2/catch.hpp>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "tests/nightly/index_fixture.h"

using namespace stereocal::test;
namespace fs = std::filesystem;

namespace {

size_t Count(const std::string& s, const std::regex& re) {
  return static_cast<size_t>(
      std::distance(std::sregex_iterator(s.begin(), s.end(), re), std::sregex_iterator()));
}

}  // namespace

TEST_CASE("nightly index renders in headless Chromium with markup kept as text",
          "[nightly][browser]") {
  REQUIRE(fs::exists("/usr/bin/chromium"));
  TempDir tmp("nightly-browser");
  const std::string evil = "<img src=x onerror=alert(1)>";
  std::vector<nlohmann::json> history;
  for (int i = 1; i <= 3; ++i)
    history.push_back(Record("2026-11-0" + std::to_string(i), evil, 0.01 * i));
  WriteHistory(tmp / "history.jsonl", history);
  const auto r =
      RunIndex(tmp.path(), "2026-11-04",
               {Record("2026-11-04", evil, 0.02),
                Record("2026-11-04", "bad<b>bold</b>", 0, "<script>alert(2)</script> failed")},
               SourcePath("workflows/nightly/thresholds.yaml"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string page = "file://" + fs::absolute(tmp / "index.html").string();
  const std::string chromium =
      "timeout 120 /usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic "
      "--no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync --user-data-dir=" +
      fs::absolute(tmp / "profile").string();
  const auto dom = Run(chromium + " --dump-dom " + page);
  INFO(dom.output);
  REQUIRE(dom.exit_code == 0);
  // Every <img> in the parsed page is a trend plot; no injected img, script or bold element.
  const size_t imgs = Count(dom.output, std::regex("<img "));
  CHECK(imgs >= 3);
  CHECK(Count(dom.output,
              std::regex("<img alt=\"trend of [a-z_.]+\" src=\"data:image/png;base64,")) == imgs);
  CHECK(dom.output.find("<script") == std::string::npos);
  CHECK(dom.output.find("<b>bold") == std::string::npos);
  CHECK(dom.output.find("&lt;img src=x onerror=alert(1)&gt;") != std::string::npos);
  CHECK(dom.output.find("&lt;script&gt;alert(2)&lt;/script&gt; failed") != std::string::npos);

  const std::string shot = fs::absolute(tmp / "index.png").string();
  const auto s = Run(chromium + " --screenshot=" + shot + " --window-size=1300,1800 " + page);
  INFO(s.output);
  REQUIRE(s.exit_code == 0);
  const cv::Mat img = cv::imread(shot, cv::IMREAD_COLOR);
  REQUIRE(!img.empty());
  long long reddish = 0, non_white = 0;
  for (int y = 0; y < img.rows; y += 2)
    for (int x = 0; x < img.cols; x += 2) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (p[0] < 240 || p[1] < 240 || p[2] < 240) ++non_white;
      if (p[2] > 150 && p[1] < 80 && p[0] < 80) ++reddish;  // the alert box's border and text
    }
  CHECK(reddish > 50);
  CHECK(non_white > static_cast<long long>(0.03 * img.total() / 4));
  if (const char* keep = std::getenv("STEREOCAL_SCREENSHOT"))
    fs::copy_file(shot, keep, fs::copy_options::overwrite_existing);
}
