// Finite-difference check of the WHOLE training loss of every variant (double, tiny config,
// dropout 0, BatchNorm in train mode) with respect to a random sample of the entries of every
// trainable parameter tensor: backbone, input projection, encoder and decoder layers, queries,
// coordinate head A / b, U-Net blocks, step encoder, final conv (and the dp encoder's layers).
//
// Smooth path: inputs are fixed and the probe is tiny (eps 1e-5), so a ReLU / max-pool kink is
// crossed only if a pre-activation lies within ~1e-5 of it; the run is deterministic (fixed seeds,
// one thread), so a pass is not luck that can change between runs. A crossed kink would show as
// a failure naming the parameter, not be skipped.
#include <gtest/gtest.h>

#include <omp.h>

#include <cstdio>

#include <set>

#include "nn/gradcheck.h"
#include "policy/policy_net.h"
#include "test_models_fixture.h"

using namespace dpga;
using namespace dpga::policy;
using namespace dpga::policy::test;

namespace {

// The module a parameter belongs to, for the coverage check.
std::string module_of(const std::string& name) {
  for (const char* m : {"cvae.", "input_proj_robot_state", "latent_out_proj", "additional_pos_embed", "action_head",
                        "backbone", "input_proj", "encoder.layers", "decoder.layers", "decoder.norm", "query_embed",
                        "head", "pool.nets", "linear", "diffusion_step_encoder", "down_modules", "mid_modules",
                        "up_modules", "final_conv"})
    if (name.find(m) != std::string::npos) return m;
  return name;
}

void check_variant(Variant v) {
  omp_set_num_threads(1);  // tiny tensors: threads only add barrier cost on a loaded machine
  const PolicyConfig cfg = tiny_config(0.0);
  auto net = make_policy_net<double>(cfg, v, 42);
  // Check at a random point, not at the initialisation: there the first decoder layer's
  // self-attention sees tgt = 0 with zero-initialised attention biases, so its LayerNorm input is
  // exactly 0 (variance 0, gain 1/sqrt(1e-5)) — a legitimate but badly conditioned point where
  // central differences lose their accuracy.
  nn::Rng jitter(77);
  for (auto& r : net->params().items())
    if (r.p->kind != nn::ParamKind::Buffer)
      for (double& x : r.p->value.data) x += 0.05 * jitter.normal();
  const int B = 2;
  const Batch batch = random_batch(cfg, B, 9);
  const StepNoise noise = random_noise(cfg, B, 13);
  net->set_training(true);
  net->params().zero_grad();
  const LossTerms L = net->run(batch, noise, true);
  ASSERT_TRUE(std::isfinite(L.total));
  std::printf("%s: loss %.4g (diff %.4g, kp %.4g, feat %.4g, kl %.4g)\n", variant_name(v).c_str(), L.total, L.diff, L.kp, L.feat, L.kl);
  if (v == Variant::kDefault || v == Variant::kCoord || v == Variant::kNoRouting) {
    EXPECT_GT(L.kp, 0.0);
    EXPECT_GT(L.feat, 0.0);
  }
  auto loss = [&] { return net->run(batch, noise, false).total; };

  auto entries = nn::entries_from(net->params());
  std::set<std::string> modules;
  for (auto& e : entries) modules.insert(module_of(e.name));
  if (v == Variant::kAct) {
    EXPECT_GT(L.kl, 0.0);
    for (const char* m : {"backbone", "input_proj", "input_proj_robot_state", "latent_out_proj", "additional_pos_embed",
                          "encoder.layers", "decoder.layers", "decoder.norm", "query_embed", "action_head", "cvae."})
      EXPECT_TRUE(modules.count(m)) << m;
  } else if (variant_uses_keypoints(v)) {
    for (const char* m : {"backbone", "input_proj", "encoder.layers", "decoder.layers", "decoder.norm", "query_embed",
                          "head"})
      EXPECT_TRUE(modules.count(m)) << m;
  } else {
    for (const char* m : {"backbone", "pool.nets", "linear"}) EXPECT_TRUE(modules.count(m)) << m;
  }
  if (v != Variant::kAct)
    for (const char* m : {"diffusion_step_encoder", "down_modules", "mid_modules", "up_modules", "final_conv"})
      EXPECT_TRUE(modules.count(m)) << m;

  nn::GradCheckOptions opt;
  opt.samples_per_entry = 2;
  // eps 1e-5: roundoff of the central difference ~1e-16 / eps = 1e-11, far below the 1e-4 floor
  // (gradients that are exactly 0, such as attention key biases, then compare to ~1e-7).
  opt.eps = 1e-5;
  opt.floor = 1e-4;
  opt.seed = 7;
  const nn::GradCheckReport rep = nn::gradcheck(loss, entries, opt);
  EXPECT_GE(rep.checked, 2 * static_cast<int>(entries.size()) - 8);  // tensors of one scalar count once
  EXPECT_LE(rep.max_rel_err, 1e-5) << variant_name(v) << ": " << rep.worst;
  std::printf("%s: %d probes over %zu tensors, max rel err %.3g (%s)\n", variant_name(v).c_str(), rep.checked,
              entries.size(), rep.max_rel_err, rep.worst.c_str());
}

TEST(GradcheckModels, Default) { check_variant(Variant::kDefault); }
TEST(GradcheckModels, Coord) { check_variant(Variant::kCoord); }
TEST(GradcheckModels, NoRouting) { check_variant(Variant::kNoRouting); }
TEST(GradcheckModels, NoAttnSup) { check_variant(Variant::kNoAttnSup); }
TEST(GradcheckModels, Dp) { check_variant(Variant::kDp); }
// ACT: its L1 term has a kink wherever a_hat = a; random targets sit far from one (|d| ~ 0.5)
// against the 1e-5 probe.
TEST(GradcheckModels, Act) { check_variant(Variant::kAct); }

// mop-* share dp's network (the markers are in the images): covered by Dp; check it builds the same.
TEST(GradcheckModels, MopIsTheDpNetwork) {
  const PolicyConfig cfg = tiny_config(0.0);
  auto dp = make_policy_net<double>(cfg, Variant::kDp, 1);
  auto mop = make_policy_net<double>(cfg, Variant::kMopBox, 1);
  ASSERT_EQ(dp->params().size(), mop->params().size());
  for (size_t i = 0; i < dp->params().size(); ++i) EXPECT_EQ(dp->params()[i].name, mop->params()[i].name);
}

}  // namespace
