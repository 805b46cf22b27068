#pragma once
// The policy networks behind `Model` (model.h), templated on the scalar like host/nn: float
// for training and inference, double for the finite-difference check of the whole loss.
// `Model::create` wraps a PolicyNet<float>; tests build PolicyNet<double> directly.
//
//   DpgaNet (dpga_model.h): default, coord, no-routing, no-attn-sup — AttnEnc per camera
//   DpNet   (dp_model.h):   dp, mop-box, mop-point — ResNet + spatial softmax per camera
// Both share DiffusionHead: the ConditionalUnet1D denoiser and L_diff.
//   ActNet  (act_model.h):  act — a CVAE transformer that predicts the chunk directly
#include <cstdint>
#include <memory>
#include <vector>

#include "diffusion/schedule.h"
#include "nn/layer.h"
#include "policy/model.h"
#include "policy/stopwatch.h"
#include "policy/unet1d.h"

namespace dpga::policy {

template <typename T>
class PolicyNet {
 public:
  virtual ~PolicyNet() = default;
  virtual const PolicyConfig& config() const = 0;
  virtual Variant variant() const = 0;
  virtual nn::ParamList<T>& params() = 0;
  virtual void set_training(bool on) = 0;
  virtual bool training() const = 0;
  // The training loss of model.h; with `backward` the parameter gradients are accumulated.
  virtual LossTerms run(const Batch& batch, const StepNoise& noise, bool backward) = 0;
  virtual void encode_frame(const float* images, FrameEncoding& out) = 0;
  virtual void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                         float* cond) = 0;
  virtual int cond_dim() const = 0;
  virtual void predict_eps(const float* x, int t, const float* cond, float* eps) = 0;
  // model.h: true for act only, whose predict_actions maps cond to the chunk.
  virtual bool predicts_actions() const { return false; }
  virtual void predict_actions(const float* cond, float* actions);
  // The global conditioning [B, Dg] built by the last run() (for consistency tests).
  virtual const nn::Tensor<T>& last_cond() const = 0;
  // Multiply-accumulates of one U-Net forward (one sample); 0 for act (no U-Net).
  virtual int64_t unet_macs() const = 0;
  // Wall time per stage (forward + backward of run()) since the last reset (model.h).
  virtual StageTimes stage_times() const = 0;
  virtual void reset_stage_times() = 0;
};


// Builds the network of `variant` with PyTorch-style initialisation drawn from init_seed.
template <typename T>
std::unique_ptr<PolicyNet<T>> make_policy_net(const PolicyConfig& cfg, Variant variant, uint64_t init_seed);

// The network behind a Model made by Model::create (for the exporter / quantizer, which need the
// layers: dynamic_cast the result to DpgaNet<float> or DpNet<float>). Throws dpga::Error for a
// Model from elsewhere.
PolicyNet<float>& policy_net_of(Model& model);

// The denoiser and its loss, shared by every variant:
//   x_t = sqrt(ab_t) a + sqrt(1 - ab_t) eps;  eps_hat = unet(x_t, t, cond);  L_diff = mean (eps_hat - eps)^2
template <typename T>
class DiffusionHead {
 public:
  DiffusionHead() = default;
  DiffusionHead(const PolicyConfig& cfg, int cond_dim, nn::Rng& rng);
  // actions [B, Ta, Da] normalised, cond [B, Dg] -> L_diff.
  double forward(const Batch& batch, const StepNoise& noise, const nn::Tensor<T>& cond);
  // dcond [B, Dg] assigned; scale = dL/dL_diff (the loss weight).
  void backward(double scale, nn::Tensor<T>& dcond);
  void predict_eps(const float* x, int t, const float* cond, float* eps);

  ConditionalUnet1D<T> unet;

 private:
  diffusion::NoiseSchedule sched_;
  int ta_ = 0, da_ = 0, dg_ = 0;
  std::vector<double> t_, t1_;
  nn::Tensor<T> xt_, eps_hat_, deps_, x1_, c1_, e1_;
  std::vector<float> noise_;
};

// Shared argument checks (one clear dpga::Error line each).
void check_batch(const PolicyConfig& cfg, const Batch& batch, bool needs_keypoints);
void check_noise(const PolicyConfig& cfg, const Batch& batch, const StepNoise& noise, bool needs_routes);

}  // namespace dpga::policy
