// Quantizer: parameter derivation, BN folding / float graph vs the float model, int reference vs
// float, determinism.
#include <cmath>

#include <gtest/gtest.h>

#include "dpga_shared/fixed_point.h"
#include "dpga_shared/quantize_multiplier.h"
#include "quant/int_reference.h"
#include "quant/model_blob.h"
#include "quant/quantize.h"
#include "quant_fixture.h"
#include "util/error.h"

namespace dpga::quant {
namespace {

using testing::TinyModel;

TEST(QuantizeMultiplier, RequantizeMatchesTheRealScale) {
  // For scales across the range the integer output is the rounded real product within 1.
  for (double real : {1e-6, 3.7e-4, 0.0123, 0.5, 0.9999, 1.0, 2.5, 77.0, 1000.0}) {
    bool ok = false;
    const fx::QuantizedMultiplier q = fx::quantize_multiplier(real, &ok);
    ASSERT_TRUE(ok) << real;
    EXPECT_GE(q.multiplier, 1 << 30);
    EXPECT_NEAR(q.multiplier / 2147483648.0 * std::ldexp(1.0, q.shift), real, real * 1e-9);
    for (int32_t acc : {-100000, -1234, -1, 0, 1, 77, 5000, 99999}) {
      const double want = acc * real;
      if (std::fabs(want) > 2e9) continue;
      EXPECT_NEAR(fx::requantize(acc, q.multiplier, q.shift), want, 1.0) << real << " " << acc;
    }
  }
}

TEST(FloatGraph, MatchesTheFloatModelIncludingFoldedBatchNorm) {
  TinyModel t;
  // Non-trivial BatchNorm statistics so that folding is exercised.
  nn::Rng rng(3, 1);
  for (auto& p : t.net.params().items())
    if (p.name.find("running_var") != std::string::npos)
      for (float& v : p.p->value.data) v = 0.5f + rng.uniform_f();
    else if (p.name.find("running_mean") != std::string::npos || p.name.find("bn") != std::string::npos)
      for (float& v : p.p->value.data) v += 0.2f * (rng.uniform_f() - 0.5f);
  FloatGraph g(t.net, t.sn, t.an);
  const auto samples = synthetic_samples(g.dims(), 1, 5);
  const fmt::Dims& d = g.dims();
  const int H = d.image_height, W = d.image_width;
  std::vector<float> chw(static_cast<size_t>(3) * H * W);
  policy::image_to_network(samples[0].frames[0].data(), H, W, chw.data());
  policy::FrameEncoding want;
  t.net.encode_frame(chw.data(), want);
  const FloatGraph::Encoding got = g.encode(samples[0].frames[0].data());
  for (size_t i = 0; i < want.features.size(); ++i) EXPECT_NEAR(got.features[0][i], want.features[i], 2e-4) << i;
  for (size_t i = 0; i < want.keypoints.size(); ++i) EXPECT_NEAR(got.keypoints[0][i], want.keypoints[i], 2e-4) << i;
  // The denoiser: the same eps for the same x, t and cond (Mish(cond) = what the U-Net reads).
  std::vector<policy::FrameEncoding> fr(d.obs_horizon, want);
  std::vector<float> state_norm(d.obs_horizon * d.state_dim), cond(t.net.cond_dim());
  for (int i = 0; i < d.obs_horizon * d.state_dim; ++i)
    state_norm[i] = t.sn.normalize(i % d.state_dim, samples[0].state[i]);
  t.net.condition(fr.data(), state_norm.data(), nullptr, cond.data());
  std::vector<FloatGraph::Encoding> fe(d.obs_horizon, got);
  const std::vector<float> mg = g.mish_cond(fe.data(), samples[0].state.data(), nullptr);
  std::vector<float> x(d.action_horizon * d.action_dim);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.7 * i);
  for (int k : {0, d.ddim_steps - 1}) {
    std::vector<float> eps_want(x.size());
    t.net.predict_eps(x.data(), d.ddim_timesteps[k], cond.data(), eps_want.data());
    const std::vector<float> eps_got = g.unet(x, k, mg);
    for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(eps_got[i], eps_want[i], 2e-4) << k << " " << i;
  }
}

struct Quantized {
  TinyModel t;
  std::vector<PolicySample> calib;
  QuantizedModel m;
  Quantized() {
    const fmt::Dims d = dims_of(t.cfg, t.net.variant());
    calib = synthetic_samples(d, 6, 11);
    m = quantize_model(t.net, t.sn, t.an, calib, "ring");
  }
};

TEST(Quantize, IntegerReferenceIsCloseToTheFloatModel) {
  Quantized q;
  const auto held = synthetic_samples(q.m.dims, 4, 99);
  const QuantReport r = compare_float_int(q.t.net, q.t.sn, q.t.an, q.m, held, 5);
  std::printf("tiny random model: keypoints %.3f px mean (max %.3f), actions RMS %.4f (max %.4f), eps RMS %.4f\n",
              r.kp_mean_px, r.kp_max_px, r.action_rms, r.action_max, r.eps_rms_first);
  // A random-weight tiny model: bounds are loose but catch a broken graph (which gives O(1) errors).
  EXPECT_LT(r.kp_mean_px, 1.5);
  EXPECT_LT(r.eps_rms_first, 0.15);
  EXPECT_LT(r.action_rms, 0.15);
}

TEST(Quantize, DeterministicAndSeedSensitive) {
  Quantized a, b;
  EXPECT_EQ(serialize_blob(a.m), serialize_blob(b.m));
  const IntReference ref(a.m);
  const FrameTrace f1 = ref.encode_frame(a.calib[0].frames[1].data());
  const FrameTrace f2 = ref.encode_frame(a.calib[0].frames[1].data());
  EXPECT_EQ(f1.cameras[0].features, f2.cameras[0].features);
  std::vector<FrameTrace> fr = {ref.encode_frame(a.calib[0].frames[0].data()), f1};
  const std::vector<int32_t> s = state_to_q16(a.calib[0].state);
  const auto mg = ref.condition(fr.data(), s.data(), nullptr, nullptr);
  const SampleTrace s1 = ref.sample(mg, 42), s2 = ref.sample(mg, 42), s3 = ref.sample(mg, 43);
  EXPECT_EQ(s1.actions_q16, s2.actions_q16);
  EXPECT_NE(s1.actions_q16, s3.actions_q16);
  // The activations are not degenerate (a collapsed graph would make the goldens meaningless).
  int distinct = 0;
  for (size_t i = 1; i < f1.cameras[0].features.size(); ++i) distinct += f1.cameras[0].features[i] != f1.cameras[0].features[0];
  EXPECT_GT(distinct, 4);
}

TEST(Quantize, OverrideMovesTheConditioningTowardsTheClick) {
  Quantized q;
  const IntReference ref(q.m);
  const fmt::Dims& d = q.m.dims;
  std::vector<FrameTrace> fr = {ref.encode_frame(q.calib[0].frames[0].data()), ref.encode_frame(q.calib[0].frames[1].data())};
  const std::vector<int32_t> s = state_to_q16(q.calib[0].state);
  // Override keypoint 0 with its own prediction: z = A^+(p - b) is then close to the part of f
  // that A sees, and the head applied to z gives back p (A A^+ = I).
  std::vector<KeypointOverride> ov(d.obs_horizon);
  for (int o = 0; o < d.obs_horizon; ++o) {
    ov[o].mask.assign(d.cameras * d.keypoints, 0);
    ov[o].mask[0] = 1;
    ov[o].unit_q16 = fr[o].cameras[0].keypoints_q16;
  }
  std::vector<int8_t> merged, plain;
  ref.condition(fr.data(), s.data(), ov.data(), &merged);
  ref.condition(fr.data(), s.data(), nullptr, &plain);
  EXPECT_NE(merged, plain);
  // Keypoint 1 was not overridden: identical.
  const int E = d.d_model;
  for (int e = 0; e < E; ++e) EXPECT_EQ(merged[E + e], plain[E + e]);
}

TEST(Quantize, DpFamilyHasFormatVersion2Dimensions) {
  TinyModel t;
  for (policy::Variant v : {policy::Variant::kDp, policy::Variant::kMopBox, policy::Variant::kMopPoint}) {
    const fmt::Dims d = dims_of(t.cfg, v);
    EXPECT_TRUE(fmt::is_global_family(d.variant));
    EXPECT_EQ(d.spatial_keypoints, 32);
    EXPECT_EQ(d.encoder_layers + d.decoder_layers + d.heads + d.ffn_dim, 0);
    EXPECT_EQ(d.cond_dim(), d.obs_horizon * (d.cameras * d.d_model + d.state_dim));
  }
  EXPECT_EQ(dims_of(t.cfg, policy::Variant::kDefault).spatial_keypoints, 0);
}

// ACT is a float baseline: `dpga quantize` refuses it (dims_of, before any work) with one line.
TEST(Quantize, ActHasNoFormat) {
  TinyModel t;
  try {
    dims_of(t.cfg, policy::Variant::kAct);
    FAIL() << "dims_of accepted act";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("float-only baseline"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dpga::quant
