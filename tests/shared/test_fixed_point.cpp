// The fixed-point primitives against a double-precision model of the documented rounding rule
// (docs/fixed-point.md), and quantize_multiplier against the real scale it encodes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "dpga_shared/fixed_point.h"
#include "dpga_shared/quantize_multiplier.h"

using namespace dpga::fx;

namespace {
// round half away from zero, in long double (exact for these magnitudes).
int64_t round_half_away(long double x) {
  return static_cast<int64_t>(x < 0 ? -std::floor(-x + 0.5L) : std::floor(x + 0.5L));
}
}  // namespace

TEST(FixedPoint, HighMulMatchesRoundedProduct) {
  std::mt19937 rng(1);
  for (int i = 0; i < 200000; ++i) {
    const int32_t a = static_cast<int32_t>(rng()), b = static_cast<int32_t>(rng());
    if (a == kInt32Min && b == kInt32Min) continue;
    const long double exact = static_cast<long double>(a) * b / 2147483648.0L;
    ASSERT_EQ(sat_rounding_doubling_high_mul(a, b), round_half_away(exact)) << a << " " << b;
  }
  EXPECT_EQ(sat_rounding_doubling_high_mul(kInt32Min, kInt32Min), kInt32Max);
}

TEST(FixedPoint, RoundingShiftMatchesRoundHalfAway) {
  std::mt19937 rng(2);
  for (int i = 0; i < 200000; ++i) {
    const int32_t x = static_cast<int32_t>(rng());
    const int e = static_cast<int>(rng() % 32);
    ASSERT_EQ(rounding_divide_by_pot(x, e), round_half_away(std::ldexp(static_cast<long double>(x), -e)))
        << x << " >> " << e;
    const int64_t y = static_cast<int64_t>((static_cast<uint64_t>(rng()) << 32) | rng()) >> 4;
    const int e2 = static_cast<int>(rng() % 50);
    ASSERT_EQ(rounding_divide_by_pot64(y, e2), round_half_away(std::ldexp(static_cast<long double>(y), -e2)));
  }
}

TEST(FixedPoint, RequantizeIsTheDocumentedDoubleRounding) {
  // requantize = high-mul then rounding shift: within one unit of the exactly rounded product,
  // and equal to the two-step model.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> scale(1e-6, 4.0);
  for (int i = 0; i < 100000; ++i) {
    const double real = scale(rng);
    bool ok = false;
    const QuantizedMultiplier q = quantize_multiplier(real, &ok);
    ASSERT_TRUE(ok);
    ASSERT_GE(q.multiplier, 1 << 30);
    const int32_t acc = static_cast<int32_t>(rng()) >> (rng() % 16);
    const int32_t got = requantize(acc, q.multiplier, q.shift);
    const long double exact = static_cast<long double>(acc) * q.multiplier / 2147483648.0L *
                              std::ldexp(1.0L, q.shift);
    // Where acc << left overflows, the documented result is the saturated one (checked below).
    const bool shift_fits = std::fabs(std::ldexp(static_cast<long double>(acc), q.shift > 0 ? q.shift : 0)) < 2147483647.0L;
    if (shift_fits) ASSERT_LE(std::fabs(got - exact), 1.0L) << acc << " " << real;
    const int32_t left = q.shift > 0 ? q.shift : 0, right = q.shift > 0 ? 0 : -q.shift;
    const int64_t shifted = std::max<int64_t>(kInt32Min, std::min<int64_t>(kInt32Max, int64_t{acc} * (int64_t{1} << left)));
    ASSERT_EQ(got, rounding_divide_by_pot(sat_rounding_doubling_high_mul(static_cast<int32_t>(shifted), q.multiplier), right));
  }
}

TEST(FixedPoint, Requantize64IsTheDocumented16BitMultiplierRule) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < 200000; ++i) {
    const int32_t mult = static_cast<int32_t>((rng() >> 33) | 0x40000000u);
    const int shift = static_cast<int>(rng() % 40) - 25;  // [-25, 14]
    const int64_t acc = static_cast<int64_t>(rng()) >> (17 + rng() % 40);  // |acc| < 2^47
    const int64_t m16 = mult >= 0x7FFF0000 ? 0x7FFF : (int64_t{mult} + 32768) >> 16;
    const long double exact = std::ldexp(static_cast<long double>(acc) * m16, -(15 - shift));
    const int64_t want = std::max<int64_t>(kInt32Min, std::min<int64_t>(kInt32Max, round_half_away(exact)));
    ASSERT_EQ(requantize64(acc, mult, shift), want) << acc << " " << mult << " " << shift;
  }
}

TEST(FixedPoint, QuantizeMultiplierEncodesTheScale) {
  for (double real : {1e-9, 0.001, 0.25, 0.5, 0.75, 0.999999999, 1.0, 3.14159, 1000.0}) {
    const QuantizedMultiplier q = quantize_multiplier(real);
    const double back = q.multiplier / 2147483648.0 * std::ldexp(1.0, q.shift);
    EXPECT_NEAR(back / real, 1.0, 1e-9) << real;
  }
  EXPECT_EQ(quantize_multiplier(0.0).multiplier, 0);
  EXPECT_EQ(quantize_multiplier(1e-12).multiplier, 0);  // below 2^-32: flushes to zero
  bool ok = true;
  quantize_multiplier(-1.0, &ok);
  EXPECT_FALSE(ok);
  quantize_multiplier(NAN, &ok);
  EXPECT_FALSE(ok);
  quantize_multiplier(1e12, &ok);
  EXPECT_FALSE(ok);
}

TEST(FixedPoint, SaturationAndSqrt) {
  EXPECT_EQ(saturate_to_int8(128), 127);
  EXPECT_EQ(saturate_to_int8(-129), -128);
  EXPECT_EQ(saturate_to_int16(-40000), -32768);
  EXPECT_EQ(saturate_to_uint8(-1), 0);
  EXPECT_EQ(requantize_to_int8(1 << 20, 1 << 30, 0, 3), 127);
  std::mt19937_64 rng(4);
  for (int i = 0; i < 100000; ++i) {
    const uint64_t x = rng() >> (rng() % 64);
    const uint64_t r = isqrt_u64(x);
    ASSERT_LE(r * r, x);
    ASSERT_GT((r + 1) * (r + 1), x);  // (r+1)^2 <= 2^64 - 1 + ... fits since r < 2^32
  }
}
