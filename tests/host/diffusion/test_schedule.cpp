#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "diffusion/schedule.h"
#include "util/error.h"

using namespace dpga::diffusion;

TEST(Schedule, CosineMatchesClosedFormAlphaBar) {
  // Away from the capped end, prod(1 - beta) equals alpha_bar(t+1)/alpha_bar(0) exactly.
  NoiseSchedule s = NoiseSchedule::make(100, "squaredcos_cap_v2");
  auto abar = [](double t) { double c = std::cos((t + 0.008) / 1.008 * M_PI / 2); return c * c; };
  for (int t = 0; t < 90; ++t) EXPECT_NEAR(s.alphas_cumprod[t], abar((t + 1) / 100.0) / abar(0), 1e-12) << t;
  EXPECT_LE(s.betas.back(), 0.999);
  for (int t = 1; t < 100; ++t) EXPECT_LT(s.alphas_cumprod[t], s.alphas_cumprod[t - 1]);
}

TEST(Schedule, UnknownScheduleIsAnError) {
  EXPECT_THROW(NoiseSchedule::make(100, "cosine?"), dpga::Error);
}

TEST(Ddim, LeadingTimestepsForEightSteps) {
  NoiseSchedule s = NoiseSchedule::make(100, "squaredcos_cap_v2");
  DdimSampler d(s, 8);
  std::vector<int> expect = {84, 72, 60, 48, 36, 24, 12, 0};
  EXPECT_EQ(d.timesteps(), expect);
  EXPECT_EQ(d.steps().back().prev_t, -12);
  EXPECT_DOUBLE_EQ(d.steps().back().sqrt_ab_prev, 1.0);  // set_alpha_to_one
}

// With the exact epsilon of a single data point, deterministic DDIM returns that point.
TEST(Ddim, ExactEpsilonRecoversTheDataPoint) {
  NoiseSchedule s = NoiseSchedule::make(100, "squaredcos_cap_v2");
  DdimSampler d(s, 8);
  const int n = 16 * 7;
  std::vector<float> x0(n), x(n), eps(n);
  for (int i = 0; i < n; ++i) {
    x0[i] = 0.9f * std::sin(0.37f * i);
    x[i] = std::cos(1.3f * i) * 1.5f;  // arbitrary start noise
  }
  for (size_t k = 0; k < d.steps().size(); ++k) {
    const double ab = s.alphas_cumprod[d.steps()[k].t];
    for (int i = 0; i < n; ++i) eps[i] = static_cast<float>((x[i] - std::sqrt(ab) * x0[i]) / std::sqrt(1 - ab));
    d.step(static_cast<int>(k), eps.data(), x.data(), n);
  }
  for (int i = 0; i < n; ++i) EXPECT_NEAR(x[i], x0[i], 1e-5) << i;
}

// eta = 0 is deterministic; eta = 1 over every training step has DDPM's posterior (fixed_small)
// variance; the last step never adds noise; a noisy step without noise is an error.
TEST(Ddim, EtaSetsThePosteriorNoise) {
  NoiseSchedule s = NoiseSchedule::make(100, "squaredcos_cap_v2");
  DdimSampler d0(s, 8, true, 0.0);
  for (const auto& c : d0.steps()) {
    EXPECT_EQ(c.sigma, 0.0);
    EXPECT_NEAR(c.dir_eps, std::sqrt(1 - c.sqrt_ab_prev * c.sqrt_ab_prev), 1e-12);
  }
  DdimSampler full(s, 100, true, 1.0);
  for (int k = 0; k + 1 < 100; ++k) {
    const int t = full.steps()[k].t;
    const double ab = s.alphas_cumprod[t], abp = s.alphas_cumprod[t - 1], beta = 1 - ab / abp;
    EXPECT_NEAR(full.steps()[k].sigma * full.steps()[k].sigma, (1 - abp) / (1 - ab) * beta, 1e-12) << t;
    EXPECT_TRUE(full.needs_noise(k));
  }
  DdimSampler d1(s, 8, true, 1.0);
  EXPECT_EQ(d1.steps().back().sigma, 0.0);
  EXPECT_FALSE(d1.needs_noise(7));
  std::vector<float> x(4, 0.5f), eps(4, 0.1f), z(4, 1.0f);
  EXPECT_THROW(d1.step(0, eps.data(), x.data(), 4), dpga::Error);
  std::vector<float> xa = x, xb = x;
  d1.step(0, eps.data(), xa.data(), 4, z.data());
  d0.step(0, eps.data(), xb.data(), 4);
  EXPECT_NE(xa[0], xb[0]);
  EXPECT_THROW(DdimSampler(s, 8, true, 1.5), dpga::Error);
}

TEST(Ddpm, ExactEpsilonWithoutNoiseRecoversTheDataPoint) {
  NoiseSchedule s = NoiseSchedule::make(100, "squaredcos_cap_v2");
  DdpmSampler p(s);
  const int n = 32;
  std::vector<float> x0(n), x(n), eps(n), z(n, 0.f);
  for (int i = 0; i < n; ++i) { x0[i] = 0.5f * std::cos(0.7f * i); x[i] = 0.3f * i - 4; }
  for (int t = 99; t >= 0; --t) {
    const double ab = s.alphas_cumprod[t];
    for (int i = 0; i < n; ++i) eps[i] = static_cast<float>((x[i] - std::sqrt(ab) * x0[i]) / std::sqrt(1 - ab));
    p.step(t, eps.data(), z.data(), x.data(), n);
  }
  for (int i = 0; i < n; ++i) EXPECT_NEAR(x[i], x0[i], 1e-4) << i;
}

TEST(AddNoise, MatchesDefinition) {
  NoiseSchedule s = NoiseSchedule::make(100, "squaredcos_cap_v2");
  float x0[3] = {1, -1, 0.5f}, e[3] = {0.1f, 2, -1}, xt[3];
  add_noise(s, 50, x0, e, xt, 3);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(xt[i], std::sqrt(s.alphas_cumprod[50]) * x0[i] + std::sqrt(1 - s.alphas_cumprod[50]) * e[i], 1e-6);
}
