// The dp / mop-* encoder (docs/model-format.md section 3.6), one camera: [MOP markers drawn on a
// copy of the frame] -> backbone (encoder.cpp) -> pool 1x1 conv (Cb -> Nk) -> spatial softmax
// (integer softmax over each channel's h x w map, expected x and y per channel) -> linear
// (2 Nk -> E) -> the global feature g [E] int8. Buffers: the arena plan (token region).
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"
#include "model_internal.h"

namespace dpga {
namespace detail {
namespace {

// linspace(-1, 1, n)[i] in Q14: div_round(2^15 i, n - 1) - 2^14 (0 for n = 1).
int32_t grid_q14(int32_t i, int32_t n) {
  if (n <= 1) return 0;
  const int32_t num = 32768 * i, den = n - 1;
  return (2 * num + den) / (2 * den) - 16384;
}

}  // namespace

void encode_camera_global(const Model& m, int32_t camera, const uint8_t* rgb, const TrackPoint* marker_px,
                          const int32_t* marker_on, int8_t* g) {
  const fmt::Dims& d = m.dims;
  const ArenaPlan plan = plan_of(m);
  const uint32_t comp = uint32_t(1 + camera), ab = fmt::enc::after_backbone(d);
  const int32_t W = d.image_width, H = d.image_height, nk = d.spatial_keypoints, E = d.d_model;
  if (fmt::draws_markers(d.variant)) {
    // The markers go on a copy in the staging area; backbone_camera converts it in place.
    uint8_t* copy = m.arena + plan.act[0];
    memcpy(copy, rgb, size_t(W) * size_t(H) * 3u);
    draw_markers_u8(copy, W, H, marker_px, marker_on, d.keypoints,
                    d.variant == fmt::kVariantMopBox ? kMarkerBox : kMarkerPoint, marker_default_style(W));
    rgb = copy;
  }
  int32_t h, w, cb;
  const int8_t* fmap = backbone_camera(m, camera, rgb, &h, &w, &cb);
  const int32_t L = h * w;
  // Pool conv (1x1 = linear over the L positions) -> [L][Nk], then per channel rows [Nk][L].
  int8_t* logits = arena_i8(m, plan.act[1]);
  int32_t zp;
  kernels::Requant rq = conv_requant(m, comp, ab + fmt::enc::kPoolConv, &zp);
  kernels::linear_s8(fmap, zp, L, cb, sec_i8(m, comp, ab + fmt::enc::kPoolConv, fmt::kWeights),
                     sec_i32(m, comp, ab + fmt::enc::kPoolConv, fmt::kBias), nk, rq, logits);
  int8_t* rows = arena_i8(m, plan.tok[0]);
  int16_t* probs = arena_i16(m, plan.tok[0] + fmt::round16(uint32_t(nk * L)));
  int8_t* coords = arena_i8(m, plan.tok[0] + fmt::round16(uint32_t(nk * L)) + fmt::round16(uint32_t(2 * nk * L)));
  for (int32_t l = 0; l < L; ++l)
    for (int32_t c = 0; c < nk; ++c) rows[c * L + l] = logits[l * nk + c];
  const uint16_t* table = reinterpret_cast<const uint16_t*>(
      section(m, fmt::section_id(comp, ab + fmt::enc::kSpatialSoftmax, fmt::kTable)));
  kernels::softmax_s8_s16(rows, nk, L, table, probs);
  // Expectation: sum_l P (Q15) x grid (Q14); sum P <= 2^15 + L, so |acc| < 2^30 (exact in int32).
  const int32_t* ep = sec_i32(m, comp, ab + fmt::enc::kSpatialSoftmax, fmt::kParams);
  for (int32_t c = 0; c < nk; ++c) {
    int32_t ax = 0, ay = 0;
    const int16_t* p = probs + c * L;
    for (int32_t l = 0; l < L; ++l) {
      ax += int32_t(p[l]) * grid_q14(l % w, w);
      ay += int32_t(p[l]) * grid_q14(l / w, h);
    }
    coords[2 * c] = fx::requantize_to_int8(ax, ep[0], ep[1], ep[2]);
    coords[2 * c + 1] = fx::requantize_to_int8(ay, ep[0], ep[1], ep[2]);
  }
  rq = conv_requant(m, comp, ab + fmt::enc::kGlobalLinear, &zp);
  kernels::linear_s8(coords, zp, 1, 2 * nk, sec_i8(m, comp, ab + fmt::enc::kGlobalLinear, fmt::kWeights),
                     sec_i32(m, comp, ab + fmt::enc::kGlobalLinear, fmt::kBias), E, rq, g);
}

}  // namespace detail
}  // namespace dpga
