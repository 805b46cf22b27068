// Bench case `train`: one training step of the m7 DP-GA model (batch 64: forward + backward +
// gradient clipping + AdamW + EMA) on synthetic data, as the trainer runs it; samples/s, peak
// RSS and the split of time between backbone, transformer (incl. head / override path) and U-Net.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>

#include "cli/bench.h"
#include "nn/optim.h"
#include "nn/rng.h"
#include "policy/model.h"
#include "policy/trainer.h"

namespace dpga::cli {
namespace {

using Clock = std::chrono::steady_clock;
double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}
// 1-minute load average: the machine is shared, so every figure is reported with it.
double load_average() {
  std::ifstream f("/proc/loadavg");
  double l = -1;
  f >> l;
  return l;
}

nlohmann::json run_train_bench(const BenchOptions& o, policy::Variant variant) {
  using namespace dpga::policy;
  const int threads = o.threads > 0 ? o.threads : 2;
  omp_set_num_threads(threads);
  PolicyConfig cfg = PolicyConfig::load("models/configs/m7.json");
  if (o.quick) cfg.train.batch_size = 8;
  const int B = cfg.train.batch_size, iters = o.quick ? 2 : 6;
  const int To = cfg.obs_horizon, C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera;
  const int H = cfg.image_height, W = cfg.image_width;
  auto model = Model::create(cfg, variant, 1);
  auto& params = model->params();
  nn::AdamWConfig ac;
  ac.lr = cfg.train.lr, ac.weight_decay = cfg.train.weight_decay, ac.beta1 = 0.95, ac.decay_all = true;
  nn::AdamW<float> adam(params, ac);
  nn::EmaConfig ec;
  nn::Ema<float> ema(params, ec);
  // Synthetic batch: smooth images (not white noise, so BatchNorm statistics are realistic).
  nn::Rng rng(7);
  Batch batch;
  batch.B = B;
  batch.images.resize(static_cast<size_t>(B) * To * C * 3 * H * W);
  for (size_t i = 0; i < batch.images.size(); ++i)
    batch.images[i] = 0.8f * std::sin(0.05f * static_cast<float>(i % W) + 0.3f * static_cast<float>((i / (H * W)) % 7)) +
                      0.1f * static_cast<float>(rng.uniform(-1, 1));
  batch.state.resize(static_cast<size_t>(B) * To * cfg.state_dim);
  batch.actions.resize(static_cast<size_t>(B) * cfg.action_horizon * cfg.action_dim);
  batch.keypoints.resize(static_cast<size_t>(B) * To * C * K * 2);
  batch.kp_valid.assign(static_cast<size_t>(B) * To * C * K, 1.f);
  for (float& v : batch.state) v = static_cast<float>(rng.uniform(-1, 1));
  for (float& v : batch.actions) v = static_cast<float>(rng.uniform(-1, 1));
  for (float& v : batch.keypoints) v = static_cast<float>(rng.uniform(-0.9, 0.9));
  StepNoise noise;
  double wall = 0, cpu = 0, fb = 0;
  StageTimes st;
  for (int it = -1; it < iters; ++it) {  // it == -1: warm-up (allocates every workspace)
    draw_step_noise(cfg, 1, it + 1, B, noise);
    if (it == 0) model->reset_stage_times();
    const double c0 = cpu_seconds();
    const auto t0 = Clock::now();
    params.zero_grad();
    model->forward_backward(batch, noise);
    const double t_fb = std::chrono::duration<double>(Clock::now() - t0).count();
    nn::clip_grad_norm(params, cfg.train.grad_clip);
    adam.step(cfg.train.lr);
    ema.step();
    if (it >= 0) {
      wall += std::chrono::duration<double>(Clock::now() - t0).count();
      cpu += cpu_seconds() - c0;
      fb += t_fb;
    }
  }
  st = model->stage_times();
  const double per = wall / iters;
  const double staged = (st.backbone_s + st.transformer_s + st.unet_s) / iters;
  return {{"config", cfg.name},
          {"variant", variant_name(variant)},
          {"batch", B},
          {"threads", threads},
          {"iters", iters},
          {"trainable_params", params.trainable_count()},
          {"step_ms", per * 1e3},
          {"samples_per_s", B / per},
          {"samples_per_cpu_s", B * iters / cpu},
          {"backbone_ms", st.backbone_s / iters * 1e3},
          {"transformer_ms", st.transformer_s / iters * 1e3},
          {"unet_ms", st.unet_s / iters * 1e3},
          {"other_fwd_bwd_ms", (fb / iters - staged) * 1e3},
          {"optimizer_ema_ms", (wall - fb) / iters * 1e3},
          {"pytorch_1_13_samples_per_s", 47.0},
          {"load_average_1min", load_average()},
          {"peak_rss_mib", peak_rss_mib()}};
}

BenchCase train_case("train", "m7 DP-GA training step (batch 64, fwd+bwd+clip+AdamW+EMA), stage split",
                     [](const BenchOptions& o) { return run_train_bench(o, policy::Variant::kDefault); });
BenchCase train_dp_case("train-dp", "m7 DP baseline training step (batch 64), for comparison",
                        [](const BenchOptions& o) { return run_train_bench(o, policy::Variant::kDp); });
BenchCase train_act_case("train-act", "m7 ACT baseline training step (batch 64; its transformers are transformer_ms)",
                         [](const BenchOptions& o) { return run_train_bench(o, policy::Variant::kAct); });

}  // namespace
}  // namespace dpga::cli
