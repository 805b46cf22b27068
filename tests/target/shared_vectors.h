// Fixed test vectors for the shared/ primitives, computed the same way on the host (gtest) and on
// every target (tests/target): the hashes must equal the constants, which were generated on x86-64
// with `build/tgt-host/tests/target/target_test_shared --print` and committed.
#ifndef DPGA_TESTS_TARGET_SHARED_VECTORS_H
#define DPGA_TESTS_TARGET_SHARED_VECTORS_H

#include <stddef.h>
#include <stdint.h>

#include "dpga_shared/crc32.h"
#include "dpga_shared/fixed_point.h"
#include "dpga_shared/gaussian.h"
#include "dpga_shared/little_endian.h"
#include "dpga_shared/philox.h"

namespace dpga {
namespace vectors {

constexpr uint32_t kSampleCount = 100000;
constexpr uint64_t kPhiloxSeed = 0x0123456789ABCDEFull;
constexpr uint32_t kPhiloxStream = 7;
constexpr uint64_t kGaussianSeed = 42;
constexpr uint32_t kGaussianStream = 1;

// CRC32 of the 10^5 words of Philox stream (kPhiloxSeed, kPhiloxStream), little-endian.
inline uint32_t philox_hash() {
  uint32_t crc = 0;
  for (uint32_t i = 0; i < kSampleCount / 4; ++i) {
    const Philox4x32 b = philox_block(kPhiloxSeed, i, kPhiloxStream);
    uint8_t bytes[16];
    for (int j = 0; j < 4; ++j) le::write_u32(bytes + 4 * j, b.v[j]);
    crc = crc32_update(crc, bytes, sizeof bytes);
  }
  return crc;
}

// CRC32 of 10^5 Q12 Gaussian samples (int16, little-endian), generated in chunks.
inline uint32_t gaussian_hash() {
  uint32_t crc = 0;
  int16_t chunk[250];
  uint8_t bytes[2 * 250];
  for (uint32_t first = 0; first < kSampleCount; first += 250) {
    gaussian_fill_q12(chunk, 250, kGaussianSeed, kGaussianStream, first);
    for (int j = 0; j < 250; ++j) le::write_i16(bytes + 2 * j, chunk[j]);
    crc = crc32_update(crc, bytes, sizeof bytes);
  }
  return crc;
}

// CRC32 of requantize / rounding / multiply-high results on 10^5 pseudo-random operands, with
// shifts over the whole range, including the edge values INT32_MIN / INT32_MAX.
inline uint32_t fixed_point_hash() {
  uint32_t crc = 0;
  for (uint32_t i = 0; i < kSampleCount / 4; ++i) {
    const Philox4x32 b = philox_block(0xF1F1F1F1ull, i, 3);
    int32_t acc = static_cast<int32_t>(b.v[0]);
    if ((i & 255u) == 0) acc = fx::kInt32Min;
    if ((i & 255u) == 1) acc = fx::kInt32Max;
    const int32_t mult = static_cast<int32_t>((b.v[1] >> 1) | 0x40000000u);  // [2^30, 2^31)
    const int shift = static_cast<int>(b.v[2] % 62u) - 31;                  // [-31, 30]
    const int small_shift = static_cast<int>(b.v[3] % 32u);
    int32_t r[6];
    r[0] = fx::requantize(acc, mult, shift);
    r[1] = fx::sat_rounding_doubling_high_mul(acc, static_cast<int32_t>(b.v[3]));
    r[2] = fx::rounding_divide_by_pot(acc, small_shift);
    r[3] = fx::requantize_to_int8(acc >> 8, mult, shift / 4, static_cast<int32_t>(b.v[3] & 255u) - 128);
    r[4] = fx::requantize_to_int16(acc >> 4, mult, shift / 2, 0);
    r[5] = static_cast<int32_t>(fx::isqrt_u64((static_cast<uint64_t>(b.v[0]) << 32) | b.v[1]));
    uint8_t bytes[24];
    for (int j = 0; j < 6; ++j) le::write_i32(bytes + 4 * j, r[j]);
    crc = crc32_update(crc, bytes, sizeof bytes);
  }
  return crc;
}

// Golden values (x86-64, see the header comment).
constexpr uint32_t kPhiloxHash = 0xa4982382u;
constexpr uint32_t kGaussianHash = 0x5ea1fa24u;
constexpr uint32_t kFixedPointHash = 0x8cea1fe7u;

}  // namespace vectors
}  // namespace dpga

#endif
