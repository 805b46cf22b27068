#pragma once
// What DpgaNet (AttnEnc per camera) and DpNet (GlobalEnc per camera) share: the config, one
// encoder per camera, the diffusion head (step encoder + ConditionalUnet1D), the parameter list
// and the PolicyNet accessors that only forward to these. Each network builds its own graph in
// run() / encode_frame() / condition().
#include <string>
#include <vector>

#include "policy/policy_net.h"

namespace dpga::policy {

template <typename T, typename Encoder>
class EncoderHeadNet : public PolicyNet<T> {
 public:
  const PolicyConfig& config() const override { return cfg_; }
  Variant variant() const override { return variant_; }
  nn::ParamList<T>& params() override { return params_; }
  void set_training(bool on) override {
    training_ = on;
    for (auto& e : enc_) e.set_training(on);
  }
  bool training() const override { return training_; }
  int cond_dim() const override { return dg_; }
  void predict_eps(const float* x, int t, const float* cond, float* eps) override {
    head_.predict_eps(x, t, cond, eps);
  }
  const nn::Tensor<T>& last_cond() const override { return cond_; }
  int64_t unet_macs() const override { return head_.unet.macs(cfg_.action_horizon); }
  StageTimes stage_times() const override { return times_; }
  void reset_stage_times() override { times_ = StageTimes(); }

  std::vector<Encoder>& encoders() { return enc_; }
  DiffusionHead<T>& diffusion_head() { return head_; }

 protected:
  EncoderHeadNet(const PolicyConfig& cfg, Variant variant)
      : cfg_(cfg), variant_(variant), C_(cfg.num_cameras()), E_(cfg.attention.d_model) {}

  // With dg_ set: one encoder per camera, then the head, from one seeded stream (this order
  // fixes the initial weights), and the parameters registered as "enc.<camera>.*", "unet.*".
  void build(uint64_t init_seed) {
    nn::Rng rng(init_seed, 0x5eed);
    enc_.reserve(C_);
    for (int c = 0; c < C_; ++c) enc_.emplace_back(cfg_, rng);
    head_ = DiffusionHead<T>(cfg_, dg_, rng);
    for (int c = 0; c < C_; ++c) enc_[c].collect(params_, "enc." + cfg_.cameras[c]);
    head_.unet.collect(params_, "unet");
    params_.check_unique_names();
  }

  PolicyConfig cfg_;
  Variant variant_;
  StageTimes times_;
  bool training_ = true;
  int C_ = 0, E_ = 0, dg_ = 0;
  std::vector<Encoder> enc_;
  DiffusionHead<T> head_;
  nn::ParamList<T> params_;
  nn::Tensor<T> cond_, dcond_;
};

}  // namespace dpga::policy
