#pragma once
// Deterministic seeded random numbers for initialisation, dropout, noise and data sampling.
// Own generator and own distributions (std:: distributions differ between library versions):
// PCG32 (O'Neill, XSH-RR 64/32) seeded through SplitMix64; uniforms from the top bits; Gaussian
// by Box-Muller. Same seed -> same stream on every platform.
#include <cstdint>

namespace dpga::nn {

// SplitMix64 step: advances state and returns a well-mixed 64-bit value.
uint64_t splitmix64(uint64_t& state);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0, uint64_t stream = 0);
  uint32_t next_u32();
  uint64_t next_u64();
  // Uniform in [0, 1) with 24 (float) / 53 (double) random bits.
  float uniform_f();
  double uniform();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), unbiased (rejection), n > 0.
  uint32_t below(uint32_t n);
  // Standard normal (Box-Muller; caches the second value).
  double normal();
  // An independent generator derived from this one's seed and a sub-stream id (for per-thread
  // or per-sample streams that do not depend on the thread count).
  Rng split(uint64_t id) const;

 private:
  uint64_t state_, inc_, seed_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace dpga::nn
