// The integer Gaussian: the committed table equals its double-precision definition, the
// interpolated inverse CDF is accurate, and 10^5 samples have the moments, the distribution
// (Kolmogorov-Smirnov) and the tails of N(0, 1). Also the golden hashes used by tests/target.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "dpga_shared/gaussian.h"
#include "gaussian_table_reference.h"
#include "shared_vectors.h"

TEST(Gaussian, TableMatchesDefinition) {
  const auto& table = dpga::gaussian_table_q16();
  for (int k = 0; k < dpga::kGaussianOctaves; ++k) {
    for (int s = 0; s <= dpga::kGaussianSegments; ++s) {
      ASSERT_EQ(table[k][s], dpga::test::gaussian_table_entry(k, s)) << "k=" << k << " s=" << s;
      if (s > 0) ASSERT_LT(table[k][s - 1] - table[k][s], 1 << 15);  // interpolation fits int32
    }
    if (k > 0) ASSERT_EQ(table[k][16], table[k - 1][0]);  // octaves join up
  }
}

TEST(Gaussian, InverseCdfAccuracy) {
  // At many points the interpolated quantile is within 0.002 sigma of the exact one.
  double worst = 0;
  for (uint32_t i = 0; i < 200000; ++i) {
    const uint32_t u = i * 21473u + 7u;  // spread over the 31 magnitude bits
    const uint32_t w = ((u & 0x7FFFFFFFu) << 1) | 1u;
    const double t = w / 4294967296.0;
    const double exact = dpga::test::two_sided_tail_quantile(t);
    worst = std::max(worst, std::fabs(std::fabs(dpga::gaussian_q16(u) / 65536.0) - exact));
  }
  EXPECT_LT(worst, 0.002);
}

TEST(Gaussian, MomentsKsAndTails) {
  const size_t n = 100000;
  std::vector<int16_t> z(n);
  dpga::gaussian_fill_q12(z.data(), n, 42, 1);
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  size_t beyond3 = 0, beyond4 = 0;
  std::vector<double> x(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = z[i] / 4096.0;
    m1 += x[i];
    m2 += x[i] * x[i];
    m3 += x[i] * x[i] * x[i];
    m4 += x[i] * x[i] * x[i] * x[i];
    beyond3 += std::fabs(x[i]) > 3.0;
    beyond4 += std::fabs(x[i]) > 4.0;
  }
  m1 /= n; m2 /= n; m3 /= n; m4 /= n;
  // Standard errors at n = 1e5: mean 0.0032, var 0.0045, skew 0.0077, kurtosis 0.015 (x ~4 margin).
  EXPECT_NEAR(m1, 0.0, 0.013);
  EXPECT_NEAR(m2, 1.0, 0.018);
  EXPECT_NEAR(m3, 0.0, 0.035);
  EXPECT_NEAR(m4, 3.0, 0.08);
  // P(|Z|>3) = 2.70e-3 -> 270 expected (sd 16); P(|Z|>4) = 6.3e-5 -> 6.3 expected.
  EXPECT_NEAR(static_cast<double>(beyond3), 270.0, 70.0);
  EXPECT_LE(beyond4, 20u);
  EXPECT_GE(beyond4, 1u);
  // Kolmogorov-Smirnov against Phi: D * sqrt(n) < 1.63 is the 1% critical value.
  std::sort(x.begin(), x.end());
  double d = 0;
  for (size_t i = 0; i < n; ++i) {
    const double cdf = 0.5 * std::erfc(-x[i] / std::sqrt(2.0));
    d = std::max({d, std::fabs(cdf - static_cast<double>(i) / n), std::fabs(cdf - static_cast<double>(i + 1) / n)});
  }
  EXPECT_LT(d * std::sqrt(static_cast<double>(n)), 1.63) << "KS D = " << d;
}

TEST(Gaussian, StreamsAreIndependentOfChunking) {
  std::vector<int16_t> whole(1003), parts(1003);
  dpga::gaussian_fill_q12(whole.data(), whole.size(), 9, 2);
  dpga::gaussian_fill_q12(parts.data(), 5, 9, 2, 0);
  dpga::gaussian_fill_q12(parts.data() + 5, 998, 9, 2, 5);
  EXPECT_EQ(whole, parts);
  std::vector<int16_t> other(1003);
  dpga::gaussian_fill_q12(other.data(), other.size(), 9, 3);
  EXPECT_NE(whole, other);
}

TEST(Gaussian, GoldenHashesOnTheHost) {
  EXPECT_EQ(dpga::vectors::philox_hash(), dpga::vectors::kPhiloxHash);
  EXPECT_EQ(dpga::vectors::gaussian_hash(), dpga::vectors::kGaussianHash);
  EXPECT_EQ(dpga::vectors::fixed_point_hash(), dpga::vectors::kFixedPointHash);
}
