// The simulator's scene: textured rectangles (box faces, planar targets), the sea plane, a
// ground plane and the sky. World frame: local NED (z down; the sea is z = 0).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/rigid3.h"
#include "sim/scenario.h"
#include "sim/texture.h"

namespace stereocal::sim {

// A pattern painted on a rectangle: a texture image, a chessboard, or AprilTag cells.
struct Material {
  enum Kind { kTexture, kChessboard, kTagGrid, kConstant } kind = kConstant;
  const MipTexture* texture = nullptr;
  double texel_m = 0.04;
  double u0 = 0, v0 = 0;  // texture offset (texels)
  float value = 0.5f;     // kConstant, and the back side of targets
  // kChessboard: squares cols x rows of `square_m`; rectangle coordinates (a, b) are relative to
  // the rectangle's origin, the pattern starts at `pattern_origin` (a, b of the squares' corner).
  int cols = 0, rows = 0;
  double square_m = 0;
  Eigen::Vector2d pattern_origin = Eigen::Vector2d::Zero();
  // kTagGrid: tags cols x rows, tag edge `square_m` (black square), centre pitch `tag_pitch_m`;
  // `tag_cells` holds one (total_width x total_width) 0/1 image per tag (libapriltag layout).
  double tag_pitch_m = 0;
  int tag_total_width = 0, tag_border_start = 0, tag_width_at_border = 0;
  const std::vector<std::vector<uint8_t>>* tag_cells = nullptr;
  bool two_sided = false;  // targets have a plain back; textured boxes are seen from outside only
};

// Rectangle: origin + a * u_axis + b * v_axis, 0 <= a <= size_u, 0 <= b <= size_v; `normal` =
// u_axis x v_axis points to the side the pattern is seen from (u right, v down as seen).
struct Rect {
  Eigen::Vector3d origin, u_axis, v_axis, normal;
  double size_u = 0, size_v = 0;
  Material material;
  float light = 1.0f;  // constant shading factor of the face
  Eigen::Vector3d sphere_center;
  double sphere_radius = 0;
  int object_id = 0;  // for tests and truth (0 = static scenery)
};

Rect MakeRect(const Eigen::Vector3d& origin, const Eigen::Vector3d& u_axis,
              const Eigen::Vector3d& v_axis, double size_u, double size_v,
              const Material& material);
// The six faces of a box (centre, size along its own axes, world_from_box rotation). Side faces
// have v pointing down (box +z); the bottom face is skipped when `skip_bottom`.
void AddBoxFaces(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                 const Eigen::Matrix3d& world_from_box, const Material& side, const Material& top,
                 bool skip_bottom, int seed, int object_id, std::vector<Rect>* out);

// Texel of the target boats' hull and deck textures: fine enough for the closest approach (~15 m).
constexpr double kBoatTexelM = 0.02;

// Everything that is constant over a session: textures and static rectangles.
struct StaticScene {
  std::vector<std::unique_ptr<MipTexture>> textures;
  std::vector<Rect> rects;
  std::vector<std::vector<uint8_t>> tag_cells;  // indexed by tag id (filled for used ids)
  int tag_total_width = 10, tag_border_start = 1, tag_width_at_border = 8;
  const MipTexture* hull_texture = nullptr;
  const MipTexture* deck_texture = nullptr;
  const MipTexture* ground_texture = nullptr;
  MipTexture wave_texture, glint_texture, cloud_texture;
  double wave_texel_m = 0.1, glint_texel_m = 0.03, cloud_texel_m = 20;
  SeaSpec sea;
  SkySpec sky;
  GroundSpec ground;
};

// Builds the static scene of a scenario (loads tag bitmaps from libapriltag's tag36h11).
std::unique_ptr<StaticScene> BuildStaticScene(const Scenario& s, int threads = 1);

// The chessboard / AprilTag-grid material and rectangle of an onshore board in the board frame:
// origin at the first inner corner (chessboard) or at the top-left corner of tag 0's black square
// (apriltag-grid), x right, y down, z into the board (the printed side faces -z).
struct BoardGeometry {
  double min_x, min_y, max_x, max_y;  // rectangle extent in the board frame, incl. white border
  Material material;
  // Corner/feature points in the board frame (chessboard inner corners row-major; tag corners
  // tag by tag in libapriltag's order).
  std::vector<Eigen::Vector3d> points;
};
BoardGeometry MakeBoardGeometry(const BoardSpec& b, const StaticScene& scene);

// Tag corners of one tag in its own frame (x right, y down, origin at the top-left corner of
// the black square) in libapriltag's detection order (counter-clockwise as seen, starting at the
// bottom-left corner).
std::array<Eigen::Vector2d, 4> TagCornerOrder(double size);

// One frame's scene: static rectangles plus moving ones (boats, onshore boards).
struct FrameScene {
  const StaticScene* fixed = nullptr;
  std::vector<Rect> moving;
  double time_s = 0;
  uint64_t frame_seed = 0;  // glints change place every frame
  Eigen::Vector2d glint_shift = Eigen::Vector2d::Zero();
};

struct TraceResult {
  float value = 0;
  double t = INFINITY;  // ray parameter (unit direction) of the hit, +inf for sky
};

// Candidate rectangles of one ray bundle (a tile of rays).
struct RectList {
  std::vector<const Rect*> rects;
};

// Shades one ray. `footprint_rad` is the angular size of the sample (for mip selection).
TraceResult Trace(const FrameScene& scene, const RectList& candidates,
                  const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double footprint_rad,
                  bool shade = true);

}  // namespace stereocal::sim
