#include "policy/global_enc.h"

#include "nn/ops.h"
#include "policy/stopwatch.h"

namespace dpga::policy {

using nn::Tensor;

template <typename T>
GlobalEnc<T>::GlobalEnc(const PolicyConfig& cfg, nn::Rng& rng)
    : backbone(cfg.backbone.stage_widths, 3, rng, cfg.backbone.blocks_per_stage),
      keypoint_conv({cfg.backbone.stage_widths.back(), kNumKp, 1, 1, 0, true}, rng),
      linear(2 * kNumKp, cfg.attention.d_model, true, rng) {}

template <typename T>
void GlobalEnc<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  backbone.collect(list, nn::join_name(prefix, "backbone"));
  keypoint_conv.collect(list, nn::join_name(prefix, "pool.nets"));
  spatial_softmax.collect(list, nn::join_name(prefix, "pool"));
  linear.collect(list, nn::join_name(prefix, "linear"));
}

template <typename T>
void GlobalEnc<T>::forward(const Tensor<T>& images, Tensor<T>& g) {
  const int N = images.dim(0);
  const Stopwatch sw;
  backbone.forward(images, fmap_);
  backbone_seconds += sw.seconds();
  keypoint_conv.forward(fmap_, kmap_);
  spatial_softmax.forward(kmap_, kp_);
  nn::reshape(kp_, {N, 2 * kNumKp});
  linear.forward(kp_, g);
}

template <typename T>
void GlobalEnc<T>::backward(const Tensor<T>& dg) {
  const int N = kp_.dim(0);
  linear.backward(dg, &g_kp_);
  nn::reshape(g_kp_, {N, kNumKp, 2});
  spatial_softmax.backward(g_kp_, g_kmap_);
  keypoint_conv.backward(g_kmap_, &g_fmap_);
  const Stopwatch sw;
  backbone.backward(g_fmap_);
  backbone_seconds += sw.seconds();
}

template class GlobalEnc<float>;
template class GlobalEnc<double>;

}  // namespace dpga::policy
