// ResNet blocks: finite-difference checks (double), float/double agreement of the m7 backbone,
// bitwise determinism for a fixed thread count, parameter names.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "nn/resnet.h"
#include "probe.h"

namespace dpga::nn::test {
namespace {

void perturb_bn(BatchNorm2d<double>& bn, Rng& rng) {
  for (double& v : bn.weight.value.data) v = 0.8 + 0.4 * rng.uniform();
  for (double& v : bn.bias.value.data) v = 0.1 * rng.normal();
}

TEST(ResNetGrad, BasicBlockIdentityAndDownsample) {
  for (int stride : {1, 2}) {
    Rng rng(31);
    const int cin = 3, cout = stride == 1 ? 3 : 4;
    BasicBlock<double> block(cin, cout, stride, rng);
    EXPECT_EQ(block.has_downsample(), stride != 1);
    perturb_bn(block.bn1, rng);
    perturb_bn(block.bn2, rng);
    if (block.has_downsample()) perturb_bn(block.down_bn, rng);
    Probe p;
    block.collect(p.params, "block");
    p.forward = [&](const TensorD& x, TensorD& y) { block.forward(x, y); };
    p.backward = [&](const TensorD& dy, TensorD& dx) { block.backward(dy, &dx); };
    TensorD x({3, cin, 6, 6});
    fill_normal(x, rng);
    const GradCheckReport rep = run_probe(p, x, 5, 12);
    std::printf("  gradcheck: %d values, max rel err %.2e (%s)\n", rep.checked, rep.max_rel_err, rep.worst.c_str());
    // (random normal inputs: no pre-activation lands within eps = 1e-5 of a ReLU kink here)
    EXPECT_LE(rep.max_rel_err, 1e-5) << rep.worst;
  }
}

TEST(ResNetGrad, TinyBackboneParameters) {
  Rng rng(32);
  ResNetBackbone<double> net({2, 3}, 3, rng, 1);
  Probe p;
  net.collect(p.params, "backbone");
  p.check_input = false;  // the backbone does not compute the image gradient
  p.forward = [&](const TensorD& x, TensorD& y) { net.forward(x, y); };
  p.backward = [&](const TensorD& dy, TensorD&) { net.backward(dy); };
  TensorD x({2, 3, 16, 20});
  fill_normal(x, rng);
  const GradCheckReport rep = run_probe(p, x, 6, 8);
  std::printf("  gradcheck: %d values, max rel err %.2e (%s)\n", rep.checked, rep.max_rel_err, rep.worst.c_str());
  EXPECT_LE(rep.max_rel_err, 1e-5) << rep.worst;
}

TEST(ResNet, M7BackboneShapesAndNames) {
  Rng rng(33);
  ResNetBackbone<float> net({16, 32, 64}, 3, rng);
  ParamList<float> params;
  net.collect(params, "backbone");
  params.check_unique_names();
  EXPECT_EQ(params[0].name, "backbone.conv1.weight");
  bool found = false;
  for (auto& r : params.items()) found |= r.name == "backbone.layer2.0.downsample.0.weight";
  EXPECT_TRUE(found);
  // 7x7 stem 3*16*49 + stages; BN running stats are Buffers, not trainable
  size_t buffers = 0;
  for (auto& r : params.items()) buffers += r.p->kind == ParamKind::Buffer;
  EXPECT_EQ(buffers, 2u * (1 + 2 * 6 + 2));  // stem + 12 block BNs + 2 downsample BNs
  Tensor<float> x({2, 3, 96, 128}), y;
  for (float& v : x.data) v = static_cast<float>(rng.normal());
  net.forward(x, y);
  EXPECT_EQ(y.shape, std::vector<int>({2, 64, 6, 8}));
}

template <typename To, typename From>
void copy_params(ParamList<From>& src, ParamList<To>& dst) {
  ASSERT_EQ(src.size(), dst.size());
  for (size_t i = 0; i < src.size(); ++i) convert(src[i].p->value, dst[i].p->value);
}

TEST(ResNet, FloatMatchesDouble) {
  Rng rf(34), rd(34);
  ResNetBackbone<float> nf({4, 8}, 3, rf);
  ResNetBackbone<double> nd({4, 8}, 3, rd);
  ParamList<float> pf;
  ParamList<double> pd;
  nf.collect(pf, "b");
  nd.collect(pd, "b");
  copy_params(pf, pd);
  Tensor<float> xf({4, 3, 32, 40}), yf, gf;
  Rng rx(35);
  for (float& v : xf.data) v = static_cast<float>(rx.normal());
  Tensor<double> xd, yd, gd;
  convert(xf, xd);
  nf.forward(xf, yf);
  nd.forward(xd, yd);
  gf.resize(yf.shape);
  for (size_t i = 0; i < gf.size(); ++i) gf[i] = static_cast<float>(std::sin(0.37 * i));
  convert(gf, gd);
  pf.zero_grad();
  pd.zero_grad();
  nf.backward(gf);
  nd.backward(gd);
  double max_y = 0;
  for (size_t i = 0; i < yf.size(); ++i) max_y = std::max(max_y, std::fabs(yf[i] - yd[i]));
  EXPECT_LT(max_y, 1e-4);
  for (size_t i = 0; i < pf.size(); ++i) {
    if (pf[i].p->kind == ParamKind::Buffer) continue;
    double num = 0, den = 0;
    for (size_t j = 0; j < pf[i].p->size(); ++j) {
      num += std::pow(pf[i].p->grad[j] - pd[i].p->grad[j], 2);
      den += std::pow(pd[i].p->grad[j], 2);
    }
    EXPECT_LT(std::sqrt(num / std::max(den, 1e-30)), 1e-3) << pf[i].name;
  }
}

TEST(ResNet, BitwiseDeterministicForFixedThreads) {
  auto run = [](std::vector<float>& grads, std::vector<float>& out) {
    Rng rng(36);
    ResNetBackbone<float> net({8, 16}, 3, rng);
    ParamList<float> params;
    net.collect(params, "b");
    Tensor<float> x({6, 3, 40, 48}), y, g;
    for (float& v : x.data) v = static_cast<float>(rng.normal());
    for (int step = 0; step < 2; ++step) {  // second step reuses every workspace
      params.zero_grad();
      net.forward(x, y);
      g.resize(y.shape);
      for (size_t i = 0; i < g.size(); ++i) g[i] = static_cast<float>(std::cos(0.1 * i));
      net.backward(g);
    }
    out = y.data;
    grads.clear();
    for (auto& r : params.items()) grads.insert(grads.end(), r.p->grad.data.begin(), r.p->grad.data.end());
  };
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);
  std::vector<float> g1, g2, y1, y2;
  run(g1, y1);
  run(g2, y2);
  omp_set_num_threads(saved);
  EXPECT_EQ(y1, y2);
  EXPECT_EQ(g1, g2);
}

}  // namespace
}  // namespace dpga::nn::test
