#pragma once
// The host integer reference of the .dpga graph (docs/model-format.md §3): plain loops written
// from docs/fixed-point.md and docs/quantization.md, independent of target/. It records every
// intermediate so the target's outputs can be compared stage by stage (golden vectors).
//
// Shapes (C cameras, K keypoints per camera, E d_model, L tokens, To obs horizon, Ta/Da action
// chunk, Ds state dim, zw = E or 2 (coord), Dg cond dim):
//   image     [C][H][W][3] uint8 RGB per frame
//   state     [To][Ds] int32 Q16 raw (dataset units)
//   override  per obs step: mask [C*K], unit coordinates [C*K][2] Q16
#include <cstdint>
#include <vector>

#include "quant/quantized_model.h"

namespace dpga::quant {

struct CameraTrace {
  std::vector<int8_t> stem;                          // [H/2][W/2][w0] after ReLU
  std::vector<int8_t> backbone;                      // [h][w][Cb]
  std::vector<int8_t> tokens;                        // [L][E] input_proj output
  std::vector<std::vector<int8_t>> encoder_layers;   // each [L][E]
  std::vector<int8_t> memory_pos;                    // [L][E]
  std::vector<std::vector<int8_t>> decoder_layers;   // each [K][E]
  std::vector<int8_t> features;                      // [K][E]; dp family: the global feature g [E]
  std::vector<int32_t> keypoints_q16;                // [K][2] unit coordinates (empty: dp family)
  // dp family only (model-format.md 3.6):
  std::vector<int8_t> pool;                          // [L][Nk] pool conv output (softmax logits)
  std::vector<int16_t> spatial_probs;                // [Nk][L] Q15
  std::vector<int8_t> spatial_coords;                // [Nk][2] expected (x, y) per channel
};

struct FrameTrace {
  std::vector<CameraTrace> cameras;
};

struct KeypointOverride {
  std::vector<uint8_t> mask;       // [C*K], 1 = overridden
  std::vector<int32_t> unit_q16;   // [C*K][2]
};

struct SampleTrace {
  std::vector<int16_t> x_init;              // [Ta][Da] Q12
  std::vector<std::vector<int16_t>> eps;    // per DDIM step [Ta][Da] Q12
  std::vector<std::vector<int16_t>> x;      // per DDIM step, the sample after the update
  std::vector<int32_t> actions_q16;         // [Ta][Da]
};

class IntReference {
 public:
  explicit IntReference(const QuantizedModel& m);

  // rgb: [C][H][W][3]; for mop-* the markers must already be drawn (IntPolicy draws them).
  FrameTrace encode_frame(const uint8_t* rgb) const;
  // Mish(global cond) int8 [Dg] from To frames (oldest first), state [To][Ds] Q16 and optional
  // overrides (To entries; nullptr = none). `merged` (optional) receives the int8 z of every
  // keypoint after the override merge, [To][C*K][zw] (coord: the int8 coordinates).
  std::vector<int8_t> condition(const FrameTrace* frames, const int32_t* state_q16, const KeypointOverride* overrides,
                                std::vector<int8_t>* merged) const;
  SampleTrace sample(const std::vector<int8_t>& mish_cond, uint64_t seed) const;
  // The U-Net alone: eps [Ta][Da] for sample x at DDIM step index k (film_g from film_accumulators).
  std::vector<int16_t> unet(const std::vector<int16_t>& x, int k, const std::vector<std::vector<int32_t>>& film_g) const;
  std::vector<std::vector<int32_t>> film_accumulators(const std::vector<int8_t>& mish_cond) const;

  const QuantizedModel& model() const { return m_; }

 private:
  // The int16 U-Net (Dims::unet_s16), model-format.md §3.4 "int16 U-Net".
  std::vector<int16_t> unet_s16(const std::vector<int16_t>& x, int k, const std::vector<std::vector<int32_t>>& film_g) const;
  const QuantizedModel& m_;
};

// Pixel <-> unit conversions of model-format.md §3.2, Q16.
int32_t pixel_to_unit_q16(int32_t px_q16, int32_t size);
int32_t unit_to_pixel_q16(int32_t unit_q16, int32_t size);

}  // namespace dpga::quant
