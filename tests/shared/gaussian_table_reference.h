// The double-precision definition of shared/include/dpga_shared/gaussian.h's table, used by the
// generator (gen_gaussian_table) and by the test that checks the committed table against it.
#ifndef DPGA_TESTS_SHARED_GAUSSIAN_TABLE_REFERENCE_H
#define DPGA_TESTS_SHARED_GAUSSIAN_TABLE_REFERENCE_H

#include <cmath>
#include <cstdint>

namespace dpga::test {

// z > 0 with P(|Z| > z) = erfc(z / sqrt 2) = t, by bisection (erfc is monotone; 200 halvings of
// [0, 40] are far below double resolution).
inline double two_sided_tail_quantile(double t) {
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (std::erfc(mid / std::sqrt(2.0)) > t) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

// Table entry (octave k, knot s): z at t = 2^-k * (1/2 + s/32), in Q16.
inline int32_t gaussian_table_entry(int k, int s) {
  const double t = std::ldexp(0.5 + s / 32.0, -k);
  return static_cast<int32_t>(std::llround(two_sided_tail_quantile(t) * 65536.0));
}

}  // namespace dpga::test

#endif
