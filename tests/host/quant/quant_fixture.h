#pragma once
// A tiny DP-GA model (random init) and its normalizers, for fast quantizer tests.
#include <memory>

#include "policy/config.h"
#include "policy/dp_model.h"
#include "policy/dpga_model.h"
#include "policy/training_data.h"

namespace dpga::quant::testing {

inline policy::PolicyConfig tiny_config() {
  policy::PolicyConfig c = policy::PolicyConfig::load("models/configs/m7.json");
  c.name = "tiny";
  c.image_width = 64;
  c.image_height = 48;
  c.backbone.stage_widths = {8, 16};
  c.backbone.blocks_per_stage = 1;
  c.attention.d_model = 16;
  c.attention.heads = 2;
  c.attention.ffn_dim = 32;
  c.attention.encoder_layers = 1;
  c.attention.decoder_layers = 1;
  c.unet.down_dims = {16, 32};
  c.unet.groups = 4;
  c.unet.step_embed_dim = 16;
  c.action_horizon = 8;
  c.action_execute = 4;
  c.diffusion.ddim_steps = 4;
  return c;
}

inline policy::Normalizer limits(int n, double lo, double hi) {
  policy::Normalizer z;
  z.min.assign(n, lo);
  z.max.assign(n, hi);
  return z;
}

struct TinyModel {
  policy::PolicyConfig cfg = tiny_config();
  policy::DpgaNet<float> net;
  policy::Normalizer sn = limits(cfg.state_dim, -2.0, 2.0), an = limits(cfg.action_dim, -3.0, 3.0);
  explicit TinyModel(policy::Variant v = policy::Variant::kDefault, uint64_t seed = 7) : net(cfg, v, seed) {
    net.set_training(false);
  }
};

// The dp family (dp, mop-box, mop-point) on the same tiny config.
struct TinyDpModel {
  policy::PolicyConfig cfg = tiny_config();
  policy::DpNet<float> net;
  policy::Normalizer sn = limits(cfg.state_dim, -2.0, 2.0), an = limits(cfg.action_dim, -3.0, 3.0);
  explicit TinyDpModel(policy::Variant v = policy::Variant::kDp, uint64_t seed = 7) : net(cfg, v, seed) {
    net.set_training(false);
  }
};

}  // namespace dpga::quant::testing
