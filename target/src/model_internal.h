// Internal to the target library: section look-up in a validated blob and the arena plan shared
// by model.cpp (checked once at init), encoder.cpp, unet1d.cpp and policy.cpp.
#ifndef DPGA_TARGET_MODEL_INTERNAL_H
#define DPGA_TARGET_MODEL_INTERNAL_H

#include "dpga/dpga.h"

namespace dpga {
namespace detail {

constexpr uint32_t kModelMagic = 0x4C444F4Du;   // "MODL"
constexpr uint32_t kPolicyMagic = 0x594C4F50u;  // "POLY"

// Section data by id (binary search of the sorted table); null if absent. Validated blobs have
// every section of fmt::for_each_section, aligned to 16, so callers cast without checks.
const uint8_t* section(const Model& m, uint32_t id);
inline const int32_t* sec_i32(const Model& m, uint32_t comp, uint32_t layer, uint32_t role) {
  return reinterpret_cast<const int32_t*>(section(m, fmt::section_id(comp, layer, role)));
}
inline const int8_t* sec_i8(const Model& m, uint32_t comp, uint32_t layer, uint32_t role) {
  return reinterpret_cast<const int8_t*>(section(m, fmt::section_id(comp, layer, role)));
}

// Byte offsets of the arena's regions (each a multiple of 16), following the terms of
// fmt::arena_bytes in order. `end` is what the plan uses; init refuses a model whose plan does
// not fit its header's arena_bytes.
struct ArenaPlan {
  // encoder phase
  uint32_t stem, act[3];          // stem output, three backbone activations
  uint32_t tok[10];               // transformer token buffers [L][E] int8
  uint32_t ffn;                   // [L][F]
  uint32_t probs, scores;         // one head: int16 [L][L], int8 [L][L]
  uint32_t dec;                   // decoder temporaries: 10 x [K][E] (inside the stem region)
  // persistent
  uint32_t features;              // [To][C][K] x (E int8 + 2 int32)
  // U-Net phase
  uint32_t x, eps;                // int16 [Ta][Da]
  uint32_t skips;                 // sum_l (Ta >> l) d_l int8
  uint32_t work[6];               // int8, widest each
  uint32_t film;                  // int32 G accumulators, 2 out per residual block
  uint32_t scratch;               // int32 conv-transpose scratch / FiLM Sc, Bc
  uint32_t cond;                  // int8 mg [Dg] (persistent)
  uint32_t end;
};
// false if the plan cannot serve these dimensions (see docs/model-format.md "Target notes").
bool arena_plan(const fmt::Dims& d, ArenaPlan* plan);

// Stages of the policy step (encoder.cpp, unet1d.cpp).
// Encodes one camera's frame: f [K][E] int8 and p [K][2] unit Q16 (the arena's encoder regions).
void encode_camera(const Model& m, int32_t camera, const uint8_t* rgb, int8_t* f, int32_t* p);
// The backbone alone (stem, max pool, residual blocks) on rgb - 128 staged in the arena (rgb may
// be the staging area itself): returns the feature map [h][w][c] (in the arena) and its size.
int8_t* backbone_camera(const Model& m, int32_t camera, const uint8_t* rgb, int32_t* h, int32_t* w, int32_t* c);
// dp family (global_encoder.cpp): the global feature g [E] int8 of one camera; mop-* first draw
// the markers at marker_px (Q16 pixels, where marker_on[k] != 0) on a copy of the frame.
void encode_camera_global(const Model& m, int32_t camera, const uint8_t* rgb, const TrackPoint* marker_px,
                          const int32_t* marker_on, int8_t* g);
// Per policy step: FiLM accumulators G of every residual block from mg (the arena's cond).
void film_accumulate(const Model& m);
// The whole sampler: initial noise from seed, ddim_steps U-Net evaluations and DDIM updates;
// leaves the final sample in the arena's x; eps_trace may be null.
void ddim_sample(const Model& m, uint64_t seed, int16_t* eps_trace);

inline int16_t* arena_i16(const Model& m, uint32_t off) { return reinterpret_cast<int16_t*>(m.arena + off); }
inline int32_t* arena_i32(const Model& m, uint32_t off) { return reinterpret_cast<int32_t*>(m.arena + off); }
inline int8_t* arena_i8(const Model& m, uint32_t off) { return reinterpret_cast<int8_t*>(m.arena + off); }
ArenaPlan plan_of(const Model& m);

// Conv/linear record (in_zp, out_zp, act_min, act_max) + per-channel mult/shift as a Requant.
inline kernels::Requant conv_requant(const Model& m, uint32_t comp, uint32_t layer, int32_t* in_zp) {
  const int32_t* p = sec_i32(m, comp, layer, fmt::kParams);
  *in_zp = p[0];
  return kernels::Requant{sec_i32(m, comp, layer, fmt::kMult), sec_i32(m, comp, layer, fmt::kShift), 1, p[1], p[2],
                          p[3]};
}
inline kernels::AddParams add_params(const Model& m, uint32_t comp, uint32_t layer) {
  const int32_t* p = sec_i32(m, comp, layer, fmt::kParams);
  return kernels::AddParams{p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11]};
}
// group_norm_s8 of layer `layer` over [len][channels] in `groups` groups.
void norm_layer(const Model& m, uint32_t comp, uint32_t layer, const int8_t* in, int32_t len, int32_t channels,
                int32_t groups, int8_t* out);
// The same with an int16 output (group_norm_s8_s16; U-Net norms chosen int16).
void norm_layer_s16(const Model& m, uint32_t comp, uint32_t layer, const int8_t* in, int32_t len, int32_t channels,
                    int32_t groups, int16_t* out);
// int16 in and out (group_norm_s16; the int16 U-Net).
void norm_layer_s16_s16(const Model& m, uint32_t comp, uint32_t layer, const int16_t* in, int32_t len,
                        int32_t channels, int32_t groups, int16_t* out);

}  // namespace detail
}  // namespace dpga

#endif
