// Bench cases of host/nn: the m7 backbone (the trainer's dominant cost) forward + backward.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <ctime>

#include "cli/bench.h"
#include "nn/resnet.h"
#include "nn/rng.h"

namespace dpga::cli {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// CPU time of the whole process [s]: on a shared machine wall time includes waiting for a core,
// CPU time does not (with OMP_WAIT_POLICY=passive it also excludes spin-waiting).
double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

// Multiply-accumulates of one image through the backbone's convolutions (forward).
double backbone_macs(nn::ResNetBackbone<float>& net, int H, int W) {
  double macs = 0;
  auto conv = [&](const nn::Conv2d<float>& c, int& h, int& w) {
    const auto& k = c.config();
    h = c.out_size(h);
    w = c.out_size(w);
    macs += static_cast<double>(k.out_channels) * k.in_channels * k.kernel * k.kernel * h * w;
  };
  int h = H, w = W;
  conv(net.stem, h, w);
  h = (h + 2 - 3) / 2 + 1;
  w = (w + 2 - 3) / 2 + 1;
  for (auto& b : net.blocks) {
    int hd = h, wd = w;
    if (b.has_downsample()) conv(b.down_conv, hd, wd);
    conv(b.conv1, h, w);
    conv(b.conv2, h, w);
  }
  return macs;
}

nlohmann::json run_conv(const BenchOptions& o) {
  const int threads = o.threads > 0 ? o.threads : 2;
  omp_set_num_threads(threads);
  const int B = o.quick ? 16 : 128, H = 96, W = 128, iters = o.quick ? 2 : 5;
  nn::Rng rng(1);
  nn::ResNetBackbone<float> net({16, 32, 64}, 3, rng);
  nn::ParamList<float> params;
  net.collect(params, "backbone");
  nn::Tensor<float> x({B, 3, H, W}), y, dy;
  for (float& v : x.data) v = static_cast<float>(rng.uniform(-1, 1));
  double t_fwd = 0, t_bwd = 0, cpu = 0;
  for (int it = -1; it < iters; ++it) {  // it == -1: warm-up (allocates the workspaces)
    params.zero_grad();
    const double c0 = cpu_seconds();
    auto t0 = Clock::now();
    net.forward(x, y);
    const double f = seconds_since(t0);
    dy.resize(y.shape);
    for (size_t i = 0; i < dy.size(); ++i) dy[i] = 1e-3f * static_cast<float>((i % 7) - 3);
    t0 = Clock::now();
    net.backward(dy);
    const double b = seconds_since(t0);
    if (it >= 0) cpu += cpu_seconds() - c0;
    if (it >= 0) {
      t_fwd += f;
      t_bwd += b;
    }
  }
  t_fwd /= iters;
  t_bwd /= iters;
  cpu /= iters;
  const double macs = backbone_macs(net, H, W);
  // backward = weight gradient (1x) + input gradient (1x, except the stem's) of the forward MACs
  const double stem_macs = 16.0 * 3 * 49 * (H / 2) * (W / 2);
  const double flop = 2.0 * B * (3 * macs - stem_macs);
  return {{"batch", B},
          {"image", std::to_string(W) + "x" + std::to_string(H)},
          {"threads", threads},
          {"fwd_mmac_per_image", macs / 1e6},
          {"forward_ms", t_fwd * 1e3},
          {"backward_ms", t_bwd * 1e3},
          {"images_per_s", B / (t_fwd + t_bwd)},
          {"gflop_per_s", flop / (t_fwd + t_bwd) / 1e9},
          {"cpu_s_per_batch", cpu},
          {"images_per_cpu_s", B / cpu},
          {"output", std::to_string(y.dim(1)) + "x" + std::to_string(y.dim(2)) + "x" + std::to_string(y.dim(3))},
          {"peak_rss_mib", peak_rss_mib()}};
}

BenchCase conv_case("nn-conv", "m7 ResNet-18-topology backbone (16/32/64) fwd+bwd, batch 128 x 3 x 96 x 128",
                    run_conv);

}  // namespace
}  // namespace dpga::cli
