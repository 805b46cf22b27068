// A built-in synthetic scene for the example firmware and the cross-architecture tracker test,
// generated with integers only (no float on the target): Philox noise on a coarse grid, two
// octaves, bilinearly interpolated, translated by a known sub-pixel offset in Q8 pixels.
#ifndef DPGA_EXAMPLE_SCENE_H
#define DPGA_EXAMPLE_SCENE_H

#include <stdint.h>

#include "dpga_shared/philox.h"

namespace dpga {
namespace example {

// Coarse random grid value at integer grid node (i, j) of octave `o` (0..255).
inline int32_t grid_value(int32_t i, int32_t j, uint32_t o) {
  const Philox4x32 b = philox_block(0x5CE4E5EEDull + o, (static_cast<uint64_t>(static_cast<uint32_t>(j)) << 32) |
                                                         static_cast<uint32_t>(i), 11);
  return static_cast<int32_t>(b.v[0] & 255u);
}

// Bilinear interpolation of octave o (grid spacing `spacing` px) at (u, v) in Q8 pixels.
inline int32_t octave_q8(int32_t u, int32_t v, int32_t spacing, uint32_t o) {
  // Grid coordinates in Q8; floor division for negative coordinates too.
  const int32_t gu = u / spacing - ((u % spacing) < 0 ? 1 : 0);
  const int32_t gv = v / spacing - ((v % spacing) < 0 ? 1 : 0);
  const int32_t i = gu >> 8, j = gv >> 8, fu = gu & 255, fv = gv & 255;
  const int32_t top = grid_value(i, j, o) * (256 - fu) + grid_value(i + 1, j, o) * fu;
  const int32_t bot = grid_value(i, j + 1, o) * (256 - fu) + grid_value(i + 1, j + 1, o) * fu;
  return top * (256 - fv) + bot * fv;  // value * 2^16
}

// Scene intensity at (u, v) Q8 pixels: 5/8 of a 6-px octave + 3/8 of a 3-px octave, 0..255.
inline uint8_t scene_pixel(int32_t u, int32_t v) {
  const int32_t a = octave_q8(u, v, 6, 0), b = octave_q8(u, v, 3, 1);
  return static_cast<uint8_t>((5 * (a >> 3) + 3 * (b >> 3) + (1 << 15)) >> 16);
}

// Frame of w x h pixels showing the scene moved by (ox, oy) Q8 px: pixel(x, y) = S(x - ox, y - oy).
inline void render_frame(uint8_t* out, int32_t w, int32_t h, int32_t ox_q8, int32_t oy_q8) {
  for (int32_t y = 0; y < h; ++y)
    for (int32_t x = 0; x < w; ++x) out[y * w + x] = scene_pixel(x * 256 - ox_q8, y * 256 - oy_q8);
}

}  // namespace example
}  // namespace dpga

#endif
