#include "sim/texture.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace stereocal::sim {

MipTexture::MipTexture(int width, int height, std::vector<float> texels) {
  if ((width & (width - 1)) || (height & (height - 1)) || width <= 0 || height <= 0 ||
      static_cast<size_t>(width) * height != texels.size())
    throw std::invalid_argument("MipTexture: sizes must be powers of two matching the data");
  levels_.push_back(std::move(texels));
  w_.push_back(width);
  h_.push_back(height);
  // Box-filtered pyramid down to 1 x 1 (wrapping sizes stay powers of two).
  while (w_.back() > 1 || h_.back() > 1) {
    const int pw = w_.back(), ph = h_.back();
    const int nw = std::max(1, pw / 2), nh = std::max(1, ph / 2);
    const auto& p = levels_.back();
    std::vector<float> n(static_cast<size_t>(nw) * nh);
    for (int y = 0; y < nh; ++y) {
      for (int x = 0; x < nw; ++x) {
        const int x0 = (2 * x) % pw, x1 = (2 * x + 1) % pw, y0 = (2 * y) % ph,
                  y1 = (2 * y + 1) % ph;
        n[static_cast<size_t>(y) * nw + x] =
            0.25f * (p[static_cast<size_t>(y0) * pw + x0] + p[static_cast<size_t>(y0) * pw + x1] +
                     p[static_cast<size_t>(y1) * pw + x0] + p[static_cast<size_t>(y1) * pw + x1]);
      }
    }
    levels_.push_back(std::move(n));
    w_.push_back(nw);
    h_.push_back(nh);
  }
}

float MipTexture::Bilinear(int level, float u, float v) const {
  const int w = w_[level], h = h_[level];
  const float x = u - 0.5f, y = v - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const int x0 = ix & (w - 1), x1 = (ix + 1) & (w - 1);
  const int y0 = iy & (h - 1), y1 = (iy + 1) & (h - 1);
  const float* t = levels_[level].data();
  const float a = t[y0 * w + x0] + ax * (t[y0 * w + x1] - t[y0 * w + x0]);
  const float b = t[y1 * w + x0] + ax * (t[y1 * w + x1] - t[y1 * w + x0]);
  return a + ay * (b - a);
}

float MipTexture::Sample(float u, float v, float footprint) const {
  if (levels_.empty()) return 0.5f;
  const int last = static_cast<int>(levels_.size()) - 1;
  const float lod = footprint > 1.0f ? std::log2(footprint) : 0.0f;
  if (lod <= 0.0f) return Bilinear(0, u, v);
  if (lod >= last) return Bilinear(last, u / (1 << last), v / (1 << last));
  const int l0 = static_cast<int>(lod);
  const float a = lod - l0;
  const float s0 = 1.0f / (1 << l0), s1 = 0.5f * s0;
  const float c0 = Bilinear(l0, u * s0, v * s0);
  const float c1 = Bilinear(l0 + 1, u * s1, v * s1);
  return c0 + a * (c1 - c0);
}

float MipTexture::SampleFast(float u, float v, float footprint) const {
  if (levels_.empty()) return 0.5f;
  const int last = static_cast<int>(levels_.size()) - 1;
  // log2 of a footprint > 1 is positive, where +0.5 and truncation round as lround does; kept so
  // the rendered bytes stay as recorded.
  const float level = footprint > 1.0f ? std::log2(footprint) + 0.5f : 0.0f;
  const int l = std::min(last, static_cast<int>(level));  // NOLINT(bugprone-incorrect-roundings)
  const float s = 1.0f / (1 << l);
  return Bilinear(l, u * s, v * s);
}

namespace {

using Rng = std::mt19937_64;

double Uniform(Rng& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

// One axis of the noise lattice at texel `i`: the two lattice cells around it (wrapping) and the
// smoothstep weight of the second.
struct LatticeAxis {
  int cell0, cell1;
  float weight;
};

LatticeAxis LatticeAxisAt(int i, float cells_per_texel, int cells) {
  const float g = i * cells_per_texel;
  const int ig = static_cast<int>(g);
  float a = g - ig;
  a = a * a * (3 - 2 * a);
  return {ig % cells, (ig + 1) % cells, a};
}

// Tileable value noise: random lattice every `cell` texels, smoothstep interpolation, wrapping.
void AddValueNoise(std::vector<float>* img, int w, int h, int cell, double amp, Rng& rng) {
  cell = std::max(1, cell);
  const int gw = std::max(1, w / cell), gh = std::max(1, h / cell);
  std::vector<float> g(static_cast<size_t>(gw) * gh);
  std::normal_distribution<float> n(0.f, 1.f);
  for (auto& x : g) x = n(rng);
  const float sx = static_cast<float>(gw) / w, sy = static_cast<float>(gh) / h;
  for (int y = 0; y < h; ++y) {
    const LatticeAxis ly = LatticeAxisAt(y, sy, gh);
    const int y0 = ly.cell0, y1 = ly.cell1;
    const float ay = ly.weight;
    for (int x = 0; x < w; ++x) {
      const LatticeAxis lx = LatticeAxisAt(x, sx, gw);
      const int x0 = lx.cell0, x1 = lx.cell1;
      const float ax = lx.weight;
      const float a = g[y0 * gw + x0] + ax * (g[y0 * gw + x1] - g[y0 * gw + x0]);
      const float b = g[y1 * gw + x0] + ax * (g[y1 * gw + x1] - g[y1 * gw + x0]);
      (*img)[static_cast<size_t>(y) * w + x] += static_cast<float>(amp) * (a + ay * (b - a));
    }
  }
}

void AddFbm(std::vector<float>* img, int w, int h, int cell, int octaves, double amp, Rng& rng) {
  for (int o = 0; o < octaves && cell >= 1; ++o) {
    AddValueNoise(img, w, h, cell, amp, rng);
    cell /= 2;
    amp *= 0.6;
  }
}

void FillRect(std::vector<float>* img, int w, int h, double x0, double y0, double x1, double y1,
              float value, float alpha = 1.0f) {
  const int ax = std::max(0, static_cast<int>(std::floor(x0))),
            bx = std::min(w, static_cast<int>(std::ceil(x1)));
  const int ay = std::max(0, static_cast<int>(std::floor(y0))),
            by = std::min(h, static_cast<int>(std::ceil(y1)));
  for (int y = ay; y < by; ++y)
    for (int x = ax; x < bx; ++x) {
      float& p = (*img)[static_cast<size_t>(y) * w + x];
      p = p + alpha * (value - p);
    }
}

void FillDisc(std::vector<float>* img, int w, int h, double cx, double cy, double r, float value,
              float alpha = 1.0f) {
  for (int y = static_cast<int>(cy - r) - 1; y <= static_cast<int>(cy + r) + 1; ++y)
    for (int x = static_cast<int>(cx - r) - 1; x <= static_cast<int>(cx + r) + 1; ++x) {
      const double d2 = (x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - cy) * (y + 0.5 - cy);
      if (d2 > r * r) continue;
      const int xx = ((x % w) + w) % w, yy = ((y % h) + h) % h;
      float& p = (*img)[static_cast<size_t>(yy) * w + xx];
      p = p + alpha * (value - p);
    }
}

void Stroke(std::vector<float>* img, int w, int h, double x0, double y0, double x1, double y1,
            double width, float value) {
  const double len = std::hypot(x1 - x0, y1 - y0);
  const int steps = std::max(1, static_cast<int>(len / std::max(0.5, width * 0.5)));
  for (int i = 0; i <= steps; ++i) {
    const double a = static_cast<double>(i) / steps;
    FillDisc(img, w, h, x0 + a * (x1 - x0), y0 + a * (y1 - y0), width * 0.5, value);
  }
}

// Random blobs/strokes/posters: the distinctive detail that feature detectors lock on to.
void AddGraffiti(std::vector<float>* img, int w, int h, double y_lo, double y_hi, int count,
                 double texel_m, Rng& rng) {
  const double m = 1.0 / texel_m;  // texels per metre
  for (int i = 0; i < count; ++i) {
    const double x = Uniform(rng, 0, w), y = Uniform(rng, y_lo, y_hi);
    const float val = static_cast<float>(Uniform(rng, 0.02, 0.98));
    const int kind = static_cast<int>(Uniform(rng, 0, 3));
    if (kind == 0) {  // poster with a few inner shapes
      const double pw = Uniform(rng, 0.5, 1.6) * m, ph = Uniform(rng, 0.6, 1.2) * m;
      FillRect(img, w, h, x, y, x + pw, y + ph, val);
      for (int k = 0; k < 4; ++k) {
        const double qx = x + Uniform(rng, 0, pw * 0.7), qy = y + Uniform(rng, 0, ph * 0.7);
        // Draws in the order of the former one-call form (last argument first; see Canvas).
        const float inner = static_cast<float>(Uniform(rng, 0, 1));
        const double qy1 = qy + Uniform(rng, 0.05, 0.3) * ph;
        const double qx1 = qx + Uniform(rng, 0.1, 0.3) * pw;
        FillRect(img, w, h, qx, qy, qx1, qy1, inner);
      }
    } else if (kind == 1) {  // spray stroke
      double px = x, py = y;
      const double width = Uniform(rng, 0.04, 0.12) * m;
      for (int k = 0; k < 6; ++k) {
        const double nx = px + Uniform(rng, -0.6, 0.6) * m, ny = py + Uniform(rng, -0.4, 0.4) * m;
        Stroke(img, w, h, px, py, nx, ny, width, val);
        px = nx;
        py = ny;
      }
    } else {  // blob
      FillDisc(img, w, h, x, y, Uniform(rng, 0.1, 0.5) * m, val, 0.8f);
    }
  }
}

void Clamp(std::vector<float>* img) {
  for (auto& p : *img) p = std::clamp(p, 0.0f, 1.0f);
}

// Texel-scale grain. A triangular distribution from two uniforms of a small xorshift generator:
// the shape does not matter here and std::normal_distribution dominated texture set-up time.
void AddWhite(std::vector<float>* img, double amp, Rng& rng) {
  uint64_t x = rng() | 1;
  const float k = static_cast<float>(amp * std::sqrt(6.0) / 4294967296.0);
  for (auto& p : *img) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    const float a = static_cast<float>(static_cast<uint32_t>(x)),
                b = static_cast<float>(static_cast<uint32_t>(x >> 32));
    p += k * (a + b - 4294967296.0f);
  }
}

// What every generator paints on: the image, its size, the texture's scale and its random stream.
// The stream is drawn from in a fixed order, so a texture is a function of its seed alone; where
// one call needs several draws they are taken into named locals first (last argument first, the
// order of the one-expression form these generators were written in), never inside one
// argument list, whose evaluation order C++ leaves to the compiler.
struct Canvas {
  Canvas(uint64_t stream, int width, int height, double texel_size_m)
      : rng(stream),
        w(width),
        h(height),
        texel_m(texel_size_m),
        m(1.0 / texel_size_m),
        img(static_cast<size_t>(width) * height, 0.0f) {}
  double U(double a, double b) { return Uniform(rng, a, b); }
  void Fill(float v) { std::fill(img.begin(), img.end(), v); }
  void Rect(double x0, double y0, double x1, double y1, float value, float alpha = 1.0f) {
    FillRect(&img, w, h, x0, y0, x1, y1, value, alpha);
  }
  void Disc(double cx, double cy, double r, float value, float alpha = 1.0f) {
    FillDisc(&img, w, h, cx, cy, r, value, alpha);
  }
  void Line(double x0, double y0, double x1, double y1, double width, float value) {
    Stroke(&img, w, h, x0, y0, x1, y1, width, value);
  }
  // Weathering: fractal noise whose coarsest cell is `cell_m`.
  void Fbm(double cell_m, int octaves, double amp) {
    AddFbm(&img, w, h, static_cast<int>(cell_m * m), octaves, amp, rng);
  }
  void White(double amp) { AddWhite(&img, amp, rng); }
  void Graffiti(double y_lo, double y_hi, int count, double graffiti_texel_m) {
    AddGraffiti(&img, w, h, y_lo, y_hi, count, graffiti_texel_m, rng);
  }
  MipTexture Finish(bool clamp = true) {
    if (clamp) Clamp(&img);
    return MipTexture(w, h, std::move(img));
  }

  Rng rng;
  const int w, h;
  const double texel_m;
  const double m;  // texels per metre
  std::vector<float> img;
};

// A procedural texture kind: its random stream (offset by the seed), its size, and what it
// paints, in order; clamped to 0..1 at the end.
struct TextureRecipe {
  uint64_t stream;
  int width, height;
  void (*paint)(Canvas& c);
};

MipTexture Bake(const TextureRecipe& recipe, int seed, double texel_m) {
  Canvas c(recipe.stream + seed, recipe.width, recipe.height, texel_m);
  recipe.paint(c);
  return c.Finish();
}

// One floor of windows from x = offset on: cornice band, then framed windows with per-window
// glass, reflections or curtains, mullion and sill (each window different, so matches are unique).
void PaintFacadeFloor(Canvas& c, double fy, double floor_h, double pitch, double win_w,
                      double win_h) {
  const double m = c.m, frame = 0.08 * m;
  c.Rect(0, fy, c.w, fy + 0.18 * m, static_cast<float>(c.U(0.6, 0.85)), 0.8f);
  for (double wx = c.U(0, pitch); wx + win_w < c.w; wx += pitch) {
    if (c.U(0, 1) < 0.06) continue;  // blind wall patch
    const double x0 = wx, y0 = fy + 0.3 * floor_h;
    c.Rect(x0 - frame, y0 - frame, x0 + win_w + frame, y0 + win_h + frame,
           static_cast<float>(c.U(0.7, 0.95)));
    const float glass = static_cast<float>(c.U(0.05, 0.35));
    c.Rect(x0, y0, x0 + win_w, y0 + win_h, glass);
    const double cut = c.U(0.2, 0.8);
    if (c.U(0, 1) < 0.5)
      c.Rect(x0, y0, x0 + win_w * cut, y0 + win_h, static_cast<float>(c.U(0.3, 0.9)), 0.7f);
    if (c.U(0, 1) < 0.3)
      c.Rect(x0, y0 + win_h * cut, x0 + win_w, y0 + win_h, static_cast<float>(c.U(0.5, 1.0)), 0.6f);
    c.Rect(x0 + win_w * 0.5 - frame * 0.4, y0, x0 + win_w * 0.5 + frame * 0.4, y0 + win_h, 0.85f);
    c.Rect(x0 - 2 * frame, y0 + win_h + frame, x0 + win_w + 2 * frame, y0 + win_h + 2.2 * frame,
           0.9f);
  }
}

void PaintFacade(Canvas& c) {
  const double m = c.m;
  c.Fill(static_cast<float>(c.U(0.35, 0.7)));
  c.Fbm(8, 6, 0.05);  // weathering at several scales
  c.White(0.035);     // plaster/brick grain at texel scale
  // Floors on a per-building grid of floor height and window pitch.
  const double floor_h = c.U(2.9, 3.6) * m;
  const double pitch = c.U(2.3, 3.6) * m;
  const double win_w = c.U(0.35, 0.6) * pitch, win_h = c.U(0.45, 0.6) * floor_h;
  for (double fy = 0; fy + floor_h <= c.h + 1; fy += floor_h)
    PaintFacadeFloor(c, fy, floor_h, pitch, win_w, win_h);
  for (int i = 0; i < 6; ++i) {  // drainpipes
    const double x = c.U(0, c.w);
    c.Rect(x, 0, x + 0.12 * m, c.h, static_cast<float>(c.U(0.1, 0.3)));
  }
  // Posters and graffiti over the whole facade height (the lower floors get most).
  c.Graffiti(0, c.h, 60, c.texel_m);
  c.Graffiti(c.h - 4 * m, c.h, 80, c.texel_m);
}

void PaintConcrete(Canvas& c) {
  const double m = c.m;
  c.Fill(static_cast<float>(c.U(0.4, 0.6)));
  c.Fbm(6, 6, 0.07);
  c.White(0.05);
  // Formwork joints and stains.
  const double panel = c.U(1.0, 2.5) * m;
  for (double x = 0; x < c.w; x += panel) c.Rect(x, 0, x + 0.03 * m, c.h, 0.25f, 0.6f);
  for (int i = 0; i < 200; ++i) {
    const double x = c.U(0, c.w), y = c.U(0, c.h);
    const float value = static_cast<float>(c.U(0.15, 0.75));
    const double y1 = y + c.U(0.3, 3.0) * m;
    const double x1 = x + c.U(0.05, 0.4) * m;
    c.Rect(x, y, x1, y1, value, 0.5f);
  }
  // Tyre fenders, ladders, bollards along the quay edge.
  for (int i = 0; i < 40; ++i) {
    const double x = c.U(0, c.w);
    const float value = static_cast<float>(c.U(0.02, 0.25));
    const double x1 = x + c.U(0.3, 1.0) * m;
    const double y0 = c.U(0, c.h * 0.5);
    c.Rect(x, y0, x1, c.h, value);
  }
  c.Graffiti(0, c.h, 40, c.texel_m);
}

void PaintContainers(Canvas& c) {
  const double m = c.m;
  c.Fill(0.5f);
  // Stacked containers 12.2 x 2.6 m, corrugation period 0.3 m, random paint and markings.
  const double cw = 12.2 * m, ch = 2.6 * m;
  for (double y = 0; y < c.h; y += ch)
    for (double x = -c.U(0, cw); x < c.w; x += cw) {
      const float paint = static_cast<float>(c.U(0.15, 0.8));
      c.Rect(x, y, x + cw - 0.05 * m, y + ch - 0.05 * m, paint);
      for (double cx = x; cx < x + cw; cx += 0.3 * m)
        c.Rect(cx, y, cx + 0.1 * m, y + ch, paint * 0.8f, 0.7f);
      for (int k = 0; k < 5; ++k) {
        const double lx = x + c.U(0.5, 10) * m, ly = y + c.U(0.2, 2.0) * m;
        const double ly1 = ly + c.U(0.1, 0.4) * m;
        const double lx1 = lx + c.U(0.2, 1.5) * m;
        c.Rect(lx, ly, lx1, ly1, paint > 0.5f ? 0.1f : 0.9f);
      }
    }
  c.Fbm(4, 5, 0.04);
  c.White(0.03);
}

void PaintHull(Canvas& c) {
  const double m = c.m, h = c.h;
  c.Fill(0.82f);
  c.Rect(0, h * 0.55, c.w, h, 0.18f);                          // dark lower hull
  c.Rect(0, h * 0.45, c.w, h * 0.5, 0.3f);                     // stripe
  for (double x = 0.3 * m; x < c.w; x += c.U(0.6, 1.2) * m) {  // windows / portholes
    const float value = static_cast<float>(c.U(0.05, 0.4));
    const double x1 = x + c.U(0.2, 0.5) * m;
    c.Rect(x, h * 0.12, x1, h * 0.3, value);
  }
  c.Graffiti(h * 0.3, h * 0.45, 10, c.texel_m * 0.3);  // name and numbers
  c.Fbm(1, 4, 0.03);
  c.White(0.02);
}

void PaintAsphalt(Canvas& c) {
  const double m = c.m;
  c.Fill(0.3f);
  c.Fbm(4, 6, 0.05);
  c.White(0.06);
  for (int i = 0; i < 30; ++i) {  // patches and cracks
    const double x = c.U(0, c.w), y = c.U(0, c.h);
    const double width = c.U(0.02, 0.06) * m;
    const double y1 = y + c.U(-2, 2) * m;
    const double x1 = x + c.U(-2, 2) * m;
    c.Line(x, y, x1, y1, width, 0.12f);
  }
}

void PaintFoliage(Canvas& c) {
  c.Fill(0.25f);
  c.Fbm(6, 7, 0.12);
  c.White(0.05);
}

// Streams: arbitrary distinct constants, one per kind, so that kinds with equal seeds differ.
constexpr TextureRecipe kFacade{0x5eed0000ULL, 2048, 1024, PaintFacade};
constexpr TextureRecipe kConcrete{0xc0c0000ULL, 2048, 512, PaintConcrete};
constexpr TextureRecipe kContainer{0xc047ULL, 2048, 512, PaintContainers};
constexpr TextureRecipe kHull{0x4011ULL, 512, 128, PaintHull};
constexpr TextureRecipe kAsphalt{0xa5fULL, 1024, 1024, PaintAsphalt};
constexpr TextureRecipe kFoliage{0xf011ULL, 1024, 512, PaintFoliage};
constexpr uint64_t kNoiseStream = 0x401eULL, kGlintStream = 0x611ULL;
// Keeps the normalisation of an all-zero noise image finite.
constexpr double kTinyVariance = 1e-12;

}  // namespace

MipTexture MakeFacadeTexture(int seed, double texel_m) { return Bake(kFacade, seed, texel_m); }
MipTexture MakeConcreteTexture(int seed, double texel_m) { return Bake(kConcrete, seed, texel_m); }
MipTexture MakeContainerTexture(int seed, double texel_m) {
  return Bake(kContainer, seed, texel_m);
}
MipTexture MakeHullTexture(int seed, double texel_m) { return Bake(kHull, seed, texel_m); }
MipTexture MakeAsphaltTexture(int seed, double texel_m) { return Bake(kAsphalt, seed, texel_m); }
MipTexture MakeFoliageTexture(int seed, double texel_m) { return Bake(kFoliage, seed, texel_m); }

MipTexture MakeTexture(const std::string& kind, int seed, double texel_m) {
  if (kind == "facade") return MakeFacadeTexture(seed, texel_m);
  if (kind == "concrete") return MakeConcreteTexture(seed, texel_m);
  if (kind == "container") return MakeContainerTexture(seed, texel_m);
  if (kind == "hull") return MakeHullTexture(seed, texel_m);
  if (kind == "asphalt") return MakeAsphaltTexture(seed, texel_m);
  if (kind == "foliage") return MakeFoliageTexture(seed, texel_m);
  throw std::invalid_argument("unknown texture " + kind);
}

MipTexture MakeNoiseTexture(int size, int seed, int cell, int octaves, double contrast) {
  Canvas c(kNoiseStream + seed, size, size, 1.0);
  AddFbm(&c.img, size, size, cell, octaves, 1.0, c.rng);
  // Normalised to mean 0.5 and std `contrast` (not clamped: the layers are combined later).
  double s2 = 0;
  for (float p : c.img) s2 += p * p;
  const float k = static_cast<float>(contrast / std::sqrt(s2 / c.img.size() + kTinyVariance));
  for (auto& p : c.img) p = 0.5f + k * p;
  return c.Finish(false);
}

MipTexture MakeGlintTexture(int size, int seed, int count) {
  Canvas c(kGlintStream + seed, size, size, 1.0);
  for (int i = 0; i < count; ++i) {
    const float value = static_cast<float>(c.U(0.5, 1.0));
    const double r = c.U(0.6, 1.6);
    const double y = c.U(0, size);
    const double x = c.U(0, size);
    c.Disc(x, y, r, value);
  }
  return c.Finish(false);
}

}  // namespace stereocal::sim
