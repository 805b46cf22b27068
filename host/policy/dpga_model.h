#pragma once
// DP-GA (paper §III): AttnEnc per camera -> keypoint features -> routed conditioning -> U-Net.
//
// Per sample b, observation step o, camera c, keypoint k (unit coordinates, training_data.h):
//   f, p      = AttnEnc_c(image[b, o, c])               f [K, E], p [K, 2]
//   z_gt      = A_c^+ (p_gt - b_c)                      (pinv.h, same A_c, b_c as the head)
//   L_kp      = mean over valid (b,o,c,k) of ||p - p_gt||^2
//   L_feat    = mean over valid (b,o,c,k) of ||f - z_gt||^2   — no stop-gradient: it trains
//               both the encoder (through f) and the head (through z_gt = A^+(p_gt - b)),
//               as the paper's formula is written
//   z         = z_gt  if route_override[b,o,c,k] and valid   (override path)
//               f     otherwise                              (prediction path)
//   cond[b]   = concat over o (oldest first) of [z of every camera and keypoint, state[b, o]]
//   L         = w_diff L_diff + w_kp L_kp + w_feat L_feat
// Variants:
//   default      as above
//   coord        z = p on the prediction path, p_gt on the override path (F = 2); same losses
//   no-routing   z = f always in training (route_override ignored); same losses. condition()
//                still applies explicit overrides (A^+ (p - b)) at rollout.
//   no-attn-sup  w_kp = w_feat = 0 (reported as 0); routing as default. The override path is
//                still A^+(p_gt - b) of the (unsupervised) head: A and b then learn only from
//                L_diff through routed keypoints, so an override is whatever feature the
//                denoiser learned to read from that path.
#include <vector>

#include "policy/attn_enc.h"
#include "policy/pinv.h"
#include "policy/policy_net.h"

namespace dpga::policy {

template <typename T>
class DpgaNet : public PolicyNet<T> {
 public:
  DpgaNet(const PolicyConfig& cfg, Variant variant, uint64_t init_seed);

  const PolicyConfig& config() const override { return cfg_; }
  Variant variant() const override { return variant_; }
  nn::ParamList<T>& params() override { return params_; }
  void set_training(bool on) override;
  bool training() const override { return training_; }
  LossTerms run(const Batch& batch, const StepNoise& noise, bool backward) override;
  void encode_frame(const float* images, FrameEncoding& out) override;
  void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                 float* cond) override;
  int cond_dim() const override { return dg_; }
  void predict_eps(const float* x, int t, const float* cond, float* eps) override {
    head_.predict_eps(x, t, cond, eps);
  }
  const nn::Tensor<T>& last_cond() const override { return cond_; }
  int64_t unet_macs() const override { return head_.unet.macs(cfg_.action_horizon); }
  StageTimes stage_times() const override { return times_; }
  void reset_stage_times() override { times_ = StageTimes(); }

  // Width of one keypoint's conditioning vector: E, or 2 for `coord`.
  int z_width() const { return zw_; }
  std::vector<AttnEnc<T>>& encoders() { return enc_; }
  DiffusionHead<T>& diffusion_head() { return head_; }

 private:
  PolicyConfig cfg_;
  Variant variant_;
  StageTimes times_;
  bool training_ = true, coord_ = false, routing_ = true, supervised_ = true;
  int C_ = 0, K_ = 0, E_ = 0, zw_ = 0, dg_ = 0;
  std::vector<AttnEnc<T>> enc_;
  std::vector<CoordInverse<T>> inv_;
  DiffusionHead<T> head_;
  nn::ParamList<T> params_;
  // Per camera: images [N, 3, H, W], f [N, K, E], p / p_gt [N, K, 2], z_gt [N, K, E], valid [N, K],
  // and the gradients of f, p, z_gt.
  std::vector<nn::Tensor<T>> img_, f_, p_, pgt_, zgt_, df_, dp_, dzgt_;
  std::vector<std::vector<uint8_t>> valid_, route_;
  nn::Tensor<T> cond_, dcond_;
  // inference
  nn::Tensor<T> img1_, f1_, p1_, pov_, zov_;
  CoordInverse<T> inv1_;
};

}  // namespace dpga::policy
