// Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11): a
// stateless counter-based generator, (key, counter) -> 4 x uint32, identical on every machine
// because it is pure 32x32->64 integer multiplies and xors. Known-answer vectors from Random123
// are checked in tests/shared and tests/target.
#ifndef DPGA_SHARED_PHILOX_H
#define DPGA_SHARED_PHILOX_H

#include <stdint.h>

namespace dpga {

struct Philox4x32 {
  uint32_t v[4];
};
struct PhiloxKey {
  uint32_t k[2];
};

inline Philox4x32 philox4x32_10(Philox4x32 ctr, PhiloxKey key) {
  const uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  const uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    if (round > 0) {
      key.k[0] += kW0;
      key.k[1] += kW1;
    }
    const uint64_t p0 = static_cast<uint64_t>(kM0) * ctr.v[0];
    const uint64_t p1 = static_cast<uint64_t>(kM1) * ctr.v[2];
    const uint32_t hi0 = static_cast<uint32_t>(p0 >> 32), lo0 = static_cast<uint32_t>(p0);
    const uint32_t hi1 = static_cast<uint32_t>(p1 >> 32), lo1 = static_cast<uint32_t>(p1);
    ctr = Philox4x32{{hi1 ^ ctr.v[1] ^ key.k[0], lo1, hi0 ^ ctr.v[3] ^ key.k[1], lo0}};
  }
  return ctr;
}

// The convention every consumer uses: a 64-bit seed is the key, and the counter is
// (index low, index high, stream, 0), so stream s, block i gives 4 words.
inline Philox4x32 philox_block(uint64_t seed, uint64_t index, uint32_t stream) {
  const PhiloxKey key{{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)}};
  const Philox4x32 ctr{{static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32), stream, 0u}};
  return philox4x32_10(ctr, key);
}

}  // namespace dpga

#endif  // DPGA_SHARED_PHILOX_H
