#include "policy/dpga_model.h"

#include <cmath>

#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

template <typename T>
DpgaNet<T>::DpgaNet(const PolicyConfig& cfg, Variant variant, uint64_t init_seed)
    : Base(cfg, variant),
      coord_(variant == Variant::kCoord),
      routing_(variant != Variant::kNoRouting),
      supervised_(variant != Variant::kNoAttnSup),
      K_(cfg.attention.keypoints_per_camera) {
  require(variant_uses_keypoints(variant), "DpgaNet: variant '" + variant_name(variant) + "' has no keypoints");
  zw_ = coord_ ? 2 : E_;
  dg_ = cfg.obs_horizon * (C_ * K_ * zw_ + cfg.state_dim);
  this->build(init_seed);
  inv_.resize(C_);
  for (auto* v : {&img_, &f_, &p_, &pgt_, &zgt_, &df_, &dp_, &dzgt_}) v->resize(C_);
  valid_.resize(C_);
  route_.resize(C_);
}

template <typename T>
LossTerms DpgaNet<T>::run(const Batch& batch, const StepNoise& noise, bool backward) {
  check_batch(cfg_, batch, true);
  check_noise(cfg_, batch, noise, routing_);
  const int B = batch.B, To = cfg_.obs_horizon, N = B * To, H = cfg_.image_height, W = cfg_.image_width;
  const int Ds = cfg_.state_dim, step_w = C_ * K_ * zw_ + Ds;
  const size_t img_n = static_cast<size_t>(3) * H * W;
  const bool use_routes = routing_ && !noise.route_override.empty();

  // ---- encoders, keypoint targets, losses -----------------------------------------------
  Stopwatch sw_enc;
  double backbone0 = 0;
  for (auto& e : enc_) backbone0 += e.backbone_seconds;
  double kp_sum = 0, feat_sum = 0;
  int n_valid = 0;
  for (int c = 0; c < C_; ++c) {
    Tensor<T>& img = img_[c];
    img.resize({N, 3, H, W});
    for (int n = 0; n < N; ++n) {
      const float* src = batch.images.data() + (static_cast<size_t>(n) * C_ + c) * img_n;
      std::copy(src, src + img_n, img.ptr() + n * img_n);
    }
    enc_[c].seed_dropout(noise.dropout_seed, c);
    enc_[c].forward(img, f_[c], p_[c]);
    pgt_[c].resize({N, K_, 2});
    valid_[c].resize(static_cast<size_t>(N) * K_);
    route_[c].resize(static_cast<size_t>(N) * K_);
    for (int n = 0; n < N; ++n)
      for (int k = 0; k < K_; ++k) {
        const size_t src = (static_cast<size_t>(n) * C_ + c) * K_ + k, dst = static_cast<size_t>(n) * K_ + k;
        pgt_[c][2 * dst] = batch.keypoints[2 * src];
        pgt_[c][2 * dst + 1] = batch.keypoints[2 * src + 1];
        valid_[c][dst] = batch.kp_valid[src] > 0.5f;
        route_[c][dst] = use_routes && valid_[c][dst] && noise.route_override[src] != 0;
      }
    inv_[c].forward(enc_[c].head.weight, enc_[c].head.bias, pgt_[c], zgt_[c]);
    for (int i = 0; i < N * K_; ++i) {
      if (!valid_[c][i]) continue;
      ++n_valid;
      for (int d = 0; d < 2; ++d) {
        const double e = double(p_[c][2 * i + d]) - pgt_[c][2 * i + d];
        kp_sum += e * e;
      }
      const T* f = f_[c].ptr() + static_cast<size_t>(i) * E_;
      const T* z = zgt_[c].ptr() + static_cast<size_t>(i) * E_;
      for (int j = 0; j < E_; ++j) {
        const double e = double(f[j]) - z[j];
        feat_sum += e * e;
      }
    }
  }
  LossTerms L;
  if (supervised_ && n_valid > 0) {
    L.kp = kp_sum / n_valid;
    L.feat = feat_sum / n_valid;
  }

  // ---- routed conditioning ----------------------------------------------------------------
  cond_.resize({B, dg_});
  for (int b = 0; b < B; ++b)
    for (int o = 0; o < To; ++o) {
      const int n = b * To + o;
      T* dst = cond_.ptr() + static_cast<size_t>(b) * dg_ + o * step_w;
      for (int c = 0; c < C_; ++c)
        for (int k = 0; k < K_; ++k) {
          const size_t i = static_cast<size_t>(n) * K_ + k;
          const T* z = coord_ ? (route_[c][i] ? pgt_[c].ptr() + 2 * i : p_[c].ptr() + 2 * i)
                              : (route_[c][i] ? zgt_[c].ptr() + i * E_ : f_[c].ptr() + i * E_);
          std::copy(z, z + zw_, dst + (c * K_ + k) * zw_);
        }
      const float* s = batch.state.data() + static_cast<size_t>(n) * Ds;
      std::copy(s, s + Ds, dst + C_ * K_ * zw_);
    }
  double enc_s = sw_enc.seconds();
  const Stopwatch sw_unet;
  L.diff = head_.forward(batch, noise, cond_);
  times_.unet_s += sw_unet.seconds();
  // Backbone time is measured inside AttnEnc; the rest of the encoder side is "transformer".
  auto account = [&](double enc_seconds) {
    double backbone = -backbone0;
    for (auto& e : enc_) backbone += e.backbone_seconds;
    times_.backbone_s += backbone;
    times_.transformer_s += enc_seconds - backbone;
  };
  const double w_kp = supervised_ ? cfg_.loss.w_kp : 0.0, w_feat = supervised_ ? cfg_.loss.w_feat : 0.0;
  L.total = cfg_.loss.w_diff * L.diff + w_kp * L.kp + w_feat * L.feat;
  if (!backward) {
    account(enc_s);
    return L;
  }

  // ---- backward ---------------------------------------------------------------------------
  const Stopwatch sw_unet_b;
  head_.backward(cfg_.loss.w_diff, dcond_);
  times_.unet_s += sw_unet_b.seconds();
  const Stopwatch sw_enc_b;
  const double gk = n_valid > 0 ? 2.0 * w_kp / n_valid : 0.0, gf = n_valid > 0 ? 2.0 * w_feat / n_valid : 0.0;
  for (int c = 0; c < C_; ++c) {
    df_[c].zeros_like(f_[c]);
    dp_[c].zeros_like(p_[c]);
    dzgt_[c].zeros_like(zgt_[c]);
    for (int b = 0; b < B; ++b)
      for (int o = 0; o < To; ++o) {
        const int n = b * To + o;
        const T* g = dcond_.ptr() + static_cast<size_t>(b) * dg_ + o * step_w;
        for (int k = 0; k < K_; ++k) {
          const size_t i = static_cast<size_t>(n) * K_ + k;
          const T* gz = g + (c * K_ + k) * zw_;
          T* dst = nullptr;  // p_gt on coord's override path is a constant
          if (coord_) {
            if (!route_[c][i]) dst = dp_[c].ptr() + 2 * i;
          } else {
            dst = (route_[c][i] ? dzgt_[c].ptr() : df_[c].ptr()) + i * E_;
          }
          if (dst)
            for (int j = 0; j < zw_; ++j) dst[j] += gz[j];
        }
      }
    for (int i = 0; i < N * K_; ++i) {
      if (!valid_[c][i]) continue;
      for (int d = 0; d < 2; ++d)
        dp_[c][2 * i + d] += static_cast<T>(gk * (double(p_[c][2 * i + d]) - pgt_[c][2 * i + d]));
      for (int j = 0; j < E_; ++j) {
        const size_t q = static_cast<size_t>(i) * E_ + j;
        const T g = static_cast<T>(gf * (double(f_[c][q]) - zgt_[c][q]));
        df_[c][q] += g;
        dzgt_[c][q] -= g;
      }
    }
    inv_[c].backward(dzgt_[c], nullptr);
    enc_[c].backward(&df_[c], &dp_[c]);
  }
  account(enc_s + sw_enc_b.seconds());
  return L;
}

template <typename T>
void DpgaNet<T>::encode_frame(const float* images, FrameEncoding& out) {
  const bool was_training = training_;
  set_training(false);
  const int H = cfg_.image_height, W = cfg_.image_width;
  const size_t img_n = static_cast<size_t>(3) * H * W;
  out.features.resize(static_cast<size_t>(C_) * K_ * E_);
  out.keypoints.resize(static_cast<size_t>(C_) * K_ * 2);
  img1_.resize({1, 3, H, W});
  for (int c = 0; c < C_; ++c) {
    for (size_t i = 0; i < img_n; ++i) {
      const float v = images[c * img_n + i];
      if (!std::isfinite(v)) throw Error("encode_frame: image holds a non-finite value");
      img1_[i] = v;
    }
    enc_[c].forward(img1_, f1_, p1_);
    for (int i = 0; i < K_ * E_; ++i) out.features[static_cast<size_t>(c) * K_ * E_ + i] = static_cast<float>(f1_[i]);
    for (int i = 0; i < K_ * 2; ++i) out.keypoints[static_cast<size_t>(c) * K_ * 2 + i] = static_cast<float>(p1_[i]);
  }
  set_training(was_training);
}

template <typename T>
void DpgaNet<T>::condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                           float* cond) {
  const int To = cfg_.obs_horizon, Ds = cfg_.state_dim, step_w = C_ * K_ * zw_ + Ds;
  for (int o = 0; o < To; ++o) {
    const FrameEncoding& fr = frames[o];
    require(fr.features.size() == static_cast<size_t>(C_) * K_ * E_ && fr.keypoints.size() == static_cast<size_t>(C_) * K_ * 2,
            "condition: frame encoding does not match the model");
    const FrameOverride* ov = overrides ? &overrides[o] : nullptr;
    const bool any = ov && !ov->mask.empty();
    if (any)
      require(ov->mask.size() == static_cast<size_t>(C_) * K_ && ov->keypoints.size() == static_cast<size_t>(C_) * K_ * 2,
              "condition: override must be keypoints [C, K, 2] and mask [C, K]");
    float* dst = cond + static_cast<size_t>(o) * step_w;
    for (int c = 0; c < C_; ++c) {
      if (any && !coord_) {
        // The same arithmetic as the training override path (CoordInverse).
        pov_.resize({K_, 2});
        for (int i = 0; i < 2 * K_; ++i) {
          const float v = ov->keypoints[static_cast<size_t>(c) * K_ * 2 + i];
          if (!std::isfinite(v)) throw Error("condition: override keypoint is not finite");
          pov_[i] = v;
        }
        inv1_.forward(enc_[c].head.weight, enc_[c].head.bias, pov_, zov_);
      }
      for (int k = 0; k < K_; ++k) {
        const size_t ck = static_cast<size_t>(c) * K_ + k;
        float* z = dst + ck * zw_;
        if (any && ov->mask[ck]) {
          if (coord_) {
            z[0] = ov->keypoints[2 * ck];
            z[1] = ov->keypoints[2 * ck + 1];
          } else {
            for (int j = 0; j < E_; ++j) z[j] = static_cast<float>(zov_[static_cast<size_t>(k) * E_ + j]);
          }
        } else if (coord_) {
          z[0] = fr.keypoints[2 * ck];
          z[1] = fr.keypoints[2 * ck + 1];
        } else {
          std::copy(fr.features.data() + ck * E_, fr.features.data() + (ck + 1) * E_, z);
        }
      }
    }
    std::copy(state + static_cast<size_t>(o) * Ds, state + static_cast<size_t>(o + 1) * Ds, dst + C_ * K_ * zw_);
  }
}

template class DpgaNet<float>;
template class DpgaNet<double>;

}  // namespace dpga::policy
