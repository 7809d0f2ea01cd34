// Session folders: session.yaml validation, frame lists, pairing, writer round trip, tags, PFM.
#include "core/session.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/pfm.h"
#include "tests/test_util.h"

using namespace stereocal;
using stereocal::test::ExpectInputError;
using stereocal::test::TempDir;
using stereocal::test::WriteFile;
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

SessionInfo FullInfo() {
  SessionInfo info;
  info.rig = "milliAmpere \"test\" rig";
  info.source = "session_test";
  info.width = 1224;
  info.height = 1024;
  info.baseline_m = 1.8;
  info.body_from_cam0 = Rigid3::FromRollPitchYaw(90.5 * kDeg, -1.25 * kDeg, 91.0 * kDeg,
                                                 Eigen::Vector3d(1.2, -0.9, -2.5));
  BoardTarget board;
  board.type = "chessboard";
  board.cols = 9;
  board.rows = 6;
  board.square_m = 0.15;
  info.target = board;
  TargetBoatSpec boat;
  boat.name = "target0";
  boat.size_m = Eigen::Vector3d(5.0, 2.0, 1.5);
  boat.antenna_m = Eigen::Vector3d(0.5, 0.0, -1.2);
  info.target_boats.push_back(boat);
  return info;
}

std::vector<NavSample> SomeNav(int64_t t0, int64_t t1) {
  std::vector<NavSample> nav;
  for (int64_t t = t0; t <= t1; t += 100'000'000) {
    NavSample s;
    s.t_ns = t;
    s.lat_deg = 63.43 + 1e-7 * static_cast<double>(t - t0) * 1e-6;
    s.lon_deg = 10.39;
    s.yaw = 0.3;
    s.std_north = s.std_east = 0.02;
    s.std_down = 0.05;
    nav.push_back(s);
  }
  return nav;
}

// A small session made with SessionWriter: 3 frames per camera (dummy image bytes: core never
// decodes them), nav, one target, tags.
void MakeSession(const std::string& dir, const SessionInfo& info) {
  SessionWriter w(dir, info, false);
  for (int i = 2; i >= 0; --i) {  // out of order on purpose: Finish sorts
    const int64_t t = 1'000'000'000LL + i * 100'000'000LL;
    WriteFile(w.AddImage(0, t), "png-bytes");
    WriteFile(w.AddImage(1, t + 500'000), "png-bytes");
  }
  w.WriteNav(SomeNav(900'000'000, 1'400'000'000));
  w.WriteTarget("target0", {{900'000'000, 63.431, 10.391, 0.5, 0.03, 0.06},
                            {1'400'000'000, 63.4311, 10.391, 0.5, 0.03, 0.06}});
  TagBoard tag;
  tag.id = 7;
  tag.size_m = 0.5;
  for (int c = 0; c < 4; ++c) {
    tag.corners[c][0] = 63.43 + c * 1e-6;
    tag.corners[c][1] = 10.39 + c * 3e-6;
    tag.corners[c][2] = 2.0 + c * 0.1;
  }
  w.WriteTags({tag});
  WriteFile(w.TruthDir() + "/left.cameramodel", "{}");
  w.Finish();
}

const char* kYamlOk =
    "format: stereocal-session/1\n"
    "image_size: [1224, 1024]\n"
    "cameras: [cam0, cam1]\n";

// A session folder with the given session.yaml and two frames per camera.
std::string SessionWithYaml(const TempDir& tmp, const std::string& yaml) {
  const std::string dir = tmp / "s";
  WriteFile(dir + "/session.yaml", yaml);
  for (const char* cam : {"cam0", "cam1"}) {
    WriteFile(dir + "/" + cam + "/data.csv",
              "#timestamp [ns],filename\n100,100.png\n200,200.png\n");
    WriteFile(dir + "/" + cam + "/data/100.png", "x");
    WriteFile(dir + "/" + cam + "/data/200.png", "x");
  }
  return dir;
}

}  // namespace

TEST_CASE("SessionWriter -> Session::Open round trip", "[unit][core][session]") {
  TempDir tmp("sess");
  const std::string dir = tmp / "session";
  const SessionInfo info = FullInfo();
  MakeSession(dir, info);
  const Session s = Session::Open(dir);
  const SessionInfo& r = s.info();
  CHECK(r.format == "stereocal-session/1");
  CHECK(r.rig == info.rig);
  CHECK(r.source == info.source);
  CHECK(r.width == 1224);
  CHECK(r.height == 1024);
  CHECK(r.cameras == std::vector<std::string>{"cam0", "cam1"});
  REQUIRE(r.baseline_m);
  CHECK(*r.baseline_m == 1.8);
  REQUIRE(r.body_from_cam0);
  CHECK((r.body_from_cam0->Matrix() - info.body_from_cam0->Matrix()).norm() < 1e-12);
  REQUIRE(r.target);
  CHECK(r.target->type == "chessboard");
  CHECK(r.target->cols == 9);
  CHECK(r.target->rows == 6);
  CHECK(r.target->square_m == 0.15);
  REQUIRE(r.target_boats.size() == 1);
  CHECK(r.target_boats[0].name == "target0");
  CHECK(r.target_boats[0].size_m == info.target_boats[0].size_m);
  CHECK(r.target_boats[0].antenna_m == info.target_boats[0].antenna_m);
  REQUIRE(s.TargetBoat("target0"));
  CHECK(s.TargetBoat("target1") == nullptr);

  REQUIRE(s.num_cameras() == 2);
  REQUIRE(s.frames(0).size() == 3);
  CHECK(s.frames(0)[0].t_ns == 1'000'000'000);
  CHECK(s.frames(0)[2].t_ns == 1'200'000'000);
  CHECK(s.frames(0)[1].path == dir + "/cam0/data/1100000000.png");
  CHECK(fs::exists(s.frames(1)[2].path));

  const auto pairs = s.Pairs();
  REQUIRE(pairs.size() == 3);
  CHECK(pairs[1].t_ns == 1'100'000'000);
  CHECK(pairs[1].right_minus_left_ns == 500'000);
  CHECK(pairs[1].right_path == dir + "/cam1/data/1100500000.png");
  CHECK(s.Pairs(100'000).empty());  // 0.5 ms offset > 0.1 ms tolerance

  REQUIRE(s.HasNav());
  const NavTrack nav = s.LoadNav();
  CHECK(nav.samples().size() == 6);
  CHECK(nav.Covers(pairs.front().t_ns));
  CHECK(s.TargetNames() == std::vector<std::string>{"target0"});
  CHECK(s.LoadTarget("target0").samples().size() == 2);
  REQUIRE(s.HasTags());
  const auto tags = s.LoadTags();
  REQUIRE(tags.size() == 1);
  CHECK(tags[0].id == 7);
  CHECK(tags[0].family == "tag36h11");
  CHECK(tags[0].corners[3][1] == 10.39 + 3 * 3e-6);
  CHECK(s.HasTruth());
  CHECK(fs::exists(s.TruthDir() + "/left.cameramodel"));

  // The written camN/data.csv is the documented EuRoC form.
  std::ifstream in(dir + "/cam0/data.csv");
  std::string l1, l2;
  std::getline(in, l1);
  std::getline(in, l2);
  CHECK(l1 == "#timestamp [ns],filename");
  CHECK(l2 == "1000000000,1000000000.png");
}

TEST_CASE("SessionWriter refuses a non-empty folder unless forced, and clears only session parts",
          "[unit][core][session]") {
  TempDir tmp("sessw");
  const std::string dir = tmp / "session";
  MakeSession(dir, FullInfo());
  ExpectInputError([&] { SessionWriter w(dir, FullInfo(), false); }, {dir, "not empty", "--force"});
  WriteFile(dir + "/notes.txt", "mine");
  {
    SessionWriter w(dir, FullInfo(), true);
    CHECK(!fs::exists(dir + "/nav0"));
    CHECK(!fs::exists(dir + "/cam0/data.csv"));
    CHECK(!fs::exists(dir + "/truth"));
    CHECK(!fs::exists(dir + "/target0"));
    CHECK(fs::exists(dir + "/notes.txt"));
    WriteFile(w.AddImage(0, 5), "x");
    // cam1 has no frames: an empty camera is an invalid session.
    ExpectInputError([&] { w.Finish(); }, {"cam1/data.csv", "no frames"});
  }
  // An empty existing folder is fine without force.
  fs::create_directories(tmp / "empty");
  SessionWriter ok(tmp / "empty", FullInfo(), false);
  ExpectInputError([&] { ok.AddImage(2, 0); }, {"camera index 2"});
  ExpectInputError([&] { ok.WriteTarget("boat", {}); }, {"target0, target1"});
  SessionInfo bad = FullInfo();
  bad.width = 0;
  ExpectInputError([&] { SessionWriter w(tmp / "x", bad, false); }, {"image_size"});
}

TEST_CASE("Pairs: nearest timestamp within the tolerance, each frame used once",
          "[unit][core][session]") {
  TempDir tmp("pairs");
  const std::string dir = tmp / "s";
  WriteFile(dir + "/session.yaml", kYamlOk);
  // left: 0, 100, 200, 300 ms; right: 1 ms late, 5 ms late, on time, two near 300 ms.
  const std::vector<int64_t> left = {0, 100'000'000, 200'000'000, 300'000'000};
  const std::vector<int64_t> right = {1'000'000, 105'000'000, 200'000'000, 299'500'000,
                                      300'800'000};
  std::string lcsv = "#timestamp [ns],filename\n", rcsv = lcsv;
  for (const int64_t t : left) {
    lcsv += std::to_string(t) + "," + std::to_string(t) + ".png\n";
    WriteFile(dir + "/cam0/data/" + std::to_string(t) + ".png", "x");
  }
  for (const int64_t t : right) {
    rcsv += std::to_string(t) + "," + std::to_string(t) + ".png\n";
    WriteFile(dir + "/cam1/data/" + std::to_string(t) + ".png", "x");
  }
  WriteFile(dir + "/cam0/data.csv", lcsv);
  WriteFile(dir + "/cam1/data.csv", rcsv);
  const Session s = Session::Open(dir);
  const auto pairs = s.Pairs(2'000'000);
  REQUIRE(pairs.size() == 3);
  CHECK(pairs[0].t_ns == 0);
  CHECK(pairs[0].right_minus_left_ns == 1'000'000);
  CHECK(pairs[1].t_ns == 200'000'000);
  CHECK(pairs[1].right_minus_left_ns == 0);
  CHECK(pairs[2].t_ns == 300'000'000);
  CHECK(pairs[2].right_minus_left_ns == -500'000);
  CHECK(s.Pairs(10'000'000).size() == 4);
  CHECK(!s.HasNav());
  CHECK(!s.HasTags());
  CHECK(!s.HasTruth());
  CHECK(s.TargetNames().empty());
  ExpectInputError([&] { s.LoadNav(); }, {"nav0/data.csv", "does not exist"});
}

TEST_CASE("session.yaml: unknown keys, wrong types and impossible values name the file and key",
          "[unit][core][session]") {
  TempDir tmp("yaml");
  const std::string yaml = tmp / "s/session.yaml";
  auto expect = [&](const std::string& text, const std::vector<std::string>& parts) {
    SessionWithYaml(tmp, text);
    std::vector<std::string> all = parts;
    all.push_back(yaml);
    ExpectInputError([&] { Session::Open(tmp / "s"); }, all);
  };
  expect(std::string(kYamlOk) + "baseline: 1.8\n", {"'baseline'", "unknown key"});
  expect(std::string(kYamlOk) + "baseline_m: wide\n", {"'baseline_m'", "expected a number"});
  expect(std::string(kYamlOk) + "baseline_m: -1.8\n", {"'baseline_m'", "> 0"});
  expect("format: stereocal-session/1\ncameras: [cam0, cam1]\n", {"'image_size'", "missing"});
  expect("format: stereocal-session/1\nimage_size: [1224]\ncameras: [cam0, cam1]\n",
         {"'image_size'"});
  expect("format: stereocal-session/1\nimage_size: [1224, abc]\ncameras: [cam0, cam1]\n",
         {"'image_size[1]'", "expected an integer"});
  expect("format: stereocal-session/1\nimage_size: [-5, 1024]\ncameras: [cam0, cam1]\n",
         {"'image_size'", "> 0"});
  expect("format: stereocal-session/2\nimage_size: [10, 10]\ncameras: [cam0, cam1]\n",
         {"'format'", "stereocal-session/1"});
  expect("image_size: [10, 10]\ncameras: [cam0, cam1]\n", {"'format'", "missing"});
  expect("format: stereocal-session/1\nimage_size: [10, 10]\ncameras: cam0\n", {"'cameras'"});
  expect("format: stereocal-session/1\nimage_size: [10, 10]\ncameras: [cam0, cam0]\n",
         {"'cameras'", "twice"});
  expect(
      std::string(kYamlOk) + "target: {type: chessboard, inner_corners: [9, 6], square_m: -0.1}\n",
      {"'target.square_m'", "> 0"});
  expect(std::string(kYamlOk) + "target: {type: chessboard, inner_corners: [9, 6], size: 0.1}\n",
         {"'target.size'", "unknown key"});
  expect(
      std::string(kYamlOk) + "target: {type: checkerboard, inner_corners: [9, 6], square_m: 0.1}\n",
      {"'target.type'", "checkerboard"});
  expect(std::string(kYamlOk) +
             "target: {type: apriltag-grid, tags: [6, 6], tag_size_m: 0.1, tag_spacing: 0.3, "
             "family: tag99}\n",
         {"'target.family'", "tag99"});
  expect(std::string(kYamlOk) + "body_from_cam0: {t_m: [1, 2], rpy_deg: [90, 0, 90]}\n",
         {"'body_from_cam0.t_m'", "[x, y, z]"});
  expect(std::string(kYamlOk) + "body_from_cam0: {t: [1, 2, 3]}\n",
         {"'body_from_cam0.t'", "unknown key"});
  expect(std::string(kYamlOk) + "target_boats: {target0: {size_m: [5, 2, -1]}}\n",
         {"'target_boats.target0.size_m'", "> 0"});
  expect(std::string(kYamlOk) + "target_boats: {boat: {size_m: [5, 2, 1]}}\n",
         {"'target_boats.boat'"});
  expect(std::string(kYamlOk) + "rig: {name: x}\n", {"'rig'", "expected a string"});
  expect(std::string(kYamlOk) + "image_size: [3, 3]\n", {"duplicate"});  // yaml-cpp: invalid YAML
  expect("format: [unclosed\n", {"not valid YAML"});
  expect("- just\n- a list\n", {"expected a YAML map"});
  ExpectInputError([&] { Session::Open(tmp / "nowhere"); }, {"nowhere", "does not exist"});
  fs::remove(yaml);
  ExpectInputError([&] { Session::Open(tmp / "s"); }, {yaml, "does not exist"});
}

TEST_CASE("session.yaml: every documented key is read", "[unit][core][session]") {
  TempDir tmp("yamlok");
  const std::string dir = SessionWithYaml(
      tmp,
      std::string(kYamlOk) +
          "rig: ferry\nsource: bag2session 0.1\nbaseline_m: 1.8\n"
          "body_from_cam0: {t_m: [1.0, 0.5, -2.0], rpy_deg: [90, 0, 90]}\n"
          "target: {type: apriltag-grid, tags: [6, 4], tag_size_m: 0.088, tag_spacing: 0.3, "
          "family: tagStandard41h12}\n"
          "target_boats:\n  target1: {size_m: [6.5, 2.5, 1.8], antenna_m: [0.0, 0.0, -1.5]}\n");
  const SessionInfo info = Session::Open(dir).info();
  CHECK(info.rig == "ferry");
  CHECK(info.source == "bag2session 0.1");
  REQUIRE(info.target);
  CHECK(info.target->type == "apriltag-grid");
  CHECK(info.target->cols == 6);
  CHECK(info.target->rows == 4);
  CHECK(info.target->square_m == 0.088);
  CHECK(info.target->tag_spacing == 0.3);
  CHECK(info.target->family == "tagStandard41h12");
  REQUIRE(info.body_from_cam0);
  // rpy [90, 0, 90] deg: camera z (forward) -> body x (bow), camera x (right) -> body y
  // (starboard), camera y (down) -> body z (down).
  Eigen::Matrix3d expected;
  expected << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  CHECK((info.body_from_cam0->RotationMatrix() - expected).norm() < 1e-12);
  CHECK(info.body_from_cam0->translation == Eigen::Vector3d(1.0, 0.5, -2.0));
  REQUIRE(info.target_boats.size() == 1);
  CHECK(info.target_boats[0].name == "target1");
  CHECK(info.target_boats[0].antenna_m.z() == -1.5);
}

TEST_CASE("Frame lists: missing images, order, empty session", "[unit][core][session]") {
  TempDir tmp("frames");
  const std::string dir = SessionWithYaml(tmp, kYamlOk);
  const std::string csv = dir + "/cam1/data.csv";
  SECTION("missing image file") {
    fs::remove(dir + "/cam1/data/200.png");
    ExpectInputError([&] { Session::Open(dir); },
                     {csv + ":3", dir + "/cam1/data/200.png", "does not exist"});
  }
  SECTION("timestamps not increasing") {
    WriteFile(csv, "#timestamp [ns],filename\n200,200.png\n100,100.png\n");
    ExpectInputError([&] { Session::Open(dir); }, {csv + ":3", "strictly increasing"});
  }
  SECTION("wrong column count") {
    WriteFile(csv, "#timestamp [ns],filename\n100,100.png,extra\n");
    ExpectInputError([&] { Session::Open(dir); }, {csv + ":2", "expected 2", "found 3"});
  }
  SECTION("empty frame list") {
    WriteFile(csv, "#timestamp [ns],filename\n");
    ExpectInputError([&] { Session::Open(dir); }, {csv, "no frames"});
  }
  SECTION("missing data.csv") {
    fs::remove(csv);
    ExpectInputError([&] { Session::Open(dir); }, {csv, "does not exist"});
  }
  SECTION("CRLF frame list") {
    WriteFile(csv, "#timestamp [ns],filename\r\n100,100.png\r\n200,200.png\r\n\r\n");
    CHECK(Session::Open(dir).frames(1).size() == 2);
  }
}

TEST_CASE("tags.csv: bad rows name file:line", "[unit][core][session]") {
  TempDir tmp("tags");
  const std::string dir = SessionWithYaml(tmp, kYamlOk);
  const std::string csv = dir + "/tags.csv";
  WriteFile(
      csv,
      "#id,family,...\n3,tag36h11,0.5,63.43,10.39,1,63.43,10.39,1,63.43,10.39,1,63.43,10.39,nan\n");
  const Session s = Session::Open(dir);
  ExpectInputError([&] { s.LoadTags(); }, {csv + ":2", "alt3 [m]"});
  WriteFile(csv, "3,tag99,0.5,63.43,10.39,1,63.43,10.39,1,63.43,10.39,1,63.43,10.39,1\n");
  ExpectInputError([&] { s.LoadTags(); }, {csv + ":1", "family"});
}

TEST_CASE("PFM round trip keeps +inf, rows are bottom-up on disk, OpenCV reads it the same",
          "[unit][core][session]") {
  TempDir tmp("pfm");
  const int w = 5, h = 3;
  std::vector<float> data(w * h);
  for (int i = 0; i < w * h; ++i) data[i] = 0.25f * i - 1.0f;
  data[7] = std::numeric_limits<float>::infinity();
  data[0] = 1e30f;
  const std::string path = tmp / "depth/cam0/100.pfm";
  WritePfm(path, w, h, data);
  int rw = 0, rh = 0;
  const std::vector<float> back = ReadPfm(path, &rw, &rh);
  CHECK(rw == w);
  CHECK(rh == h);
  REQUIRE(back.size() == data.size());
  for (size_t i = 0; i < data.size(); ++i) CHECK(std::memcmp(&back[i], &data[i], 4) == 0);
  CHECK(std::isinf(back[7]));

  // On disk: "Pf", size, negative scale (little endian), first stored row = last image row.
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string header = "Pf\n5 3\n-1.0\n";
  REQUIRE(bytes.size() == header.size() + 4 * w * h);
  CHECK(bytes.substr(0, header.size()) == header);
  float first_on_disk = 0;
  std::memcpy(&first_on_disk, bytes.data() + header.size(), 4);
  CHECK(first_on_disk == data[(h - 1) * w]);

  // Independent reader: OpenCV's PFM decoder.
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  REQUIRE(!m.empty());
  REQUIRE(m.type() == CV_32FC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) CHECK(std::memcmp(&m.at<float>(y, x), &data[y * w + x], 4) == 0);
  }

  // Big-endian files (positive scale) are read too.
  std::string be = "Pf\n2 1\n1.0\n";
  for (const float v : {1.5f, -2.0f}) {
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    be += std::string{static_cast<char>(b[3]), static_cast<char>(b[2]), static_cast<char>(b[1]),
                      static_cast<char>(b[0])};
  }
  WriteFile(tmp / "be.pfm", be);
  const auto be_data = ReadPfm(tmp / "be.pfm", &rw, &rh);
  CHECK(be_data == std::vector<float>{1.5f, -2.0f});

  WriteFile(tmp / "trunc.pfm", "Pf\n4 4\n-1.0\nabcd");
  ExpectInputError([&] { ReadPfm(tmp / "trunc.pfm", &rw, &rh); }, {"trunc.pfm", "truncated"});
  WriteFile(tmp / "colour.pfm", "PF\n1 1\n-1.0\n000000000000");
  ExpectInputError([&] { ReadPfm(tmp / "colour.pfm", &rw, &rh); }, {"colour.pfm", "one channel"});
  ExpectInputError([&] { ReadPfm(tmp / "none.pfm", &rw, &rh); }, {"none.pfm", "does not exist"});
  ExpectInputError([&] { WritePfm(tmp / "x.pfm", 2, 2, {1.0f}); }, {"x.pfm", "2 x 2"});
}

TEST_CASE("LidarScans and LoadLidarDepth: KITTI depth PNG (metres x 256) to metres",
          "[unit][core][session]") {
  TempDir dir("lidar");
  SessionInfo info;
  info.width = 4;
  info.height = 3;
  SessionWriter writer(dir.path(), info, false);
  cv::imwrite(writer.AddImage(0, 100), cv::Mat::zeros(3, 4, CV_8U));
  cv::imwrite(writer.AddImage(1, 100), cv::Mat::zeros(3, 4, CV_8U));
  writer.Finish();
  const Session without = Session::Open(dir.path());
  CHECK(without.LidarScans().empty());

  fs::create_directories(dir / "lidar0/data");
  cv::Mat raw = cv::Mat::zeros(3, 4, CV_16U);
  raw.at<uint16_t>(1, 2) = 2560;   // 10 m
  raw.at<uint16_t>(2, 3) = 65535;  // the largest depth the format holds
  REQUIRE(cv::imwrite(dir / "lidar0/data/100.png", raw));
  WriteFile(dir / "lidar0/data.csv", "#timestamp [ns],filename\n100,100.png\n");
  const std::vector<LidarScan> scans = Session::Open(dir.path()).LidarScans();
  REQUIRE(scans.size() == 1);
  CHECK(scans[0].timestamp_ns == 100);
  const cv::Mat depth = Session::LoadLidarDepth(scans[0].path);
  REQUIRE(depth.type() == CV_32F);
  CHECK(depth.at<float>(1, 2) == Approx(10.0));
  CHECK(depth.at<float>(2, 3) == Approx(65535.0 / 256.0));
  CHECK(depth.at<float>(0, 0) == 0.0f);

  REQUIRE(cv::imwrite(dir / "lidar0/data/8bit.png", cv::Mat::zeros(3, 4, CV_8U)));
  ExpectInputError([&] { Session::LoadLidarDepth(dir / "lidar0/data/8bit.png"); },
                   {"8bit.png", "16-bit"});
  ExpectInputError([&] { Session::LoadLidarDepth(dir / "lidar0/data/none.png"); }, {"none.png"});
  WriteFile(dir / "lidar0/data.csv", "#timestamp [ns],filename\n100,missing.png\n");
  ExpectInputError([&] { Session::Open(dir.path()).LidarScans(); }, {"lidar0/data.csv:2"});
}
