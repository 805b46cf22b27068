// Fixed-point primitives shared by the host integer reference and the target library.
//
// One rounding rule everywhere: TFLite / CMSIS-NN "double rounding" (docs/fixed-point.md):
//   requantize(acc, M, shift) = rounding_divide_by_pot(sat_rounding_doubling_high_mul(acc << l, M), r)
// with l = max(shift, 0), r = max(-shift, 0); both steps round half away from zero.
// Dependency-free: only <stdint.h>; no floating point (see quantize_multiplier.h for the host helper).
#ifndef DPGA_SHARED_FIXED_POINT_H
#define DPGA_SHARED_FIXED_POINT_H

#include <stdint.h>

namespace dpga {
namespace fx {

constexpr int32_t kInt32Min = -2147483647 - 1;
constexpr int32_t kInt32Max = 2147483647;

// round(a * b / 2^31), half away from zero, saturating the single overflow case (MIN * MIN).
inline int32_t sat_rounding_doubling_high_mul(int32_t a, int32_t b) {
  if (a == kInt32Min && b == kInt32Min) return kInt32Max;
  const int64_t ab = static_cast<int64_t>(a) * static_cast<int64_t>(b);
  const int64_t nudge = ab >= 0 ? (int64_t{1} << 30) : (int64_t{1} - (int64_t{1} << 30));
  // Division (not >>) so the quotient truncates toward zero, as in gemmlowp.
  return static_cast<int32_t>((ab + nudge) / (int64_t{1} << 31));
}

// round(x / 2^exponent), half away from zero; exponent in [0, 31]. Relies on arithmetic right
// shift of negative values (guaranteed by every compiler we build with; C++20 makes it standard).
inline int32_t rounding_divide_by_pot(int32_t x, int exponent) {
  if (exponent <= 0) return x;
  if (exponent > 31) exponent = 31;
  const int32_t mask = static_cast<int32_t>((int64_t{1} << exponent) - 1);
  const int32_t remainder = x & mask;
  const int32_t threshold = (mask >> 1) + (x < 0 ? 1 : 0);
  return (x >> exponent) + (remainder > threshold ? 1 : 0);
}

// Same rule on 64-bit values (used by the tracker and norms), exponent in [0, 62].
inline int64_t rounding_divide_by_pot64(int64_t x, int exponent) {
  if (exponent <= 0) return x;
  if (exponent > 62) exponent = 62;
  const int64_t mask = (int64_t{1} << exponent) - 1;
  const int64_t remainder = x & mask;
  const int64_t threshold = (mask >> 1) + (x < 0 ? 1 : 0);
  return (x >> exponent) + (remainder > threshold ? 1 : 0);
}

inline int32_t saturate_to_int32(int64_t x) {
  return x > kInt32Max ? kInt32Max : (x < kInt32Min ? kInt32Min : static_cast<int32_t>(x));
}
inline int8_t saturate_to_int8(int32_t x) {
  return static_cast<int8_t>(x > 127 ? 127 : (x < -128 ? -128 : x));
}
inline int16_t saturate_to_int16(int32_t x) {
  return static_cast<int16_t>(x > 32767 ? 32767 : (x < -32768 ? -32768 : x));
}
inline uint8_t saturate_to_uint8(int32_t x) {
  return static_cast<uint8_t>(x > 255 ? 255 : (x < 0 ? 0 : x));
}

// x * 2^shift for shift in [0, 31], saturated to int32 (TFLite leaves this overflow undefined;
// we saturate so every input has one defined result).
inline int32_t saturating_left_shift(int32_t x, int shift) {
  if (shift <= 0) return x;
  if (shift > 31) shift = 31;
  return saturate_to_int32(static_cast<int64_t>(x) * (int64_t{1} << shift));
}

// acc * multiplier * 2^(shift - 31), the real factor being multiplier / 2^31 * 2^shift with
// multiplier in [2^30, 2^31) (or 0) and shift in [-31, 30]: see quantize_multiplier().
inline int32_t requantize(int32_t acc, int32_t multiplier, int shift) {
  const int left = shift > 0 ? shift : 0;
  const int right = shift > 0 ? 0 : -shift;
  return rounding_divide_by_pot(
      sat_rounding_doubling_high_mul(saturating_left_shift(acc, left), multiplier), right);
}

// requantize + output zero point + saturation to the int8 / int16 range.
inline int8_t requantize_to_int8(int32_t acc, int32_t multiplier, int shift, int32_t zero_point) {
  return saturate_to_int8(
      static_cast<int32_t>(saturate_to_int32(int64_t{requantize(acc, multiplier, shift)} + zero_point)));
}
inline int16_t requantize_to_int16(int32_t acc, int32_t multiplier, int shift, int32_t zero_point) {
  return saturate_to_int16(
      static_cast<int32_t>(saturate_to_int32(int64_t{requantize(acc, multiplier, shift)} + zero_point)));
}

// The int64-accumulator variant for int16 activations (TFLite's 16x8 scheme): the multiplier
// is rounded to 16 bits, m16 = min((multiplier + 2^15) >> 16, 2^15 - 1), the product acc * m16 is
// exact in int64 for |acc| < 2^47, and one rounding shift by 15 - shift follows, half away from
// zero like every other rounding here; the result saturates to int32. shift in [-31, 14].
inline int32_t requantize64(int64_t acc, int32_t multiplier, int shift) {
  const int64_t m16 = multiplier >= 0x7FFF0000 ? 0x7FFF : (static_cast<int64_t>(multiplier) + (1 << 15)) >> 16;
  const int64_t limit = int64_t{1} << 47;
  if (acc > limit) acc = limit;
  if (acc < -limit) acc = -limit;
  const int total_shift = 15 - shift;
  return saturate_to_int32(rounding_divide_by_pot64(acc * m16, total_shift < 0 ? 0 : total_shift));
}

// Index of the highest set bit + 1 (0 for 0), i.e. the number of significant bits.
inline int bit_length_u64(uint64_t x) {
  int n = 0;
  while (x >= (uint64_t{1} << 32)) { x >>= 32; n += 32; }
  uint32_t y = static_cast<uint32_t>(x);
  while (y != 0) { y >>= 1; ++n; }
  return n;
}

// Count of leading zero bits of a 32-bit value (32 for 0).
inline int count_leading_zeros_u32(uint32_t x) {
#if defined(__GNUC__)
  return x == 0 ? 32 : __builtin_clz(x);
#else
  int n = 0;
  if (x == 0) return 32;
  while ((x & 0x80000000u) == 0) { x <<= 1; ++n; }
  return n;
#endif
}

// floor(sqrt(x)) for 64-bit unsigned x, bit by bit (no floating point, no division).
inline uint32_t isqrt_u64(uint64_t x) {
  uint64_t result = 0;
  uint64_t bit = uint64_t{1} << 62;
  while (bit > x) bit >>= 2;
  while (bit != 0) {
    if (x >= result + bit) {
      x -= result + bit;
      result = (result >> 1) + bit;
    } else {
      result >>= 1;
    }
    bit >>= 2;
  }
  return static_cast<uint32_t>(result);
}

}  // namespace fx
}  // namespace dpga

#endif  // DPGA_SHARED_FIXED_POINT_H
