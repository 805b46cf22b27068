// AdamW, cosine schedule, EMA and gradient clipping against the PyTorch / diffusers / Diffusion
// Policy formulas, evaluated by hand in the test.
#include <gtest/gtest.h>

#include <cmath>

#include "nn/optim.h"

namespace dpga::nn {
namespace {

struct OneParam {
  Parameter<double> w, b, buf;
  ParamList<double> list;
  OneParam() {
    w.init_shape({1}, ParamKind::Weight);
    b.init_shape({1}, ParamKind::NoDecay);
    buf.init_shape({1}, ParamKind::Buffer);
    w.value[0] = 1.0;
    b.value[0] = -0.5;
    buf.value[0] = 3.0;
    list.add("w", w);
    list.add("b", b);
    list.add("buf", buf);
  }
};

TEST(AdamW, TwoStepsMatchTorchFormula) {
  OneParam p;
  AdamWConfig cfg;
  cfg.lr = 0.1;
  cfg.weight_decay = 0.01;
  AdamW<double> opt(p.list, cfg);
  const double g1[2] = {0.5, -0.25}, g2[2] = {-0.2, 0.4};
  // By hand, torch.optim.AdamW (amsgrad False, maximize False).
  double w = 1.0, b = -0.5, mw = 0, vw = 0, mb = 0, vb = 0;
  for (int t = 1; t <= 2; ++t) {
    const double gw = t == 1 ? g1[0] : g2[0], gb = t == 1 ? g1[1] : g2[1];
    p.w.grad[0] = gw;
    p.b.grad[0] = gb;
    opt.step();
    const double bc1 = 1 - std::pow(0.9, t), bc2 = 1 - std::pow(0.999, t);
    w *= 1 - 0.1 * 0.01;  // decoupled decay on the weight only
    mw = 0.9 * mw + 0.1 * gw;
    vw = 0.999 * vw + 0.001 * gw * gw;
    w -= 0.1 / bc1 * mw / (std::sqrt(vw) / std::sqrt(bc2) + 1e-8);
    mb = 0.9 * mb + 0.1 * gb;
    vb = 0.999 * vb + 0.001 * gb * gb;
    b -= 0.1 / bc1 * mb / (std::sqrt(vb) / std::sqrt(bc2) + 1e-8);
    EXPECT_NEAR(p.w.value[0], w, 1e-14) << "step " << t;
    EXPECT_NEAR(p.b.value[0], b, 1e-14) << "step " << t;
    // Adam's first step moves a parameter by ~lr against its gradient's sign.
    if (t == 1) {
      EXPECT_NEAR(p.w.value[0], 0.999 - 0.1, 1e-6);
    }
  }
  EXPECT_EQ(p.buf.value[0], 3.0);
  EXPECT_EQ(opt.t, 2);
}

TEST(AdamW, DecayAllDecaysBiases) {
  OneParam p;
  AdamWConfig cfg;
  cfg.lr = 0.1;
  cfg.weight_decay = 0.5;
  cfg.decay_all = true;
  AdamW<double> opt(p.list, cfg);
  p.b.grad[0] = 0.0;  // zero gradient: only the decay acts
  p.w.grad[0] = 0.0;
  opt.step();
  EXPECT_NEAR(p.b.value[0], -0.5 * (1 - 0.05), 1e-15);
  EXPECT_NEAR(p.w.value[0], 1.0 * (1 - 0.05), 1e-15);
}

TEST(CosineSchedule, DiffusersValues) {
  // warmup 10, total 110, base 1: linear ramp, then half a cosine down to 0
  EXPECT_DOUBLE_EQ(cosine_schedule_with_warmup(0, 10, 110, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(cosine_schedule_with_warmup(5, 10, 110, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(cosine_schedule_with_warmup(10, 10, 110, 1.0), 1.0);
  EXPECT_NEAR(cosine_schedule_with_warmup(35, 10, 110, 1.0), 0.5 * (1 + std::cos(M_PI / 4)), 1e-15);
  EXPECT_NEAR(cosine_schedule_with_warmup(60, 10, 110, 2e-4), 1e-4, 1e-18);
  EXPECT_NEAR(cosine_schedule_with_warmup(110, 10, 110, 1.0), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(cosine_schedule_with_warmup(500, 10, 110, 1.0), 0.5 * (1 + std::cos(M_PI * 4.9)));
  EXPECT_DOUBLE_EQ(cosine_schedule_with_warmup(3, 0, 10, 1.0), 0.5 * (1 + std::cos(M_PI * 0.3)));
}

TEST(Ema, DecayValues) {
  EmaConfig cfg;  // power 0.75, inv_gamma 1, max 0.9999, update_after_step 0
  EXPECT_EQ(ema_decay(0, cfg), 0.0);
  EXPECT_EQ(ema_decay(1, cfg), 0.0);
  EXPECT_NEAR(ema_decay(2, cfg), 1 - std::pow(2.0, -0.75), 1e-15);   // 0.4054...
  EXPECT_NEAR(ema_decay(10, cfg), 1 - std::pow(10.0, -0.75), 1e-15);  // 0.8222
  EXPECT_NEAR(ema_decay(10, cfg), 0.8221720589961, 1e-12);
  EXPECT_EQ(ema_decay(100000000, cfg), 0.9999);
  cfg.update_after_step = 5;
  EXPECT_EQ(ema_decay(6, cfg), 0.0);
  EXPECT_NEAR(ema_decay(7, cfg), 1 - std::pow(2.0, -0.75), 1e-15);
}

TEST(Ema, AveragesParametersAndCopiesBuffers) {
  OneParam p;
  Ema<double> ema(p.list, EmaConfig{}, {false, true, false});  // "b" copy-only
  double avg = 1.0;  // starts as a copy
  for (int step = 0; step < 4; ++step) {
    p.w.value[0] = 2.0 + step;
    p.b.value[0] = -step;
    p.buf.value[0] = 10.0 + step;
    ema.step();
    const double d = ema_decay(step, EmaConfig{});
    avg = d * avg + (1 - d) * p.w.value[0];
    EXPECT_NEAR(ema.averaged[0][0], avg, 1e-15);
    EXPECT_EQ(ema.averaged[1][0], -step);
    EXPECT_EQ(ema.averaged[2][0], 10.0 + step);
    EXPECT_EQ(ema.last_decay(), d);
  }
  ema.copy_to(p.list);
  EXPECT_NEAR(p.w.value[0], avg, 1e-15);
}

TEST(ClipGradNorm, ScalesOnlyAboveTheLimit) {
  OneParam p;
  p.w.grad[0] = 3.0;
  p.b.grad[0] = 4.0;
  EXPECT_NEAR(clip_grad_norm(p.list, 10.0), 5.0, 1e-15);
  EXPECT_EQ(p.w.grad[0], 3.0);
  EXPECT_NEAR(clip_grad_norm(p.list, 1.0), 5.0, 1e-15);
  EXPECT_NEAR(p.w.grad[0], 3.0 / (5.0 + 1e-6), 1e-15);
  EXPECT_NEAR(p.b.grad[0], 4.0 / (5.0 + 1e-6), 1e-15);
}

}  // namespace
}  // namespace dpga::nn
