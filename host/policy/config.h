#pragma once
// Model + training configuration (models/configs/*.json). Parsing is strict: an unknown key, a
// missing key or a value of the wrong type is a dpga::Error naming the key, so a typo in a config
// never silently trains the wrong model.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dpga::policy {

struct BackboneConfig {
  // 7x7/2 stem conv (width = stage_widths[0]) + 3x3/2 max-pool (stride 4), then ResNet
  // BasicBlock stages; the first keeps the stride, each further one halves the resolution.
  std::vector<int> stage_widths;
  int blocks_per_stage = 2;            // 2 = ResNet-18 topology
  int stride() const { return 4 << (static_cast<int>(stage_widths.size()) - 1); }
};

struct AttentionConfig {
  int d_model = 64, heads = 4, ffn_dim = 128, encoder_layers = 2, decoder_layers = 2;
  double dropout = 0.1;
  int keypoints_per_camera = 2;
};

struct UnetConfig {
  std::vector<int> down_dims;
  int kernel_size = 5, groups = 8, step_embed_dim = 64;
};

struct DiffusionConfig {
  int train_steps = 100;
  std::string beta_schedule = "squaredcos_cap_v2";
  bool clip_sample = true;
  int ddim_steps = 8;
  double ddim_eta = 0;  // DDIM's eta: 0 deterministic (default), 1 = DDPM-sized noise per step
};

struct LossConfig {
  double w_diff = 1, w_kp = 1, w_feat = 1;
  double routing_override_prob = 0.5;  // probability that a keypoint's z_i takes the override path
  // What one routing draw covers: "slot" = one observation frame's keypoint of one camera (each
  // frame drawn on its own); "keypoint" = a camera's keypoint in all observation frames at once,
  // as a corrected rollout overrides a keypoint in every frame of the window.
  std::string routing_per = "slot";
  // Sigma (px, per coordinate) of Gaussian noise added to the keypoint labels of every training
  // sample, drawn fresh each step: the tracked keypoints of training carry the tracker's error,
  // as in the paper's tracking-noise study (its appendix: noise on the tracked keypoints during
  // training and rollout; `dpga eval --track-noise` is the rollout half). The labels feed the
  // keypoint loss and the override path alike. 0 = none (every earlier model).
  double keypoint_noise_px = 0;
};
// Throws "<what> must be slot or keypoint, not '<value>'" unless value is a routing_per value.
void require_routing_per(const std::string& value, const std::string& what);

// The ACT baseline's own settings (Zhao et al. 2023; variant `act`): the CVAE's latent size and the
// weight of its KL term (ACT's kl_weight). Its transformer takes the sizes of `attention`.
struct ActConfig {
  int latent_dim = 32;
  double kl_weight = 10;
};

struct TrainConfig {
  int batch_size = 64;
  double lr = 1e-4, weight_decay = 1e-6;
  int warmup_steps = 500, steps = 20000;
  double ema_power = 0.75, ema_max = 0.9999, grad_clip = 1.0;
  int checkpoint_every = 500;
  unsigned long long seed = 0;
  int threads = 2;
};

struct PolicyConfig {
  std::string name;
  std::vector<std::string> cameras;
  int image_width = 128, image_height = 96;
  int obs_horizon = 2, action_horizon = 16, action_execute = 8;
  int state_dim = 7, action_dim = 7;
  BackboneConfig backbone;
  AttentionConfig attention;
  UnetConfig unet;
  DiffusionConfig diffusion;
  LossConfig loss;
  ActConfig act;
  TrainConfig train;

  int num_cameras() const { return static_cast<int>(cameras.size()); }
  int feature_rows() const { return image_height / backbone.stride(); }
  int feature_cols() const { return image_width / backbone.stride(); }

  static PolicyConfig from_json(const nlohmann::json& j);  // strict; throws dpga::Error
  static PolicyConfig load(const std::string& path);       // file + from_json
  nlohmann::json to_json() const;                          // round-trips through from_json
};

// Variants and baselines trained by `dpga train --variant` (DESIGN.md §4).
enum class Variant { kDefault, kCoord, kNoRouting, kNoAttnSup, kDp, kMopBox, kMopPoint, kAct };
Variant parse_variant(const std::string& name);  // throws dpga::Error listing the valid names
std::string variant_name(Variant v);
inline bool variant_uses_keypoints(Variant v) {
  return v == Variant::kDefault || v == Variant::kCoord || v == Variant::kNoRouting || v == Variant::kNoAttnSup;
}
// Every variant but `act` is a diffusion policy (a denoiser behind DDIM / DDPM); act predicts its
// action chunk in one pass and exists in float only (no target format).
inline bool variant_is_diffusion(Variant v) { return v != Variant::kAct; }

}  // namespace dpga::policy
