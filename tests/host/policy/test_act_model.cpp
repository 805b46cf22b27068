// The ACT baseline (host/policy/act_model.h): its inference path against its training graph,
// that it learns a batch, and the errors of a diffusion-only call. The whole loss's gradient is
// checked in test_gradcheck_models (GradcheckModels.Act), training / loading / acting through the
// float policy in test_float_policy (EveryVariant.TrainsLoadsAndActs/act).
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>

#include "nn/optim.h"
#include "policy/act_model.h"
#include "policy/policy_net.h"
#include "test_models_fixture.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;
using namespace dpga::policy::test;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// With the posterior pinned to N(0, I) (latent_proj zero) and zero latent noise, training's z is
// the 0 that inference uses: then run()'s conditioning is condition() on encode_frame() of the
// newest frame, its L1 is that of predict_actions() on it, and its KL is 0.
TEST(ActModel, InferenceMatchesTrainingGraph) {
  omp_set_num_threads(1);
  const PolicyConfig cfg = tiny_config(0.1);
  const int B = 2, To = cfg.obs_horizon, C = cfg.num_cameras();
  const size_t img_n = static_cast<size_t>(3) * cfg.image_height * cfg.image_width;
  auto made = make_policy_net<float>(cfg, Variant::kAct, 3);
  auto& net = dynamic_cast<ActNet<float>&>(*made);
  for (int s = 0; s < 3; ++s) net.run(random_batch(cfg, B, 100 + s), random_noise(cfg, B, 200 + s), false);
  net.latent_proj.weight.value.fill(0.f);
  net.latent_proj.bias.value.fill(0.f);
  // Small outputs, so that predict_actions' clip to [-1, 1] does not act.
  for (float& w : net.action_head.weight.value.data) w *= 0.1f;
  net.set_training(false);
  const Batch batch = random_batch(cfg, B, 5);
  StepNoise noise = random_noise(cfg, B, 6);
  std::fill(noise.latent.begin(), noise.latent.end(), 0.f);
  const LossTerms L = net.run(batch, noise, false);
  EXPECT_EQ(L.kl, 0.0);
  EXPECT_EQ(L.kp, 0.0);
  EXPECT_EQ(L.feat, 0.0);
  const nn::Tensor<float> cond_train = net.last_cond();
  ASSERT_EQ(net.cond_dim(), C * cfg.feature_rows() * cfg.feature_cols() * cfg.attention.d_model + cfg.state_dim);
  const int n = cfg.action_horizon * cfg.action_dim;
  std::vector<float> cond(net.cond_dim()), a(n);
  double l1 = 0, max_abs = 0;
  for (int b = 0; b < B; ++b) {
    std::vector<FrameEncoding> frames(To);
    for (int o = 0; o < To; ++o) {
      net.encode_frame(batch.images.data() + static_cast<size_t>(b * To + o) * C * img_n, frames[o]);
      EXPECT_TRUE(frames[o].keypoints.empty());
    }
    net.condition(frames.data(), batch.state.data() + static_cast<size_t>(b) * To * cfg.state_dim, nullptr, cond.data());
    for (int i = 0; i < net.cond_dim(); ++i)
      ASSERT_NEAR(cond[i], cond_train[static_cast<size_t>(b) * net.cond_dim() + i], 2e-5) << "b " << b << " i " << i;
    net.predict_actions(cond.data(), a.data());
    for (int i = 0; i < n; ++i) {
      l1 += std::fabs(a[i] - batch.actions[static_cast<size_t>(b) * n + i]);
      max_abs = std::max(max_abs, std::fabs(double(a[i])));
    }
  }
  ASSERT_LT(max_abs, 1.0);  // the clip did not act, so the comparison is exact
  EXPECT_NEAR(l1 / (B * n), L.diff, 1e-5);
}

// The L1 of the inference path (z = 0, eval mode) on the batch's own newest frames.
double inference_l1(PolicyNet<float>& net, const PolicyConfig& cfg, const Batch& batch) {
  const int To = cfg.obs_horizon, C = cfg.num_cameras(), n = cfg.action_horizon * cfg.action_dim;
  const size_t img_n = static_cast<size_t>(3) * cfg.image_height * cfg.image_width;
  std::vector<float> cond(net.cond_dim()), a(n);
  double l1 = 0;
  for (int b = 0; b < batch.B; ++b) {
    std::vector<FrameEncoding> frames(To);
    for (int o = 0; o < To; ++o)
      net.encode_frame(batch.images.data() + static_cast<size_t>(b * To + o) * C * img_n, frames[o]);
    net.condition(frames.data(), batch.state.data() + static_cast<size_t>(b) * To * cfg.state_dim, nullptr, cond.data());
    net.predict_actions(cond.data(), a.data());
    for (int i = 0; i < n; ++i) l1 += std::fabs(a[i] - batch.actions[static_cast<size_t>(b) * n + i]);
  }
  return l1 / (batch.B * n);
}

// AdamW on one fixed batch: the training L1 falls well below its start, and so does the L1 of
// the inference path (z = 0), so the frames and states carry the chunks, not the posterior alone.
TEST(ActModel, LearnsOneBatch) {
  omp_set_num_threads(1);
  const PolicyConfig cfg = tiny_config(0.0);
  auto net = make_policy_net<float>(cfg, Variant::kAct, 4);
  const Batch batch = random_batch(cfg, 4, 8);
  nn::AdamWConfig ac;
  ac.lr = 3e-3;
  ac.weight_decay = 0;
  nn::AdamW<float> opt(net->params(), ac);
  net->set_training(true);
  double first = 0, last = 0;
  const double infer_first = inference_l1(*net, cfg, batch);
  for (int s = 0; s < 150; ++s) {
    const StepNoise noise = random_noise(cfg, 4, 1000 + s);
    net->params().zero_grad();
    const LossTerms L = net->run(batch, noise, true);
    ASSERT_TRUE(std::isfinite(L.total)) << "step " << s;
    if (s == 0) first = L.diff;
    last = L.diff;
    opt.step();
  }
  const double infer_last = inference_l1(*net, cfg, batch);
  std::printf("act on one batch: L1 %.4f -> %.4f (training), %.4f -> %.4f (inference, z = 0)\n", first, last,
              infer_first, infer_last);
  EXPECT_LT(last, 0.3 * first);
  EXPECT_LT(infer_last, 0.5 * infer_first);
}

// m7: the newest frame's 48 tokens of 64 + the state; the parameter count for docs/policy.md.
TEST(ActModel, M7Size) {
  const PolicyConfig cfg = PolicyConfig::load("models/configs/m7.json");
  auto net = make_policy_net<float>(cfg, Variant::kAct, 0);
  EXPECT_EQ(net->cond_dim(), 48 * 64 + 7);
  size_t cvae = 0, backbone = 0;
  for (const auto& r : net->params().items())
    if (r.p->kind != nn::ParamKind::Buffer) {
      if (r.name.rfind("cvae.", 0) == 0) cvae += r.p->size();
      if (r.name.rfind("backbone.", 0) == 0) backbone += r.p->size();
    }
  std::printf("act m7: cond_dim %d, trainable %zu (backbone %zu, posterior %zu)\n", net->cond_dim(),
              net->params().trainable_count(), backbone, cvae);
  // The same backbone as every other variant's.
  auto dpga = make_policy_net<float>(cfg, Variant::kDefault, 0);
  size_t dpga_backbone = 0;
  for (const auto& r : dpga->params().items())
    if (r.p->kind != nn::ParamKind::Buffer && r.name.rfind("enc.front.backbone.", 0) == 0) dpga_backbone += r.p->size();
  EXPECT_EQ(backbone, dpga_backbone);
  EXPECT_EQ(net->params().trainable_count(), 424663u);  // docs/policy.md
  EXPECT_EQ(cvae, 72192u);
}

TEST(ActModel, NoDenoiserAndNoSamplerCalls) {
  const PolicyConfig cfg = tiny_config(0.0);
  auto act = make_policy_net<float>(cfg, Variant::kAct, 1);
  auto dp = make_policy_net<float>(cfg, Variant::kDp, 1);
  EXPECT_TRUE(act->predicts_actions());
  EXPECT_FALSE(dp->predicts_actions());
  EXPECT_EQ(act->unet_macs(), 0);
  std::vector<float> x(cfg.action_horizon * cfg.action_dim), cond(act->cond_dim());
  EXPECT_NE(error_of([&] { act->predict_eps(x.data(), 0, cond.data(), x.data()); }).find("no denoiser"),
            std::string::npos);
  std::vector<float> dcond(dp->cond_dim());
  EXPECT_NE(error_of([&] { dp->predict_actions(dcond.data(), x.data()); }).find("diffusion policy"), std::string::npos);
  PolicyConfig no_enc = cfg;
  no_enc.attention.encoder_layers = 0;
  EXPECT_NE(error_of([&] { make_policy_net<float>(no_enc, Variant::kAct, 1); }).find("at least one encoder layer"),
            std::string::npos);
  // Its step noise must carry the latent draw.
  StepNoise noise = random_noise(cfg, 2, 3);
  noise.latent.clear();
  EXPECT_NE(error_of([&] { act->run(random_batch(cfg, 2, 4), noise, false); }).find("latent"), std::string::npos);
}

}  // namespace
