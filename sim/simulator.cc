#include "sim/simulator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/navigation.h"
#include "core/session.h"
#include "core/version.h"
#include "sim/nav_noise.h"
#include "sim/parallel.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace stereocal::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;

uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

int64_t FrameNs(const Scenario& s, int i) {
  return s.timing.start_ns + static_cast<int64_t>(std::llround(s.FrameTime(i) * 1e9));
}

BoardTarget SessionBoard(const BoardSpec& b) {
  BoardTarget t;
  t.type = b.type;
  if (b.type == "chessboard") {
    t.cols = b.cols - 1;  // inner corners
    t.rows = b.rows - 1;
    t.square_m = b.square_m;
  } else {
    t.cols = b.cols;
    t.rows = b.rows;
    t.square_m = b.square_m;
    t.tag_spacing = b.tag_spacing;
    t.family = "tag36h11";
  }
  return t;
}

std::string Fmt(double v, int prec = 10) {
  std::ostringstream s;
  s << std::setprecision(prec) << v;
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw RuntimeFailure(path + ": cannot write");
}

// The boat's hull rectangles at its pose.
void AddBoat(const StaticScene& scene, const TargetSpec& t, const Rigid3& nav_from_boat, int id, std::vector<Rect>* out) {
  Material side;
  side.kind = Material::kTexture;
  side.texture = scene.hull_texture;
  side.texel_m = 0.02;
  Material top;
  top.kind = Material::kTexture;
  top.texture = scene.deck_texture;
  top.texel_m = 0.02;
  AddBoxFaces(nav_from_boat.translation, t.size_m, nav_from_boat.RotationMatrix(), side, top, true, t.seed, id, out);
  // Cabin on deck (a smaller box), so the boat is not a plain brick.
  const Eigen::Vector3d cabin_size(t.size_m.x() * 0.35, t.size_m.y() * 0.8, t.size_m.z() * 0.5);
  const Eigen::Vector3d cabin_center = nav_from_boat * Eigen::Vector3d(-t.size_m.x() * 0.1, 0, -0.5 * t.size_m.z() - 0.5 * cabin_size.z());
  AddBoxFaces(cabin_center, cabin_size, nav_from_boat.RotationMatrix(), side, top, true, t.seed + 1, id, out);
}

Rigid3 BoatPose(const TargetSpec& t, double time_s) { return t.trajectory.NavFromBody(time_s); }

}  // namespace

bool ProjectVisible(const CameraModel& cam, const Eigen::Vector3d& p, Eigen::Vector2d* q) {
  // The polynomial distortion folds back beyond its monotonic radius, so a point far outside the
  // field of view can "project" into the image; accept only projections that unproject back to
  // the same ray, and only inside the image.
  if (!cam.Project(p, q)) return false;
  Eigen::Vector3d v;
  if (!cam.Unproject(*q, &v)) return false;
  if ((v.normalized() - p.normalized()).norm() > 1e-6) return false;
  return q->x() >= 0 && q->y() >= 0 && q->x() <= cam.width - 1 && q->y() <= cam.height - 1;
}

void SimulateOptions::Check() const {
  if (out.empty()) throw InputError("--out: a session folder is required");
  if (frames == 0 || frames < -1) throw InputError("--frames: must be positive");
  if (threads < 0) throw InputError("--threads: must not be negative");
}

std::vector<Rigid3> GenerateBoardPoses(const Scenario& s, uint64_t seed) {
  const StereoRig rig = s.TrueRig();
  const OnshoreSpec& on = s.onshore;
  StaticScene dummy;
  const BoardGeometry g = MakeBoardGeometry(on.board, dummy);
  const Eigen::Vector3d center_board(0.5 * (g.min_x + g.max_x), 0.5 * (g.min_y + g.max_y), 0);
  const std::vector<Eigen::Vector3d> outline = {{g.min_x, g.min_y, 0}, {g.max_x, g.min_y, 0},
                                                {g.max_x, g.max_y, 0}, {g.min_x, g.max_y, 0},
                                                {center_board.x(), g.min_y, 0}, {center_board.x(), g.max_y, 0},
                                                {g.min_x, center_board.y(), 0}, {g.max_x, center_board.y(), 0}};
  const Rigid3 left_from_right = rig.right_from_left.Inverse();
  (void)left_from_right;
  std::mt19937_64 rng(Mix(seed * 7919 + 17));
  std::uniform_real_distribution<double> U(0, 1);
  const double W = rig.left.width, H = rig.left.height, m = on.margin_px;
  auto inside = [&](const CameraModel& cam, const Eigen::Vector3d& p) {
    Eigen::Vector2d q;
    if (!ProjectVisible(cam, p, &q)) return false;
    return q.x() >= m && q.y() >= m && q.x() <= cam.width - 1 - m && q.y() <= cam.height - 1 - m;
  };
  std::vector<Rigid3> poses;
  for (int i = 0; i < on.poses; ++i) {
    const int cell = i % 9;
    bool found = false;
    for (int attempt = 0; attempt < 20000 && !found; ++attempt) {
      // After many failures (near board too big for a corner cell) relax towards the centre.
      const double relax = std::min(1.0, attempt / 5000.0);
      const double cu = (cell % 3 + U(rng)) / 3.0, cv = (cell / 3 + U(rng)) / 3.0;
      const double u = (1 - relax) * cu * W + relax * (0.25 + 0.5 * U(rng)) * W;
      const double v = (1 - relax) * cv * H + relax * (0.25 + 0.5 * U(rng)) * H;
      const double dist = on.min_distance_m * std::pow(on.max_distance_m / on.min_distance_m, U(rng));
      Eigen::Vector3d ray;
      if (!rig.left.Unproject(Eigen::Vector2d(u, v), &ray)) continue;
      ray.normalize();
      // Facing the camera (board z along the ray), then tilted about a random in-plane axis and
      // rolled about its normal.
      const Eigen::Quaterniond face = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), ray);
      const double phi = 2 * M_PI * U(rng);
      const double tilt = on.max_tilt_deg * kDeg * std::sqrt(U(rng));
      const double roll = on.max_roll_deg * kDeg * (2 * U(rng) - 1);
      const Eigen::Quaterniond q =
          face * Eigen::Quaterniond(Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))) *
          Eigen::Quaterniond(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()));
      const Eigen::Vector3d t = dist * ray - (q * center_board);
      const Rigid3 cam0_from_board(q, t);
      bool ok = true;
      for (const auto& p : outline) {
        const Eigen::Vector3d pl = cam0_from_board * p;
        if (!inside(rig.left, pl) || !inside(rig.right, rig.right_from_left * pl)) {
          ok = false;
          break;
        }
      }
      // The printed side must face both cameras.
      const Eigen::Vector3d n_cam = q * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d c_left = cam0_from_board * center_board;
      const Eigen::Vector3d c_right_in_left = rig.right_from_left.Inverse().translation;
      if (ok && (n_cam.dot(c_left) <= 0 || n_cam.dot(c_left - c_right_in_left) <= 0)) ok = false;
      if (ok) {
        poses.push_back(cam0_from_board);
        found = true;
      }
    }
    if (!found) throw InputError(s.path + ": onshore: cannot place board pose " + std::to_string(i) +
                                 " inside both images (board too large for distance_m/margin_px?)");
  }
  return poses;
}

SimulateSummary Simulate(const Scenario& sc, const SimulateOptions& opt) {
  opt.Check();
  const auto t_setup = std::chrono::steady_clock::now();
  Scenario s = sc;
  if (opt.frames > 0) s.timing.frames = std::min(s.timing.frames, opt.frames);
  const bool onshore = s.kind == "onshore";
  const int n = s.timing.frames;
  const StereoRig rig = s.TrueRig();
  const Rigid3 left_from_right = rig.right_from_left.Inverse();
  const int threads = opt.threads > 0 ? opt.threads : std::max(1u, std::thread::hardware_concurrency());

  SessionInfo info;
  info.rig = s.rig.name;
  info.source = "stereocal simulate (" + s.name + ", seed " + std::to_string(opt.seed) + ", stereocal " +
                SoftwareVersion() + ")";
  info.width = s.rig.width;
  info.height = s.rig.height;
  info.baseline_m = s.rig.baseline_m;
  if (onshore) {
    info.target = SessionBoard(s.onshore.board);
  } else {
    info.body_from_cam0 = s.rig.body_from_cam0;
    for (const auto& t : s.targets) {
      TargetBoatSpec b;
      b.name = t.name;
      b.size_m = t.size_m;
      b.antenna_m = t.antenna_m;
      info.target_boats.push_back(b);
    }
  }
  // Target visibility (hull centre in both images): the statistics of the summary.
  SimulateSummary summary;
  summary.frames = n;
  std::vector<double> target_range(n, -1);
  if (!s.targets.empty()) {
    for (int i = 0; i < n; ++i) {
      const Rigid3 world_from_cam0 = s.ownship.NavFromBody(s.FrameTime(i)) * s.rig.body_from_cam0;
      const Eigen::Vector3d p = world_from_cam0.Inverse() * BoatPose(s.targets[0], s.FrameTime(i)).translation;
      Eigen::Vector2d q, qr;
      if (ProjectVisible(rig.left, p, &q) && ProjectVisible(rig.right, rig.right_from_left * p, &qr))
        target_range[i] = p.norm();
    }
  }
  auto finish_stats = [&] {
    double rmin = INFINITY, rmax = 0;
    for (double r : target_range)
      if (r >= 0) {
        ++summary.target_frames_in_view;
        rmin = std::min(rmin, r);
        rmax = std::max(rmax, r);
      }
    summary.target_min_range_m = std::isfinite(rmin) ? rmin : 0;
    summary.target_max_range_m = rmax;
  };
  finish_stats();
  if (opt.plan_only) {
    if (onshore) GenerateBoardPoses(s, opt.seed);
    return summary;
  }

  SessionWriter writer(opt.out, info, opt.force);
  const std::string truth = writer.TruthDir();
  std::filesystem::create_directories(truth + "/depth/cam0");
  if (s.write_right_depth) std::filesystem::create_directories(truth + "/depth/cam1");

  // Image paths (recorded in order for data.csv).
  std::vector<std::string> left_paths(n), right_paths(n);
  const int64_t right_delay_ns = static_cast<int64_t>(std::llround(s.timing.right_delay_ms * 1e6));
  for (int i = 0; i < n; ++i) {
    left_paths[i] = writer.AddImage(0, FrameNs(s, i));
    right_paths[i] = writer.AddImage(1, FrameNs(s, i) + right_delay_ns);
  }

  std::vector<Rigid3> board_poses;
  BoardGeometry board;
  auto scene = BuildStaticScene(s, threads);
  if (onshore) {
    board_poses = GenerateBoardPoses(s, opt.seed);
    board = MakeBoardGeometry(s.onshore.board, *scene);
  }

  // Per-camera rays, once per session.
  std::unique_ptr<CameraRays> rays[2];
  rays[0] = std::make_unique<CameraRays>(rig.left, s.image.supersample, threads);
  rays[1] = std::make_unique<CameraRays>(rig.right, s.image.supersample, threads);
  summary.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_setup).count();


  const auto t_render = std::chrono::steady_clock::now();
  std::atomic<int> done{0};
  std::mutex print_mutex;
  ParallelFor(n, threads, [&](int i) {
    const double time_s = s.FrameTime(i);
    const uint64_t frame_seed = Mix(Mix(opt.seed) ^ static_cast<uint64_t>(i));
    const Rigid3 world_from_body = s.ownship.NavFromBody(time_s);
    const Rigid3 world_from_cam0 = world_from_body * s.rig.body_from_cam0;
    const Rigid3 world_from_cam1 = world_from_cam0 * left_from_right;
    FrameScene fs;
    fs.fixed = scene.get();
    fs.time_s = time_s;
    fs.frame_seed = frame_seed;
    fs.glint_shift = Eigen::Vector2d(static_cast<double>(frame_seed % 100000) * 0.37,
                                     static_cast<double>((frame_seed >> 20) % 100000) * 0.53);
    for (size_t k = 0; k < s.targets.size(); ++k) {
      const Rigid3 nav_from_boat = BoatPose(s.targets[k], time_s);
      AddBoat(*scene, s.targets[k], nav_from_boat, static_cast<int>(k) + 1, &fs.moving);
    }
    if (onshore) {
      const Rigid3 world_from_board = world_from_cam0 * board_poses[i];
      Rect r = MakeRect(world_from_board * Eigen::Vector3d(board.min_x, board.min_y, 0),
                        world_from_board.rotation * Eigen::Vector3d::UnitX(),
                        world_from_board.rotation * Eigen::Vector3d::UnitY(), board.max_x - board.min_x,
                        board.max_y - board.min_y, board.material);
      r.light = 1.0f;
      r.object_id = 100;
      fs.moving.push_back(r);
    }
    const bool depth = s.depth_every > 0 && i % s.depth_every == 0;
    for (int cam = 0; cam < 2; ++cam) {
      const bool want_depth = depth && (cam == 0 || s.write_right_depth);
      RenderedView view = RenderView(fs, *rays[cam], cam == 0 ? world_from_cam0 : world_from_cam1, want_depth);
      const auto pixels = Expose(view, s.image, Mix(frame_seed ^ (0xca3ULL + cam)));
      WritePng(cam == 0 ? left_paths[i] : right_paths[i], view.width, view.height, pixels, s.image.png_compression);
      if (want_depth) {
        const int64_t ns = FrameNs(s, i) + (cam == 1 ? right_delay_ns : 0);
        WritePfm(truth + "/depth/cam" + std::to_string(cam) + "/" + std::to_string(ns) + ".pfm", view.width,
                 view.height, view.depth);
      }
    }
    const int d = ++done;
    if (opt.progress) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_render).count();
      std::lock_guard<std::mutex> lock(print_mutex);
      std::cerr << "\rsimulate: " << d << "/" << n << " pairs, " << std::fixed << std::setprecision(2)
                << d / std::max(el, 1e-9) << " pairs/s, ETA " << std::setprecision(0)
                << (n - d) * el / d << " s   " << std::flush;
      if (d == n) std::cerr << "\n";
    }
  });
  summary.render_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_render).count();
  summary.pairs_per_second = n / std::max(summary.render_seconds, 1e-9);

  // Truth cameras (the rig as it was in this session).
  WriteMrcalCameraModel(truth + "/left.cameramodel", rig.left, Rigid3(), true);
  WriteMrcalCameraModel(truth + "/right.cameramodel", rig.right, rig.right_from_left, true);

  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  const double t_begin = -s.timing.margin_s, t_end = s.FrameTime(n - 1) + s.timing.margin_s;
  if (!onshore) {
    // Own ship: true track and reported (with errors) at nav_rate_hz.
    ErrorGenerator pos_err(s.nav_position_error, Mix(opt.seed * 31 + 1));
    ErrorModel att_model = s.nav_attitude_error;
    att_model.gm_sigma *= kDeg;
    att_model.white *= kDeg;
    ErrorGenerator att_err(att_model, Mix(opt.seed * 31 + 2));
    const double dt = 1.0 / s.timing.nav_rate_hz;
    const Eigen::Vector3d std_ned = (s.nav_position_error.gm_sigma.array().square() +
                                     s.nav_position_error.white.array().square()).sqrt();
    std::vector<NavSample> nav;
    std::string truth_csv =
        "#timestamp [ns],lat [deg],lon [deg],alt [m],roll [rad],pitch [rad],yaw [rad],north [m],east [m],down [m]\n";
    const int64_t offset_ns = static_cast<int64_t>(std::llround(s.timing.nav_clock_offset_ms * 1e6));
    for (int k = 0;; ++k) {
      const double t = t_begin + k * dt;
      if (t > t_end + 1e-9) break;
      const Rigid3 nav_from_body = s.ownship.NavFromBody(t);
      const Eigen::Vector3d rpy = nav_from_body.RollPitchYaw();
      const int64_t t_ns = s.timing.start_ns + static_cast<int64_t>(std::llround(t * 1e9));
      double lat, lon, alt;
      ned.ToGeodetic(nav_from_body.translation, &lat, &lon, &alt);
      {
        std::ostringstream l;
        l << t_ns << std::setprecision(12) << "," << lat << "," << lon << "," << std::setprecision(9) << alt << ","
          << rpy[0] << "," << rpy[1] << "," << rpy[2] << "," << nav_from_body.translation[0] << ","
          << nav_from_body.translation[1] << "," << nav_from_body.translation[2] << "\n";
        truth_csv += l.str();
      }
      const Eigen::Vector3d pe = pos_err.Next(dt), ae = att_err.Next(dt);
      NavSample ns;
      ns.t_ns = t_ns + offset_ns;
      ned.ToGeodetic(nav_from_body.translation + pe, &ns.lat_deg, &ns.lon_deg, &ns.alt_m);
      ns.roll = rpy[0] + ae[0];
      ns.pitch = rpy[1] + ae[1];
      ns.yaw = std::remainder(rpy[2] + ae[2], 2 * M_PI);
      ns.std_north = std_ned[0];
      ns.std_east = std_ned[1];
      ns.std_down = std_ned[2];
      nav.push_back(ns);
    }
    writer.WriteNav(nav);
    WriteText(truth + "/nav_truth.csv", truth_csv);

    // Targets: antenna GNSS with the same error model.
    for (size_t k = 0; k < s.targets.size(); ++k) {
      const TargetSpec& tg = s.targets[k];
      ErrorGenerator terr(s.target_position_error, Mix(opt.seed * 31 + 10 + k));
      const double tdt = 1.0 / s.timing.target_rate_hz;
      const Eigen::Vector3d tstd = (s.target_position_error.gm_sigma.array().square() +
                                    s.target_position_error.white.array().square()).sqrt();
      std::vector<TargetSample> samples;
      std::string tcsv =
          "#timestamp [ns],lat [deg],lon [deg],alt [m],antenna north [m],antenna east [m],antenna down [m],"
          "hull north [m],hull east [m],hull down [m],roll [rad],pitch [rad],yaw [rad]\n";
      for (int j = 0;; ++j) {
        const double t = t_begin + j * tdt;
        if (t > t_end + 1e-9) break;
        const Rigid3 nav_from_boat = BoatPose(tg, t);
        const Eigen::Vector3d antenna = nav_from_boat * tg.antenna_m;
        const Eigen::Vector3d rpy = nav_from_boat.RollPitchYaw();
        const int64_t t_ns = s.timing.start_ns + static_cast<int64_t>(std::llround(t * 1e9));
        double lat, lon, alt;
        ned.ToGeodetic(antenna, &lat, &lon, &alt);
        std::ostringstream l;
        l << t_ns << std::setprecision(12) << "," << lat << "," << lon << "," << std::setprecision(9) << alt;
        for (int c = 0; c < 3; ++c) l << "," << antenna[c];
        for (int c = 0; c < 3; ++c) l << "," << nav_from_boat.translation[c];
        for (int c = 0; c < 3; ++c) l << "," << rpy[c];
        l << "\n";
        tcsv += l.str();
        TargetSample ts;
        ts.t_ns = t_ns + offset_ns;
        ned.ToGeodetic(antenna + terr.Next(tdt), &ts.lat_deg, &ts.lon_deg, &ts.alt_m);
        ts.std_h = std::hypot(tstd[0], tstd[1]) / std::sqrt(2.0);
        ts.std_v = tstd[2];
        samples.push_back(ts);
      }
      writer.WriteTarget(tg.name, samples);
      WriteText(truth + "/" + tg.name + "_truth.csv", tcsv);
    }

    // AprilTag boards with known corner positions.
    if (!s.tag_boards.empty()) {
      std::vector<TagBoard> tags;
      std::string tcsv = "#id,corner,north [m],east [m],down [m]\n";
      for (const auto& tb : s.tag_boards) {
        const Rect* rect = nullptr;
        for (const auto& r : scene->rects)
          if (r.material.kind == Material::kTagGrid && r.material.u0 == tb.first_id &&
              (r.sphere_center - tb.center_ned_m).norm() < 1e-6)
            rect = &r;
        if (!rect) throw RuntimeFailure("tag board rectangle missing");
        const auto order = TagCornerOrder(tb.tag_size_m);
        for (int r = 0; r < tb.rows; ++r)
          for (int c = 0; c < tb.cols; ++c) {
            TagBoard t;
            t.id = tb.first_id + r * tb.cols + c;
            t.size_m = tb.tag_size_m;
            for (int j = 0; j < 4; ++j) {
              const double a = tb.gap_m + c * (tb.tag_size_m + tb.gap_m) + order[j].x();
              const double b = tb.gap_m + r * (tb.tag_size_m + tb.gap_m) + order[j].y();
              const Eigen::Vector3d p = rect->origin + a * rect->u_axis + b * rect->v_axis;
              ned.ToGeodetic(p, &t.corners[j][0], &t.corners[j][1], &t.corners[j][2]);
              tcsv += std::to_string(t.id) + "," + std::to_string(j) + "," + Fmt(p.x(), 12) + "," + Fmt(p.y(), 12) +
                      "," + Fmt(p.z(), 12) + "\n";
            }
            tags.push_back(t);
          }
      }
      writer.WriteTags(tags);
      WriteText(truth + "/tags_ned.csv", tcsv);
    }
  } else {
    // Onshore: board poses and geometry.
    std::string csv = "#timestamp [ns],rx,ry,rz,tx [m],ty [m],tz [m]   (cam0_from_board, mrcal rt)\n";
    for (int i = 0; i < n; ++i) {
      double rt[6];
      board_poses[i].ToRt(rt);
      csv += std::to_string(FrameNs(s, i));
      for (double v : rt) csv += "," + Fmt(v, 17);
      csv += "\n";
    }
    WriteText(truth + "/board_poses.csv", csv);
    std::ostringstream y;
    const BoardSpec& b = s.onshore.board;
    y << "# Board frame: origin at the first inner corner (chessboard) or at the top-left corner of\n"
         "# tag 0's black square (apriltag-grid); x right, y down, z into the board.\n"
      << "type: " << b.type << "\n"
      << "cols: " << (b.type == "chessboard" ? b.cols - 1 : b.cols) << "\n"
      << "rows: " << (b.type == "chessboard" ? b.rows - 1 : b.rows) << "\n"
      << "square_m: " << Fmt(b.square_m, 17) << "\n"
      << "tag_spacing: " << Fmt(b.tag_spacing, 17) << "\n"
      << "first_id: " << b.first_id << "\n"
      << "extent_m: [" << Fmt(board.min_x, 17) << ", " << Fmt(board.min_y, 17) << ", " << Fmt(board.max_x, 17) << ", "
      << Fmt(board.max_y, 17) << "]\n"
      << "points_m:\n";
    for (const auto& p : board.points) y << "  - [" << Fmt(p.x(), 17) << ", " << Fmt(p.y(), 17) << ", 0]\n";
    WriteText(truth + "/board.yaml", y.str());
  }


  std::ostringstream info_yaml;
  info_yaml << "scenario: " << std::filesystem::absolute(s.path).string() << "\n"
            << "name: " << s.name << "\n"
            << "kind: " << s.kind << "\n"
            << "seed: " << opt.seed << "\n"
            << "frames: " << n << "\n"
            << "frame_rate_hz: " << Fmt(s.timing.frame_rate_hz) << "\n"
            << "origin: {lat_deg: " << Fmt(s.origin_lat_deg, 12) << ", lon_deg: " << Fmt(s.origin_lon_deg, 12)
            << ", alt_m: " << Fmt(s.origin_alt_m) << "}\n"
            << "supersample: " << s.image.supersample << "\n"
            << "software: " << SoftwareVersion() << " (" << SoftwareGit() << ")\n";
  if (!onshore) {
    const Rigid3& m = s.rig.body_from_cam0;
    const Eigen::Vector3d rpy = m.RollPitchYaw() / kDeg;
    info_yaml << "body_from_cam0: {t_m: [" << Fmt(m.translation[0]) << ", " << Fmt(m.translation[1]) << ", "
              << Fmt(m.translation[2]) << "], rpy_deg: [" << Fmt(rpy[0]) << ", " << Fmt(rpy[1]) << ", "
              << Fmt(rpy[2]) << "]}\n"
              << "target0_frames_in_view: " << summary.target_frames_in_view << "\n"
              << "target0_range_m: [" << Fmt(summary.target_min_range_m, 5) << ", "
              << Fmt(summary.target_max_range_m, 5) << "]\n";
  }
  WriteText(truth + "/sim_info.yaml", info_yaml.str());
  writer.Finish();
  return summary;
}

}  // namespace stereocal::sim
