// Rendering tests: sessions rendered through the CLI (a few frames each) are checked with
// independent tools (OpenCV's chessboard detector and calibrateCamera, libapriltag) and
// independent geometry (core's camera model, truth files), never with the renderer's own code.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/calibration_io.h"
#include "core/pfm.h"
#include "core/session.h"
#include "tests/test_util.h"

using namespace stereocal;
namespace fs = std::filesystem;

namespace {

std::map<int64_t, Rigid3> ReadBoardPoses(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::map<int64_t, Rigid3> poses;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tok;
    std::getline(ss, tok, ',');
    const int64_t t = std::stoll(tok);
    double rt[6];
    for (double& v : rt) {
      std::getline(ss, tok, ',');
      v = std::stod(tok);
    }
    poses[t] = Rigid3::FromRt(rt);
  }
  return poses;
}

std::vector<Eigen::Vector3d> ReadBoardPoints(const std::string& path) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : YAML::LoadFile(path)["points_m"])
    pts.emplace_back(p[0].as<double>(), p[1].as<double>(), p[2].as<double>());
  return pts;
}

// nav_truth.csv row at t: nav_from_body.
Rigid3 TrueNavFromBody(const std::string& path, int64_t t_ns) {
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string tok;
    std::vector<double> v;
    std::getline(ss, tok, ',');
    if (std::stoll(tok) != t_ns) continue;
    while (std::getline(ss, tok, ',')) v.push_back(std::stod(tok));
    return Rigid3::FromRollPitchYaw(v[3], v[4], v[5], Eigen::Vector3d(v[6], v[7], v[8]));
  }
  FAIL("no nav truth at " << t_ns);
  return Rigid3();
}

std::string ReadBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// All files of a folder (relative path -> bytes).
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[fs::relative(e.path(), dir).string()] = ReadBytes(e.path().string());
  return out;
}

// The onshore preset, rendered once for the chessboard tests: all 40 poses, because a plain
// calibrateCamera on fewer (16-24) of them is not well conditioned enough for 0.2 % (principal
// point and k3 trade against the focal length).
const std::string& OnshoreSession() {
  static test::TempDir dir("sim-onshore");
  static std::string session;
  if (session.empty()) {
    const auto r = test::RunCli("simulate --preset onshore --quiet --out " + (dir / "s"));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    session = dir / "s";
  }
  return session;
}

}  // namespace

TEST_CASE("onshore: findChessboardCornersSB finds the board and the corners match the truth") {
  const std::string dir = OnshoreSession();
  const Session session = Session::Open(dir);
  REQUIRE(session.info().target.has_value());
  CHECK(session.info().target->cols == 19);
  CHECK(session.info().target->rows == 9);
  const CameraModel cam = ReadMrcalCameraModel(dir + "/truth/left.cameramodel").camera;
  const auto poses = ReadBoardPoses(dir + "/truth/board_poses.csv");
  const auto points = ReadBoardPoints(dir + "/truth/board.yaml");
  REQUIRE(points.size() == 19 * 9);
  const auto& frames = session.frames(0);
  REQUIRE(frames.size() == 40);
  int detected = 0;
  double sum2 = 0;
  int count = 0;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const auto& fr : frames) {
    const cv::Mat img = cv::imread(fr.path, cv::IMREAD_GRAYSCALE);
    REQUIRE(!img.empty());
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCornersSB(img, cv::Size(19, 9), corners,
                                     cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY))
      continue;
    ++detected;
    const Rigid3& cam_from_board = poses.at(fr.t_ns);
    std::vector<Eigen::Vector2d> truth;
    for (const auto& p : points) {
      Eigen::Vector2d q;
      REQUIRE(cam.Project(cam_from_board * p, &q));
      truth.push_back(q);
    }
    // The 20 x 10 board is symmetric under a half turn: accept either corner order.
    double e_fwd = 0, e_rev = 0;
    const size_t n = truth.size();
    for (size_t i = 0; i < n; ++i) {
      e_fwd += (Eigen::Vector2d(corners[i].x, corners[i].y) - truth[i]).squaredNorm();
      e_rev += (Eigen::Vector2d(corners[i].x, corners[i].y) - truth[n - 1 - i]).squaredNorm();
    }
    const bool rev = e_rev < e_fwd;
    sum2 += std::min(e_fwd, e_rev);
    count += static_cast<int>(n);
    std::vector<cv::Point3f> obj;
    for (size_t i = 0; i < n; ++i) {
      const auto& p = points[rev ? n - 1 - i : i];
      obj.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
    }
    object_points.push_back(obj);
    image_points.push_back(corners);
  }
  INFO("detected " << detected << " / " << frames.size());
  CHECK(detected >= 0.95 * frames.size());
  REQUIRE(count > 0);
  const double rms = std::sqrt(sum2 / count);
  INFO("corner RMS vs truth " << rms << " px");
  std::cout << "sim test: chessboard found in " << detected << "/" << frames.size()
            << " onshore frames, corner RMS vs truth " << rms << " px\n";
  CHECK(rms < 0.1);

  SECTION("plain calibrateCamera recovers the true focal length within 0.2 %") {
    cv::Mat K, D;
    std::vector<cv::Mat> rvecs, tvecs;
    const double rep = cv::calibrateCamera(object_points, image_points,
                                           cv::Size(cam.width, cam.height), K, D, rvecs, tvecs);
    INFO("reprojection RMS " << rep << ", fx " << K.at<double>(0, 0) << " vs " << cam.fx()
                             << ", fy " << K.at<double>(1, 1) << " vs " << cam.fy());
    std::cout << "sim test: calibrateCamera fx " << K.at<double>(0, 0) << " fy "
              << K.at<double>(1, 1) << " (true " << cam.fx() << "), cx " << K.at<double>(0, 2)
              << " cy " << K.at<double>(1, 2) << ", reprojection RMS " << rep << "\n";
    CHECK(std::abs(K.at<double>(0, 0) / cam.fx() - 1) < 0.002);
    CHECK(std::abs(K.at<double>(1, 1) / cam.fy() - 1) < 0.002);
    CHECK(std::abs(K.at<double>(0, 2) - cam.cx()) < 3);
    CHECK(std::abs(K.at<double>(1, 2) - cam.cy()) < 3);
  }
}

TEST_CASE("apriltag-grid board: libapriltag detects the rendered tags, corners within 0.2 px RMS") {
  test::TempDir dir("sim-tags");
  const std::string scen = dir / "tags.yaml";
  std::ofstream(scen)
      << "kind: onshore\nrig: " << test::SourcePath("scenarios/rig.yaml") << "\n"
      << "image: {supersample: 3, blur_sigma_px: 0.6, read_noise_dn: 1.5}\n"
         "ground: {enabled: true, down_m: 12}\n"
         "onshore: {poses: 3, distance_m: [3, 6], max_tilt_deg: 35, board: {type: apriltag-grid, "
         "tags: [6, 4], tag_size_m: 0.2, tag_spacing: 0.3, first_id: 5}}\n";
  const auto r = test::RunCli("simulate --quiet --scenario " + scen + " --out " + (dir / "s"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string sdir = dir / "s";
  const Session session = Session::Open(sdir);
  REQUIRE(session.info().target.has_value());
  CHECK(session.info().target->type == "apriltag-grid");
  const CameraModel cam = ReadMrcalCameraModel(sdir + "/truth/left.cameramodel").camera;
  const auto poses = ReadBoardPoses(sdir + "/truth/board_poses.csv");
  const auto points = ReadBoardPoints(sdir + "/truth/board.yaml");
  REQUIRE(points.size() == 6 * 4 * 4);

  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, tf);
  td->quad_decimate = 1.0;
  td->refine_edges = 1;
  td->nthreads = 1;
  int found = 0, wrong_id = 0;
  double sum2 = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  int n = 0;
  for (const auto& fr : session.frames(0)) {
    cv::Mat img = cv::imread(fr.path, cv::IMREAD_GRAYSCALE);
    REQUIRE(img.isContinuous());
    image_u8_t im{img.cols, img.rows, img.cols, img.data};
    zarray_t* dets = apriltag_detector_detect(td, &im);
    for (int i = 0; i < zarray_size(dets); ++i) {
      apriltag_detection_t* det;
      zarray_get(dets, i, &det);
      const int k = det->id - 5;
      if (k < 0 || k >= 24) {
        ++wrong_id;
        continue;
      }
      ++found;
      for (int c = 0; c < 4; ++c) {
        Eigen::Vector2d q;
        REQUIRE(cam.Project(poses.at(fr.t_ns) * points[4 * k + c], &q));
        // libapriltag 3.3 reports corners with pixel centres at +0.5 (its quad fit works on
        // pixel-corner coordinates); the session convention (and OpenCV's, mrcal's) puts pixel
        // centres at integers, so shift by half a pixel (docs/simulator-notes.md).
        const Eigen::Vector2d corner(det->p[c][0] - 0.5, det->p[c][1] - 0.5);
        sum2 += (corner - q).squaredNorm();
        mean += corner - q;
        ++n;
      }
    }
    apriltag_detections_destroy(dets);
  }
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
  CHECK(wrong_id == 0);
  CHECK(found >= 0.9 * 3 * 24);
  REQUIRE(n > 0);
  const double rms = std::sqrt(sum2 / n);
  INFO("tag corner RMS vs truth " << rms << " px over " << found << " tags, mean offset "
                                  << (mean / n).transpose());
  std::cout << "sim test: apriltag " << found << " tags, corner RMS vs truth " << rms << " px\n";
  CHECK(rms < 0.2);
  CHECK((mean / n).norm() < 0.05);  // no systematic offset left
}

TEST_CASE("s2-facade: depth maps agree with the scene geometry, sky is +inf") {
  test::TempDir dir("sim-depth");
  const auto r =
      test::RunCli("simulate --preset s2-facade --frames 1 --quiet --out " + (dir / "s"));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string sdir = dir / "s";
  const Session session = Session::Open(sdir);
  REQUIRE(session.HasNav());
  REQUIRE(session.info().body_from_cam0.has_value());
  REQUIRE(session.TargetNames().size() == 1);
  REQUIRE(session.info().target_boats.size() == 1);
  const CameraModel cam = ReadMrcalCameraModel(sdir + "/truth/left.cameramodel").camera;
  const int64_t t = session.frames(0)[0].t_ns;
  int w = 0, h = 0;
  const auto depth = ReadPfm(sdir + "/truth/depth/cam0/" + std::to_string(t) + ".pfm", &w, &h);
  REQUIRE(w == cam.width);
  REQUIRE(h == cam.height);
  const Rigid3 cam_from_nav =
      (TrueNavFromBody(sdir + "/truth/nav_truth.csv", t) * *session.info().body_from_cam0)
          .Inverse();
  int behind = 0;
  auto check_point = [&](const Eigen::Vector3d& p_nav, int* tested, int* good) {
    const Eigen::Vector3d pc = cam_from_nav * p_nav;
    Eigen::Vector2d q;
    if (!cam.Project(pc, &q)) return;
    // Only points really in view: the distortion polynomial folds far off-axis points back into
    // the image, so the pixel must unproject to the point's ray.
    Eigen::Vector3d v;
    if (!cam.Unproject(q, &v) || (v.normalized() - pc.normalized()).norm() > 1e-6) return;
    const int x = static_cast<int>(std::lround(q.x())), y = static_cast<int>(std::lround(q.y()));
    if (x < 2 || y < 2 || x >= w - 2 || y >= h - 2) return;
    ++*tested;
    const double ratio = depth[static_cast<size_t>(y) * w + x] / pc.z();
    if (std::abs(ratio - 1) < 0.01) ++*good;
    // Anything else must be an occluder in front of the known surface, never a surface behind it.
    if (!(ratio < 1.01)) {
      ++behind;
      std::cout << "sim test: depth behind the known surface at " << x << "," << y << ": " << ratio
                << " point " << p_nav.transpose() << " z " << pc.z() << "\n";
    }
  };
  // Front faces (towards the ferry, -x of each box) of the scenario's boxes, read independently.
  const YAML::Node scen = YAML::LoadFile(test::SourcePath("scenarios/s2-facade.yaml"));
  int tested = 0, good = 0;
  for (const auto& b : scen["boxes"]) {
    const Eigen::Vector3d c(b["center_ned_m"][0].as<double>(), b["center_ned_m"][1].as<double>(),
                            b["center_ned_m"][2].as<double>());
    const Eigen::Vector3d s(b["size_m"][0].as<double>(), b["size_m"][1].as<double>(),
                            b["size_m"][2].as<double>());
    const double yaw = (b["yaw_deg"] ? b["yaw_deg"].as<double>() : 0.0) * M_PI / 180;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // Central part of each front face: the sides of a neighbour standing further forward, the
    // boat and the containers may still hide some points (they must then be nearer, see below).
    for (double a = -0.35; a <= 0.351; a += 0.07)
      for (double z = -0.4; z <= 0.25; z += 0.13)  // the part above the water
      {
        const Eigen::Vector3d p = c + R * Eigen::Vector3d(-0.5 * s.x(), a * s.y(), z * s.z());
        if (p.z() < -0.05) check_point(p, &tested, &good);  // above the water line only
      }
  }
  // Sea surface between the ferry and the boat's lane.
  for (double n = 6; n <= 14; n += 2)
    for (double e = -4; e <= 4; e += 2) check_point(Eigen::Vector3d(n, e, 0), &tested, &good);
  INFO(good << " of " << tested << " scene points within 1 % of the depth map");
  std::cout << "sim test: depth " << good << "/" << tested << " scene points within 1 %\n";
  CHECK(tested >= 60);
  CHECK(behind == 0);
  CHECK(good >= 0.8 * tested);
  // Sky above the facades.
  CHECK(std::isinf(depth[5 * w + w / 2]));
}

TEST_CASE("simulate: invalid input exits 2 naming the file and key") {
  test::TempDir dir("sim-cli");
  const std::string bad = dir / "bad.yaml";
  std::ofstream(bad) << "kind: sea\nrig: " << test::SourcePath("scenarios/rig.yaml")
                     << "\nimage: {blurr_sigma_px: 1}\n";
  auto r = test::RunCli("simulate --scenario " + bad + " --out " + (dir / "o"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("bad.yaml") != std::string::npos);
  CHECK(r.output.find("image.blurr_sigma_px") != std::string::npos);
  const std::string bad2 = dir / "bad2.yaml";
  std::ofstream(bad2) << "kind: sea\nrig: " << test::SourcePath("scenarios/rig.yaml")
                      << "\nimage: {supersample: 9}\n";
  r = test::RunCli("simulate --scenario " + bad2 + " --out " + (dir / "o"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("image.supersample") != std::string::npos);
  r = test::RunCli("simulate --preset no-such-preset --out " + (dir / "o"));
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("no-such-preset") != std::string::npos);
  r = test::RunCli("simulate --out " + (dir / "o"));
  CHECK(r.exit_code == 2);
  // Never overwrite without --force.
  fs::create_directories(dir / "full");
  std::ofstream(dir / "full/keep.txt") << "user data";
  r = test::RunCli("simulate --preset onshore --frames 1 --out " + (dir / "full"));
  CHECK(r.exit_code == 2);
  CHECK(fs::exists(dir / "full/keep.txt"));
}

TEST_CASE("same seed, same bytes, independent of threads, another seed differs") {
  test::TempDir dir("sim-det");
  const std::string scen = dir / "small.yaml";
  std::ofstream(scen) << R"(kind: sea
rig:
  width: 320
  height: 256
  lens_model: LENSMODEL_OPENCV5
  left: {intrinsics: [330, 330, 161, 129, -0.35, 0.15, 0.0001, 0, -0.03]}
  right: {intrinsics: [331, 331, 158, 127, -0.35, 0.15, 0, 0.0001, -0.03]}
  baseline_m: 1.8
  relative_yaw_deg: 2
  body_from_cam0: {t_m: [2, -0.9, -2.5], rpy_deg: [89, 0, 90]}
timing: {frames: 2, frame_rate_hz: 2}
ownship: {waypoints: [{t_s: 0, ned_m: [0, 0, 0], yaw_deg: 0}, {t_s: 10, ned_m: [5, 10, 0]}], roll_amp_deg: 1}
boxes:
  - {center_ned_m: [60, 0, -6], size_m: [10, 60, 12], texture: facade, seed: 3}
tag_boards:
  - {center_ned_m: [40, 5, -3], facing_deg: 180, tags: [2, 1], tag_size_m: 1.0, gap_m: 0.3}
targets:
  - {trajectory: {waypoints: [{t_s: 0, ned_m: [25, 0, -0.25]}, {t_s: 10, ned_m: [30, 15, -0.25]}]}}
)";
  const std::string base = "simulate --quiet --scenario " + scen;
  REQUIRE(test::RunCli(base + " --seed 5 --threads 2 --out " + (dir / "a")).exit_code == 0);
  REQUIRE(test::RunCli(base + " --seed 5 --threads 1 --out " + (dir / "b")).exit_code == 0);
  REQUIRE(test::RunCli(base + " --seed 6 --threads 2 --out " + (dir / "c")).exit_code == 0);
  const auto a = Tree(dir / "a"), b = Tree(dir / "b"), c = Tree(dir / "c");
  REQUIRE(a.size() > 10);
  CHECK(a.size() == b.size());
  for (const auto& [name, bytes] : a) {
    INFO(name);
    REQUIRE(b.count(name));
    CHECK(b.at(name) == bytes);
  }
  // Another seed: other image noise and other nav errors.
  const Session sa = Session::Open(dir / "a");
  const std::string img = fs::relative(sa.frames(0)[0].path, dir / "a").string();
  CHECK(c.at(img) != a.at(img));
  CHECK(c.at("nav0/data.csv") != a.at("nav0/data.csv"));
  // Tag boards give tags.csv with every tag.
  REQUIRE(sa.HasTags());
  CHECK(sa.LoadTags().size() == 2);
}

// The stamps of a written session against the key values (docs/scenario-format.md, "Real-data
// errors"): uniform jitters are bounded by their half-width and have sd = half-width / sqrt(3);
// the nav stamps against truth/nav_truth.csv (the true times) carry the -9 ms offset.
TEST_CASE(
    "simulate --realistic-errors: the written stamps carry the measured offsets and jitters") {
  test::TempDir dir("sim-real");
  const std::string scen = dir / "tiny.yaml";
  std::ofstream(scen) << R"(kind: sea
rig: {width: 48, height: 32, lens_model: PINHOLE, left: {intrinsics: [40, 40, 24, 16]},
      right: {intrinsics: [40, 40, 24, 16]}, baseline_m: 1,
      body_from_cam0: {t_m: [0, 0, -2], rpy_deg: [90, 0, 90]}}
timing: {frames: 60, frame_rate_hz: 10, nav_rate_hz: 50, margin_s: 1}
image: {supersample: 1}
ownship: {waypoints: [{t_s: 0, ned_m: [0, 0, 0]}, {t_s: 10, ned_m: [30, 0, 0]}]}
)";
  const std::string base = "simulate --quiet --threads 1 --scenario " + scen;
  REQUIRE(test::RunCli(base + " --realistic-errors --out " + (dir / "s")).exit_code == 0);
  const Session s = Session::Open(dir / "s");
  CHECK(s.info().source.find("tiny+realistic-errors") != std::string::npos);
  REQUIRE(s.info().pair_tolerance_ms.has_value());
  CHECK(*s.info().pair_tolerance_ms == Approx(2 + 3.8));
  const auto pairs = s.Pairs();
  REQUIRE(pairs.size() == 60);
  std::vector<double> lr_ms, interval_ms;
  for (size_t i = 0; i < pairs.size(); ++i) {
    lr_ms.push_back(1e-6 * pairs[i].right_minus_left_ns);
    if (i > 0) interval_ms.push_back(1e-6 * (pairs[i].t_ns - pairs[i - 1].t_ns));
  }
  auto sd = [](const std::vector<double>& v) {
    double m = 0, m2 = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) m2 += (x - m) * (x - m) / v.size();
    return std::sqrt(m2);
  };
  for (double d : lr_ms) CHECK(std::abs(d) <= 3.8 + 1e-6);
  CHECK(sd(lr_ms) == Approx(3.8 / std::sqrt(3.0)).epsilon(0.3));
  // Intervals: differences of two frame jitters of +-5 ms around 100 ms.
  for (double d : interval_ms) CHECK(std::abs(d - 100) <= 10 + 1e-6);
  CHECK(sd(interval_ms) == Approx(std::sqrt(2.0) * 5 / std::sqrt(3.0)).epsilon(0.3));
  // Nav stamps minus the true times of the same samples: -9 ms +- 5 ms.
  const std::vector<NavSample> nav = s.LoadNav().samples();
  std::ifstream truth(dir / "s/truth/nav_truth.csv");
  std::string line;
  std::vector<double> nav_ms;
  for (size_t k = 0; std::getline(truth, line);) {
    if (line.empty() || line[0] == '#') continue;
    REQUIRE(k < nav.size());
    nav_ms.push_back(1e-6 * (nav[k++].t_ns - std::stoll(line.substr(0, line.find(',')))));
  }
  REQUIRE(nav_ms.size() == nav.size());
  double mean = 0;
  for (double d : nav_ms) {
    CHECK(std::abs(d + 9) <= 5 + 1e-6);
    mean += d / nav_ms.size();
  }
  CHECK(mean == Approx(-9).margin(4 * 5 / std::sqrt(3.0 * nav_ms.size())));
  CHECK(sd(nav_ms) == Approx(5 / std::sqrt(3.0)).epsilon(0.1));
  // Without the flag the same scenario has none of it; onshore scenarios refuse the flag.
  REQUIRE(test::RunCli(base + " --out " + (dir / "plain")).exit_code == 0);
  for (const auto& p : Session::Open(dir / "plain").Pairs()) CHECK(p.right_minus_left_ns == 0);
  const auto onshore =
      test::RunCli("simulate --preset onshore --frames 1 --realistic-errors --out " + (dir / "on"));
  CHECK(onshore.exit_code == 2);
  CHECK(onshore.output.find("onshore") != std::string::npos);
}
