// Finite-difference checks (double) of every layer's backward: parameters and inputs.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "nn/activation.h"
#include "nn/attention.h"
#include "nn/conv1d.h"
#include "nn/conv2d.h"
#include "nn/embedding.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "nn/ops.h"
#include "nn/pool.h"
#include "probe.h"

namespace dpga::nn::test {
namespace {

struct Conv2dCase {
  int cin, cout, k, s, p;
  bool bias;
  int H, W;
};

class Conv2dGrad : public ::testing::TestWithParam<Conv2dCase> {};

TEST_P(Conv2dGrad, MatchesFiniteDifferences) {
  const Conv2dCase c = GetParam();
  Rng rng(11);
  Conv2d<double> conv({c.cin, c.cout, c.k, c.s, c.p, c.bias}, rng);
  Probe p;
  conv.collect(p.params, "conv");
  p.forward = [&](const TensorD& x, TensorD& y) { conv.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { conv.backward(dy, &dx); };
  TensorD x({3, c.cin, c.H, c.W});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

INSTANTIATE_TEST_SUITE_P(Shapes, Conv2dGrad,
                         ::testing::Values(Conv2dCase{3, 4, 3, 1, 1, true, 6, 7},   // same padding
                                           Conv2dCase{2, 3, 3, 2, 1, false, 7, 8},  // stride 2
                                           Conv2dCase{3, 4, 7, 2, 3, false, 9, 10}, // ResNet stem
                                           Conv2dCase{4, 3, 1, 1, 0, true, 5, 4},   // 1x1 (no im2col)
                                           Conv2dCase{4, 5, 1, 2, 0, false, 6, 5},  // downsample 1x1/2
                                           Conv2dCase{2, 2, 2, 1, 0, true, 4, 5},   // even kernel
                                           // K*Wo large enough that im2col runs in row chunks:
                                           Conv2dCase{16, 2, 7, 1, 3, true, 3, 40},
                                           Conv2dCase{16, 2, 7, 2, 3, false, 5, 66}));

TEST(Conv2dGrad, SkippedInputGradientLeavesParamsRight) {
  Rng rng(12);
  Conv2d<double> conv({2, 3, 3, 2, 1, true}, rng);
  Probe p;
  conv.collect(p.params, "conv");
  p.check_input = false;
  p.forward = [&](const TensorD& x, TensorD& y) { conv.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD&) { conv.backward(dy, nullptr); };
  TensorD x({2, 2, 6, 6});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

class BatchNormGrad : public ::testing::TestWithParam<std::tuple<bool, bool>> {};

TEST_P(BatchNormGrad, MatchesFiniteDifferences) {
  const auto [training, relu] = GetParam();
  Rng rng(13);
  BatchNorm2d<double> bn(3, relu);
  // Non-trivial affine and running statistics.
  for (int c = 0; c < 3; ++c) {
    bn.weight.value[c] = 0.5 + c;
    bn.bias.value[c] = 0.1 * c - 0.05;
    bn.running_mean.value[c] = 0.2 * c;
    bn.running_var.value[c] = 0.5 + c;
  }
  bn.set_training(training);
  Probe p;
  bn.collect(p.params, "bn");
  p.forward = [&](const TensorD& x, TensorD& y) { bn.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { bn.backward(dy, dx); };
  TensorD x({4, 3, 3, 5});
  if (relu) {
    // keep the normalised values away from the ReLU kink: check it, and re-draw otherwise
    fill_normal(x, rng);
    TensorD y;
    for (int attempt = 0; attempt < 100; ++attempt) {
      bn.forward(x, y);
      bool ok = true;
      for (size_t i = 0; i < y.size(); ++i) ok = ok && (y[i] > 1e-3 || y[i] == 0.0);
      // y == 0 entries: the pre-activation must be clearly negative; check via a copy without relu
      BatchNorm2d<double> plain(3, false);
      plain.weight = bn.weight;
      plain.bias = bn.bias;
      plain.running_mean = bn.running_mean;
      plain.running_var = bn.running_var;
      plain.set_training(training);
      TensorD z;
      plain.forward(x, z);
      for (size_t i = 0; i < z.size(); ++i) ok = ok && std::fabs(z[i]) > 1e-3;
      if (ok) break;
      fill_normal(x, rng);
    }
  } else {
    fill_normal(x, rng);
  }
  EXPECT_GRADCHECK(p, x);
}

INSTANTIATE_TEST_SUITE_P(Modes, BatchNormGrad,
                         ::testing::Combine(::testing::Bool(), ::testing::Bool()));

TEST(NormGrad, GroupNorm) {
  Rng rng(14);
  GroupNorm<double> gn(2, 6);
  for (int c = 0; c < 6; ++c) {
    gn.weight.value[c] = 0.7 + 0.1 * c;
    gn.bias.value[c] = -0.2 + 0.05 * c;
  }
  Probe p;
  gn.collect(p.params, "gn");
  p.forward = [&](const TensorD& x, TensorD& y) { gn.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { gn.backward(dy, dx); };
  TensorD x({3, 6, 5});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(NormGrad, LayerNorm) {
  Rng rng(15);
  LayerNorm<double> ln(6);
  for (int c = 0; c < 6; ++c) {
    ln.weight.value[c] = 0.7 + 0.1 * c;
    ln.bias.value[c] = -0.2 + 0.05 * c;
  }
  Probe p;
  ln.collect(p.params, "ln");
  p.forward = [&](const TensorD& x, TensorD& y) { ln.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { ln.backward(dy, dx); };
  TensorD x({2, 4, 6});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(ActivationGrad, ReLU) {
  Rng rng(16);
  ReLU<double> relu;
  Probe p;
  p.forward = [&](const TensorD& x, TensorD& y) { relu.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { relu.backward(dy, dx); };
  TensorD x({3, 4, 5});
  fill_away_from_zero(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(ActivationGrad, Mish) {
  Rng rng(17);
  Mish<double> mish;
  Probe p;
  p.forward = [&](const TensorD& x, TensorD& y) { mish.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { mish.backward(dy, dx); };
  TensorD x({3, 40});
  fill_normal(x, rng, 3.0);
  EXPECT_GRADCHECK(p, x);
}

TEST(ActivationGrad, Dropout) {
  Dropout<double> drop(0.3, 99);
  Rng saved = drop.rng();
  Probe p;
  p.before_forward = [&] { drop.rng() = saved; };  // same mask in every evaluation
  p.forward = [&](const TensorD& x, TensorD& y) { drop.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { drop.backward(dy, dx); };
  Rng rng(18);
  TensorD x({4, 30});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(PoolGrad, MaxPool) {
  Rng rng(19);
  MaxPool2d<double> pool(3, 2, 1);
  Probe p;
  p.forward = [&](const TensorD& x, TensorD& y) { pool.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { pool.backward(dy, dx); };
  TensorD x({2, 3, 7, 8});
  fill_distinct(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(LinearGrad, WithAndWithoutBias) {
  for (bool bias : {true, false}) {
    Rng rng(20);
    Linear<double> lin(5, 4, bias, rng);
    Probe p;
    lin.collect(p.params, "lin");
    p.forward = [&](const TensorD& x, TensorD& y) { lin.forward(x, y); };
    p.backward = [&](const TensorD& dy, TensorD& dx) { lin.backward(dy, &dx); };
    TensorD x({2, 3, 5});
    fill_normal(x, rng);
    EXPECT_GRADCHECK(p, x);
  }
}

TEST(AttentionGrad, CrossAttentionEachInput) {
  Rng rng(21);
  MultiheadAttention<double> mha(8, 2, rng);
  for (Linear<double>* l : {&mha.q_proj, &mha.k_proj, &mha.v_proj, &mha.out_proj})
    for (double& b : l->bias.value.data) b = 0.1 * rng.normal();  // exercise bias gradients
  TensorD q({2, 3, 8}), k({2, 5, 8}), v({2, 5, 8});
  fill_normal(q, rng);
  fill_normal(k, rng);
  fill_normal(v, rng);
  // One probe per input, the other two fixed.
  for (int which = 0; which < 3; ++which) {
    Probe p;
    mha.collect(p.params, "mha");
    TensorD dq, dk, dv;
    p.forward = [&](const TensorD& x, TensorD& y) {
      mha.forward(which == 0 ? x : q, which == 1 ? x : k, which == 2 ? x : v, y);
    };
    p.backward = [&](const TensorD& dy, TensorD& dx) {
      mha.backward(dy, &dq, &dk, &dv);
      dx = which == 0 ? dq : which == 1 ? dk : dv;
    };
    TensorD x = which == 0 ? q : which == 1 ? k : v;
    EXPECT_GRADCHECK(p, x);
  }
}

TEST(AttentionGrad, SelfAttentionSumsInputGradients) {
  Rng rng(22);
  MultiheadAttention<double> mha(8, 4, rng);
  TensorD pos({2, 6, 8});
  fill_normal(pos, rng);
  Probe p;
  mha.collect(p.params, "mha");
  TensorD qk, dq, dk, dv;
  // DETR encoder pattern: q = k = x + pos, v = x
  p.forward = [&](const TensorD& x, TensorD& y) {
    add(x, pos, qk);
    mha.forward(qk, qk, x, y);
  };
  p.backward = [&](const TensorD& dy, TensorD& dx) {
    mha.backward(dy, &dq, &dk, &dv);
    dx = dq;
    add_into(dx, dk);
    add_into(dx, dv);
  };
  TensorD x({2, 6, 8});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

struct Conv1dCase {
  int cin, cout, k, s, p, L;
};

class Conv1dGrad : public ::testing::TestWithParam<Conv1dCase> {};

TEST_P(Conv1dGrad, MatchesFiniteDifferences) {
  const Conv1dCase c = GetParam();
  Rng rng(23);
  Conv1d<double> conv(c.cin, c.cout, c.k, c.s, c.p, true, rng);
  Probe p;
  conv.collect(p.params, "conv");
  p.forward = [&](const TensorD& x, TensorD& y) { conv.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { conv.backward(dy, &dx); };
  TensorD x({3, c.cin, c.L});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

INSTANTIATE_TEST_SUITE_P(Shapes, Conv1dGrad,
                         ::testing::Values(Conv1dCase{3, 4, 5, 1, 2, 8},   // U-Net block conv
                                           Conv1dCase{4, 4, 3, 2, 1, 8},   // Downsample1d
                                           Conv1dCase{5, 2, 1, 1, 0, 6})); // final 1x1

TEST(Conv1dGrad, ConvTranspose1dUpsample) {
  for (int s : {2, 1}) {
    Rng rng(24);
    ConvTranspose1d<double> up(4, 3, 4, s, 1, true, rng);
    Probe p;
    up.collect(p.params, "up");
    p.forward = [&](const TensorD& x, TensorD& y) { up.forward(x, y); };
    p.backward = [&](const TensorD& dy, TensorD& dx) { up.backward(dy, &dx); };
    TensorD x({2, 4, 5});
    fill_normal(x, rng);
    EXPECT_GRADCHECK(p, x);
  }
}

TEST(SpatialSoftmaxGrad, LearnableTemperature) {
  Rng rng(25);
  SpatialSoftmax<double> ss(true, 0.7);
  Probe p;
  ss.collect(p.params, "ss");
  p.forward = [&](const TensorD& x, TensorD& y) { ss.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD& dx) { ss.backward(dy, dx); };
  TensorD x({2, 3, 4, 5});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(OpsGrad, ConcatSplitTokensMean) {
  Rng rng(26);
  TensorD other({2, 3, 2, 2});
  fill_normal(other, rng);
  // x [2, 2, 2, 2] -> concat with other on channels -> tokens [2, 4, 5] -> mean over tokens
  TensorD cat, tok, dtok, dcat, dother;
  Probe p;
  p.forward = [&](const TensorD& x, TensorD& y) {
    concat<double>({&x, &other}, 1, cat);
    nchw_to_tokens(cat, tok);
    mean_axis(tok, 1, y);
  };
  p.backward = [&](const TensorD& dy, TensorD& dx) {
    mean_axis_backward(dy, tok.shape, 1, dtok);
    tokens_to_nchw(dtok, 2, 2, dcat);
    split<double>(dcat, 1, {2, 3}, {&dx, &dother});
  };
  TensorD x({2, 2, 2, 2});
  fill_normal(x, rng);
  EXPECT_GRADCHECK(p, x);
}

TEST(GradCheck, DetectsAWrongGradient) {
  // The checker must be able to fail: a loss sum(x^2) with the analytic gradient 2x + 0.01.
  TensorD x({10}), g({10});
  Rng rng(27);
  fill_normal(x, rng);
  for (size_t i = 0; i < x.size(); ++i) g[i] = 2 * x[i] + 0.01;
  auto loss = [&] {
    double s = 0;
    for (double v : x.data) s += v * v;
    return s;
  };
  GradCheckReport bad = gradcheck(loss, {entry_for("x", x, g)});
  EXPECT_GT(bad.max_rel_err, 1e-3);
  for (size_t i = 0; i < x.size(); ++i) g[i] = 2 * x[i];
  GradCheckReport good = gradcheck(loss, {entry_for("x", x, g)});
  EXPECT_LE(good.max_rel_err, 1e-8);
  EXPECT_EQ(good.checked, 10);
}

}  // namespace
}  // namespace dpga::nn::test
