#pragma once
// Shared by the model tests: a tiny config (fast in double) and random batches / step noise.
#include <fstream>

#include <nlohmann/json.hpp>

#include "nn/rng.h"
#include "policy/config.h"
#include "policy/model.h"

namespace dpga::policy::test {

// 1 camera 32x32, widths {4, 8} (stride 8 -> 4x4 tokens), d_model 8, 2 heads, U-Net {8, 16}, act
// latent 4.
inline PolicyConfig tiny_config(double dropout = 0.0) {
  std::ifstream f("models/configs/m7.json");
  nlohmann::json j;
  f >> j;
  j["name"] = "tiny";
  j["image_width"] = 32;
  j["image_height"] = 32;
  j["action_horizon"] = 4;
  j["action_execute"] = 2;
  j["state_dim"] = 3;
  j["action_dim"] = 3;
  j["backbone"]["stage_widths"] = {4, 8};
  j["attention"]["d_model"] = 8;
  j["attention"]["heads"] = 2;
  j["attention"]["ffn_dim"] = 16;
  j["attention"]["encoder_layers"] = 1;
  j["attention"]["decoder_layers"] = 2;
  j["attention"]["dropout"] = dropout;
  j["unet"]["down_dims"] = {8, 16};
  j["unet"]["kernel_size"] = 3;
  j["unet"]["groups"] = 4;
  j["unet"]["step_embed_dim"] = 8;
  j["diffusion"]["train_steps"] = 10;
  j["diffusion"]["ddim_steps"] = 4;
  // act: latent 4 and KL weight 1 keep its loss O(1), as the other variants' (the gradient
  // check's floor of 1e-4 is set against roundoff on a loss of that size).
  j["act"]["latent_dim"] = 4;
  j["act"]["kl_weight"] = 1.0;
  return PolicyConfig::from_json(j);
}

inline Batch random_batch(const PolicyConfig& cfg, int B, uint64_t seed, bool with_invalid = true) {
  nn::Rng rng(seed, 7);
  const size_t To = cfg.obs_horizon, C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera;
  Batch b;
  b.B = B;
  b.images.resize(B * To * C * 3 * cfg.image_height * cfg.image_width);
  for (float& v : b.images) v = static_cast<float>(rng.uniform(-1, 1));
  b.state.resize(B * To * cfg.state_dim);
  for (float& v : b.state) v = static_cast<float>(rng.uniform(-1, 1));
  b.actions.resize(B * cfg.action_horizon * cfg.action_dim);
  for (float& v : b.actions) v = static_cast<float>(rng.uniform(-1, 1));
  b.keypoints.resize(B * To * C * K * 2);
  for (float& v : b.keypoints) v = static_cast<float>(rng.uniform(-0.9, 0.9));
  b.kp_valid.assign(B * To * C * K, 1.f);
  if (with_invalid) b.kp_valid[1] = 0.f;  // one invalid keypoint: masked out of losses and routing
  return b;
}

inline StepNoise random_noise(const PolicyConfig& cfg, int B, uint64_t seed, int route_mode = -1) {
  nn::Rng rng(seed, 11);
  StepNoise n;
  for (int b = 0; b < B; ++b) n.timesteps.push_back(static_cast<int>(rng.below(cfg.diffusion.train_steps)));
  n.noise.resize(static_cast<size_t>(B) * cfg.action_horizon * cfg.action_dim);
  for (float& v : n.noise) v = static_cast<float>(rng.normal());
  n.route_override.resize(static_cast<size_t>(B) * cfg.obs_horizon * cfg.num_cameras() *
                          cfg.attention.keypoints_per_camera);
  for (auto& r : n.route_override) r = route_mode < 0 ? static_cast<uint8_t>(rng.below(2)) : uint8_t(route_mode);
  n.dropout_seed = seed;
  n.latent.resize(static_cast<size_t>(B) * cfg.act.latent_dim);
  for (float& v : n.latent) v = static_cast<float>(rng.normal());
  return n;
}

inline const Variant kDiffusionVariants[] = {Variant::kDefault, Variant::kCoord,  Variant::kNoRouting, Variant::kNoAttnSup,
                                       Variant::kDp,      Variant::kMopBox, Variant::kMopPoint};

}  // namespace dpga::policy::test
