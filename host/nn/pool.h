#pragma once
// MaxPool2d(kernel, stride, padding) as PyTorch (padding counts as -inf).
// Shapes:   x [B, C, H, W] -> y [B, C, Ho, Wo],  Ho = (H + 2p - k) / s + 1
// Cache:    argmax index (into x) of every output (layer-owned).
// Backward: dx assigned (zero except at argmax positions, where dy is summed).
#include <vector>

#include "nn/layer.h"

namespace dpga::nn {

template <typename T>
class MaxPool2d {
 public:
  MaxPool2d() = default;
  MaxPool2d(int kernel, int stride, int padding);
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);

 private:
  int k_ = 2, s_ = 2, p_ = 0;
  std::vector<int> in_shape_;
  std::vector<int> argmax_;
};

}  // namespace dpga::nn
