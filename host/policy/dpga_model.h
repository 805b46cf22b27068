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
#include "policy/encoder_head_net.h"

namespace dpga::policy {

template <typename T>
class DpgaNet : public EncoderHeadNet<T, AttnEnc<T>> {
 public:
  using EncoderHeadNet<T, AttnEnc<T>>::set_training;
  DpgaNet(const PolicyConfig& cfg, Variant variant, uint64_t init_seed);

  LossTerms run(const Batch& batch, const StepNoise& noise, bool backward) override;
  void encode_frame(const float* images, FrameEncoding& out) override;
  void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                 float* cond) override;

  // Width of one keypoint's conditioning vector: E, or 2 for `coord`.
  int z_width() const { return zw_; }

 private:
  using Base = EncoderHeadNet<T, AttnEnc<T>>;
  using Base::cfg_;
  using Base::variant_;
  using Base::times_;
  using Base::training_;
  using Base::C_;
  using Base::E_;
  using Base::dg_;
  using Base::enc_;
  using Base::head_;
  using Base::params_;
  using Base::cond_;
  using Base::dcond_;
  bool coord_ = false, routing_ = true, supervised_ = true;
  int K_ = 0, zw_ = 0;
  std::vector<CoordInverse<T>> inv_;
  // Per camera: images [N, 3, H, W], f [N, K, E], p / p_gt [N, K, 2], z_gt [N, K, E], valid [N, K],
  // and the gradients of f, p, z_gt.
  std::vector<nn::Tensor<T>> img_, f_, p_, pgt_, zgt_, df_, dp_, dzgt_;
  std::vector<std::vector<uint8_t>> valid_, route_;
  // inference
  nn::Tensor<T> img1_, f1_, p1_, pov_, zov_;
  CoordInverse<T> inv1_;
};

}  // namespace dpga::policy
