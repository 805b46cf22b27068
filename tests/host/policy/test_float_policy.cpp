// Every variant and baseline trains a few steps on a tiny config, its checkpoint loads into the
// float policy, and the policy produces finite actions of the right shape (issue 3, acceptance 6);
// plus the policy's reproducibility, override and history behaviour, and offline evaluation.
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <filesystem>

#include "dpga_shared/gaussian.h"
#include "dpga_shared/model_format.h"
#include "policy/float_policy.h"
#include "policy/offline_eval.h"
#include "policy/trainer.h"
#include "test_trainer_fixture.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;
namespace fs = std::filesystem;

namespace {

struct Trained {
  std::string dir;
  std::vector<data::Episode> eps;
};

// Trains `variant` for 3 steps in-process; returns the run directory.
std::string train_variant(Variant v, const std::vector<data::Episode>& eps, const std::string& dir) {
  PolicyConfig cfg = test::tiny_config();
  const bool kp = variant_uses_keypoints(v);
  TrainingData td(eps, cfg, variant_needs_annotation(v));
  DataFacts facts;
  facts.data_hash = td.data_hash();
  facts.action_mean = mean_action(eps, cfg.action_dim);
  facts.val_episodes = {0};
  TrainerOptions o;
  o.run_dir = dir;
  o.seed = 3;
  o.threads = 2;
  o.steps = 3;
  o.checkpoint_every = 2;
  o.progress = false;
  auto model = Model::create(cfg, v, 3);
  Trainer t(*model, td, &td, facts, o);
  install_default_batch_hook(t, v);
  t.run();
  for (const LogRow& r : t.history()) EXPECT_TRUE(std::isfinite(r.total)) << variant_name(v);
  if (kp && v != Variant::kNoAttnSup) EXPECT_GT(t.history().back().kp, 0.0) << variant_name(v);
  return dir;
}

}  // namespace

class EveryVariant : public ::testing::TestWithParam<Variant> {};

TEST_P(EveryVariant, TrainsLoadsAndActs) {
  omp_set_num_threads(2);
  const Variant v = GetParam();
  std::vector<data::Episode> eps = {test::tiny_episode(20, 0, true), test::tiny_episode(22, 1, true)};
  const std::string dir = test::temp_dir("float_policy_" + variant_name(v));
  train_variant(v, eps, dir);
  ASSERT_TRUE(fs::exists(dir + "/final.ckpt"));

  FloatPolicy p(dir + "/final.ckpt");
  EXPECT_EQ(p.variant(), v);
  const PolicyConfig& cfg = p.config();
  const int C = 1, K = cfg.attention.keypoints_per_camera;
  Observation obs;
  obs.images = {eps[0].frame(0, 0)};
  obs.state.assign(eps[0].joint_pos.row(0).data(), eps[0].joint_pos.row(0).data() + 7);
  KeypointOverridePx ovr;
  ovr.pixels = {12.0, 20.0, 24.0, 6.0};
  ovr.mask = {1, 0};
  p.reset();
  PolicyAction a = p.act(obs, &ovr, 42);
  ASSERT_EQ(a.horizon, cfg.action_horizon);
  ASSERT_EQ(a.dim, cfg.action_dim);
  ASSERT_EQ(a.actions.size(), static_cast<size_t>(cfg.action_horizon * cfg.action_dim));
  for (double x : a.actions) ASSERT_TRUE(std::isfinite(x));
  if (variant_uses_keypoints(v)) {
    ASSERT_EQ(a.keypoints_px.size(), static_cast<size_t>(C * K * 2));
    for (double x : a.keypoints_px) ASSERT_TRUE(std::isfinite(x));
  } else {
    EXPECT_TRUE(a.keypoints_px.empty());
  }
  // Actions are unnormalised: within (a little beyond) the data's limits, not in [-1, 1] units.
  const Normalizer& an = p.action_normalizer();
  for (int s = 0; s < a.horizon; ++s)
    for (int i = 0; i < a.dim; ++i) {
      const double lo = an.min[i], hi = an.max[i], pad = 0.01 * (hi - lo) + 1e-6;
      EXPECT_GE(a.actions[s * a.dim + i], lo - pad);
      EXPECT_LE(a.actions[s * a.dim + i], hi + pad);
    }
  // A second step (history of two different frames), DDPM also works.
  obs.images = {eps[0].frame(0, 1)};
  PolicyAction b = p.act(obs, nullptr, 43);
  for (double x : b.actions) ASSERT_TRUE(std::isfinite(x));
  FloatPolicyOptions ddpm;
  ddpm.sampler = SamplerKind::kDdpm;
  if (v == Variant::kAct) {
    // No sampler: the seed does not matter, sampler options are refused.
    EXPECT_EQ(p.act(obs, nullptr, 44).actions, p.act(obs, nullptr, 45).actions);
    EXPECT_THROW(FloatPolicy(dir + "/final.ckpt", ddpm), Error);
  } else {
    FloatPolicy q(dir + "/final.ckpt", ddpm);
    q.reset();
    for (double x : q.act(obs, nullptr, 1).actions) ASSERT_TRUE(std::isfinite(x));
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(AllVariants, EveryVariant,
                         ::testing::Values(Variant::kDefault, Variant::kCoord, Variant::kNoRouting, Variant::kNoAttnSup,
                                           Variant::kDp, Variant::kMopBox, Variant::kMopPoint, Variant::kAct),
                         [](const ::testing::TestParamInfo<Variant>& i) {
                           std::string n = variant_name(i.param);
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(FloatPolicy, ReproducibleHistoryAndOverrides) {
  omp_set_num_threads(2);
  std::vector<data::Episode> eps = {test::tiny_episode(20, 0, true), test::tiny_episode(22, 1, true)};
  const std::string dir = test::temp_dir("float_policy_repro");
  train_variant(Variant::kDefault, eps, dir);
  FloatPolicy p(dir + "/final.ckpt");
  auto obs_at = [&](int t) {
    Observation o;
    o.images = {eps[1].frame(0, t)};
    o.state.assign(eps[1].joint_pos.row(t).data(), eps[1].joint_pos.row(t).data() + 7);
    return o;
  };
  p.reset();
  const PolicyAction a1 = p.act(obs_at(0), nullptr, 7);
  p.reset();
  const PolicyAction a2 = p.act(obs_at(0), nullptr, 7);
  EXPECT_EQ(a1.actions, a2.actions);  // same seed, same rollout
  p.reset();
  EXPECT_NE(p.act(obs_at(0), nullptr, 8).actions, a1.actions);  // the seed matters
  // The history matters: frame 5 after frame 4 differs from frame 5 right after reset (padded).
  p.reset();
  p.observe(obs_at(4));
  const PolicyAction with_prev = p.act(obs_at(5), nullptr, 7);
  p.reset();
  const PolicyAction padded = p.act(obs_at(5), nullptr, 7);
  EXPECT_NE(with_prev.actions, padded.actions);
  EXPECT_EQ(with_prev.keypoints_px, padded.keypoints_px);  // the frame's own prediction
  // An override changes the conditioning (and so the sample), not the predicted keypoints.
  KeypointOverridePx ovr;
  ovr.pixels = {3.0, 3.0, 28.0, 28.0};
  ovr.mask = {1, 1};
  p.reset();
  const PolicyAction over = p.act(obs_at(5), &ovr, 7);
  EXPECT_NE(over.actions, padded.actions);
  EXPECT_EQ(over.keypoints_px, padded.keypoints_px);
  // EMA vs raw weights are different parameter sets.
  FloatPolicyOptions raw;
  raw.use_ema = false;
  FloatPolicy r(dir + "/final.ckpt", raw);
  r.reset();
  EXPECT_NE(r.act(obs_at(5), nullptr, 7).actions, padded.actions);
  // Bad observations: one clear error.
  Observation bad = obs_at(0);
  bad.state.pop_back();
  EXPECT_THROW(p.observe(bad), Error);
  ovr.mask.pop_back();
  EXPECT_THROW(p.observe(obs_at(0), &ovr), Error);
  fs::remove_all(dir);
}

TEST(OfflineEval, MetricsOnHeldOutEpisodes) {
  omp_set_num_threads(2);
  std::vector<data::Episode> eps = {test::tiny_episode(20, 0, true), test::tiny_episode(22, 1, true)};
  const std::string dir = test::temp_dir("offline_eval");
  train_variant(Variant::kDefault, eps, dir);
  FloatPolicy p(dir + "/final.ckpt");
  OfflineEvalOptions o;
  o.progress = false;
  o.stride = 3;
  const OfflineEvalResult r = offline_eval(p, {&eps[1]}, o);
  EXPECT_EQ(r.episodes, 1);
  // Windows t = 0, 3, ..., with t <= T - Ta + To - 1 + Te - 1 = 22 - 16 + 1 + 7 = 14.
  EXPECT_EQ(r.windows, 5);
  EXPECT_EQ(r.keypoints, 8 * 2);  // frames 0, 3, ..., 21, two valid keypoints each
  EXPECT_TRUE(std::isfinite(r.kp_rmse_px));
  EXPECT_GT(r.kp_rmse_px, 0.0);
  ASSERT_EQ(r.kp_rmse_px_per_keypoint.size(), 2u);
  EXPECT_GT(r.baseline_mse, 0.0);
  EXPECT_GT(r.action_mse, 0.0);
  const auto j = r.to_json();
  EXPECT_EQ(j.at("windows"), 5);
  EXPECT_EQ(held_out_episodes(p.meta()), std::vector<int>{0});
  // An episode without annotation cannot be scored for keypoints.
  data::Episode plain = test::tiny_episode(20, 2, false);
  EXPECT_THROW(offline_eval(p, {&plain}, o), Error);
  fs::remove_all(dir);
}

// NoiseSource::kTarget draws exactly the target library's Q12 stream (chunked: a count above the
// 64-entry buffer, a start inside a Philox block).
TEST(FloatPolicy, TargetNoiseIsTheTargetsQ12Stream) {
  const size_t n = 150;
  const uint64_t first = 7;
  std::vector<int16_t> q(n);
  gaussian_fill_q12(q.data(), n, 0xABCDEFull, fmt::kNoiseStream, first);
  std::vector<float> f(n);
  target_noise(0xABCDEFull, first, f.data(), n);
  for (size_t i = 0; i < n; ++i) ASSERT_EQ(f[i], q[i] / 4096.0f) << i;
}
