// Internal helper of the kernels: the per-channel output stage shared by every accumulating
// kernel (docs/fixed-point.md, "Output stage").
#ifndef DPGA_TARGET_KERNELS_REQUANT_INTERNAL_H
#define DPGA_TARGET_KERNELS_REQUANT_INTERNAL_H

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"

namespace dpga {
namespace kernels {
namespace detail {

// clamp(zp + requantize(acc, m[c], s[c]), act_min, act_max), in int32 (callers narrow).
inline int32_t output_stage(int32_t acc, const Requant& rq, int32_t channel) {
  const int32_t i = channel * rq.channel_stride;
  int64_t v = static_cast<int64_t>(fx::requantize(acc, rq.multiplier[i], rq.shift[i])) + rq.out_zero_point;
  if (v < rq.act_min) v = rq.act_min;
  if (v > rq.act_max) v = rq.act_max;
  return static_cast<int32_t>(v);
}

// The int64 output stage (int16-activation kernels): requantize64 instead of requantize.
inline int32_t output_stage64(int64_t acc, const Requant& rq, int32_t channel) {
  const int32_t i = channel * rq.channel_stride;
  int64_t v = static_cast<int64_t>(fx::requantize64(acc, rq.multiplier[i], rq.shift[i])) + rq.out_zero_point;
  if (v < rq.act_min) v = rq.act_min;
  if (v > rq.act_max) v = rq.act_max;
  return static_cast<int32_t>(v);
}

}  // namespace detail
}  // namespace kernels
}  // namespace dpga

#endif
