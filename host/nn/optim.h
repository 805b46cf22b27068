#pragma once
// Optimisation: AdamW (PyTorch semantics), diffusers' cosine schedule with linear warmup,
// Diffusion Policy's EMAModel, gradient clipping by global norm.
#include <cstdint>
#include <vector>

#include "nn/layer.h"

namespace dpga::nn {

struct AdamWConfig {
  double lr = 1e-4, beta1 = 0.9, beta2 = 0.999, eps = 1e-8, weight_decay = 1e-2;
  bool decay_all = false;  // true: decay NoDecay parameters too (Diffusion Policy's U-Net does)
};

// torch.optim.AdamW, per parameter (t = step count after increment):
//   p -= lr * wd * p                      (decoupled decay; Weight kind, or all with decay_all)
//   m = b1 m + (1 - b1) g;  v = b2 v + (1 - b2) g^2
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// Buffers are skipped. State (m, v, t) is public for checkpoints.
template <typename T>
class AdamW {
 public:
  AdamW(const ParamList<T>& params, const AdamWConfig& cfg);
  // One update with learning rate lr (from the schedule).
  void step(double lr);
  void step() { step(cfg_.lr); }
  const AdamWConfig& config() const { return cfg_; }

  int64_t t = 0;
  std::vector<std::vector<T>> m, v;  // per entry of the ParamList, in its order

 private:
  const ParamList<T>& params_;
  AdamWConfig cfg_;
};

// diffusers.get_cosine_schedule_with_warmup(num_cycles = 0.5) as a learning rate for `step`:
//   step < warmup: base * step / max(1, warmup)
//   else: base * max(0, 0.5 (1 + cos(pi * 2 * num_cycles * progress))),
//         progress = (step - warmup) / max(1, total - warmup)
double cosine_schedule_with_warmup(int64_t step, int64_t warmup, int64_t total, double base_lr,
                                   double num_cycles = 0.5);

// Diffusion Policy's EMAModel: decay(step) with s = max(0, step - update_after - 1):
//   s == 0 -> 0;  else clamp(1 - (1 + s / inv_gamma)^-power, min, max)
// step(): averaged = decay * averaged + (1 - decay) * param for trainable parameters;
// copied for Buffers (and for any entry marked copy_only, e.g. BatchNorm affine parameters,
// which Diffusion Policy copies rather than averages).
struct EmaConfig {
  double inv_gamma = 1.0, power = 0.75, min_value = 0.0, max_value = 0.9999;
  int64_t update_after_step = 0;
};

double ema_decay(int64_t optimization_step, const EmaConfig& cfg);

template <typename T>
class Ema {
 public:
  // Starts as a copy of the current values (Diffusion Policy deep-copies the model).
  Ema(const ParamList<T>& params, const EmaConfig& cfg, std::vector<bool> copy_only = {});
  void step();
  // Writes the averaged values into the parameters (e.g. a policy used for evaluation).
  void copy_to(ParamList<T>& params) const;
  double last_decay() const { return decay_; }

  int64_t optimization_step = 0;
  std::vector<Tensor<T>> averaged;  // per entry of the ParamList

 private:
  const ParamList<T>& params_;
  EmaConfig cfg_;
  std::vector<bool> copy_only_;
  double decay_ = 0.0;
};

// torch.nn.utils.clip_grad_norm_: total = ||all grads||_2 (Buffers excluded); when
// max_norm / (total + 1e-6) < 1 every gradient is scaled by it. Returns total.
template <typename T>
double clip_grad_norm(ParamList<T>& params, double max_norm);

}  // namespace dpga::nn
