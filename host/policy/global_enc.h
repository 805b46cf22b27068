#pragma once
// The Diffusion Policy image encoder used by the `dp` and `mop-*` baselines (robomimic's
// VisualCore with a SpatialSoftmax pool, on the same ResNetBackbone as AttnEnc):
//   image [N, 3, H, W] -> ResNetBackbone -> [N, Cb, h, w] -> keypoint_conv (1x1 Conv2d Cb -> 32)
//   -> SpatialSoftmax (temperature 1, fixed) -> [N, 32, 2] -> flatten [N, 64]
//   -> Linear(64, d_model) -> global feature g [N, E]
// No keypoints, no keypoint losses. Backward accumulates parameter gradients; the image gets none.
#include "nn/conv2d.h"
#include "nn/embedding.h"
#include "nn/linear.h"
#include "nn/resnet.h"
#include "policy/config.h"

namespace dpga::policy {

template <typename T>
class GlobalEnc {
 public:
  static constexpr int kNumKp = 32;  // robomimic's default num_kp

  GlobalEnc() = default;
  GlobalEnc(const PolicyConfig& cfg, nn::Rng& rng);
  void forward(const nn::Tensor<T>& images, nn::Tensor<T>& g);
  void backward(const nn::Tensor<T>& dg);
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  void set_training(bool on) { backbone.set_training(on); }
  double backbone_seconds = 0;  // forward + backward, accumulated; the caller resets it

  nn::ResNetBackbone<T> backbone;
  nn::Conv2d<T> keypoint_conv;
  nn::SpatialSoftmax<T> spatial_softmax{false, 1.0};
  nn::Linear<T> linear;

 private:
  nn::Tensor<T> fmap_, kmap_, kp_, g_kp_, g_kmap_, g_fmap_;
};

}  // namespace dpga::policy
