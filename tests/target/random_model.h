// A random-weight .dpga blob for the target tests, built on the target itself (no heap, no
// float): the header and section table of docs/model-format.md, every section of
// fmt::for_each_section filled from Philox with parameters in the documented ranges and scales
// that keep activations spread (so the graph is exercised, not saturated). Written from the spec
// only; it is not the quantizer's output and says nothing about accuracy.
#ifndef DPGA_TESTS_TARGET_RANDOM_MODEL_H
#define DPGA_TESTS_TARGET_RANDOM_MODEL_H

#include <stdint.h>
#include <string.h>

#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "dpga_shared/model_format.h"
#include "dpga_shared/philox.h"

namespace dpga {
namespace test {

// Tiny dimensions: fast under every emulator, every graph path present.
inline fmt::Dims tiny_dims(int32_t variant) {
  fmt::Dims d;
  memset(&d, 0, sizeof d);
  d.variant = variant; d.cameras = 1; d.image_width = 32; d.image_height = 24; d.keypoints = 2;
  d.obs_horizon = 2; d.action_horizon = 8; d.action_execute = 4; d.state_dim = 4; d.action_dim = 3;
  d.stages = 2; d.stage_widths[0] = 8; d.stage_widths[1] = 16; d.blocks_per_stage = 1;
  d.d_model = 16; d.heads = 2; d.ffn_dim = 32; d.encoder_layers = 1; d.decoder_layers = 1;
  d.unet_levels = 2; d.down_dims[0] = 8; d.down_dims[1] = 16; d.kernel_size = 3; d.groups = 4;
  d.step_embed_dim = 8; d.ddim_steps = 3; d.train_steps = 100;
  d.ddim_timesteps[0] = 66; d.ddim_timesteps[1] = 33; d.ddim_timesteps[2] = 0;
  return d;
}

// The m7 sizes (models/configs/m7.json), for footprint and speed figures.
inline fmt::Dims m7_dims() {
  fmt::Dims d;
  memset(&d, 0, sizeof d);
  d.variant = fmt::kVariantDefault; d.cameras = 1; d.image_width = 128; d.image_height = 96; d.keypoints = 2;
  d.obs_horizon = 2; d.action_horizon = 16; d.action_execute = 8; d.state_dim = 7; d.action_dim = 7;
  d.stages = 3; d.stage_widths[0] = 16; d.stage_widths[1] = 32; d.stage_widths[2] = 64; d.blocks_per_stage = 2;
  d.d_model = 64; d.heads = 4; d.ffn_dim = 128; d.encoder_layers = 2; d.decoder_layers = 2;
  d.unet_levels = 3; d.down_dims[0] = 32; d.down_dims[1] = 64; d.down_dims[2] = 128; d.kernel_size = 5;
  d.groups = 8; d.step_embed_dim = 64; d.ddim_steps = 8; d.train_steps = 100;
  for (int i = 0; i < 8; ++i) d.ddim_timesteps[i] = 84 - 12 * i;
  return d;
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : seed_(seed) {}
  uint32_t next() {
    const uint64_t i = i_++;
    return philox_block(seed_, i / 4, 0x54455354u).v[i % 4];
  }
  int32_t range(int32_t lo, int32_t hi) { return lo + int32_t(next() % uint32_t(hi - lo + 1)); }
 private:
  uint64_t seed_;
  uint64_t i_ = 0;
};

inline int32_t bitlen(uint32_t v) { int32_t n = 0; while (v) { ++n; v >>= 1; } return n; }

inline bool has_role(const fmt::Dims& d, uint32_t comp, uint32_t layer, uint32_t role) {
  bool found = false;
  fmt::for_each_section(d, [&](uint32_t id, uint32_t, uint32_t) { found = found || id == fmt::section_id(comp, layer, role); });
  return found;
}
inline bool has_bias(const fmt::Dims& d, uint32_t comp, uint32_t layer) { return has_role(d, comp, layer, fmt::kBias); }
inline bool has_bias64(const fmt::Dims& d, uint32_t comp, uint32_t layer) {
  bool found = false;
  fmt::for_each_section(d, [&](uint32_t id, uint32_t t, uint32_t) {
    found = found || (id == fmt::section_id(comp, layer, fmt::kBias) && t == fmt::kI64);
  });
  return found;
}

inline uint32_t random_blob_bytes(const fmt::Dims& d) {
  uint32_t count = 0, end = 0;
  fmt::for_each_section(d, [&](uint32_t, uint32_t, uint32_t) { ++count; });
  end = fmt::round16(fmt::kHeaderBytes + fmt::kSectionEntryBytes * count);
  fmt::for_each_section(d, [&](uint32_t, uint32_t t, uint32_t n) { end = fmt::round16(end) + n * fmt::dtype_bytes(t); });
  return end;
}

// Writes the blob into out (capacity bytes, 16-aligned); returns its size or 0 if it does not fit.
inline uint32_t build_random_blob(const fmt::Dims& d, uint64_t seed, uint8_t* out, uint32_t capacity) {
  const uint32_t total = random_blob_bytes(d);
  if (total > capacity) return 0;
  memset(out, 0, total);
  Rng rng(seed);
  uint32_t count = 0;
  fmt::for_each_section(d, [&](uint32_t, uint32_t, uint32_t) { ++count; });
  le::write_u32(out + fmt::off::kMagic, fmt::kMagic);
  le::write_u32(out + fmt::off::kVersion, fmt::kVersion);
  le::write_u32(out + fmt::off::kBlobBytes, total);
  le::write_i32(out + fmt::off::kHeaderBytes, int32_t(fmt::kHeaderBytes));
  le::write_i32(out + fmt::off::kSectionCount, int32_t(count));
  le::write_i32(out + fmt::off::kArenaBytes, int32_t(fmt::arena_bytes(d)));
  fmt::write_dims(d, out);
  le::write_u32(out + fmt::off::kSeedStream, fmt::kNoiseStream);
  memcpy(out + fmt::off::kTaskName, "random", 6);
  for (int c = 0; c < d.cameras; ++c) out[fmt::off::kKeypointDynamic + 4 * c] = 1;  // keypoint 0 dynamic
  const uint32_t t_eps = fmt::section_id(fmt::kUnet, fmt::unet::tail_base(d) + fmt::unet::kEpsConv, 0) >> 4;
  uint32_t index = 0, at = fmt::round16(fmt::kHeaderBytes + fmt::kSectionEntryBytes * count);
  uint32_t taps = 1;      // taps of the current layer (weights / out channels)
  bool bias64 = false;
  fmt::for_each_section(d, [&](uint32_t id, uint32_t t, uint32_t n) {
    at = fmt::round16(at);
    uint8_t* e = out + fmt::kHeaderBytes + fmt::kSectionEntryBytes * index++;
    le::write_u32(e, id); le::write_u32(e + 4, t); le::write_u32(e + 8, at); le::write_u32(e + 12, n * fmt::dtype_bytes(t));
    uint8_t* p = out + at;
    at += n * fmt::dtype_bytes(t);
    const uint32_t role = id & 15u, comp = id >> 16, layer = (id >> 4) & 0xFFFu;
    auto i32 = [p](uint32_t i, int32_t v) { le::write_i32(p + 4 * i, v); };
    const int32_t zp_small = 6;
    if (comp == fmt::kGlobal) {
      if (layer == fmt::glob::kDdim) {
        for (uint32_t k = 0; k < n / fmt::kDdimCoeffs; ++k) {
          const int64_t one = int64_t(1) << 32;
          // Odd steps get a noise coefficient (eta > 0), even ones none, so both paths run.
          const int64_t c[fmt::kDdimCoeffs] = {one + int64_t(rng.next()), int64_t(rng.next()) * 2,
                                               one / 2 + int64_t(rng.next() >> 1), int64_t(rng.next() >> 1),
                                               k % 2 == 1 ? int64_t(rng.next() >> 2) : 0};
          for (int j = 0; j < fmt::kDdimCoeffs; ++j) le::write_u64(p + 8 * (fmt::kDdimCoeffs * k + j), uint64_t(c[j]));
        }
      } else if (layer == fmt::glob::kNormalizer) {
        for (uint32_t i = 0; i < n; ++i)
          i32(i, role == fmt::kConst || role == fmt::kExtra2 ? rng.range(-65536, 65536) : rng.range(32768, 131072));
      } else if (role == fmt::kParams && n == fmt::kConvertParams) {
        i32(0, (1 << 30) + int32_t(rng.next() >> 3)); i32(1, -9); i32(2, rng.range(-zp_small, zp_small));
      } else if (role == fmt::kParams) {
        i32(0, rng.range(-zp_small, zp_small));
      } else {
        for (uint32_t i = 0; i < n; ++i) p[i] = uint8_t(rng.next());
      }
      return;
    }
    switch (role) {
      case fmt::kParams:
        if (n == fmt::kConvParams && layer == t_eps) {
          i32(0, rng.range(-zp_small, zp_small)); i32(1, 0); i32(2, -32768); i32(3, 32767);
        } else if (n == fmt::kConvParams && has_bias(d, comp, layer)) {  // in_zp, out_zp, act_min, act_max
          const bool s16_in = comp == fmt::kUnet && has_bias64(d, comp, layer);
          const int32_t out_zp = rng.range(-zp_small, zp_small);
          i32(0, s16_in ? 0 : rng.range(-zp_small, zp_small)); i32(1, out_zp);
          i32(2, -128); i32(3, 127);  // no fused ReLU: keeps the random graph lively
        } else if (n == fmt::kConvParams) {  // film / pv: zp, mult, shift, out_zp
          const bool film = comp == fmt::kUnet;
          i32(0, rng.range(-zp_small, zp_small)); i32(1, (1 << 30) + int32_t(rng.next() >> 3));
          i32(2, film ? -12 : -15); i32(3, rng.range(-zp_small, zp_small));
        } else if (n == fmt::kAddParams) {
          const int32_t v[12] = {rng.range(-zp_small, zp_small), (1 << 30) + int32_t(rng.next() >> 3), -1,
                                 rng.range(-zp_small, zp_small), (1 << 30) + int32_t(rng.next() >> 3), -1, 20,
                                 (1 << 30) + int32_t(rng.next() >> 3), -19, rng.range(-zp_small, zp_small), -128, 127};
          for (int i = 0; i < 12; ++i) i32(uint32_t(i), v[i]);
        } else if (n == fmt::kNormParams) {
          const int32_t v[6] = {rng.range(-zp_small, zp_small), 1000, 0, rng.range(-zp_small, zp_small), -128, 127};
          for (int i = 0; i < 6; ++i) i32(uint32_t(i), v[i]);
        } else if (n == fmt::kScoresParams) {
          const int32_t v[5] = {rng.range(-zp_small, zp_small), rng.range(-zp_small, zp_small),
                                (1 << 30) + int32_t(rng.next() >> 3), -3, rng.range(-zp_small, zp_small)};
          for (int i = 0; i < 5; ++i) i32(uint32_t(i), v[i]);
        } else if (n == fmt::kConcatParams) {
          const int32_t v[8] = {rng.range(-zp_small, zp_small), (1 << 30) + int32_t(rng.next() >> 3), 0,
                                rng.range(-zp_small, zp_small), (1 << 30) + int32_t(rng.next() >> 3), 0,
                                rng.range(-zp_small, zp_small), 0};
          for (int i = 0; i < 8; ++i) i32(uint32_t(i), v[i]);
        } else {
          for (uint32_t i = 0; i < n; ++i) i32(i, rng.range(-zp_small, zp_small));
        }
        break;
      case fmt::kWeights:
        if (t == fmt::kI32) {  // override pseudoinverse
          for (uint32_t i = 0; i < n; ++i) i32(i, rng.range(-(1 << 14), 1 << 14));
        } else {
          for (uint32_t i = 0; i < n; ++i) p[i] = uint8_t(int8_t(rng.range(-127, 127)));
        }
        taps = n;
        break;
      case fmt::kBias:
        bias64 = t == fmt::kI64;
        if (bias64) {
          for (uint32_t i = 0; i < n; ++i) le::write_u64(p + 8 * i, uint64_t(int64_t(rng.range(-100000, 100000))));
        } else {
          for (uint32_t i = 0; i < n; ++i) i32(i, rng.range(-2000, 2000));
        }
        taps = n ? taps / n : 1;
        break;
      case fmt::kMult:
        for (uint32_t i = 0; i < n; ++i) i32(i, (1 << 30) + int32_t(rng.next() >> 3));
        break;
      case fmt::kShift: {
        const bool norm = has_role(d, comp, layer, fmt::kGamma);
        for (uint32_t i = 0; i < n; ++i) {
          int32_t s = -(bitlen(taps) / 2 + 4);
          if (bias64) s = -(bitlen(taps) / 2 + 13);
          if (layer == t_eps) s = -2;
          if (comp != fmt::kUnet && layer == fmt::enc::after_backbone(d) + fmt::enc::kHead) s = 1;
          if ((layer & 15u) == fmt::unet::kFilm && comp == fmt::kUnet && layer < fmt::unet::tail_base(d))
            s = i < n / 2 ? -2 : 2;
          if (norm) s = -16;
          i32(i, s);
        }
        bias64 = false;
        break;
      }
      case fmt::kTable:
        if (t == fmt::kU16) {
          uint32_t v = 32768;
          for (uint32_t i = 0; i < n; ++i) { le::write_u16(p + 2 * i, uint16_t(v)); v = v * 61 / 64; }
        } else if (t == fmt::kI32) {
          for (uint32_t i = 0; i < n; ++i) i32(i, rng.range(-20000, 20000));
        } else {
          for (uint32_t i = 0; i < n; ++i) p[i] = uint8_t(int8_t((int32_t(i) - 128) * 3 / 4 + rng.range(-3, 3)));
        }
        break;
      case fmt::kGamma:
        for (uint32_t i = 0; i < n; ++i) le::write_i16(p + 2 * i, int16_t(rng.range(1000, 4000)));
        break;
      default:
        for (uint32_t i = 0; i < n; ++i) p[i] = uint8_t(rng.next());
    }
  });
  le::write_u32(out + fmt::off::kCrc, crc32(out + fmt::kCrcStart, total - fmt::kCrcStart));
  return total;
}

// Recomputes the CRC after an edit (tests that reach the checks behind it).
inline void fix_crc(uint8_t* blob) {
  const uint32_t n = le::read_u32(blob + fmt::off::kBlobBytes);
  le::write_u32(blob + fmt::off::kCrc, crc32(blob + fmt::kCrcStart, n - fmt::kCrcStart));
}

}  // namespace test
}  // namespace dpga

#endif
