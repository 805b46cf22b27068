#pragma once
// The contract between the policy models (DP-GA and its variants, the DP, MOP and ACT baselines)
// and the code that drives them: the trainer, the float policy used in evaluation, the quantizer.
//
// Shapes (B batch, To obs horizon, Ta action horizon, C cameras, K keypoints per camera,
// F feature width = attention.d_model, Ds/Da state/action dims, Dg = cond_dim()):
//   images     [B, To, C, 3, H, W] in [-1, 1]        (training_data.h)
//   keypoints  [.., C, K, 2] unit coordinates in [-1, 1] (pixel_to_unit)
//   state      [B, To, Ds] normalized;  actions [B, Ta, Da] normalized
//   features   [C, K, F] attention features f_i (keypoint variants) | [C, F] global (dp, mop-*)
//              | [C, L, F] the projected image tokens (act, L = feature_rows * feature_cols)
//   cond       [Dg] = per observation step (oldest first): the conditioning features z of every
//              camera (f_i / A^+(p - b) / p for `coord`, or global features) then the state;
//              act: the newest frame's tokens of every camera, then its state (ACT sees one frame).
//
// Inference is split the way the target runs it — encode each new frame once, merge overridden
// keypoints, then run the sampler's denoiser — so the float policy and the fixed-point target
// can be compared stage by stage. ACT has no denoiser: predicts_actions() is true and
// predict_actions() maps cond to the chunk in one pass.
#include <cstdint>
#include <memory>
#include <vector>

#include "nn/layer.h"
#include "policy/config.h"
#include "policy/training_data.h"

namespace dpga::policy {

// diff: the action term — L_diff (eps MSE) of the diffusion variants, ACT's L1 reconstruction;
// kp, feat: DP-GA's L_kp, L_feat; kl: ACT's KL divergence of the CVAE posterior from N(0, I).
struct LossTerms {
  double total = 0, diff = 0, kp = 0, feat = 0, kl = 0;
};

// Per-frame encoder output (one observation step, all cameras).
struct FrameEncoding {
  std::vector<float> features;   // [C, K, F] or [C, F]
  std::vector<float> keypoints;  // [C, K, 2] predicted p_i (unit coords); empty for dp / mop-*
};

// Keypoints used instead of the prediction for one frame (first-frame correction + tracking at
// rollout): unit coordinates + mask.
struct FrameOverride {
  std::vector<float> keypoints;  // [C, K, 2]
  std::vector<uint8_t> mask;     // [C, K]: 1 = take the override path for that keypoint
};

// The randomness of one training step. The trainer draws it from its own seeded RNG (so a
// resumed run draws the same numbers); the model never draws on its own.
struct StepNoise {
  std::vector<int> timesteps;           // [B] diffusion timestep per sample, in [0, train_steps)
  std::vector<float> noise;             // [B, Ta, Da] epsilon
  std::vector<uint8_t> route_override;  // [B, To, C, K] 1 = z_i from the override path (ignored
                                        // where the keypoint is invalid or the variant has no routing)
  uint64_t dropout_seed = 0;
  std::vector<float> keypoint_noise;    // [B, To, C, K, 2] N(0, 1) per label coordinate (empty
                                        // when loss.keypoint_noise_px is 0); apply_keypoint_noise
  std::vector<float> latent;            // [B, act.latent_dim] N(0, 1): ACT's reparameterisation
                                        // (the trainer draws it for every variant; act reads it)
};

// Wall time spent per stage since the last reset_stage_times(), forward + backward, for the
// training benchmark's split (backbone / transformer incl. head and override path / U-Net).
struct StageTimes {
  double backbone_s = 0, transformer_s = 0, unet_s = 0;
};

class Model {
 public:
  virtual ~Model() = default;
  // Builds the model of `variant` for `cfg` with PyTorch-style initialisation from init_seed.
  static std::unique_ptr<Model> create(const PolicyConfig& cfg, Variant variant, uint64_t init_seed);

  virtual const PolicyConfig& config() const = 0;
  virtual Variant variant() const = 0;
  virtual nn::ParamList<float>& params() = 0;  // every parameter and buffer, unique names
  virtual void set_training(bool on) = 0;

  // Training loss on a batch (for mop-* the batch images already carry the markers). Accumulates
  // parameter gradients (the caller zeroes them) and returns the loss terms.
  virtual LossTerms forward_backward(const Batch& batch, const StepNoise& noise) = 0;
  // The same loss without backward (validation); does not touch gradients.
  virtual LossTerms loss(const Batch& batch, const StepNoise& noise) = 0;

  // Inference on one sample, in eval mode.
  virtual void encode_frame(const float* images /* [C, 3, H, W] */, FrameEncoding& out) = 0;
  // cond [Dg] from To frames (oldest first) and the normalized state [To, Ds]; `overrides` is
  // nullptr or To entries (an entry with an empty mask overrides nothing).
  virtual void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                         float* cond) = 0;
  virtual int cond_dim() const = 0;
  // Denoiser: eps [Ta, Da] for the noisy chunk x [Ta, Da] at diffusion timestep t (diffusion
  // variants; act throws).
  virtual void predict_eps(const float* x, int t, const float* cond, float* eps) = 0;
  // act: the normalized chunk [Ta, Da] from cond, the CVAE's latent at its prior mean 0.
  virtual bool predicts_actions() const { return false; }
  virtual void predict_actions(const float* cond, float* actions);  // this default throws

  virtual StageTimes stage_times() const = 0;
  virtual void reset_stage_times() = 0;
};

}  // namespace dpga::policy
