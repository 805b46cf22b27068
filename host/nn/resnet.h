#pragma once
// ResNet building blocks (torchvision topology) on the host/nn layers.
#include <vector>

#include "nn/conv2d.h"
#include "nn/layer.h"
#include "nn/norm.h"
#include "nn/pool.h"
#include "nn/activation.h"

namespace dpga::nn {

// torchvision BasicBlock:  y = relu(bn2(conv2(relu(bn1(conv1(x))))) + skip(x)),
//   conv1 3x3 stride s, conv2 3x3 stride 1 (no biases); skip = bn(conv1x1 stride s) when the
//   shape changes, else identity.
// Shapes:   x [B, Cin, H, W] -> y [B, Cout, H/s, W/s]
// Cache:    its internal activations (block-owned) and a pointer to x.
// Backward: dx assigned (skipped when nullptr); all parameter grads accumulated.
template <typename T>
class BasicBlock {
 public:
  BasicBlock() = default;
  BasicBlock(int in_channels, int out_channels, int stride, Rng& rng);
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>* dx);
  void collect(ParamList<T>& list, const std::string& prefix);
  void set_training(bool on);
  bool has_downsample() const { return has_down_; }

  Conv2d<T> conv1, conv2, down_conv;
  BatchNorm2d<T> bn1, bn2, down_bn;

 private:
  bool has_down_ = false;
  ReLU<T> relu_;
  Tensor<T> a1_, a2_, a3_, a4_, d1_, d2_, s_;
  Tensor<T> g_s_, g_a3_, g_a2_, g_a1_, g_d1_, g_dx_;
};

// ResNet-18 topology backbone without the pooling/fc head:
//   conv7x7/2 (3 -> w0) -> bn+relu -> maxpool3x3/2 -> stage 1 (2 blocks, w0, stride 1)
//   -> stage i>1 (2 blocks, w_i, first with stride 2) ...
// widths {16, 32, 64} = m7 (output stride 16); {64, 128, 256, 512} = torchvision ResNet-18
// (output stride 32).
// Shapes:   x [B, 3, H, W] -> y [B, w_last, H / stride, W / stride]
// Backward: no input gradient (the input is the image); all parameter grads accumulated.
template <typename T>
class ResNetBackbone {
 public:
  ResNetBackbone() = default;
  ResNetBackbone(const std::vector<int>& widths, int in_channels, Rng& rng, int blocks_per_stage = 2);
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy);
  void collect(ParamList<T>& list, const std::string& prefix);
  void set_training(bool on);
  int out_channels() const { return widths_.back(); }

  Conv2d<T> stem;
  BatchNorm2d<T> stem_bn;
  MaxPool2d<T> pool;
  std::vector<BasicBlock<T>> blocks;

 private:
  std::vector<int> widths_;
  std::vector<Tensor<T>> acts_;   // stem, bn, pool, then each block's output except the last
  std::vector<Tensor<T>> grads_;  // gradients of acts_
};

}  // namespace dpga::nn
