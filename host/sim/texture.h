#pragma once
// Table textures for the appearance conditions, a seeded integer PRNG, and bilinear sampling.
//
// Appearance ID: a solid green table with a subtle fixed grain (the same for every seed).
// App-OOD: the same table plus randomly placed, randomly oriented colourful square patches drawn
// from `seed`. Everything is computed with integer hashing and +,*,/ so that a seed gives the
// same texels on every machine (no std:: distributions, no libm).
//
// Texture layout (see render.h): rows from the box's +y edge (row 0) to its -y edge, columns from
// -x to +x, so the texture looks like an image of the table seen from above. Choose
// texels_w / texels_h equal to the table's x / y extent ratio so that texels (and patches) are
// square on the table.
#include <cstdint>

#include "sim/render.h"

namespace dpga::sim {

// splitmix64 (Steele, Lea, Flood 2014): advances `state` and returns the next 64-bit output.
inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
// Uniform double in [0, 1) from the top 53 bits.
inline double uniform01(uint64_t& state) { return static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53; }

// Base colour of the table (8-bit RGB).
constexpr uint8_t kTableGreen[3] = {52, 140, 70};

struct TablePatchOptions {
  int count = 12;           // number of squares
  double min_side = 0.05;   // side length as a fraction of the texture width
  double max_side = 0.12;
};

// Builds a texels_w x texels_h table texture (1..8192 each; bad sizes throw dpga::Error).
// `seed` only matters when `patches` is true.
Texture make_table_texture(bool patches, uint64_t seed, int texels_w, int texels_h,
                           const TablePatchOptions& patch_options = {});

// Bilinear sample at texture coordinates (u, v) in [0, 1] (clamped to the edge texels; texel
// centres at ((i + 0.5) / width, (j + 0.5) / height)). Writes RGB in [0, 1].
inline void sample_bilinear(const Texture& t, float u, float v, float out[3]) {
  float tx = u * static_cast<float>(t.width) - 0.5f;
  float ty = v * static_cast<float>(t.height) - 0.5f;
  tx = tx < 0.f ? 0.f : (tx > static_cast<float>(t.width - 1) ? static_cast<float>(t.width - 1) : tx);
  ty = ty < 0.f ? 0.f : (ty > static_cast<float>(t.height - 1) ? static_cast<float>(t.height - 1) : ty);
  const int x0 = static_cast<int>(tx), y0 = static_cast<int>(ty);  // tx, ty >= 0: truncation = floor
  const float fx = tx - static_cast<float>(x0), fy = ty - static_cast<float>(y0);
  const int x1 = x0 + 1 < t.width ? x0 + 1 : x0, y1 = y0 + 1 < t.height ? y0 + 1 : y0;
  const uint8_t* r0 = t.rgb.data() + static_cast<size_t>(y0) * t.width * 3;
  const uint8_t* r1 = t.rgb.data() + static_cast<size_t>(y1) * t.width * 3;
  const float w00 = (1.f - fx) * (1.f - fy), w01 = fx * (1.f - fy), w10 = (1.f - fx) * fy, w11 = fx * fy;
  for (int c = 0; c < 3; ++c) {
    const float s = ((w00 * r0[x0 * 3 + c] + w01 * r0[x1 * 3 + c]) + w10 * r1[x0 * 3 + c]) + w11 * r1[x1 * 3 + c];
    out[c] = s * (1.f / 255.f);
  }
}

}  // namespace dpga::sim
