#pragma once
// 1D convolutions of Diffusion Policy's ConditionalUnet1D (im2col + GEMM per sample, samples
// over the OpenMP threads, per-thread workspaces kept between calls).
#include <vector>

#include "nn/layer.h"
#include "nn/rng.h"

namespace dpga::nn {

// Conv1d (PyTorch nn.Conv1d, dilation 1, groups 1).
// Shapes:   x [B, Cin, L] -> y [B, Cout, Lo],  Lo = (L + 2p - k) / s + 1
//           weight [Cout, Cin, k], bias [Cout]
// Cache:    pointer to x.
// Backward: dx assigned (skipped when nullptr); weight.grad, bias.grad accumulated.
template <typename T>
class Conv1d {
 public:
  Conv1d() = default;
  Conv1d(int in_channels, int out_channels, int kernel, int stride, int padding, bool bias, Rng& rng);

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>* dx);
  void collect(ParamList<T>& list, const std::string& prefix);

  Parameter<T> weight, bias;

 private:
  int ci_ = 0, co_ = 0, k_ = 1, s_ = 1, p_ = 0, Lo_ = 0;
  bool has_bias_ = true;
  const Tensor<T>* x_ = nullptr;
  std::vector<std::vector<T>> cols_, dw_, db_;
};

// ConvTranspose1d (PyTorch nn.ConvTranspose1d, output_padding 0); Diffusion Policy's Upsample1d
// is ConvTranspose1d(C, C, 4, 2, 1), which doubles L.
// Shapes:   x [B, Cin, L] -> y [B, Cout, Lo],  Lo = (L - 1) * s - 2p + k
//           weight [Cin, Cout, k] (PyTorch layout), bias [Cout];  y[o, i*s - p + j] += W[c, o, j] x[c, i]
// Init:     PyTorch's fan_in for this layout = Cout * k.
// Cache:    pointer to x.
// Backward: dx assigned (skipped when nullptr); weight.grad, bias.grad accumulated.
template <typename T>
class ConvTranspose1d {
 public:
  ConvTranspose1d() = default;
  ConvTranspose1d(int in_channels, int out_channels, int kernel, int stride, int padding, bool bias, Rng& rng);

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>* dx);
  void collect(ParamList<T>& list, const std::string& prefix);

  Parameter<T> weight, bias;

 private:
  int ci_ = 0, co_ = 0, k_ = 1, s_ = 1, p_ = 0, Lo_ = 0;
  bool has_bias_ = true;
  const Tensor<T>* x_ = nullptr;
  std::vector<std::vector<T>> cols_, dw_, db_;
};

}  // namespace dpga::nn
