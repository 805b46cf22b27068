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
#include "policy/policy_net.h"

namespace dpga::policy {

template <typename T>
class DpNet : public PolicyNet<T> {
 public:
  DpNet(const PolicyConfig& cfg, Variant variant, uint64_t init_seed);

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

  std::vector<GlobalEnc<T>>& encoders() { return enc_; }

 private:
  PolicyConfig cfg_;
  Variant variant_;
  StageTimes times_;
  bool training_ = true;
  int C_ = 0, E_ = 0, dg_ = 0;
  std::vector<GlobalEnc<T>> enc_;
  DiffusionHead<T> head_;
  nn::ParamList<T> params_;
  std::vector<nn::Tensor<T>> img_, g_, dg_cam_;
  nn::Tensor<T> cond_, dcond_, img1_, g1_;
};

}  // namespace dpga::policy
