#pragma once
// The Diffusion Policy baseline `dp` and the marker-overlay baselines `mop-box` / `mop-point`
// (paper appendix, after Muttaqien et al.): one GlobalEnc per camera (global_enc.h), no keypoints.
//   cond[b] = concat over o (oldest first) of [g of every camera (E each), state[b, o]]
//   L = w_diff L_diff
// For mop-* the images already carry the markers (markers.h): the trainer draws them from the
// annotated keypoints before the batch reaches the model, the evaluator on every rollout frame
// from the tracked keypoints; the network is the dp network. condition() ignores overrides.
#include <vector>

#include "policy/global_enc.h"
#include "policy/encoder_head_net.h"

namespace dpga::policy {

template <typename T>
class DpNet : public EncoderHeadNet<T, GlobalEnc<T>> {
 public:
  using EncoderHeadNet<T, GlobalEnc<T>>::set_training;
  DpNet(const PolicyConfig& cfg, Variant variant, uint64_t init_seed);

  LossTerms run(const Batch& batch, const StepNoise& noise, bool backward) override;
  void encode_frame(const float* images, FrameEncoding& out) override;
  void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                 float* cond) override;

 private:
  using Base = EncoderHeadNet<T, GlobalEnc<T>>;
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
  std::vector<nn::Tensor<T>> img_, g_, dg_cam_;
  nn::Tensor<T> img1_, g1_;
};

}  // namespace dpga::policy
