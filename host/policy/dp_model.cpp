#include "policy/dp_model.h"

#include <cmath>

#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

template <typename T>
DpNet<T>::DpNet(const PolicyConfig& cfg, Variant variant, uint64_t init_seed)
    : Base(cfg, variant) {
  require(!variant_uses_keypoints(variant), "DpNet: variant '" + variant_name(variant) + "' needs DpgaNet");
  dg_ = cfg.obs_horizon * (C_ * E_ + cfg.state_dim);
  this->build(init_seed);
  img_.resize(C_);
  g_.resize(C_);
  dg_cam_.resize(C_);
}

template <typename T>
LossTerms DpNet<T>::run(const Batch& batch, const StepNoise& noise, bool backward) {
  check_batch(cfg_, batch, false);
  check_noise(cfg_, batch, noise, false);
  const int B = batch.B, To = cfg_.obs_horizon, N = B * To, H = cfg_.image_height, W = cfg_.image_width;
  const int Ds = cfg_.state_dim, step_w = C_ * E_ + Ds;
  const size_t img_n = static_cast<size_t>(3) * H * W;
  const Stopwatch sw_enc;
  double backbone0 = 0;
  for (auto& e : enc_) backbone0 += e.backbone_seconds;
  for (int c = 0; c < C_; ++c) {
    img_[c].resize({N, 3, H, W});
    for (int n = 0; n < N; ++n) {
      const float* src = batch.images.data() + (static_cast<size_t>(n) * C_ + c) * img_n;
      std::copy(src, src + img_n, img_[c].ptr() + n * img_n);
    }
    enc_[c].forward(img_[c], g_[c]);
  }
  cond_.resize({B, dg_});
  for (int n = 0; n < N; ++n) {
    T* dst = cond_.ptr() + static_cast<size_t>(n / To) * dg_ + (n % To) * step_w;
    for (int c = 0; c < C_; ++c) std::copy(g_[c].ptr() + static_cast<size_t>(n) * E_, g_[c].ptr() + (n + 1) * E_, dst + c * E_);
    const float* s = batch.state.data() + static_cast<size_t>(n) * Ds;
    std::copy(s, s + Ds, dst + C_ * E_);
  }
  LossTerms L;
  const double enc_s = sw_enc.seconds();
  const Stopwatch sw_unet;
  L.diff = head_.forward(batch, noise, cond_);
  L.total = cfg_.loss.w_diff * L.diff;
  times_.unet_s += sw_unet.seconds();
  auto account = [&](double enc_seconds) {
    double backbone = -backbone0;
    for (auto& e : enc_) backbone += e.backbone_seconds;
    times_.backbone_s += backbone;
    times_.transformer_s += enc_seconds - backbone;  // 1x1 conv, spatial softmax, linear
  };
  if (!backward) {
    account(enc_s);
    return L;
  }
  const Stopwatch sw_unet_b;
  head_.backward(cfg_.loss.w_diff, dcond_);
  times_.unet_s += sw_unet_b.seconds();
  const Stopwatch sw_enc_b;
  for (int c = 0; c < C_; ++c) {
    dg_cam_[c].resize({N, E_});
    for (int n = 0; n < N; ++n) {
      const T* src = dcond_.ptr() + static_cast<size_t>(n / To) * dg_ + (n % To) * step_w + c * E_;
      std::copy(src, src + E_, dg_cam_[c].ptr() + static_cast<size_t>(n) * E_);
    }
    enc_[c].backward(dg_cam_[c]);
  }
  account(enc_s + sw_enc_b.seconds());
  return L;
}

template <typename T>
void DpNet<T>::encode_frame(const float* images, FrameEncoding& out) {
  const bool was_training = training_;
  set_training(false);
  const int H = cfg_.image_height, W = cfg_.image_width;
  const size_t img_n = static_cast<size_t>(3) * H * W;
  out.features.resize(static_cast<size_t>(C_) * E_);
  out.keypoints.clear();
  img1_.resize({1, 3, H, W});
  for (int c = 0; c < C_; ++c) {
    for (size_t i = 0; i < img_n; ++i) {
      const float v = images[c * img_n + i];
      if (!std::isfinite(v)) throw Error("encode_frame: image holds a non-finite value");
      img1_[i] = v;
    }
    enc_[c].forward(img1_, g1_);
    for (int i = 0; i < E_; ++i) out.features[static_cast<size_t>(c) * E_ + i] = static_cast<float>(g1_[i]);
  }
  set_training(was_training);
}

template <typename T>
void DpNet<T>::condition(const FrameEncoding* frames, const float* state, const FrameOverride*, float* cond) {
  const int To = cfg_.obs_horizon, Ds = cfg_.state_dim, step_w = C_ * E_ + Ds;
  for (int o = 0; o < To; ++o) {
    require(frames[o].features.size() == static_cast<size_t>(C_) * E_, "condition: frame encoding does not match the model");
    float* dst = cond + static_cast<size_t>(o) * step_w;
    std::copy(frames[o].features.begin(), frames[o].features.end(), dst);
    std::copy(state + static_cast<size_t>(o) * Ds, state + static_cast<size_t>(o + 1) * Ds, dst + C_ * E_);
  }
}

template class DpNet<float>;
template class DpNet<double>;

}  // namespace dpga::policy
