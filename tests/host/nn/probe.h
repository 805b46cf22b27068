#pragma once
// Test helper: finite-difference check of one layer (double) through the generic checker.
// loss = sum(w * forward(x)) with a fixed random w, so backward receives dy = w.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

#include "nn/gradcheck.h"
#include "nn/rng.h"

namespace dpga::nn::test {

using TensorD = Tensor<double>;

struct Probe {
  std::function<void(const TensorD& x, TensorD& y)> forward;
  std::function<void(const TensorD& dy, TensorD& dx)> backward;  // dx may be left empty
  ParamList<double> params;
  bool check_input = true;
  std::function<void()> before_forward;  // e.g. rewind a dropout Rng
};

inline void fill_normal(TensorD& t, Rng& rng, double scale = 1.0) {
  for (double& v : t.data) v = scale * rng.normal();
}

// Values in +-[0.2, 1.2]: at least 0.2 away from ReLU's kink.
inline void fill_away_from_zero(TensorD& t, Rng& rng) {
  for (double& v : t.data) v = (rng.uniform() < 0.5 ? -1 : 1) * (0.2 + rng.uniform());
}

// Distinct values on a 0.01 grid in random order: max pooling never sees ties within eps.
inline void fill_distinct(TensorD& t, Rng& rng) {
  for (size_t i = 0; i < t.size(); ++i) t[i] = 0.01 * static_cast<double>(i);
  for (size_t i = t.size(); i > 1; --i) std::swap(t[i - 1], t[rng.below(static_cast<uint32_t>(i))]);
}

inline GradCheckReport run_probe(Probe& p, TensorD& x, uint64_t seed = 7, int samples = 24) {
  Rng rng(seed, 3);
  TensorD y, w, dx;
  if (p.before_forward) p.before_forward();
  p.forward(x, y);
  w.resize(y.shape);
  fill_normal(w, rng);
  p.params.zero_grad();
  if (p.before_forward) p.before_forward();
  p.forward(x, y);
  p.backward(w, dx);
  std::vector<GradCheckEntry> entries = entries_from(p.params);
  if (p.check_input) entries.push_back(entry_for("input", x, dx));
  TensorD yy;
  auto loss = [&]() {
    if (p.before_forward) p.before_forward();
    p.forward(x, yy);
    double s = 0;
    for (size_t i = 0; i < yy.size(); ++i) s += w[i] * yy[i];
    return s;
  };
  GradCheckOptions opt;
  opt.samples_per_entry = samples;
  opt.seed = seed;
  return gradcheck(loss, entries, opt);
}

#define EXPECT_GRADCHECK(probe, x)                                                  \
  do {                                                                             \
    const ::dpga::nn::GradCheckReport rep_ = ::dpga::nn::test::run_probe(probe, x); \
    EXPECT_GT(rep_.checked, 0);                                                    \
    std::printf("  gradcheck: %d values, max rel err %.2e (%s)\n", rep_.checked, rep_.max_rel_err, rep_.worst.c_str()); \
    EXPECT_LE(rep_.max_rel_err, 1e-5) << "worst: " << rep_.worst;                  \
  } while (0)

}  // namespace dpga::nn::test
