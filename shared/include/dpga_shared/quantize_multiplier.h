// Host-only: turn a real scale into the (multiplier, shift) pair that fx::requantize() applies.
// Uses double, so the target must never include it (DPGA_TARGET is defined in target builds).
#ifndef DPGA_SHARED_QUANTIZE_MULTIPLIER_H
#define DPGA_SHARED_QUANTIZE_MULTIPLIER_H

#if defined(DPGA_TARGET)
#error "quantize_multiplier.h uses double and is host-only; the target gets (multiplier, shift) from the model"
#endif

#include <cmath>
#include <cstdint>

namespace dpga {
namespace fx {

struct QuantizedMultiplier {
  int32_t multiplier;  // in [2^30, 2^31), or 0 for a zero scale
  int shift;           // real = multiplier / 2^31 * 2^shift, shift in [-31, 30]
};

// Same convention as TFLite's QuantizeMultiplier: real = q * 2^e with q in [0.5, 1), multiplier =
// round(q * 2^31). Scales too small to represent become 0; negative or non-finite scales and scales
// >= 2^30 are rejected with ok = false (the quantizer reports them as errors).
inline QuantizedMultiplier quantize_multiplier(double real, bool* ok = nullptr) {
  if (ok) *ok = true;
  if (!(real >= 0.0) || !std::isfinite(real)) {
    if (ok) *ok = false;
    return {0, 0};
  }
  if (real == 0.0) return {0, 0};
  int exponent = 0;
  const double q = std::frexp(real, &exponent);
  int64_t q_fixed = static_cast<int64_t>(std::llround(q * static_cast<double>(int64_t{1} << 31)));
  if (q_fixed == (int64_t{1} << 31)) {
    q_fixed /= 2;
    ++exponent;
  }
  if (exponent < -31) return {0, 0};
  if (exponent > 30) {
    if (ok) *ok = false;
    return {0, 0};
  }
  return {static_cast<int32_t>(q_fixed), exponent};
}

}  // namespace fx
}  // namespace dpga

#endif  // DPGA_SHARED_QUANTIZE_MULTIPLIER_H
