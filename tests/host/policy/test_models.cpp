// The policy networks: sizes, inference consistent with the training graph, determinism,
// L_feat's gradient paths, every variant through Model::create, and bad input.
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstdio>

#include "diffusion/schedule.h"
#include "nn/gradcheck.h"
#include "policy/dpga_model.h"
#include "policy/policy_net.h"
#include "test_models_fixture.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;
using namespace dpga::policy::test;

namespace {

class Models : public ::testing::Test {
 protected:
  void SetUp() override { omp_set_num_threads(1); }
};

const nn::Parameter<float>* find_param(nn::ParamList<float>& list, const std::string& name) {
  for (auto& r : list.items())
    if (r.name == name) return r.p;
  return nullptr;
}

double abs_sum(const nn::Tensor<float>& t) {
  double s = 0;
  for (float v : t.data) s += std::fabs(v);
  return s;
}

TEST_F(Models, M7SizesAndUnetMacs) {
  const PolicyConfig cfg = PolicyConfig::load("models/configs/m7.json");
  for (Variant v : kDiffusionVariants) {
    auto net = make_policy_net<float>(cfg, v, 0);
    const int per_step = variant_uses_keypoints(v) ? 2 * (v == Variant::kCoord ? 2 : 64) + 7 : 64 + 7;
    EXPECT_EQ(net->cond_dim(), 2 * per_step) << variant_name(v);
    net->params().check_unique_names();
    std::printf("%-12s cond_dim %4d  trainable %zu  unet MACs %lld\n", variant_name(v).c_str(), net->cond_dim(),
                net->params().trainable_count(), static_cast<long long>(net->unet_macs()));
  }
  // The issue quotes ~5.2 M MACs per U-Net forward for m7 (default variant, Dg = 270).
  auto net = make_policy_net<float>(cfg, Variant::kDefault, 0);
  EXPECT_GT(net->unet_macs(), 5.0e6);
  EXPECT_LT(net->unet_macs(), 5.4e6);
}

// condition() on encode_frame()'s output == the training graph's conditioning (eval mode), with
// no overrides (prediction path) and with every valid keypoint overridden (override path).
TEST_F(Models, InferenceMatchesTrainingGraph) {
  const PolicyConfig cfg = tiny_config(0.1);
  const int B = 2, To = cfg.obs_horizon, C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera;
  const size_t img_n = static_cast<size_t>(3) * cfg.image_height * cfg.image_width;
  for (Variant v : kDiffusionVariants) {
    auto net = make_policy_net<float>(cfg, v, 3);
    // Train a little so BatchNorm running statistics are not the identity.
    for (int s = 0; s < 3; ++s) net->run(random_batch(cfg, B, 100 + s), random_noise(cfg, B, 200 + s), false);
    net->set_training(false);
    const Batch batch = random_batch(cfg, B, 5);
    for (int route : {0, 1}) {
      const StepNoise noise = random_noise(cfg, B, 6, route);
      const LossTerms L = net->run(batch, noise, false);
      const nn::Tensor<float> cond_train = net->last_cond();
      std::vector<float> cond(net->cond_dim());
      for (int b = 0; b < B; ++b) {
        std::vector<FrameEncoding> frames(To);
        std::vector<FrameOverride> ov(To);
        for (int o = 0; o < To; ++o) {
          net->encode_frame(batch.images.data() + static_cast<size_t>(b * To + o) * C * img_n, frames[o]);
          // no-routing trains on the prediction path only: its training graph ignores the routes.
          if (route == 1 && variant_uses_keypoints(v) && v != Variant::kNoRouting) {
            const size_t kb = static_cast<size_t>(b * To + o) * C * K;
            ov[o].keypoints.assign(batch.keypoints.begin() + 2 * kb, batch.keypoints.begin() + 2 * (kb + C * K));
            for (int i = 0; i < C * K; ++i) ov[o].mask.push_back(batch.kp_valid[kb + i] > 0.5f);
          }
        }
        net->condition(frames.data(), batch.state.data() + static_cast<size_t>(b) * To * cfg.state_dim,
                       route ? ov.data() : nullptr, cond.data());
        for (int i = 0; i < net->cond_dim(); ++i)
          ASSERT_NEAR(cond[i], cond_train[static_cast<size_t>(b) * net->cond_dim() + i], 2e-5)
              << variant_name(v) << " route " << route << " b " << b << " i " << i;
      }
      // predict_eps on the same x_t reproduces L_diff.
      const auto sched = diffusion::NoiseSchedule::make(cfg.diffusion.train_steps, cfg.diffusion.beta_schedule);
      const int n = cfg.action_horizon * cfg.action_dim;
      double mse = 0;
      std::vector<float> xt(n), eps(n);
      for (int b = 0; b < B; ++b) {
        diffusion::add_noise(sched, noise.timesteps[b], batch.actions.data() + b * n, noise.noise.data() + b * n,
                             xt.data(), n);
        net->predict_eps(xt.data(), noise.timesteps[b], cond_train.ptr() + static_cast<size_t>(b) * net->cond_dim(),
                         eps.data());
        for (int i = 0; i < n; ++i) mse += (eps[i] - noise.noise[b * n + i]) * (eps[i] - noise.noise[b * n + i]);
      }
      EXPECT_NEAR(mse / (B * n), L.diff, 1e-4 * L.diff) << variant_name(v);
    }
  }
}

// The override path really changes the conditioning (routing is not a no-op), except for
// no-routing and the baselines.
TEST_F(Models, RoutingSelectsThePath) {
  const PolicyConfig cfg = tiny_config(0.0);
  const Batch batch = random_batch(cfg, 2, 5, /*with_invalid=*/false);
  for (Variant v : kDiffusionVariants) {
    auto net = make_policy_net<float>(cfg, v, 3);
    net->run(batch, random_noise(cfg, 2, 6, 0), false);
    const nn::Tensor<float> pred = net->last_cond();
    net->run(batch, random_noise(cfg, 2, 6, 1), false);
    double diff = 0;
    for (size_t i = 0; i < pred.size(); ++i) diff += std::fabs(pred[i] - net->last_cond()[i]);
    const bool routes = v == Variant::kDefault || v == Variant::kCoord || v == Variant::kNoAttnSup;
    if (routes)
      EXPECT_GT(diff, 1e-3) << variant_name(v);
    else
      EXPECT_EQ(diff, 0.0) << variant_name(v);
  }
}

TEST_F(Models, DeterministicAndDropoutSeeded) {
  const PolicyConfig cfg = tiny_config(0.1);
  const Batch batch = random_batch(cfg, 2, 5);
  auto a = Model::create(cfg, Variant::kDefault, 11), b = Model::create(cfg, Variant::kDefault, 11);
  StepNoise n1 = random_noise(cfg, 2, 6);
  a->params().zero_grad();
  b->params().zero_grad();
  const LossTerms la = a->forward_backward(batch, n1), lb = b->forward_backward(batch, n1);
  EXPECT_EQ(la.total, lb.total);
  for (size_t i = 0; i < a->params().size(); ++i)
    ASSERT_EQ(a->params()[i].p->grad.data, b->params()[i].p->grad.data) << a->params()[i].name;
  // Another dropout seed, same everything else: a different loss (dropout is active)...
  StepNoise n2 = n1;
  n2.dropout_seed = n1.dropout_seed + 1;
  EXPECT_NE(a->loss(batch, n2).total, a->loss(batch, n1).total);
  // ...and the same seed again reproduces it.
  EXPECT_EQ(a->loss(batch, n1).total, b->loss(batch, n1).total);
}

// L_feat alone (w_diff = w_kp = 0): its gradient reaches A, b and the encoder, and matches
// finite differences (double).
TEST_F(Models, FeatureLossReachesHeadAndEncoder) {
  PolicyConfig cfg = tiny_config(0.0);
  cfg.loss.w_diff = 0;
  cfg.loss.w_kp = 0;
  cfg.loss.w_feat = 1;
  auto net = make_policy_net<double>(cfg, Variant::kDefault, 8);
  const Batch batch = random_batch(cfg, 2, 5);
  const StepNoise noise = random_noise(cfg, 2, 6);
  net->params().zero_grad();
  const LossTerms L = net->run(batch, noise, true);
  EXPECT_GT(L.feat, 0.0);
  EXPECT_EQ(L.total, L.feat);
  std::vector<nn::GradCheckEntry> entries;
  for (auto& e : nn::entries_from(net->params())) {
    const bool watched = e.name == "enc.front.head.weight" || e.name == "enc.front.head.bias" ||
                         e.name == "enc.front.backbone.conv1.weight" || e.name == "enc.front.query_embed" ||
                         e.name == "enc.front.encoder.layers.0.linear1.weight";
    if (!watched) continue;
    double s = 0;
    for (size_t i = 0; i < e.n; ++i) s += std::fabs(e.analytic[i]);
    EXPECT_GT(s, 0.0) << e.name;
    entries.push_back(e);
  }
  ASSERT_EQ(entries.size(), 5u);
  for (auto& r : net->params().items())
    if (r.name.rfind("unet.", 0) == 0 && r.p->kind != nn::ParamKind::Buffer) {
      double s = 0;
      for (double g : r.p->grad.data) s += std::fabs(g);
      EXPECT_EQ(s, 0.0) << r.name << " gets gradient from L_feat";
    }
  nn::GradCheckOptions opt;
  opt.samples_per_entry = 8;
  auto rep = nn::gradcheck([&] { return net->run(batch, noise, false).total; }, entries, opt);
  EXPECT_LE(rep.max_rel_err, 1e-5) << rep.worst;
}

TEST_F(Models, EveryVariantTrainsThroughModelInterface) {
  const PolicyConfig cfg = tiny_config(0.1);
  for (Variant v : kDiffusionVariants) {
    auto m = Model::create(cfg, v, 1);
    EXPECT_EQ(m->variant(), v);
    EXPECT_EQ(&policy_net_of(*m).params(), &m->params());
    EXPECT_EQ(dynamic_cast<DpgaNet<float>*>(&policy_net_of(*m)) != nullptr, variant_uses_keypoints(v));
    const Batch batch = random_batch(cfg, 3, 5);
    StepNoise noise = random_noise(cfg, 3, 6);
    if (!variant_uses_keypoints(v)) noise.route_override.clear();
    m->reset_stage_times();
    m->params().zero_grad();
    const LossTerms L = m->forward_backward(batch, noise);
    EXPECT_TRUE(std::isfinite(L.total) && L.diff > 0) << variant_name(v);
    if (v == Variant::kNoAttnSup || !variant_uses_keypoints(v)) {
      EXPECT_EQ(L.kp, 0.0);
      EXPECT_EQ(L.feat, 0.0);
    }
    const StageTimes t = m->stage_times();
    EXPECT_GT(t.backbone_s, 0.0);
    EXPECT_GT(t.unet_s, 0.0);
    // The backbone's first conv and the U-Net's final conv both receive gradient.
    EXPECT_GT(abs_sum(find_param(m->params(), "enc.front.backbone.conv1.weight")->grad), 0.0) << variant_name(v);
    EXPECT_GT(abs_sum(find_param(m->params(), "unet.final_conv.1.weight")->grad), 0.0) << variant_name(v);
    if (variant_uses_keypoints(v))
      EXPECT_GT(abs_sum(find_param(m->params(), "enc.front.head.weight")->grad), 0.0) << variant_name(v);
    // A few SGD steps on one batch lower its loss (gradients point downhill in float too). The
    // step has a fixed length in parameter space (gradient / its norm), so the check does not
    // depend on the config's loss weights (m7's w_kp = 10 makes a plain lr-0.02 step overshoot).
    const double before = m->loss(batch, noise).total;
    for (int s = 0; s < 5; ++s) {
      m->params().zero_grad();
      m->forward_backward(batch, noise);
      double norm2 = 0;
      for (auto& r : m->params().items())
        if (r.p->kind != nn::ParamKind::Buffer)
          for (size_t i = 0; i < r.p->size(); ++i) norm2 += double(r.p->grad[i]) * r.p->grad[i];
      const float step = static_cast<float>(0.05 / std::sqrt(norm2 + 1e-30));
      for (auto& r : m->params().items())
        if (r.p->kind != nn::ParamKind::Buffer)
          for (size_t i = 0; i < r.p->size(); ++i) r.p->value[i] -= step * r.p->grad[i];
    }
    EXPECT_LT(m->loss(batch, noise).total, before) << variant_name(v);
  }
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(Models, BadInputIsOneClearError) {
  const PolicyConfig cfg = tiny_config(0.0);
  auto m = Model::create(cfg, Variant::kDefault, 1);
  const Batch good = random_batch(cfg, 2, 5);
  const StepNoise noise = random_noise(cfg, 2, 6);
  Batch b = good;
  b.images.pop_back();
  EXPECT_NE(error_of([&] { m->loss(b, noise); }).find("'images'"), std::string::npos);
  b = good;
  b.state[3] = NAN;
  EXPECT_NE(error_of([&] { m->loss(b, noise); }).find("non-finite"), std::string::npos);
  b = good;
  b.keypoints.clear();
  EXPECT_NE(error_of([&] { m->loss(b, noise); }).find("'keypoints'"), std::string::npos);
  StepNoise n = noise;
  n.timesteps[0] = cfg.diffusion.train_steps;
  EXPECT_NE(error_of([&] { m->loss(good, n); }).find("out of range"), std::string::npos);
  n = noise;
  n.route_override.clear();
  EXPECT_NE(error_of([&] { m->loss(good, n); }).find("route_override"), std::string::npos);
  // dp needs no keypoints.
  auto dp = Model::create(cfg, Variant::kDp, 1);
  b = good;
  b.keypoints.clear();
  b.kp_valid.clear();
  n = noise;
  n.route_override.clear();
  EXPECT_TRUE(std::isfinite(dp->loss(b, n).total));
}

}  // namespace
