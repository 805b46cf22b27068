#pragma once
// Conv2d (PyTorch nn.Conv2d with dilation 1, groups 1): im2col + GEMM per sample, samples spread
// over the OpenMP threads; per-thread workspaces are kept between calls.
//
// Shapes:  x [B, Cin, H, W] -> y [B, Cout, Ho, Wo],  Ho = (H + 2p - k) / s + 1 (same for W)
//          weight [Cout, Cin, k, k], bias [Cout] (optional)
// Cache:   pointer to x (the caller keeps x alive until backward).
// Backward: dx assigned (skipped when dx == nullptr), weight.grad / bias.grad accumulated.
#include <vector>

#include "nn/layer.h"
#include "nn/rng.h"

namespace dpga::nn {

struct Conv2dConfig {
  int in_channels = 0, out_channels = 0, kernel = 3, stride = 1, padding = 0;
  bool bias = true;
};

template <typename T>
class Conv2d {
 public:
  Conv2d() = default;
  Conv2d(const Conv2dConfig& cfg, Rng& rng);  // PyTorch default init (init.h)

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>* dx);
  void collect(ParamList<T>& list, const std::string& prefix);

  const Conv2dConfig& config() const { return cfg_; }
  int out_size(int in) const { return (in + 2 * cfg_.padding - cfg_.kernel) / cfg_.stride + 1; }

  Parameter<T> weight, bias;

 private:
  bool direct_1x1() const { return cfg_.kernel == 1 && cfg_.stride == 1 && cfg_.padding == 0; }
  // Stride-1 convs compute dx as a convolution of dy with the flipped kernel (a gather + one
  // GEMM with K = Cout*k*k) instead of GEMM + col2im scatter: measured faster (docs/nn.md).
  bool dx_by_flipped_conv() const { return cfg_.stride == 1 && !direct_1x1() && cfg_.padding <= cfg_.kernel - 1; }

  Conv2dConfig cfg_;
  const Tensor<T>* x_ = nullptr;
  int Ho_ = 0, Wo_ = 0;
  std::vector<std::vector<T>> cols_, dcols_, dw_, db_;  // per thread
  std::vector<T> wflip_;                                // [Cin, Cout*k*k] flipped kernel
};

}  // namespace dpga::nn
