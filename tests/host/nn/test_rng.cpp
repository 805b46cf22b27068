// Seeded generator: reproducible streams, sane distributions.
#include <gtest/gtest.h>

#include <cmath>

#include "nn/rng.h"

namespace dpga::nn {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43), d(42, 1);
  bool differs_seed = false, differs_stream = false;
  for (int i = 0; i < 100; ++i) {
    const uint32_t x = a.next_u32();
    EXPECT_EQ(x, b.next_u32());
    differs_seed |= x != c.next_u32();
    differs_stream |= x != d.next_u32();
  }
  EXPECT_TRUE(differs_seed);
  EXPECT_TRUE(differs_stream);
}

TEST(Rng, UniformAndNormalMoments) {
  Rng r(7);
  const int n = 200000;
  double su = 0, sn = 0, sn2 = 0;
  float fmin = 1, fmax = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const float f = r.uniform_f();
    fmin = std::min(fmin, f);
    fmax = std::max(fmax, f);
    const double g = r.normal();
    sn += g;
    sn2 += g * g;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.01);
  EXPECT_GE(fmin, 0.0f);
  EXPECT_LT(fmax, 1.0f);
}

TEST(Rng, BelowIsInRangeAndCoversIt) {
  Rng r(9);
  int counts[7] = {0};
  for (int i = 0; i < 7000; ++i) {
    const uint32_t v = r.below(7);
    ASSERT_LT(v, 7u);
    ++counts[v];
  }
  for (int c : counts) EXPECT_NEAR(c, 1000, 150);
}

TEST(Rng, SplitStreamsAreReproducibleAndDistinct) {
  Rng base(5);
  Rng s1 = base.split(1), s1b = base.split(1), s2 = base.split(2);
  base.next_u32();  // advancing the parent does not change its splits
  Rng s1c = base.split(1);
  const uint32_t v = s1.next_u32();
  EXPECT_EQ(v, s1b.next_u32());
  EXPECT_EQ(v, s1c.next_u32());
  EXPECT_NE(v, s2.next_u32());
}

}  // namespace
}  // namespace dpga::nn
