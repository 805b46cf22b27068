#pragma once
// Normalisation layers: BatchNorm2d, GroupNorm, LayerNorm (PyTorch semantics, eps 1e-5), and
// the fold of an eval-mode BatchNorm2d into the preceding convolution for export.
#include <vector>

#include "nn/conv2d.h"
#include "nn/layer.h"

namespace dpga::nn {

// BatchNorm2d, optionally fused with a following ReLU (one pass over memory instead of two).
// Shapes:   x [B, C, H, W] -> y same;  weight, bias [C];  running_mean, running_var [C] (Buffer)
// Train:    batch statistics (biased variance for normalising); running stats updated with
//           momentum 0.1 and the unbiased variance, as PyTorch. Eval: running statistics.
// Cache:    pointers to x (and, when fused, to y: the caller keeps the output alive until backward,
//           as it is the next layer's input) plus mean and 1/sqrt(var + eps) per channel; xhat is
//           recomputed in backward instead of stored (saves a full-size write per call).
// Backward: dx assigned; weight.grad, bias.grad accumulated.
template <typename T>
class BatchNorm2d {
 public:
  BatchNorm2d() = default;
  explicit BatchNorm2d(int channels, bool fused_relu = false, double momentum = 0.1, double eps = 1e-5);

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);
  void collect(ParamList<T>& list, const std::string& prefix);
  void set_training(bool on) { training_ = on; }
  bool training() const { return training_; }
  int channels() const { return C_; }
  double eps() const { return eps_; }

  Parameter<T> weight, bias, running_mean, running_var;

 private:
  int C_ = 0;
  bool relu_ = false, training_ = true, cached_training_ = true;
  double momentum_ = 0.1, eps_ = 1e-5;
  const Tensor<T>* x_ = nullptr;
  const Tensor<T>* y_ = nullptr;
  std::vector<T> mean_, inv_std_;
};

// Conv (weight [Co, Ci, k, k], optional bias) followed by eval-mode BN -> one conv:
//   w'[o] = w[o] * g[o] / sqrt(rv[o] + eps),  b'[o] = (b[o] - rm[o]) * g[o] / sqrt(rv[o] + eps) + beta[o]
template <typename T>
void fold_batchnorm(const Conv2d<T>& conv, const BatchNorm2d<T>& bn, Tensor<T>& weight_out, Tensor<T>& bias_out);

// GroupNorm(groups, channels) over x [B, C, *] (any trailing spatial dims, flattened to S).
// Shapes:   x [B, C, ...] -> y same;  weight, bias [C]
// Cache:    xhat [B, C, S] and 1/sqrt(var + eps) per (b, group) (layer-owned).
// Backward: dx assigned; weight.grad, bias.grad accumulated.
template <typename T>
class GroupNorm {
 public:
  GroupNorm() = default;
  GroupNorm(int groups, int channels, double eps = 1e-5);

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);
  void collect(ParamList<T>& list, const std::string& prefix);

  Parameter<T> weight, bias;

 private:
  int G_ = 0, C_ = 0;
  double eps_ = 1e-5;
  Tensor<T> xhat_;
  std::vector<T> inv_std_;
};

// LayerNorm over the last dimension E.
// Shapes:   x [..., E] -> y same;  weight, bias [E]
// Cache:    xhat and 1/sqrt(var + eps) per row (layer-owned).
// Backward: dx assigned; weight.grad, bias.grad accumulated.
template <typename T>
class LayerNorm {
 public:
  LayerNorm() = default;
  explicit LayerNorm(int features, double eps = 1e-5);

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);
  void collect(ParamList<T>& list, const std::string& prefix);

  Parameter<T> weight, bias;

 private:
  int E_ = 0;
  double eps_ = 1e-5;
  Tensor<T> xhat_;
  std::vector<T> inv_std_;
};

}  // namespace dpga::nn
