#include "nn/rng.h"

#include <cmath>

namespace dpga::nn {

uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

Rng::Rng(uint64_t seed, uint64_t stream) : seed_(seed ^ (stream * 0xD1B54A32D192ED03ULL)) {
  uint64_t s = seed_;
  state_ = splitmix64(s);
  inc_ = (splitmix64(s) << 1) | 1u;  // PCG increments must be odd
  next_u32();
}

uint32_t Rng::next_u32() {
  uint64_t old = state_;
  state_ = old * 6364136223846793005ULL + inc_;
  uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
  uint32_t rot = static_cast<uint32_t>(old >> 59u);
  return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
}

uint64_t Rng::next_u64() { return (static_cast<uint64_t>(next_u32()) << 32) | next_u32(); }

float Rng::uniform_f() { return static_cast<float>(next_u32() >> 8) * (1.0f / 16777216.0f); }

double Rng::uniform() { return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

uint32_t Rng::below(uint32_t n) {
  uint32_t threshold = (-n) % n;  // 2^32 mod n
  for (;;) {
    uint32_t r = next_u32();
    if (r >= threshold) return r % n;
  }
}

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = uniform();
  while (u1 <= 0.0) u1 = uniform();
  double u2 = uniform();
  double r = std::sqrt(-2.0 * std::log(u1));
  double a = 6.283185307179586476925 * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

Rng Rng::split(uint64_t id) const {
  uint64_t s = seed_ + 0x632BE59BD9B4E019ULL * (id + 1);
  return Rng(splitmix64(s), id + 1);
}

}  // namespace dpga::nn
