// Forward passes against naive reference implementations and hand-derived values.
#include <gtest/gtest.h>

#include <cmath>

#include "nn/activation.h"
#include "nn/attention.h"
#include "nn/conv1d.h"
#include "nn/conv2d.h"
#include "nn/embedding.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "nn/pool.h"
#include "util/error.h"

namespace dpga::nn {
namespace {

template <typename T>
void fill(Tensor<T>& t, Rng& rng, double s = 1.0) {
  for (T& v : t.data) v = static_cast<T>(s * rng.normal());
}

struct ConvCase {
  int cin, cout, k, s, p, H, W;
  bool bias;
};

TEST(Conv2dForward, MatchesDirectConvolution) {
  for (ConvCase c : {ConvCase{3, 16, 7, 2, 3, 20, 26, false}, ConvCase{8, 8, 3, 1, 1, 9, 11, true},
                     ConvCase{8, 16, 3, 2, 1, 10, 7, false}, ConvCase{8, 4, 1, 1, 0, 5, 6, true},
                     ConvCase{8, 4, 1, 2, 0, 5, 6, false},
                     ConvCase{24, 4, 7, 1, 3, 5, 64, true},    // im2col in row chunks
                     ConvCase{24, 4, 7, 2, 3, 9, 130, false}}) {
    Rng rng(1);
    Conv2d<float> conv({c.cin, c.cout, c.k, c.s, c.p, c.bias}, rng);
    Tensor<float> x({3, c.cin, c.H, c.W}), y;
    fill(x, rng);
    conv.forward(x, y);
    const int Ho = (c.H + 2 * c.p - c.k) / c.s + 1, Wo = (c.W + 2 * c.p - c.k) / c.s + 1;
    ASSERT_EQ(y.shape, std::vector<int>({3, c.cout, Ho, Wo}));
    double max_err = 0;
    for (int n = 0; n < 3; ++n)
      for (int o = 0; o < c.cout; ++o)
        for (int oy = 0; oy < Ho; ++oy)
          for (int ox = 0; ox < Wo; ++ox) {
            double s = c.bias ? conv.bias.value[o] : 0.0;
            for (int ci = 0; ci < c.cin; ++ci)
              for (int i = 0; i < c.k; ++i)
                for (int j = 0; j < c.k; ++j) {
                  const int iy = oy * c.s - c.p + i, ix = ox * c.s - c.p + j;
                  if (iy < 0 || iy >= c.H || ix < 0 || ix >= c.W) continue;
                  s += static_cast<double>(conv.weight.value[((o * c.cin + ci) * c.k + i) * c.k + j]) *
                       x[((n * c.cin + ci) * c.H + iy) * c.W + ix];
                }
            max_err = std::max(max_err, std::fabs(s - y[((n * c.cout + o) * Ho + oy) * Wo + ox]));
          }
    EXPECT_LT(max_err, 1e-5) << "k" << c.k << " s" << c.s;
  }
}

TEST(Conv2dForward, BadInputIsOneClearError) {
  Rng rng(1);
  Conv2d<float> conv({3, 4, 3, 1, 1, true}, rng);
  Tensor<float> x({1, 2, 5, 5}), y;
  EXPECT_THROW(conv.forward(x, y), dpga::Error);
  Tensor<float> x3({2, 3, 5});
  EXPECT_THROW(conv.forward(x3, y), dpga::Error);
}

TEST(Conv1dForward, MatchesDirectConvolution) {
  Rng rng(2);
  Conv1d<double> conv(3, 5, 5, 1, 2, true, rng);
  Tensor<double> x({2, 3, 9}), y;
  fill(x, rng);
  conv.forward(x, y);
  ASSERT_EQ(y.shape, std::vector<int>({2, 5, 9}));
  for (int n = 0; n < 2; ++n)
    for (int o = 0; o < 5; ++o)
      for (int t = 0; t < 9; ++t) {
        double s = conv.bias.value[o];
        for (int c = 0; c < 3; ++c)
          for (int j = 0; j < 5; ++j) {
            const int i = t - 2 + j;
            if (i >= 0 && i < 9) s += conv.weight.value[(o * 3 + c) * 5 + j] * x[(n * 3 + c) * 9 + i];
          }
        EXPECT_NEAR(y[(n * 5 + o) * 9 + t], s, 1e-12);
      }
}

TEST(ConvTranspose1dForward, UpsampleDoublesLengthAndMatchesScatter) {
  Rng rng(3);
  ConvTranspose1d<double> up(4, 3, 4, 2, 1, true, rng);  // Diffusion Policy's Upsample1d
  Tensor<double> x({2, 4, 5}), y;
  fill(x, rng);
  up.forward(x, y);
  ASSERT_EQ(y.shape, std::vector<int>({2, 3, 10}));
  Tensor<double> ref;
  ref.zeros({2, 3, 10});
  for (int n = 0; n < 2; ++n)
    for (int o = 0; o < 3; ++o) {
      for (int t = 0; t < 10; ++t) ref[(n * 3 + o) * 10 + t] = up.bias.value[o];
      for (int c = 0; c < 4; ++c)
        for (int i = 0; i < 5; ++i)
          for (int j = 0; j < 4; ++j) {
            const int t = i * 2 - 1 + j;
            if (t >= 0 && t < 10) ref[(n * 3 + o) * 10 + t] += up.weight.value[(c * 3 + o) * 4 + j] * x[(n * 4 + c) * 5 + i];
          }
    }
  for (size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(y[i], ref[i], 1e-12);
}

TEST(LinearForward, MatchesMatrixProduct) {
  Rng rng(4);
  Linear<float> lin(7, 3, true, rng);
  Tensor<float> x({4, 7}), y;
  fill(x, rng);
  lin.forward(x, y);
  for (int r = 0; r < 4; ++r)
    for (int o = 0; o < 3; ++o) {
      double s = lin.bias.value[o];
      for (int i = 0; i < 7; ++i) s += static_cast<double>(lin.weight.value[o * 7 + i]) * x[r * 7 + i];
      EXPECT_NEAR(y[r * 3 + o], s, 1e-5);
    }
  // PyTorch default init bound 1/sqrt(fan_in)
  for (float w : lin.weight.value.data) EXPECT_LE(std::fabs(w), 1.0 / std::sqrt(7.0));
}

TEST(AttentionForward, MatchesPerHeadFormula) {
  Rng rng(5);
  const int E = 8, H = 2, D = 4, Lq = 3, Lk = 5;
  MultiheadAttention<double> mha(E, H, rng);
  for (double& b : mha.q_proj.bias.value.data) b = 0.1 * rng.normal();
  Tensor<double> q({1, Lq, E}), k({1, Lk, E}), v({1, Lk, E}), y;
  fill(q, rng);
  fill(k, rng);
  fill(v, rng);
  mha.forward(q, k, v, y);
  auto proj = [&](const Linear<double>& l, const Tensor<double>& x, int L) {
    std::vector<double> out(L * E);
    for (int r = 0; r < L; ++r)
      for (int o = 0; o < E; ++o) {
        double s = l.bias.value[o];
        for (int i = 0; i < E; ++i) s += l.weight.value[o * E + i] * x[r * E + i];
        out[r * E + o] = s;
      }
    return out;
  };
  auto Q = proj(mha.q_proj, q, Lq), K = proj(mha.k_proj, k, Lk), V = proj(mha.v_proj, v, Lk);
  std::vector<double> O(Lq * E, 0.0);
  for (int h = 0; h < H; ++h)
    for (int i = 0; i < Lq; ++i) {
      std::vector<double> s(Lk);
      double mx = -1e300, z = 0;
      for (int j = 0; j < Lk; ++j) {
        double d = 0;
        for (int e = 0; e < D; ++e) d += Q[i * E + h * D + e] * K[j * E + h * D + e];
        s[j] = d / std::sqrt(static_cast<double>(D));
        mx = std::max(mx, s[j]);
      }
      for (int j = 0; j < Lk; ++j) z += (s[j] = std::exp(s[j] - mx));
      for (int j = 0; j < Lk; ++j)
        for (int e = 0; e < D; ++e) O[i * E + h * D + e] += s[j] / z * V[j * E + h * D + e];
    }
  Tensor<double> Ot({1, Lq, E});
  Ot.data = O;
  auto Y = proj(mha.out_proj, Ot, Lq);
  for (int i = 0; i < Lq * E; ++i) EXPECT_NEAR(y[i], Y[i], 1e-12);
  // init: zero in-projection biases except the one set above; xavier bound sqrt(6 / (E + 3E))
  for (double b : mha.k_proj.bias.value.data) EXPECT_EQ(b, 0.0);
  for (double w : mha.v_proj.weight.value.data) EXPECT_LE(std::fabs(w), std::sqrt(6.0 / (4 * E)));
}

TEST(BatchNormForward, TrainStatisticsAndRunningUpdate) {
  Rng rng(6);
  BatchNorm2d<double> bn(2);
  Tensor<double> x({3, 2, 4, 4}), y;
  for (size_t i = 0; i < x.size(); ++i) x[i] = 2.0 + 3.0 * rng.normal();
  bn.forward(x, y);
  for (int c = 0; c < 2; ++c) {
    double m = 0, v = 0, mx = 0, vx = 0;
    const int N = 3 * 16;
    for (int n = 0; n < 3; ++n)
      for (int i = 0; i < 16; ++i) {
        m += y[(n * 2 + c) * 16 + i] / N;
        mx += x[(n * 2 + c) * 16 + i] / N;
      }
    for (int n = 0; n < 3; ++n)
      for (int i = 0; i < 16; ++i) {
        v += std::pow(y[(n * 2 + c) * 16 + i] - m, 2) / N;
        vx += std::pow(x[(n * 2 + c) * 16 + i] - mx, 2) / N;
      }
    EXPECT_NEAR(m, 0.0, 1e-12);
    EXPECT_NEAR(v, vx / (vx + 1e-5), 1e-9);
    EXPECT_NEAR(bn.running_mean.value[c], 0.1 * mx, 1e-12);
    EXPECT_NEAR(bn.running_var.value[c], 0.9 + 0.1 * vx * N / (N - 1), 1e-12);
  }
}

TEST(BatchNormForward, FoldIntoConvMatchesEvalMode) {
  Rng rng(7);
  for (bool conv_bias : {false, true}) {
    Conv2d<double> conv({3, 4, 3, 2, 1, conv_bias}, rng);
    BatchNorm2d<double> bn(4);
    for (int c = 0; c < 4; ++c) {
      bn.weight.value[c] = 0.5 + c;
      bn.bias.value[c] = 0.3 - 0.1 * c;
      bn.running_mean.value[c] = 0.2 * c - 0.1;
      bn.running_var.value[c] = 0.4 + 0.3 * c;
    }
    bn.set_training(false);
    Tensor<double> x({2, 3, 7, 6}), a, y;
    fill(x, rng);
    conv.forward(x, a);
    bn.forward(a, y);
    Tensor<double> w, b;
    fold_batchnorm(conv, bn, w, b);
    Conv2d<double> folded({3, 4, 3, 2, 1, true}, rng);
    folded.weight.value = w;
    folded.bias.value = b;
    Tensor<double> y2;
    folded.forward(x, y2);
    for (size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(y[i], y2[i], 1e-12);
  }
}

TEST(GroupNormForward, NormalisesEachGroup) {
  Rng rng(8);
  GroupNorm<double> gn(2, 4);
  Tensor<double> x({2, 4, 6}), y;
  for (size_t i = 0; i < x.size(); ++i) x[i] = 1.0 + 2.0 * rng.normal();
  gn.forward(x, y);
  for (int bg = 0; bg < 4; ++bg) {
    double m = 0, v = 0;
    for (int i = 0; i < 12; ++i) m += y[bg * 12 + i] / 12;
    for (int i = 0; i < 12; ++i) v += std::pow(y[bg * 12 + i] - m, 2) / 12;
    EXPECT_NEAR(m, 0.0, 1e-12);
    EXPECT_NEAR(v, 1.0, 1e-4);
  }
  EXPECT_THROW(GroupNorm<double>(3, 4), dpga::Error);
}

TEST(ActivationForward, MishAndReLUValues) {
  Tensor<double> x({4}), y;
  x.data = {-1.0, 0.0, 1.0, 30.0};
  Mish<double> mish;
  mish.forward(x, y);
  EXPECT_NEAR(y[0], -1.0 * std::tanh(std::log1p(std::exp(-1.0))), 1e-15);
  EXPECT_EQ(y[1], 0.0);
  EXPECT_NEAR(y[2], 0.8650983882673103, 1e-15);  // tanh(ln(1 + e))
  EXPECT_NEAR(y[3], 30.0, 1e-12);
  ReLU<double> relu;
  relu.forward(x, y);
  EXPECT_EQ(y.data, std::vector<double>({0.0, 0.0, 1.0, 30.0}));
}

TEST(DropoutForward, RateScaleEvalAndReproducibility) {
  Dropout<float> d1(0.25, 3), d2(0.25, 3);
  Tensor<float> x({100000}), y1, y2;
  x.fill(1.0f);
  d1.forward(x, y1);
  d2.forward(x, y2);
  EXPECT_EQ(y1.data, y2.data);
  int zeros = 0;
  for (float v : y1.data) {
    if (v == 0.0f) ++zeros;
    else EXPECT_FLOAT_EQ(v, 1.0f / 0.75f);
  }
  EXPECT_NEAR(zeros / 100000.0, 0.25, 0.01);
  d1.forward(x, y2);  // a new mask on the next call
  EXPECT_NE(y1.data, y2.data);
  d1.set_training(false);
  d1.forward(x, y2);
  EXPECT_EQ(y2.data, x.data);
}

TEST(MaxPoolForward, MatchesWindowMaximum) {
  Rng rng(9);
  MaxPool2d<float> pool(3, 2, 1);
  Tensor<float> x({2, 3, 9, 8}), y;
  fill(x, rng);
  pool.forward(x, y);
  ASSERT_EQ(y.shape, std::vector<int>({2, 3, 5, 4}));
  for (int bc = 0; bc < 6; ++bc)
    for (int oy = 0; oy < 5; ++oy)
      for (int ox = 0; ox < 4; ++ox) {
        float m = -1e30f;
        for (int i = -1; i <= 1; ++i)
          for (int j = -1; j <= 1; ++j) {
            const int iy = 2 * oy + i, ix = 2 * ox + j;
            if (iy >= 0 && iy < 9 && ix >= 0 && ix < 8) m = std::max(m, x[(bc * 9 + iy) * 8 + ix]);
          }
        EXPECT_EQ(y[(bc * 5 + oy) * 4 + ox], m);
      }
}

TEST(Embeddings, SinusoidalStepEmbeddingValues) {
  Tensor<double> y;
  sinusoidal_step_embedding<double>({0.0, 1.0, 7.0}, 4, y);  // half 2: frequencies 1 and 1e-4
  ASSERT_EQ(y.shape, std::vector<int>({3, 4}));
  EXPECT_EQ(y[0], 0.0);
  EXPECT_EQ(y[2], 1.0);
  EXPECT_NEAR(y[4], std::sin(1.0), 1e-15);
  EXPECT_NEAR(y[5], std::sin(1e-4), 1e-15);
  EXPECT_NEAR(y[6], std::cos(1.0), 1e-15);
  EXPECT_NEAR(y[7], std::cos(1e-4), 1e-15);
  EXPECT_NEAR(y[8 + 1], std::sin(7e-4), 1e-15);
}

TEST(Embeddings, PositionEmbeddingSineValues) {
  Tensor<double> pe;
  position_embedding_sine<double>(8, 2, 3, pe);  // npf 4: dim_t = 1, 1, 100, 100
  ASSERT_EQ(pe.shape, std::vector<int>({1, 8, 2, 3}));
  const double two_pi = 2 * M_PI;
  auto at = [&](int k, int r, int c) { return pe[(k * 2 + r) * 3 + c]; };
  const double ye1 = 2 / (2 + 1e-6) * two_pi, xe0 = 1 / (3 + 1e-6) * two_pi;
  EXPECT_NEAR(at(0, 1, 0), std::sin(ye1), 1e-12);
  EXPECT_NEAR(at(1, 1, 2), std::cos(ye1), 1e-12);
  EXPECT_NEAR(at(2, 1, 1), std::sin(ye1 / 100), 1e-12);
  EXPECT_NEAR(at(3, 0, 1), std::cos(1 / (2 + 1e-6) * two_pi / 100), 1e-12);
  EXPECT_NEAR(at(4, 1, 0), std::sin(xe0), 1e-12);
  EXPECT_NEAR(at(5, 0, 0), std::cos(xe0), 1e-12);
  EXPECT_NEAR(at(7, 0, 2), std::cos(3 / (3 + 1e-6) * two_pi / 100), 1e-12);
}

TEST(Embeddings, SpatialSoftmaxFindsThePeak) {
  SpatialSoftmax<double> ss;
  Tensor<double> x({1, 2, 5, 9}), y;
  x.fill(0.0);
  x[0 * 45 + 1 * 9 + 6] = 50.0;  // channel 0: row 1, col 6
  x[1 * 45 + 4 * 9 + 0] = 50.0;  // channel 1: row 4, col 0
  ss.forward(x, y);
  ASSERT_EQ(y.shape, std::vector<int>({1, 2, 2}));
  EXPECT_NEAR(y[0], -1 + 2.0 * 6 / 8, 1e-12);  // x
  EXPECT_NEAR(y[1], -1 + 2.0 * 1 / 4, 1e-12);  // y
  EXPECT_NEAR(y[2], -1.0, 1e-12);
  EXPECT_NEAR(y[3], 1.0, 1e-12);
  x.fill(0.0);
  ss.forward(x, y);  // uniform attention: the centre
  for (double v : y.data) EXPECT_NEAR(v, 0.0, 1e-12);
}

}  // namespace
}  // namespace dpga::nn
