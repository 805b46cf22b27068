#pragma once
// AttnEnc: the visual attention encoder of DP-GA (paper §III-B, fig. 2B), DETR-style.
//
//   image [N, 3, H, W] -> ResNetBackbone (widths = backbone.stage_widths) -> [N, Cb, h, w]
//   -> input_proj (1x1 Conv2d Cb -> E) -> tokens src [N, L = h*w, E]  (+ 2D sine pos [L, E])
//   -> encoder_layers x DetrEncoderLayer -> memory [N, L, E]
//   -> decoder_layers x DetrDecoderLayer on K learnable queries (query_embed [K, E] = query_pos,
//      tgt starts at 0) -> decoder norm (DETR's final LayerNorm) -> features f [N, K, E]
//   -> coordinate head p = A f + b (head.weight = A [2, E], head.bias = b [2]) -> p [N, K, 2]
//
// One AttnEnc per camera, with its own weights (the paper's "for each camera image, a visual
// attention encoder"). Follows the nn layer contract: forward caches pointers to the image,
// backward accumulates parameter gradients; the image gets no gradient.
#include <vector>

#include "nn/conv2d.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "nn/resnet.h"
#include "policy/config.h"
#include "policy/detr.h"

namespace dpga::policy {

template <typename T>
class AttnEnc {
 public:
  AttnEnc() = default;
  AttnEnc(const PolicyConfig& cfg, nn::Rng& rng);

  // f [N, K, E], p [N, K, 2] (unit coordinates in the head's training target space).
  void forward(const nn::Tensor<T>& images, nn::Tensor<T>& f, nn::Tensor<T>& p);
  // df [N, K, E] and dp [N, K, 2]: gradients of the loss w.r.t. both outputs (either may be
  // nullptr = zero). Parameter gradients accumulated.
  void backward(const nn::Tensor<T>* df, const nn::Tensor<T>* dp);
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  void set_training(bool on);
  // Re-seeds every dropout layer from one seed (the trainer's per-step StepNoise.dropout_seed).
  void seed_dropout(uint64_t seed, uint64_t stream);

  // Wall time spent in the backbone (forward + backward), accumulated; the caller resets it.
  double backbone_seconds = 0;

  int keypoints() const { return K_; }
  int d_model() const { return E_; }
  int tokens() const { return h_ * w_; }
  // Attention probabilities of the last decoder layer's cross-attention [N, heads, K, L].
  const nn::Tensor<T>& last_cross_attention() const { return decoder.back().cross_attn.probabilities(); }

  nn::ResNetBackbone<T> backbone;
  nn::Conv2d<T> input_proj;
  std::vector<DetrEncoderLayer<T>> encoder;
  std::vector<DetrDecoderLayer<T>> decoder;
  nn::LayerNorm<T> decoder_norm;
  nn::Parameter<T> query_embed;  // [K, E]
  nn::Linear<T> head;            // A = head.weight [2, E], b = head.bias [2]

 private:
  int K_ = 0, E_ = 0, h_ = 0, w_ = 0;
  nn::Tensor<T> pos_one_;  // [L, E]
  // Activations (fwd) and their gradients (bwd).
  nn::Tensor<T> fmap_, proj_, src_, pos_, qpos_, tgt0_, mem_pos_;
  std::vector<nn::Tensor<T>> enc_out_, dec_out_;
  nn::Tensor<T> g_f_, g_dec_, g_tgt_a_, g_tgt_b_, g_qpos_, g_mem_, g_mem2_, g_proj_, g_fmap_;
};

}  // namespace dpga::policy
