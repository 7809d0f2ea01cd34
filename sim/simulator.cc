#include "sim/simulator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <random>
#include <sstream>

#include "core/calibration_io.h"
#include "core/error.h"
#include "core/navigation.h"
#include "core/parallel.h"
#include "core/pfm.h"
#include "core/session.h"
#include "core/timer.h"
#include "core/version.h"
#include "sim/nav_noise.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/simulator_internal.h"

namespace stereocal::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
// The cabin on deck as fractions of the hull box (length, width, height; shifted aft), so that a
// boat is not a plain brick.
constexpr double kCabinLength = 0.35, kCabinWidth = 0.8, kCabinHeight = 0.5, kCabinAft = 0.1;
// Object id of the onshore board (boats are 1, 2, ...; static scenery 0).
constexpr int kBoardObjectId = 100;
// ProjectVisible: a projection is genuine when it unprojects to the same unit ray within this.
constexpr double kRoundTripTolerance = 1e-6;
// Board poses: tries per pose; after kRelaxAttempts tries the centres drift towards the image
// centre (a near board may not fit a corner cell).
constexpr int kBoardPoseAttempts = 20000;
constexpr double kRelaxAttempts = 5000.0;
// Board centres are spread over a kPoseGrid x kPoseGrid grid of the image; relaxed centres fall
// in the central half of it.
constexpr int kPoseGrid = 3;
constexpr double kCentralBegin = 0.25, kCentralWidth = 0.5;
// A tag board's rectangle is the one whose centre lies within this of the board's centre.
constexpr double kSameCentreM = 1e-6;
// Sample times t_begin + k dt past the end by less than this are still inside (round-off).
constexpr double kTimeSlackS = 1e-9;
// Rates divide by elapsed times that can round to zero.
constexpr double kMinElapsedS = 1e-9;
// Random streams derived from the session seed, one per purpose, so that changing the draws of
// one never changes another's numbers.
constexpr uint64_t kBoardPoseMul = 7919, kBoardPoseAdd = 17;
constexpr uint64_t kNavStreamMul = 31, kNavPositionStream = 1, kNavAttitudeStream = 2,
                   kNavStepStream = 3, kNavStampStream = 4, kFrameJitterStream = 5,
                   kRightStampJitterStream = 6, kRightExposureJitterStream = 7,
                   kTargetStreamBase = 10;
constexpr uint64_t kReadNoiseStream = 0xca3;
// Sun glints move every frame by a seed-derived offset (metres) of up to ~kGlintShiftModulo x
// kGlintShiftScale.
constexpr uint64_t kGlintShiftModulo = 100000;
constexpr double kGlintShiftScaleNorth = 0.37, kGlintShiftScaleEast = 0.53;
constexpr int kGlintShiftBits = 20;

uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t FrameSeed(uint64_t seed, int i) { return Mix(Mix(seed) ^ static_cast<uint64_t>(i)); }
uint64_t NavErrorSeed(uint64_t seed, uint64_t stream) { return Mix(seed * kNavStreamMul + stream); }

// Session time (ns) of scenario time t_s.
int64_t SessionNs(const Scenario& s, double t_s) {
  return s.timing.start_ns + static_cast<int64_t>(std::llround(t_s * 1e9));
}
int64_t FrameNs(const Scenario& s, int i) { return SessionNs(s, s.FrameTime(i)); }
int64_t MsToNs(double ms) { return static_cast<int64_t>(std::llround(ms * 1e6)); }
// Draw i of a per-frame jitter (TimingDraws, seconds); 0 when that jitter is off.
double JitterS(const std::vector<double>& draws_s, int i) {
  return draws_s.empty() ? 0.0 : draws_s[static_cast<size_t>(i)];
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

Material TextureMaterial(const MipTexture* texture, double texel_m) {
  Material m;
  m.kind = Material::kTexture;
  m.texture = texture;
  m.texel_m = texel_m;
  return m;
}

// The boat's hull rectangles at its pose.
void AddBoat(const StaticScene& scene, const TargetSpec& t, const Rigid3& nav_from_boat, int id,
             std::vector<Rect>* out) {
  const Material side = TextureMaterial(scene.hull_texture, kBoatTexelM);
  const Material top = TextureMaterial(scene.deck_texture, kBoatTexelM);
  AddBoxFaces(nav_from_boat.translation, t.size_m, nav_from_boat.RotationMatrix(), side, top, true,
              t.seed, id, out);
  const Eigen::Vector3d cabin_size(t.size_m.x() * kCabinLength, t.size_m.y() * kCabinWidth,
                                   t.size_m.z() * kCabinHeight);
  const Eigen::Vector3d cabin_center =
      nav_from_boat *
      Eigen::Vector3d(-t.size_m.x() * kCabinAft, 0, -0.5 * t.size_m.z() - 0.5 * cabin_size.z());
  AddBoxFaces(cabin_center, cabin_size, nav_from_boat.RotationMatrix(), side, top, true, t.seed + 1,
              id, out);
}

Rigid3 BoatPose(const TargetSpec& t, double time_s) { return t.trajectory.NavFromBody(time_s); }

// The onshore board's rectangle in the world at pose world_from_board.
Rect BoardRect(const BoardGeometry& board, const Rigid3& world_from_board) {
  Rect r = MakeRect(world_from_board * Eigen::Vector3d(board.min_x, board.min_y, 0),
                    world_from_board.rotation * Eigen::Vector3d::UnitX(),
                    world_from_board.rotation * Eigen::Vector3d::UnitY(), board.max_x - board.min_x,
                    board.max_y - board.min_y, board.material);
  r.light = 1.0f;
  r.object_id = kBoardObjectId;
  return r;
}

// Board outline points (corners and edge midpoints, incl. the white border) that must be in view.
std::vector<Eigen::Vector3d> BoardOutline(const BoardGeometry& g, const Eigen::Vector3d& center) {
  return {{g.min_x, g.min_y, 0},    {g.max_x, g.min_y, 0},    {g.max_x, g.max_y, 0},
          {g.min_x, g.max_y, 0},    {center.x(), g.min_y, 0}, {center.x(), g.max_y, 0},
          {g.min_x, center.y(), 0}, {g.max_x, center.y(), 0}};
}

// Every outline point `margin_px` inside both images, and the printed side (board z axis,
// `normal_cam` in cam0) facing both cameras.
bool BoardPoseFits(const StereoRig& rig, const Rigid3& cam0_from_board,
                   const Eigen::Vector3d& normal_cam, const std::vector<Eigen::Vector3d>& outline,
                   const Eigen::Vector3d& center_board, double margin_px) {
  auto inside = [&](const CameraModel& cam, const Eigen::Vector3d& p) {
    Eigen::Vector2d q;
    if (!ProjectVisible(cam, p, &q)) return false;
    return q.x() >= margin_px && q.y() >= margin_px && q.x() <= cam.width - 1 - margin_px &&
           q.y() <= cam.height - 1 - margin_px;
  };
  for (const auto& p : outline) {
    const Eigen::Vector3d pl = cam0_from_board * p;
    if (!inside(rig.left, pl) || !inside(rig.right, rig.right_from_left * pl)) return false;
  }
  const Eigen::Vector3d c_left = cam0_from_board * center_board;
  const Eigen::Vector3d c_right_in_left = rig.right_from_left.Inverse().translation;
  return normal_cam.dot(c_left) > 0 && normal_cam.dot(c_left - c_right_in_left) > 0;
}

}  // namespace

bool ProjectVisible(const CameraModel& cam, const Eigen::Vector3d& p, Eigen::Vector2d* q) {
  // The polynomial distortion folds back beyond its monotonic radius, so a point far outside the
  // field of view can "project" into the image; accept only projections that unproject back to
  // the same ray, and only inside the image.
  if (!cam.Project(p, q)) return false;
  Eigen::Vector3d v;
  if (!cam.Unproject(*q, &v)) return false;
  if ((v.normalized() - p.normalized()).norm() > kRoundTripTolerance) return false;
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
  const StaticScene no_textures;  // only the board's extent is needed here
  const BoardGeometry g = MakeBoardGeometry(on.board, no_textures);
  const Eigen::Vector3d center_board(0.5 * (g.min_x + g.max_x), 0.5 * (g.min_y + g.max_y), 0);
  const std::vector<Eigen::Vector3d> outline = BoardOutline(g, center_board);
  std::mt19937_64 rng(Mix(seed * kBoardPoseMul + kBoardPoseAdd));
  std::uniform_real_distribution<double> U(0, 1);
  const double W = rig.left.width, H = rig.left.height;
  std::vector<Rigid3> poses;
  for (int i = 0; i < on.poses; ++i) {
    const int cell = i % (kPoseGrid * kPoseGrid);
    bool found = false;
    for (int attempt = 0; attempt < kBoardPoseAttempts && !found; ++attempt) {
      const double relax = std::min(1.0, attempt / kRelaxAttempts);
      const int row = cell / kPoseGrid, col = cell % kPoseGrid;
      const double cu = (col + U(rng)) / kPoseGrid;
      const double cv = (row + U(rng)) / kPoseGrid;
      const double u = (1 - relax) * cu * W + relax * (kCentralBegin + kCentralWidth * U(rng)) * W;
      const double v = (1 - relax) * cv * H + relax * (kCentralBegin + kCentralWidth * U(rng)) * H;
      const double dist =
          on.min_distance_m * std::pow(on.max_distance_m / on.min_distance_m, U(rng));
      Eigen::Vector3d ray;
      if (!rig.left.Unproject(Eigen::Vector2d(u, v), &ray)) continue;
      ray.normalize();
      // Facing the camera (board z along the ray), then tilted about a random in-plane axis and
      // rolled about its normal.
      const Eigen::Quaterniond face =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), ray);
      const double phi = 2 * M_PI * U(rng);
      const double tilt = on.max_tilt_deg * kDeg * std::sqrt(U(rng));
      const double roll = on.max_roll_deg * kDeg * (2 * U(rng) - 1);
      const Eigen::Quaterniond q =
          face *
          Eigen::Quaterniond(
              Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))) *
          Eigen::Quaterniond(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()));
      const Rigid3 cam0_from_board(q, dist * ray - (q * center_board));
      if (BoardPoseFits(rig, cam0_from_board, q * Eigen::Vector3d::UnitZ(), outline, center_board,
                        on.margin_px)) {
        poses.push_back(cam0_from_board);
        found = true;
      }
    }
    if (!found)
      throw InputError(s.path + ": onshore: cannot place board pose " + std::to_string(i) +
                       " inside both images (board too large for distance_m/margin_px?)");
  }
  return poses;
}

namespace internal {

SessionInfo MakeSessionInfo(const Scenario& s, uint64_t seed) {
  SessionInfo info;
  info.rig = s.rig.name;
  info.source = "stereocal simulate (" + s.name + ", seed " + std::to_string(seed) +
                ", stereocal " + SoftwareVersion() + ")";
  info.width = s.rig.width;
  info.height = s.rig.height;
  info.baseline_m = s.rig.baseline_m;
  if (s.kind == "onshore") {
    info.target = SessionBoard(s.onshore.board);
    return info;
  }
  info.body_from_cam0 = s.rig.body_from_cam0;
  // Jittered right stamps pair only within the default tolerance plus the jitter.
  if (s.timing.right_stamp_jitter_ms > 0)
    info.pair_tolerance_ms = kDefaultPairToleranceMs + std::abs(s.timing.right_delay_ms) +
                             s.timing.right_stamp_jitter_ms;
  for (const auto& t : s.targets) {
    TargetBoatSpec b;
    b.name = t.name;
    b.size_m = t.size_m;
    b.antenna_m = t.antenna_m;
    info.target_boats.push_back(b);
  }
  return info;
}

std::vector<double> TargetRanges(const Scenario& s, const StereoRig& rig) {
  std::vector<double> range(s.timing.frames, -1);
  if (s.targets.empty()) return range;
  for (int i = 0; i < s.timing.frames; ++i) {
    const Rigid3 world_from_cam0 = s.ownship.NavFromBody(s.FrameTime(i)) * s.rig.body_from_cam0;
    const Eigen::Vector3d p =
        world_from_cam0.Inverse() * BoatPose(s.targets[0], s.FrameTime(i)).translation;
    Eigen::Vector2d q, qr;
    if (ProjectVisible(rig.left, p, &q) && ProjectVisible(rig.right, rig.right_from_left * p, &qr))
      range[i] = p.norm();
  }
  return range;
}

std::vector<double> SampleTimes(double begin_s, double end_s, double rate_hz) {
  const double dt = 1.0 / rate_hz;
  std::vector<double> times;
  for (int k = 0;; ++k) {
    const double t = begin_s + k * dt;
    if (t > end_s + kTimeSlackS) break;
    times.push_back(t);
  }
  return times;
}

void DrawTimingJitter(Scenario* s, uint64_t seed) {
  const TimingSpec& t = s->timing;
  TimingDraws& d = s->timing_draws;
  d.frame_s =
      UniformJitter(t.frames, 1e-3 * t.frame_jitter_ms, NavErrorSeed(seed, kFrameJitterStream));
  d.right_stamp_s = UniformJitter(t.frames, 1e-3 * t.right_stamp_jitter_ms,
                                  NavErrorSeed(seed, kRightStampJitterStream));
  d.right_exposure_s = UniformJitter(t.frames, 1e-3 * t.right_exposure_jitter_ms,
                                     NavErrorSeed(seed, kRightExposureJitterStream));
}

std::vector<NavSample> ReportedNav(const Scenario& s, uint64_t seed, const LocalNed& ned,
                                   const std::vector<double>& times) {
  ErrorGenerator pos_err(s.nav_position_error, NavErrorSeed(seed, kNavPositionStream));
  ErrorModel att_model = s.nav_attitude_error;
  att_model.gm_sigma *= kDeg;
  att_model.white *= kDeg;
  ErrorGenerator att_err(att_model, NavErrorSeed(seed, kNavAttitudeStream));
  const double dt = 1.0 / s.timing.nav_rate_hz;
  const Eigen::Vector3d std_ned =
      (s.nav_position_error.gm_sigma.array().square() + s.nav_position_error.white.array().square())
          .sqrt();
  const int64_t offset_ns = MsToNs(s.timing.nav_clock_offset_ms);
  const double t0 = times.empty() ? 0.0 : times.front();
  NavSystematicError systematic(s.nav_systematics, NavErrorSeed(seed, kNavStepStream),
                                NavErrorSeed(seed, kNavStampStream), s.ownship.NavFromBody(t0), t0);
  std::vector<NavSample> nav;
  for (double t : times) {
    const Rigid3 nav_from_body = systematic.Apply(t, s.ownship.NavFromBody(t));
    const Eigen::Vector3d rpy = nav_from_body.RollPitchYaw();
    const Eigen::Vector3d pe = pos_err.Next(dt), ae = att_err.Next(dt);
    NavSample ns;
    ns.t_ns = SessionNs(s, t + systematic.NextStampJitterS()) + offset_ns;
    ned.ToGeodetic(nav_from_body.translation + pe, &ns.lat_deg, &ns.lon_deg, &ns.alt_m);
    ns.roll = rpy[0] + ae[0];
    ns.pitch = rpy[1] + ae[1];
    ns.yaw = std::remainder(rpy[2] + ae[2], 2 * M_PI);
    ns.std_north = std_ned[0];
    ns.std_east = std_ned[1];
    ns.std_down = std_ned[2];
    nav.push_back(ns);
  }
  return nav;
}

RenderSetup PrepareRendering(const Scenario& s, const StereoRig& rig, uint64_t seed, int threads) {
  RenderSetup setup;
  setup.scene = BuildStaticScene(s, threads);
  if (s.kind == "onshore") {
    setup.board_poses = GenerateBoardPoses(s, seed);
    setup.board = MakeBoardGeometry(s.onshore.board, *setup.scene);
  }
  // Per-camera rays, once per session.
  setup.rays[0] = std::make_unique<CameraRays>(rig.left, s.image.supersample, threads);
  setup.rays[1] = std::make_unique<CameraRays>(rig.right, s.image.supersample, threads,
                                               s.image.right_vertical_saddle);
  setup.left_from_right = rig.right_from_left.Inverse();
  return setup;
}

FrameScene MakeFrameScene(const Scenario& s, const RenderSetup& setup, int i, uint64_t frame_seed,
                          const Rigid3& world_from_cam0) {
  const double time_s = s.FrameTime(i);
  FrameScene fs;
  fs.fixed = setup.scene.get();
  fs.time_s = time_s;
  fs.frame_seed = frame_seed;
  fs.glint_shift =
      Eigen::Vector2d(static_cast<double>(frame_seed % kGlintShiftModulo) * kGlintShiftScaleNorth,
                      static_cast<double>((frame_seed >> kGlintShiftBits) % kGlintShiftModulo) *
                          kGlintShiftScaleEast);
  for (size_t k = 0; k < s.targets.size(); ++k) {
    AddBoat(*setup.scene, s.targets[k], BoatPose(s.targets[k], time_s), static_cast<int>(k) + 1,
            &fs.moving);
  }
  if (s.kind == "onshore")
    fs.moving.push_back(BoardRect(setup.board, world_from_cam0 * setup.board_poses[i]));
  return fs;
}

}  // namespace internal

namespace {

using internal::RenderSetup;

// Where each frame's images go (recorded in order for data.csv).
struct FrameFiles {
  std::vector<std::string> left, right;
  std::vector<int64_t> right_ns;  // cam1's stamps
  std::string truth;              // SESSION/truth
};

FrameFiles AddFrames(const Scenario& s, SessionWriter* writer) {
  FrameFiles files;
  files.truth = writer->TruthDir();
  std::filesystem::create_directories(files.truth + "/depth/cam0");
  if (s.write_right_depth) std::filesystem::create_directories(files.truth + "/depth/cam1");
  const int n = s.timing.frames;
  files.left.resize(n);
  files.right.resize(n);
  files.right_ns.resize(n);
  const int64_t right_delay_ns = MsToNs(s.timing.right_delay_ms);
  for (int i = 0; i < n; ++i) {
    files.left[i] = writer->AddImage(0, FrameNs(s, i));
    files.right_ns[i] =
        FrameNs(s, i) + right_delay_ns +
        static_cast<int64_t>(std::llround(JitterS(s.timing_draws.right_stamp_s, i) * 1e9));
    files.right[i] = writer->AddImage(1, files.right_ns[i]);
  }
  return files;
}

// Renders, exposes and writes frame i of both cameras, and its truth depth maps when due.
void RenderFrame(const Scenario& s, const RenderSetup& setup, const FrameFiles& files,
                 uint64_t seed, int i) {
  const uint64_t frame_seed = FrameSeed(seed, i);
  const Rigid3 world_from_cam0 = s.ownship.NavFromBody(s.FrameTime(i)) * s.rig.body_from_cam0;
  // An unsynchronised right camera sees the scene from where the boat is when it exposes.
  const double right_exposure_s = s.FrameTime(i) + 1e-3 * s.timing.right_exposure_delay_ms +
                                  JitterS(s.timing_draws.right_exposure_s, i);
  const Rigid3 world_from_cam1 =
      s.ownship.NavFromBody(right_exposure_s) * s.rig.body_from_cam0 * setup.left_from_right;
  const FrameScene fs = internal::MakeFrameScene(s, setup, i, frame_seed, world_from_cam0);
  const bool depth = s.depth_every > 0 && i % s.depth_every == 0;
  for (int cam = 0; cam < 2; ++cam) {
    const bool want_depth = depth && (cam == 0 || s.write_right_depth);
    const RenderedView view =
        RenderView(fs, *setup.rays[cam], cam == 0 ? world_from_cam0 : world_from_cam1, want_depth);
    const auto pixels = Expose(view, s.image, Mix(frame_seed ^ (kReadNoiseStream + cam)));
    WritePng(cam == 0 ? files.left[i] : files.right[i], view.width, view.height, pixels,
             s.image.png_compression);
    if (want_depth) {
      const int64_t ns = cam == 1 ? files.right_ns[i] : FrameNs(s, i);
      WritePfm(files.truth + "/depth/cam" + std::to_string(cam) + "/" + std::to_string(ns) + ".pfm",
               view.width, view.height, view.depth);
    }
  }
}

// "simulate: done/total pairs, rate, ETA" on stderr, from whichever thread finished a frame.
class RenderProgress {
 public:
  RenderProgress(int total, bool enabled) : total_(total), enabled_(enabled) {}
  void FrameDone() {
    const int d = ++done_;
    if (!enabled_) return;
    const double el = watch_.Seconds();
    std::lock_guard<std::mutex> lock(mutex_);
    std::cerr << "\rsimulate: " << d << "/" << total_ << " pairs, " << std::fixed
              << std::setprecision(2) << d / std::max(el, kMinElapsedS) << " pairs/s, ETA "
              << std::setprecision(0) << (total_ - d) * el / d << " s   " << std::flush;
    if (d == total_) std::cerr << "\n";
  }

 private:
  const int total_;
  const bool enabled_;
  const Stopwatch watch_;
  std::atomic<int> done_{0};
  std::mutex mutex_;
};

// Renders every frame on `threads` threads; returns the seconds it took.
double RenderFrames(const Scenario& s, const RenderSetup& setup, const FrameFiles& files,
                    const SimulateOptions& opt, int threads) {
  const Stopwatch watch;
  RenderProgress progress(s.timing.frames, opt.progress);
  ParallelFor(s.timing.frames, threads, [&](int i) {
    RenderFrame(s, setup, files, opt.seed, i);
    progress.FrameDone();
  });
  return watch.Seconds();
}

// Truth cameras (the rig as it was in this session).
void WriteTruthCameras(const std::string& truth, const StereoRig& rig) {
  WriteMrcalCameraModel(truth + "/left.cameramodel", rig.left, Rigid3(), true);
  WriteMrcalCameraModel(truth + "/right.cameramodel", rig.right, rig.right_from_left, true);
}

// Truth and reported tracks are written over the frames plus margin_s on both sides.
struct TrackSpan {
  double begin_s, end_s;
};
TrackSpan TrackSpanOf(const Scenario& s) {
  return {-s.timing.margin_s, s.FrameTime(s.timing.frames - 1) + s.timing.margin_s};
}

std::string TruthLine(int64_t t_ns, double lat, double lon, double alt) {
  std::ostringstream l;
  l << t_ns << std::setprecision(12) << "," << lat << "," << lon << "," << std::setprecision(9)
    << alt;
  return l.str();
}

// Own ship: true track (truth/nav_truth.csv) and reported with errors (nav0/data.csv).
void WriteOwnshipNav(const Scenario& s, uint64_t seed, const LocalNed& ned, SessionWriter* writer,
                     const std::string& truth) {
  const TrackSpan span = TrackSpanOf(s);
  const std::vector<double> times =
      internal::SampleTimes(span.begin_s, span.end_s, s.timing.nav_rate_hz);
  std::string csv =
      "#timestamp [ns],lat [deg],lon [deg],alt [m],roll [rad],pitch [rad],yaw [rad],north [m],east "
      "[m],down [m]\n";
  for (double t : times) {
    const Rigid3 nav_from_body = s.ownship.NavFromBody(t);
    const Eigen::Vector3d rpy = nav_from_body.RollPitchYaw();
    double lat, lon, alt;
    ned.ToGeodetic(nav_from_body.translation, &lat, &lon, &alt);
    std::ostringstream l;
    l << TruthLine(SessionNs(s, t), lat, lon, alt) << std::setprecision(9);
    for (int c = 0; c < 3; ++c) l << "," << rpy[c];
    for (int c = 0; c < 3; ++c) l << "," << nav_from_body.translation[c];
    csv += l.str() + "\n";
  }
  writer->WriteNav(internal::ReportedNav(s, seed, ned, times));
  WriteText(truth + "/nav_truth.csv", csv);
}

// Target k: antenna GNSS with the target error model (targetK/data.csv) and its truth.
void WriteTargetTrack(const Scenario& s, size_t k, uint64_t seed, const LocalNed& ned,
                      SessionWriter* writer, const std::string& truth) {
  const TargetSpec& tg = s.targets[k];
  ErrorGenerator terr(s.target_position_error, NavErrorSeed(seed, kTargetStreamBase + k));
  const double tdt = 1.0 / s.timing.target_rate_hz;
  const Eigen::Vector3d tstd = (s.target_position_error.gm_sigma.array().square() +
                                s.target_position_error.white.array().square())
                                   .sqrt();
  const int64_t offset_ns = MsToNs(s.timing.nav_clock_offset_ms);
  const TrackSpan span = TrackSpanOf(s);
  std::vector<TargetSample> samples;
  std::string csv =
      "#timestamp [ns],lat [deg],lon [deg],alt [m],antenna north [m],antenna east [m],antenna down "
      "[m],"
      "hull north [m],hull east [m],hull down [m],roll [rad],pitch [rad],yaw [rad]\n";
  for (double t : internal::SampleTimes(span.begin_s, span.end_s, s.timing.target_rate_hz)) {
    const Rigid3 nav_from_boat = BoatPose(tg, t);
    const Eigen::Vector3d antenna = nav_from_boat * tg.antenna_m;
    const Eigen::Vector3d rpy = nav_from_boat.RollPitchYaw();
    const int64_t t_ns = SessionNs(s, t);
    double lat, lon, alt;
    ned.ToGeodetic(antenna, &lat, &lon, &alt);
    std::ostringstream l;
    l << TruthLine(t_ns, lat, lon, alt) << std::setprecision(9);
    for (int c = 0; c < 3; ++c) l << "," << antenna[c];
    for (int c = 0; c < 3; ++c) l << "," << nav_from_boat.translation[c];
    for (int c = 0; c < 3; ++c) l << "," << rpy[c];
    csv += l.str() + "\n";
    TargetSample ts;
    ts.t_ns = t_ns + offset_ns;
    ned.ToGeodetic(antenna + terr.Next(tdt), &ts.lat_deg, &ts.lon_deg, &ts.alt_m);
    ts.std_h = std::hypot(tstd[0], tstd[1]) / std::sqrt(2.0);
    ts.std_v = tstd[2];
    samples.push_back(ts);
  }
  writer->WriteTarget(tg.name, samples);
  WriteText(truth + "/" + tg.name + "_truth.csv", csv);
}

// The static rectangle BuildStaticScene made for tag board `tb`.
const Rect& TagBoardRect(const StaticScene& scene, const TagBoardSpec& tb) {
  const Rect* rect = nullptr;
  for (const auto& r : scene.rects)
    if (r.material.kind == Material::kTagGrid && r.material.u0 == tb.first_id &&
        (r.sphere_center - tb.center_ned_m).norm() < kSameCentreM)
      rect = &r;
  if (!rect) throw RuntimeFailure("tag board rectangle missing");
  return *rect;
}

// AprilTag boards with known corner positions: tags.csv (geodetic) and truth/tags_ned.csv.
void WriteTagBoards(const Scenario& s, const StaticScene& scene, const LocalNed& ned,
                    SessionWriter* writer, const std::string& truth) {
  std::vector<TagBoard> tags;
  std::string csv = "#id,corner,north [m],east [m],down [m]\n";
  for (const auto& tb : s.tag_boards) {
    const Rect& rect = TagBoardRect(scene, tb);
    const auto order = TagCornerOrder(tb.tag_size_m);
    for (int r = 0; r < tb.rows; ++r)
      for (int c = 0; c < tb.cols; ++c) {
        TagBoard t;
        t.id = tb.first_id + r * tb.cols + c;
        t.size_m = tb.tag_size_m;
        for (int j = 0; j < 4; ++j) {
          const double a = tb.gap_m + c * (tb.tag_size_m + tb.gap_m) + order[j].x();
          const double b = tb.gap_m + r * (tb.tag_size_m + tb.gap_m) + order[j].y();
          const Eigen::Vector3d p = rect.origin + a * rect.u_axis + b * rect.v_axis;
          ned.ToGeodetic(p, &t.corners[j][0], &t.corners[j][1], &t.corners[j][2]);
          csv += std::to_string(t.id) + "," + std::to_string(j) + "," + Fmt(p.x(), 12) + "," +
                 Fmt(p.y(), 12) + "," + Fmt(p.z(), 12) + "\n";
        }
        tags.push_back(t);
      }
  }
  writer->WriteTags(tags);
  WriteText(truth + "/tags_ned.csv", csv);
}

// Sea sessions: own-ship nav, target tracks, tag boards, each with its truth.
void WriteSeaTracks(const Scenario& s, uint64_t seed, const StaticScene& scene,
                    SessionWriter* writer, const std::string& truth) {
  const LocalNed ned(s.origin_lat_deg, s.origin_lon_deg, s.origin_alt_m);
  WriteOwnshipNav(s, seed, ned, writer, truth);
  for (size_t k = 0; k < s.targets.size(); ++k) WriteTargetTrack(s, k, seed, ned, writer, truth);
  if (!s.tag_boards.empty()) WriteTagBoards(s, scene, ned, writer, truth);
}

// Onshore sessions: truth/board_poses.csv (cam0_from_board per frame) and truth/board.yaml.
void WriteBoardTruth(const Scenario& s, const RenderSetup& setup, const std::string& truth) {
  std::string csv = "#timestamp [ns],rx,ry,rz,tx [m],ty [m],tz [m]   (cam0_from_board, mrcal rt)\n";
  for (int i = 0; i < s.timing.frames; ++i) {
    double rt[6];
    setup.board_poses[i].ToRt(rt);
    csv += std::to_string(FrameNs(s, i));
    for (double v : rt) csv += "," + Fmt(v, 17);
    csv += "\n";
  }
  WriteText(truth + "/board_poses.csv", csv);
  const BoardSpec& b = s.onshore.board;
  const BoardGeometry& board = setup.board;
  std::ostringstream y;
  y << "# Board frame: origin at the first inner corner (chessboard) or at the top-left corner of\n"
       "# tag 0's black square (apriltag-grid); x right, y down, z into the board.\n"
    << "type: " << b.type << "\n"
    << "cols: " << (b.type == "chessboard" ? b.cols - 1 : b.cols) << "\n"
    << "rows: " << (b.type == "chessboard" ? b.rows - 1 : b.rows) << "\n"
    << "square_m: " << Fmt(b.square_m, 17) << "\n"
    << "tag_spacing: " << Fmt(b.tag_spacing, 17) << "\n"
    << "first_id: " << b.first_id << "\n"
    << "extent_m: [" << Fmt(board.min_x, 17) << ", " << Fmt(board.min_y, 17) << ", "
    << Fmt(board.max_x, 17) << ", " << Fmt(board.max_y, 17) << "]\n"
    << "points_m:\n";
  for (const auto& p : board.points)
    y << "  - [" << Fmt(p.x(), 17) << ", " << Fmt(p.y(), 17) << ", 0]\n";
  WriteText(truth + "/board.yaml", y.str());
}

// truth/sim_info.yaml: what was simulated, and the target statistics of the summary.
void WriteSimInfo(const Scenario& s, uint64_t seed, const SimulateSummary& summary,
                  const std::string& truth) {
  std::ostringstream y;
  y << "scenario: " << std::filesystem::absolute(s.path).string() << "\n"
    << "name: " << s.name << "\n"
    << "kind: " << s.kind << "\n"
    << "seed: " << seed << "\n"
    << "frames: " << s.timing.frames << "\n"
    << "frame_rate_hz: " << Fmt(s.timing.frame_rate_hz) << "\n"
    << "origin: {lat_deg: " << Fmt(s.origin_lat_deg, 12)
    << ", lon_deg: " << Fmt(s.origin_lon_deg, 12) << ", alt_m: " << Fmt(s.origin_alt_m) << "}\n"
    << "supersample: " << s.image.supersample << "\n"
    << "software: " << SoftwareVersion() << " (" << SoftwareGit() << ")\n";
  if (s.kind != "onshore") {
    const Rigid3& m = s.rig.body_from_cam0;
    const Eigen::Vector3d rpy = m.RollPitchYaw() / kDeg;
    y << "body_from_cam0: {t_m: [" << Fmt(m.translation[0]) << ", " << Fmt(m.translation[1]) << ", "
      << Fmt(m.translation[2]) << "], rpy_deg: [" << Fmt(rpy[0]) << ", " << Fmt(rpy[1]) << ", "
      << Fmt(rpy[2]) << "]}\n"
      << "target0_frames_in_view: " << summary.target_frames_in_view << "\n"
      << "target0_range_m: [" << Fmt(summary.target_min_range_m, 5) << ", "
      << Fmt(summary.target_max_range_m, 5) << "]\n";
  }
  WriteText(truth + "/sim_info.yaml", y.str());
}

// Frames and target-visibility statistics: all a plan-only run reports.
SimulateSummary PlanSummary(const Scenario& s, const StereoRig& rig) {
  SimulateSummary summary;
  summary.frames = s.timing.frames;
  double rmin = INFINITY, rmax = 0;
  for (double r : internal::TargetRanges(s, rig)) {
    if (r < 0) continue;
    ++summary.target_frames_in_view;
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
  }
  summary.target_min_range_m = std::isfinite(rmin) ? rmin : 0;
  summary.target_max_range_m = rmax;
  return summary;
}

Scenario WithFrameLimit(const Scenario& scenario, int frames) {
  Scenario s = scenario;
  if (frames > 0) s.timing.frames = std::min(s.timing.frames, frames);
  return s;
}

}  // namespace

SimulateSummary Simulate(const Scenario& scenario, const SimulateOptions& opt) {
  opt.Check();
  const Stopwatch setup_watch;
  Scenario s = WithFrameLimit(scenario, opt.frames);
  internal::DrawTimingJitter(&s, opt.seed);
  const StereoRig rig = s.TrueRig();
  SimulateSummary summary = PlanSummary(s, rig);
  if (opt.plan_only) {
    if (s.kind == "onshore") GenerateBoardPoses(s, opt.seed);  // fails as a real run would
    return summary;
  }
  SessionWriter writer(opt.out, internal::MakeSessionInfo(s, opt.seed), opt.force);
  const FrameFiles files = AddFrames(s, &writer);
  const int threads = ThreadCount(opt.threads);
  const RenderSetup setup = internal::PrepareRendering(s, rig, opt.seed, threads);
  summary.setup_seconds = setup_watch.Seconds();

  summary.render_seconds = RenderFrames(s, setup, files, opt, threads);
  summary.pairs_per_second = summary.frames / std::max(summary.render_seconds, kMinElapsedS);

  WriteTruthCameras(files.truth, rig);
  if (s.kind == "onshore") {
    WriteBoardTruth(s, setup, files.truth);
  } else {
    WriteSeaTracks(s, opt.seed, *setup.scene, &writer, files.truth);
  }
  WriteSimInfo(s, opt.seed, summary, files.truth);
  writer.Finish();
  return summary;
}

}  // namespace stereocal::sim
