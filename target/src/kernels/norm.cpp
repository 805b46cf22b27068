// Group / layer normalisation in integers (docs/fixed-point.md, "Normalisation"):
//   per group: n elements x' = x - zp, S1 = sum x', S2 = sum x'^2 (int64),
//   V = n S2 - S1^2 + epsilon_n2  (= n^2 (var + eps) in input units),
//   q = largest even-count shift with V << 2q < 2^62, r = isqrt(V << 2q)  (= sqrt(V) 2^q),
//   inv = floor((2^(30 + q) + r / 2) / r)  (= 2^30 / sqrt(V)),
//   z = sat16(round_half_away((n x' - S1) * inv / 2^19))  (Q11 normalised value),
//   out = clamp(zp_out + requantize(z * gamma[c] + beta[c], m[c], s[c])).
#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"
#include "requant_internal.h"

namespace dpga {
namespace kernels {
namespace {

template <typename Out>
void group_norm(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq, Out* out) {
  const int32_t per_group = channels / p.groups;
  const int64_t n = static_cast<int64_t>(len) * per_group;
  for (int32_t g = 0; g < p.groups; ++g) {
    const int32_t c0 = g * per_group;
    int64_t s1 = 0, s2 = 0;
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = c0; c < c0 + per_group; ++c) {
        const int32_t v = in[t * channels + c] - p.in_zero_point;
        s1 += v;
        s2 += v * v;
      }
    int64_t var_n2 = n * s2 - s1 * s1 + p.epsilon_n2;
    if (var_n2 < 1) var_n2 = 1;
    int q = 0;
    while (q < 30 && (static_cast<uint64_t>(var_n2) << (2 * q + 2)) < (uint64_t{1} << 62)) ++q;
    const uint64_t r = fx::isqrt_u64(static_cast<uint64_t>(var_n2) << (2 * q));
    const uint64_t numerator = uint64_t{1} << (30 + q);
    const int64_t inv = static_cast<int64_t>((numerator + r / 2) / r);
    for (int32_t t = 0; t < len; ++t)
      for (int32_t c = c0; c < c0 + per_group; ++c) {
        const int64_t centred = n * (in[t * channels + c] - p.in_zero_point) - s1;
        const int32_t z = fx::saturate_to_int16(
            static_cast<int32_t>(fx::saturate_to_int32(fx::rounding_divide_by_pot64(centred * inv, 19))));
        const int64_t acc = static_cast<int64_t>(z) * p.gamma[c] + p.beta[c];
        out[t * channels + c] = static_cast<Out>(detail::output_stage(fx::saturate_to_int32(acc), rq, c));
      }
  }
}

}  // namespace

void group_norm_s8(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                   int8_t* out) {
  group_norm<int8_t>(in, len, channels, p, rq, out);
}

void group_norm_s8_s16(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                       int16_t* out) {
  group_norm<int16_t>(in, len, channels, p, rq, out);
}

}  // namespace kernels
}  // namespace dpga
