#include "sim/scene.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/parallel.h"
#include "sim/scene_internal.h"

namespace stereocal::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;

// Direction towards the sun (NED: from the south-west, 45 degrees up); faces get a constant
// shading factor so box faces differ in brightness as in daylight.
const Eigen::Vector3d kSun = Eigen::Vector3d(-0.5, -0.5, -0.7071).normalized();

// Shading of a face: ambient part plus the sunlit part along its normal.
constexpr double kAmbientLight = 0.65, kSunLight = 0.35;
float FaceLight(const Eigen::Vector3d& n) {
  return static_cast<float>(kAmbientLight + kSunLight * std::max(0.0, n.dot(kSun)));
}

// Printed targets: paper white and ink black (not 0 / 1, so blur and noise do not clip).
constexpr float kPaperWhite = 0.92f, kInkBlack = 0.06f;
// The plain backs of onshore boards and of the AprilTag boards at sea.
constexpr float kBoardBackValue = 0.45f, kTagBoardBackValue = 0.4f;
// AprilTag-grid boards: white border of at least this fraction of a tag around the tags.
constexpr double kMinTagBorder = 0.25;
// The deck texture's seed is offset from the hull's so that deck and hull differ.
constexpr int kDeckSeedOffset = 100;
// Sea waves: a tileable noise whose coarsest cell is one wave length.
constexpr int kWaveTextureSize = 512, kWaveSeed = 11, kWaveTexelsPerLength = 32, kWaveOctaves = 5;
constexpr double kWaveContrast = 0.25;
// Second and third wave layers: finer scales (non-integer, so they never line up) and weights.
constexpr double kWave2Scale = 2.3, kWave3Scale = 5.1, kWave2Weight = 0.7, kWave3Weight = 0.5;
// Brightness modulation per unit of sea.wave_contrast.
constexpr double kWaveGain = 4.0;
// Sun glints: texture of sparse dots (3 cm texels) shown where the first wave layer is a crest.
constexpr int kGlintTextureSize = 1024, kGlintSeed = 12;
constexpr double kGlintsPerTexture = 1500, kGlintTexelM = 0.03, kGlintCrest = 0.7, kGlintGain = 1.2;
// Clouds: a coarse noise layer at 25 m texels.
constexpr int kCloudTextureSize = 512, kCloudSeed = 13, kCloudCell = 64, kCloudOctaves = 6;
constexpr double kCloudTexelM = 25;
// Clouds fade out towards the horizon (up = sin elevation) and are not drawn below kMinCloudUp.
constexpr double kMinCloudUp = 0.01, kCloudFade = 8;
// Water: Fresnel reflectance at normal incidence, and the share of the sky it mirrors.
constexpr double kWaterR0 = 0.02, kSkyReflectance = 0.85;
// Ray casting: rays this close to parallel to a rectangle miss it; hits nearer than kMinHitT are
// the surface the ray starts on; a ray needs d.z > kMinDownZ to reach a plane below.
constexpr double kParallelDenominator = 1e-12, kMinHitT = 1e-6, kMinDownZ = 1e-9;
// Incidence cosines are clamped for the mip footprint (grazing views would pick the 1 x 1 level).
constexpr double kMinRectCos = 0.05, kMinGroundCos = 0.02, kMinSeaCos = 0.01;
// Bounding spheres are a little larger than the rectangle, so round-off never culls a hit.
constexpr double kSphereSlackM = 1e-6;
// libapriltag's bitmaps are 0 / 255; above this is a white cell.
constexpr int kWhiteCellThreshold = 127;

uint64_t Mix(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return x;
}

float PatternValue(const Material& m, double a, double b, double footprint_m) {
  switch (m.kind) {
    case Material::kConstant:
      return m.value;
    case Material::kTexture: {
      const double k = 1.0 / m.texel_m;
      return m.texture->Sample(static_cast<float>(a * k + m.u0), static_cast<float>(b * k + m.v0),
                               static_cast<float>(footprint_m * k));
    }
    case Material::kChessboard: {
      const double x = a - m.pattern_origin.x(), y = b - m.pattern_origin.y();
      if (x < 0 || y < 0) return kPaperWhite;  // white border
      const int ix = static_cast<int>(x / m.square_m), iy = static_cast<int>(y / m.square_m);
      if (ix >= m.cols || iy >= m.rows) return kPaperWhite;
      return ((ix + iy) % 2 == 0) ? kInkBlack : kPaperWhite;
    }
    case Material::kTagGrid: {
      const double x = a - m.pattern_origin.x(), y = b - m.pattern_origin.y();
      if (x < 0 || y < 0) return kPaperWhite;
      const int tc = static_cast<int>(x / m.tag_pitch_m), tr = static_cast<int>(y / m.tag_pitch_m);
      if (tc >= m.cols || tr >= m.rows) return kPaperWhite;
      const double lx = x - tc * m.tag_pitch_m, ly = y - tr * m.tag_pitch_m;
      if (lx >= m.square_m || ly >= m.square_m) return kPaperWhite;
      const double cell = m.square_m / m.tag_width_at_border;
      const int cx = static_cast<int>(lx / cell) + m.tag_border_start;
      const int cy = static_cast<int>(ly / cell) + m.tag_border_start;
      const int id = static_cast<int>(m.u0) + tr * m.cols + tc;  // u0 holds the first id
      const auto& cells = (*m.tag_cells)[id];
      return cells[cy * m.tag_total_width + cx] ? kPaperWhite : kInkBlack;
    }
  }
  return 0.5f;
}

// A grid of tag36h11 tags (edge `tag_m`, centre pitch `pitch_m`, ids from `first_id` row by row).
Material TagGridMaterial(const StaticScene& scene, int cols, int rows, double tag_m, double pitch_m,
                         int first_id) {
  Material m;
  m.kind = Material::kTagGrid;
  m.cols = cols;
  m.rows = rows;
  m.square_m = tag_m;
  m.tag_pitch_m = pitch_m;
  m.tag_cells = &scene.tag_cells;
  m.tag_total_width = scene.tag_total_width;
  m.tag_border_start = scene.tag_border_start;
  m.tag_width_at_border = scene.tag_width_at_border;
  m.u0 = first_id;  // PatternValue reads the first id from u0
  return m;
}

// Moves `texture` into the scene, which keeps it alive for the materials that point to it.
const MipTexture* OwnTexture(StaticScene* scene, MipTexture texture) {
  scene->textures.push_back(std::make_unique<MipTexture>(std::move(texture)));
  return scene->textures.back().get();
}

}  // namespace

Rect MakeRect(const Eigen::Vector3d& origin, const Eigen::Vector3d& u_axis,
              const Eigen::Vector3d& v_axis, double size_u, double size_v,
              const Material& material) {
  Rect r;
  r.origin = origin;
  r.u_axis = u_axis.normalized();
  r.v_axis = v_axis.normalized();
  r.normal = r.u_axis.cross(r.v_axis).normalized();
  r.size_u = size_u;
  r.size_v = size_v;
  r.material = material;
  r.sphere_center = origin + 0.5 * size_u * r.u_axis + 0.5 * size_v * r.v_axis;
  r.sphere_radius = 0.5 * std::hypot(size_u, size_v) + kSphereSlackM;
  // The pattern faces the viewer looking along +normal... the viewer sees u right, v down when
  // looking along u x v, so the visible side is the one the normal points away from: store the
  // outward normal (towards the viewer).
  r.normal = -r.normal;
  r.light = FaceLight(r.normal);
  return r;
}

void AddBoxFaces(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                 const Eigen::Matrix3d& R, const Material& side, const Material& top,
                 bool skip_bottom, int seed, int object_id, std::vector<Rect>* out) {
  const Eigen::Vector3d ax = R.col(0), ay = R.col(1), az = R.col(2);
  const Eigen::Vector3d h = 0.5 * size;
  struct Face {
    Eigen::Vector3d n, u, v;
    double su, sv, hn;
    bool is_side;
  };
  // Outward normal n, seen with u right and v down: u = n x v (viewer looks along -n).
  const Face faces[6] = {
      {ax, ax.cross(az), az, size.y(), size.z(), h.x(), true},
      {-ax, (-ax).cross(az), az, size.y(), size.z(), h.x(), true},
      {ay, ay.cross(az), az, size.x(), size.z(), h.y(), true},
      {-ay, (-ay).cross(az), az, size.x(), size.z(), h.y(), true},
      {-az, (-az).cross(ax), ax, size.y(), size.x(), h.z(), false},
      {az, az.cross(ax), ax, size.y(), size.x(), h.z(), false},
  };
  for (int i = 0; i < 6; ++i) {
    if (skip_bottom && i == 5) continue;
    const Face& f = faces[i];
    Material m = f.is_side ? side : top;
    if (m.kind == Material::kTexture && m.texture) {
      // Decorrelate the faces: each starts at another place of the texture.
      const uint64_t r = Mix(static_cast<uint64_t>(seed) * 16 + i + 1);
      m.u0 = static_cast<double>(r % static_cast<uint64_t>(m.texture->width()));
      if (!f.is_side)
        m.v0 = static_cast<double>((r >> 20) % static_cast<uint64_t>(m.texture->height()));
    }
    const Eigen::Vector3d o = center + f.hn * f.n - 0.5 * f.su * f.u - 0.5 * f.sv * f.v;
    Rect rect = MakeRect(o, f.u, f.v, f.su, f.sv, m);
    rect.object_id = object_id;
    out->push_back(rect);
  }
}

std::array<Eigen::Vector2d, 4> TagCornerOrder(double s) {
  // libapriltag (apriltag.c): det->p[i] = H * (tcx, tcy) with tcx = -1, 1, 1, -1 and
  // tcy = 1, 1, -1, -1 in tag coordinates whose y grows with the tag image's rows; so p[0] is the
  // bottom-left corner of the black square as printed, then bottom-right, top-right, top-left.
  return {Eigen::Vector2d(0, s), Eigen::Vector2d(s, s), Eigen::Vector2d(s, 0),
          Eigen::Vector2d(0, 0)};
}

BoardGeometry MakeBoardGeometry(const BoardSpec& b, const StaticScene& scene) {
  BoardGeometry g;
  if (b.type == "chessboard") {
    Material& m = g.material;
    m.kind = Material::kChessboard;
    m.cols = b.cols;
    m.rows = b.rows;
    m.square_m = b.square_m;
    // Board frame origin at the first inner corner; the squares start one square before it.
    g.min_x = -b.square_m - b.border_m;
    g.min_y = -b.square_m - b.border_m;
    g.max_x = (b.cols - 1) * b.square_m + b.border_m;
    g.max_y = (b.rows - 1) * b.square_m + b.border_m;
    m.pattern_origin = Eigen::Vector2d(b.border_m, b.border_m);
    for (int r = 0; r + 1 < b.rows; ++r)
      for (int c = 0; c + 1 < b.cols; ++c)
        g.points.emplace_back(c * b.square_m, r * b.square_m, 0.0);
  } else {
    g.material = TagGridMaterial(scene, b.cols, b.rows, b.square_m,
                                 b.square_m * (1 + b.tag_spacing), b.first_id);
    const Material& m = g.material;
    const double border = std::max(b.border_m, b.square_m * kMinTagBorder);
    g.min_x = -border;
    g.min_y = -border;
    g.max_x = (b.cols - 1) * m.tag_pitch_m + b.square_m + border;
    g.max_y = (b.rows - 1) * m.tag_pitch_m + b.square_m + border;
    g.material.pattern_origin = Eigen::Vector2d(border, border);
    const auto order = TagCornerOrder(b.square_m);
    for (int r = 0; r < b.rows; ++r)
      for (int c = 0; c < b.cols; ++c)
        for (const auto& p : order)
          g.points.emplace_back(c * m.tag_pitch_m + p.x(), r * m.tag_pitch_m + p.y(), 0.0);
  }
  g.material.two_sided = true;
  g.material.value = kBoardBackValue;
  return g;
}

namespace internal {

void LoadTagCells(const Scenario& s, StaticScene* scene) {
  // AprilTag bitmaps from libapriltag's own family data (apriltag_to_image draws the code bits
  // at bit_x/bit_y inside the black border, with the white border around it).
  apriltag_family_t* fam = tag36h11_create();
  scene->tag_total_width = fam->total_width;
  scene->tag_width_at_border = fam->width_at_border;
  scene->tag_border_start = (fam->total_width - fam->width_at_border) / 2;
  scene->tag_cells.resize(fam->ncodes);
  std::vector<int> ids;
  for (const auto& tb : s.tag_boards)
    for (int i = 0; i < tb.cols * tb.rows; ++i) ids.push_back(tb.first_id + i);
  if (s.onshore.board.type == "apriltag-grid")
    for (int i = 0; i < s.onshore.board.cols * s.onshore.board.rows; ++i)
      ids.push_back(s.onshore.board.first_id + i);
  for (int id : ids) {
    if (id < 0 || id >= static_cast<int>(fam->ncodes)) continue;
    if (!scene->tag_cells[id].empty()) continue;
    image_u8_t* im = apriltag_to_image(fam, id);
    std::vector<uint8_t> cells(static_cast<size_t>(im->width) * im->height);
    for (int y = 0; y < im->height; ++y)
      for (int x = 0; x < im->width; ++x)
        cells[y * im->width + x] = im->buf[y * im->stride + x] > kWhiteCellThreshold ? 1 : 0;
    scene->tag_cells[id] = std::move(cells);
    image_u8_destroy(im);
  }
  tag36h11_destroy(fam);
}

void AddBoxes(const Scenario& s, int threads, StaticScene* scene) {
  // Each box gets its own texture (seeded), so two buildings never look the same.
  std::vector<MipTexture> box_textures(s.boxes.size());
  ParallelFor(static_cast<int>(s.boxes.size()), threads, [&](int i) {
    box_textures[i] = MakeTexture(s.boxes[i].texture, s.boxes[i].seed, s.boxes[i].texel_m);
  });
  for (size_t i = 0; i < s.boxes.size(); ++i) {
    const BoxSpec& b = s.boxes[i];
    Material side;
    side.kind = Material::kTexture;
    side.texture = OwnTexture(scene, std::move(box_textures[i]));
    side.texel_m = b.texel_m;
    const Material top = side;
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(b.yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    AddBoxFaces(b.center_ned_m, b.size_m, R, side, top, true, b.seed, 0, &scene->rects);
  }
}

void AddTagBoards(const Scenario& s, StaticScene* scene) {
  // AprilTag boards at sea: vertical, printed side facing `facing_deg`.
  for (const auto& tb : s.tag_boards) {
    Material m = TagGridMaterial(*scene, tb.cols, tb.rows, tb.tag_size_m, tb.tag_size_m + tb.gap_m,
                                 tb.first_id);
    m.two_sided = true;
    m.value = kTagBoardBackValue;
    m.pattern_origin = Eigen::Vector2d(tb.gap_m, tb.gap_m);
    const double w = tb.cols * m.tag_pitch_m + tb.gap_m, h = tb.rows * m.tag_pitch_m + tb.gap_m;
    const double f = tb.facing_deg * kDeg;
    const Eigen::Vector3d n(std::cos(f), std::sin(f), 0);  // towards the viewer
    const Eigen::Vector3d v(0, 0, 1);
    const Eigen::Vector3d u = n.cross(v);
    Rect r = MakeRect(tb.center_ned_m - 0.5 * w * u - 0.5 * h * v, u, v, w, h, m);
    r.light = 1.0f;
    scene->rects.push_back(r);
  }
}

void AddSurfaceTextures(const Scenario& s, StaticScene* scene) {
  if (!s.targets.empty()) {
    scene->hull_texture = OwnTexture(scene, MakeHullTexture(s.targets[0].seed, kBoatTexelM));
    scene->deck_texture =
        OwnTexture(scene, MakeConcreteTexture(s.targets[0].seed + kDeckSeedOffset, kBoatTexelM));
  }
  if (s.ground.enabled)
    scene->ground_texture = OwnTexture(scene, MakeAsphaltTexture(s.ground.seed, s.ground.texel_m));
  // Sea: two scrolling wave layers (the pattern changes every frame) plus glints; sky clouds.
  scene->wave_texel_m = s.sea.wave_length_m / kWaveTexelsPerLength;
  scene->wave_texture = MakeNoiseTexture(kWaveTextureSize, kWaveSeed, kWaveTexelsPerLength,
                                         kWaveOctaves, kWaveContrast);
  scene->glint_texel_m = kGlintTexelM;
  scene->glint_texture =
      MakeGlintTexture(kGlintTextureSize, kGlintSeed,
                       static_cast<int>(kGlintsPerTexture * std::max(0.0, s.sea.glint_rate)));
  scene->cloud_texel_m = kCloudTexelM;
  scene->cloud_texture =
      MakeNoiseTexture(kCloudTextureSize, kCloudSeed, kCloudCell, kCloudOctaves, 1.0);
}

}  // namespace internal

std::unique_ptr<StaticScene> BuildStaticScene(const Scenario& s, int threads) {
  auto scene = std::make_unique<StaticScene>();
  scene->sea = s.sea;
  scene->sky = s.sky;
  scene->ground = s.ground;
  internal::LoadTagCells(s, scene.get());
  internal::AddBoxes(s, threads, scene.get());
  internal::AddTagBoards(s, scene.get());
  internal::AddSurfaceTextures(s, scene.get());
  return scene;
}

namespace {

// The nearest rectangle or plane a ray meets.
struct Hit {
  double t = INFINITY;
  const Rect* rect = nullptr;
  double a = 0, b = 0;  // rectangle coordinates of the hit
  bool back = false;    // the rectangle's back side
  enum Plane { kNone, kGround, kSea } plane = kNone;
};

Hit NearestRect(const RectList& candidates, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  Hit hit;
  for (const Rect* r : candidates.rects) {
    const double denom = r->normal.dot(d);
    if (denom >= 0 && !r->material.two_sided) continue;  // back face
    if (std::abs(denom) < kParallelDenominator) continue;
    const double t = r->normal.dot(r->origin - o) / denom;
    if (!(t > kMinHitT && t < hit.t)) continue;
    const Eigen::Vector3d p = o + t * d - r->origin;
    const double a = p.dot(r->u_axis), b = p.dot(r->v_axis);
    if (a < 0 || b < 0 || a > r->size_u || b > r->size_v) continue;
    hit.t = t;
    hit.rect = r;
    hit.a = a;
    hit.b = b;
    hit.back = denom >= 0;
  }
  return hit;
}

// Ground plane (onshore) and sea plane (z = 0), both below the camera, when nearer than `hit`.
void NearestPlane(const StaticScene& st, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                  Hit* hit) {
  if (st.ground.enabled && d.z() > kMinDownZ) {
    const double t = (st.ground.down_m - o.z()) / d.z();
    if (t > 0 && t < hit->t) {
      hit->t = t;
      hit->rect = nullptr;
      hit->plane = Hit::kGround;
    }
  }
  if (st.sea.enabled && d.z() > kMinDownZ && hit->plane == Hit::kNone) {
    const double t = -o.z() / d.z();
    if (t > 0 && t < hit->t) {
      hit->t = t;
      hit->rect = nullptr;
      hit->plane = Hit::kSea;
    }
  }
}

double SkyValue(const FrameScene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& dir,
                double footprint_rad, bool clouds) {
  const StaticScene& st = *scene.fixed;
  const SkySpec& sky = st.sky;
  const double up = std::max(0.0, -dir.z());
  double v = sky.horizon + (sky.zenith - sky.horizon) * std::sqrt(up);
  if (clouds && up > kMinCloudUp && sky.cloud_contrast > 0) {
    const double t = (sky.cloud_height_m + o.z()) / up;  // o.z is negative (above the sea)
    const double x = o.x() + t * dir.x() - sky.wind_mps.x() * scene.time_s;
    const double y = o.y() + t * dir.y() - sky.wind_mps.y() * scene.time_s;
    const double k = 1.0 / st.cloud_texel_m;
    const double fp = t * footprint_rad / up * k;
    const double c = st.cloud_texture.SampleFast(static_cast<float>(x * k),
                                                 static_cast<float>(y * k), static_cast<float>(fp));
    v += sky.cloud_contrast * (c - 0.5) * std::min(1.0, up * kCloudFade);
  }
  return v;
}

float GroundValue(const StaticScene& st, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                  double t, double footprint_rad) {
  const Eigen::Vector3d p = o + t * d;
  const double cosi = std::max(kMinGroundCos, d.z());
  const double k = 1.0 / st.ground.texel_m;
  return st.ground_texture->Sample(static_cast<float>(p.x() * k), static_cast<float>(p.y() * k),
                                   static_cast<float>(t * footprint_rad / std::sqrt(cosi) * k)) *
         FaceLight(Eigen::Vector3d(0, 0, -1));
}

float SeaValue(const FrameScene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
               double best, double footprint_rad) {
  const StaticScene& st = *scene.fixed;
  const SeaSpec& sea = st.sea;
  const Eigen::Vector3d p = o + best * d;
  const double cosi = std::max(kMinSeaCos, d.z());
  const double k = 1.0 / st.wave_texel_m;
  const float fp = static_cast<float>(best * footprint_rad / std::sqrt(cosi) * k);
  const double vt = sea.wave_speed_mps * scene.time_s;
  // Three scrolling layers at different scales and directions: the pattern changes every frame.
  const double w1 = st.wave_texture.SampleFast(static_cast<float>((p.x() + 0.8 * vt) * k),
                                               static_cast<float>((p.y() + 0.6 * vt) * k), fp);
  const double w2 = st.wave_texture.SampleFast(
      static_cast<float>((0.6 * p.x() - 0.8 * p.y() - 0.5 * vt) * k * kWave2Scale),
      static_cast<float>((0.8 * p.x() + 0.6 * p.y() + 0.3 * vt) * k * kWave2Scale),
      fp * static_cast<float>(kWave2Scale));
  const double w3 = st.wave_texture.SampleFast(
      static_cast<float>((0.9 * p.x() + 0.43 * p.y() + 0.7 * vt) * k * kWave3Scale),
      static_cast<float>((-0.43 * p.x() + 0.9 * p.y() - 0.2 * vt) * k * kWave3Scale),
      fp * static_cast<float>(kWave3Scale));
  // Fresnel reflection of the sky grows towards grazing incidence (Schlick's approximation).
  const double c1 = 1.0 - cosi, c2 = c1 * c1;
  const double refl = kWaterR0 + (1 - kWaterR0) * c2 * c2 * c1;
  const Eigen::Vector3d mirrored(d.x(), d.y(), -d.z());
  const double base = sea.albedo * (1 - refl) +
                      refl * kSkyReflectance * SkyValue(scene, o, mirrored, footprint_rad, false);
  double v =
      base * (1.0 + sea.wave_contrast * kWaveGain *
                        ((w1 - 0.5) + kWave2Weight * (w2 - 0.5) + kWave3Weight * (w3 - 0.5)));
  if (sea.glint_rate > 0 && w1 > kGlintCrest) {
    // Sun glints on wave crests, at places that change every frame (per-frame shift).
    const double kg = 1.0 / st.glint_texel_m;
    const double g = st.glint_texture.SampleFast(
        static_cast<float>((p.x() + scene.glint_shift.x()) * kg),
        static_cast<float>((p.y() + scene.glint_shift.y()) * kg),
        static_cast<float>(best * footprint_rad / std::sqrt(cosi) * kg));
    v += kGlintGain * g;
  }
  return static_cast<float>(v);
}

}  // namespace

TraceResult Trace(const FrameScene& scene, const RectList& candidates, const Eigen::Vector3d& o,
                  const Eigen::Vector3d& d, double footprint_rad, bool shade) {
  Hit hit = NearestRect(candidates, o, d);
  NearestPlane(*scene.fixed, o, d, &hit);
  TraceResult res;
  res.t = hit.t;
  if (!shade) return res;
  if (hit.rect) {
    const double cosi = std::max(kMinRectCos, std::abs(hit.rect->normal.dot(d)));
    const double fp_m = hit.t * footprint_rad / std::sqrt(cosi);
    const float v =
        hit.back ? hit.rect->material.value : PatternValue(hit.rect->material, hit.a, hit.b, fp_m);
    res.value = v * hit.rect->light;
  } else if (hit.plane == Hit::kGround) {
    res.value = GroundValue(*scene.fixed, o, d, hit.t, footprint_rad);
  } else if (hit.plane == Hit::kSea) {
    res.value = SeaValue(scene, o, d, hit.t, footprint_rad);
  } else {
    res.value = static_cast<float>(SkyValue(scene, o, d, footprint_rad, true));
  }
  return res;
}

}  // namespace stereocal::sim
