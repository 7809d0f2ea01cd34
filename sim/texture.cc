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
        const int x0 = (2 * x) % pw, x1 = (2 * x + 1) % pw, y0 = (2 * y) % ph, y1 = (2 * y + 1) % ph;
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
  const int l = footprint > 1.0f ? std::min(last, static_cast<int>(std::log2(footprint) + 0.5f)) : 0;
  const float s = 1.0f / (1 << l);
  return Bilinear(l, u * s, v * s);
}

namespace {

using Rng = std::mt19937_64;

double Uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

// Tileable value noise: random lattice every `cell` texels, smoothstep interpolation, wrapping.
void AddValueNoise(std::vector<float>* img, int w, int h, int cell, double amp, Rng& rng) {
  cell = std::max(1, cell);
  const int gw = std::max(1, w / cell), gh = std::max(1, h / cell);
  std::vector<float> g(static_cast<size_t>(gw) * gh);
  std::normal_distribution<float> n(0.f, 1.f);
  for (auto& x : g) x = n(rng);
  const float sx = static_cast<float>(gw) / w, sy = static_cast<float>(gh) / h;
  for (int y = 0; y < h; ++y) {
    const float gy = y * sy;
    const int iy = static_cast<int>(gy);
    float ay = gy - iy;
    ay = ay * ay * (3 - 2 * ay);
    const int y0 = iy % gh, y1 = (iy + 1) % gh;
    for (int x = 0; x < w; ++x) {
      const float gx = x * sx;
      const int ix = static_cast<int>(gx);
      float ax = gx - ix;
      ax = ax * ax * (3 - 2 * ax);
      const int x0 = ix % gw, x1 = (ix + 1) % gw;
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
  const int ax = std::max(0, static_cast<int>(std::floor(x0))), bx = std::min(w, static_cast<int>(std::ceil(x1)));
  const int ay = std::max(0, static_cast<int>(std::floor(y0))), by = std::min(h, static_cast<int>(std::ceil(y1)));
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
        FillRect(img, w, h, qx, qy, qx + Uniform(rng, 0.1, 0.3) * pw, qy + Uniform(rng, 0.05, 0.3) * ph,
                 static_cast<float>(Uniform(rng, 0, 1)));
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

std::vector<float> Plain(int w, int h, float v) { return std::vector<float>(static_cast<size_t>(w) * h, v); }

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
    const float a = static_cast<float>(static_cast<uint32_t>(x)), b = static_cast<float>(static_cast<uint32_t>(x >> 32));
    p += k * (a + b - 4294967296.0f);
  }
}

}  // namespace

MipTexture MakeFacadeTexture(int seed, double texel_m) {
  Rng rng(0x5eed0000ULL + seed);
  const int w = 2048, h = 1024;
  const double m = 1.0 / texel_m;
  auto img = Plain(w, h, static_cast<float>(Uniform(rng, 0.35, 0.7)));
  AddFbm(&img, w, h, static_cast<int>(8 * m), 6, 0.05, rng);  // weathering at several scales
  AddWhite(&img, 0.035, rng);                                  // plaster/brick grain at texel scale
  // Floors: cornice band at each floor, windows on a per-building grid with per-window variety.
  const double floor_h = Uniform(rng, 2.9, 3.6) * m;
  const double pitch = Uniform(rng, 2.3, 3.6) * m;
  const double win_w = Uniform(rng, 0.35, 0.6) * pitch, win_h = Uniform(rng, 0.45, 0.6) * floor_h;
  const double frame = 0.08 * m;
  for (double fy = 0; fy + floor_h <= h + 1; fy += floor_h) {
    FillRect(&img, w, h, 0, fy, w, fy + 0.18 * m, static_cast<float>(Uniform(rng, 0.6, 0.85)), 0.8f);
    for (double wx = Uniform(rng, 0, pitch); wx + win_w < w; wx += pitch) {
      if (Uniform(rng, 0, 1) < 0.06) continue;  // blind wall patch
      const double x0 = wx, y0 = fy + 0.3 * floor_h;
      FillRect(&img, w, h, x0 - frame, y0 - frame, x0 + win_w + frame, y0 + win_h + frame,
               static_cast<float>(Uniform(rng, 0.7, 0.95)));
      const float glass = static_cast<float>(Uniform(rng, 0.05, 0.35));
      FillRect(&img, w, h, x0, y0, x0 + win_w, y0 + win_h, glass);
      // Reflections / curtains / lit rooms: each window different, so matches are unique.
      const double cut = Uniform(rng, 0.2, 0.8);
      if (Uniform(rng, 0, 1) < 0.5)
        FillRect(&img, w, h, x0, y0, x0 + win_w * cut, y0 + win_h, static_cast<float>(Uniform(rng, 0.3, 0.9)), 0.7f);
      if (Uniform(rng, 0, 1) < 0.3)
        FillRect(&img, w, h, x0, y0 + win_h * cut, x0 + win_w, y0 + win_h, static_cast<float>(Uniform(rng, 0.5, 1.0)), 0.6f);
      // Mullion.
      FillRect(&img, w, h, x0 + win_w * 0.5 - frame * 0.4, y0, x0 + win_w * 0.5 + frame * 0.4, y0 + win_h, 0.85f);
      // Sill.
      FillRect(&img, w, h, x0 - 2 * frame, y0 + win_h + frame, x0 + win_w + 2 * frame, y0 + win_h + 2.2 * frame, 0.9f);
    }
  }
  // Drainpipes.
  for (int i = 0; i < 6; ++i) {
    const double x = Uniform(rng, 0, w);
    FillRect(&img, w, h, x, 0, x + 0.12 * m, h, static_cast<float>(Uniform(rng, 0.1, 0.3)));
  }
  // Posters and graffiti over the whole facade height (the lower floors get most).
  AddGraffiti(&img, w, h, 0, h, 60, texel_m, rng);
  AddGraffiti(&img, w, h, h - 4 * m, h, 80, texel_m, rng);
  Clamp(&img);
  return MipTexture(w, h, std::move(img));
}

MipTexture MakeConcreteTexture(int seed, double texel_m) {
  Rng rng(0xc0c0000ULL + seed);
  const int w = 2048, h = 512;
  const double m = 1.0 / texel_m;
  auto img = Plain(w, h, static_cast<float>(Uniform(rng, 0.4, 0.6)));
  AddFbm(&img, w, h, static_cast<int>(6 * m), 6, 0.07, rng);
  AddWhite(&img, 0.05, rng);
  // Formwork joints and stains.
  const double panel = Uniform(rng, 1.0, 2.5) * m;
  for (double x = 0; x < w; x += panel) FillRect(&img, w, h, x, 0, x + 0.03 * m, h, 0.25f, 0.6f);
  for (int i = 0; i < 200; ++i) {
    const double x = Uniform(rng, 0, w), y = Uniform(rng, 0, h);
    FillRect(&img, w, h, x, y, x + Uniform(rng, 0.05, 0.4) * m, y + Uniform(rng, 0.3, 3.0) * m,
             static_cast<float>(Uniform(rng, 0.15, 0.75)), 0.5f);
  }
  // Tyre fenders, ladders, bollards along the quay edge.
  for (int i = 0; i < 40; ++i) {
    const double x = Uniform(rng, 0, w);
    FillRect(&img, w, h, x, Uniform(rng, 0, h * 0.5), x + Uniform(rng, 0.3, 1.0) * m, h,
             static_cast<float>(Uniform(rng, 0.02, 0.25)));
  }
  AddGraffiti(&img, w, h, 0, h, 40, texel_m, rng);
  Clamp(&img);
  return MipTexture(w, h, std::move(img));
}

MipTexture MakeContainerTexture(int seed, double texel_m) {
  Rng rng(0xc047ULL + seed);
  const int w = 2048, h = 512;
  const double m = 1.0 / texel_m;
  auto img = Plain(w, h, 0.5f);
  // Stacked containers 12.2 x 2.6 m, corrugation period 0.3 m, random paint and markings.
  const double cw = 12.2 * m, ch = 2.6 * m;
  for (double y = 0; y < h; y += ch)
    for (double x = -Uniform(rng, 0, cw); x < w; x += cw) {
      const float paint = static_cast<float>(Uniform(rng, 0.15, 0.8));
      FillRect(&img, w, h, x, y, x + cw - 0.05 * m, y + ch - 0.05 * m, paint);
      for (double cx = x; cx < x + cw; cx += 0.3 * m)
        FillRect(&img, w, h, cx, y, cx + 0.1 * m, y + ch, paint * 0.8f, 0.7f);
      for (int k = 0; k < 5; ++k) {
        const double lx = x + Uniform(rng, 0.5, 10) * m, ly = y + Uniform(rng, 0.2, 2.0) * m;
        FillRect(&img, w, h, lx, ly, lx + Uniform(rng, 0.2, 1.5) * m, ly + Uniform(rng, 0.1, 0.4) * m,
                 paint > 0.5f ? 0.1f : 0.9f);
      }
    }
  AddFbm(&img, w, h, static_cast<int>(4 * m), 5, 0.04, rng);
  AddWhite(&img, 0.03, rng);
  Clamp(&img);
  return MipTexture(w, h, std::move(img));
}

MipTexture MakeHullTexture(int seed, double texel_m) {
  Rng rng(0x4011ULL + seed);
  const int w = 512, h = 128;
  const double m = 1.0 / texel_m;
  auto img = Plain(w, h, 0.82f);
  FillRect(&img, w, h, 0, h * 0.55, w, h, 0.18f);                    // dark lower hull
  FillRect(&img, w, h, 0, h * 0.45, w, h * 0.5, 0.3f);                // stripe
  for (double x = 0.3 * m; x < w; x += Uniform(rng, 0.6, 1.2) * m)  // windows / portholes
    FillRect(&img, w, h, x, h * 0.12, x + Uniform(rng, 0.2, 0.5) * m, h * 0.3, static_cast<float>(Uniform(rng, 0.05, 0.4)));
  AddGraffiti(&img, w, h, h * 0.3, h * 0.45, 10, texel_m * 0.3, rng);  // name and numbers
  AddFbm(&img, w, h, static_cast<int>(1 * m), 4, 0.03, rng);
  AddWhite(&img, 0.02, rng);
  Clamp(&img);
  return MipTexture(w, h, std::move(img));
}

MipTexture MakeAsphaltTexture(int seed, double texel_m) {
  Rng rng(0xa5fULL + seed);
  const int w = 1024, h = 1024;
  const double m = 1.0 / texel_m;
  auto img = Plain(w, h, 0.3f);
  AddFbm(&img, w, h, static_cast<int>(4 * m), 6, 0.05, rng);
  AddWhite(&img, 0.06, rng);
  for (int i = 0; i < 30; ++i) {  // patches and cracks
    const double x = Uniform(rng, 0, w), y = Uniform(rng, 0, h);
    Stroke(&img, w, h, x, y, x + Uniform(rng, -2, 2) * m, y + Uniform(rng, -2, 2) * m,
           Uniform(rng, 0.02, 0.06) * m, 0.12f);
  }
  Clamp(&img);
  return MipTexture(w, h, std::move(img));
}

MipTexture MakeFoliageTexture(int seed, double texel_m) {
  Rng rng(0xf011ULL + seed);
  const int w = 1024, h = 512;
  const double m = 1.0 / texel_m;
  auto img = Plain(w, h, 0.25f);
  AddFbm(&img, w, h, static_cast<int>(6 * m), 7, 0.12, rng);
  AddWhite(&img, 0.05, rng);
  Clamp(&img);
  return MipTexture(w, h, std::move(img));
}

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
  Rng rng(0x401eULL + seed);
  auto img = Plain(size, size, 0.0f);
  AddFbm(&img, size, size, cell, octaves, 1.0, rng);
  double s2 = 0;
  for (float p : img) s2 += p * p;
  const float k = static_cast<float>(contrast / std::sqrt(s2 / img.size() + 1e-12));
  for (auto& p : img) p = 0.5f + k * p;
  return MipTexture(size, size, std::move(img));
}

MipTexture MakeGlintTexture(int size, int seed, int count) {
  Rng rng(0x611ULL + seed);
  auto img = Plain(size, size, 0.0f);
  for (int i = 0; i < count; ++i)
    FillDisc(&img, size, size, Uniform(rng, 0, size), Uniform(rng, 0, size), Uniform(rng, 0.6, 1.6),
             static_cast<float>(Uniform(rng, 0.5, 1.0)));
  return MipTexture(size, size, std::move(img));
}

}  // namespace stereocal::sim
