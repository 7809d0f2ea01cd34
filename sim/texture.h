// Textures are images looked up bilinearly with mip levels (trilinear filtering), not procedural
// noise evaluated per sample: the procedural generators below run once per scene, at load time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace stereocal::sim {

// Grey texture with a mip pyramid. Sizes are powers of two so that wrapping (repeat) is a mask.
class MipTexture {
 public:
  MipTexture() = default;
  // `texels` row-major, width x height, both powers of two.
  MipTexture(int width, int height, std::vector<float> texels);

  // (u, v) in level-0 texels (texel centres at integers + 0.5 as in GL), `footprint` the size of
  // the sample's footprint in level-0 texels; repeat wrap.
  float Sample(float u, float v, float footprint) const;
  // Bilinear in the nearest mip level only (half the cost of Sample): for the low-contrast sea
  // and cloud layers where a level switch is invisible.
  float SampleFast(float u, float v, float footprint) const;
  int width() const { return w_.empty() ? 0 : w_[0]; }
  int height() const { return h_.empty() ? 0 : h_[0]; }
  bool empty() const { return levels_.empty(); }

 private:
  float Bilinear(int level, float u, float v) const;
  std::vector<std::vector<float>> levels_;
  std::vector<int> w_, h_;
};

// Procedural generators (deterministic in `seed`). Output sizes are powers of two; values 0..1.
MipTexture MakeFacadeTexture(int seed, double texel_m);
MipTexture MakeConcreteTexture(int seed, double texel_m);
MipTexture MakeContainerTexture(int seed, double texel_m);
MipTexture MakeHullTexture(int seed, double texel_m);
MipTexture MakeAsphaltTexture(int seed, double texel_m);
MipTexture MakeFoliageTexture(int seed, double texel_m);
MipTexture MakeTexture(const std::string& kind, int seed, double texel_m);
// Tileable fractal noise, mean 0.5, std about `contrast`; `cell` is the coarsest feature size in
// texels.
MipTexture MakeNoiseTexture(int size, int seed, int cell, int octaves, double contrast);
// Sparse bright dots (sun glints) on black.
MipTexture MakeGlintTexture(int size, int seed, int count);

}  // namespace stereocal::sim
