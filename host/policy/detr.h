#pragma once
// DETR's post-norm transformer layers (Carion et al. 2020, models/transformer.py with
// normalize_before=False, activation relu), built on host/nn and following its layer contract
// (nn/layer.h): forward caches pointers to its inputs, input gradients are assigned (except
// where a signature says "accumulated"), parameter gradients are accumulated.
//
// Shapes (N images, L memory tokens, Q queries, E = d_model, F = ffn_dim):
//   encoder:  src [N, L, E], pos [N, L, E] -> out [N, L, E]
//   decoder:  tgt [N, Q, E], query_pos [N, Q, E], memory [N, L, E], memory_pos = memory + pos
//             -> out [N, Q, E]
// Positional embeddings are added to queries and keys, never to values (as DETR).
#include <cstdint>
#include <functional>
#include <vector>

#include "nn/activation.h"
#include "nn/attention.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "nn/rng.h"

namespace dpga::policy {

// Linear(E, F) -> ReLU -> Dropout -> Linear(F, E): the feed-forward half of both layers.
template <typename T>
class FeedForward {
 public:
  FeedForward() = default;
  FeedForward(int d_model, int ffn_dim, double dropout, nn::Rng& rng);
  void forward(const nn::Tensor<T>& x, nn::Tensor<T>& y);
  void backward(const nn::Tensor<T>& dy, nn::Tensor<T>& dx);
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  void set_training(bool on) { dropout.set_training(on); }

  nn::Linear<T> linear1, linear2;
  nn::Dropout<T> dropout;

 private:
  nn::ReLU<T> relu_;
  nn::Tensor<T> h1_, h1r_, h1d_, g_h1d_, g_h1r_, g_h1_;
};

// x = norm1(src + drop1(self_attn(q = k = src + pos, v = src)))
// y = norm2(x + drop2(ffn(x)))
template <typename T>
class DetrEncoderLayer {
 public:
  DetrEncoderLayer() = default;
  DetrEncoderLayer(int d_model, int heads, int ffn_dim, double dropout, nn::Rng& rng);
  void forward(const nn::Tensor<T>& src, const nn::Tensor<T>& pos, nn::Tensor<T>& y);
  // dsrc assigned.
  void backward(const nn::Tensor<T>& dy, nn::Tensor<T>& dsrc);
  // After backward: dpos += the gradient w.r.t. pos (q and k are src + pos); for a learned
  // positional embedding (ACT's), which DETR's constant sine embedding does not need.
  void accumulate_pos_grad(nn::Tensor<T>& dpos) const;
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  void set_training(bool on);
  // Re-seeds the three dropout layers (one training step's randomness).
  void seed_dropout(const nn::Rng& base);

  nn::MultiheadAttention<T> self_attn;
  FeedForward<T> ffn;
  nn::LayerNorm<T> norm1, norm2;
  nn::Dropout<T> dropout1, dropout2;

 private:
  nn::Tensor<T> qk_, sa_, sad_, s1_, n1_, ff_, ffd_, s2_;
  nn::Tensor<T> g_s2_, g_ffd_, g_ff_, g_n1_, g_s1_, g_sa_, g_q_, g_k_, g_v_;
};

// x1 = norm1(tgt + drop1(self_attn(q = k = tgt + query_pos, v = tgt)))
// x2 = norm2(x1 + drop2(cross_attn(q = x1 + query_pos, k = memory_pos, v = memory)))
// y  = norm3(x2 + drop3(ffn(x2)))
template <typename T>
class DetrDecoderLayer {
 public:
  DetrDecoderLayer() = default;
  DetrDecoderLayer(int d_model, int heads, int ffn_dim, double dropout, nn::Rng& rng);
  void forward(const nn::Tensor<T>& tgt, const nn::Tensor<T>& query_pos, const nn::Tensor<T>& memory,
               const nn::Tensor<T>& memory_pos, nn::Tensor<T>& y);
  // dtgt assigned (nullptr skips it: the first layer's tgt is the constant 0);
  // dquery_pos and dmemory ACCUMULATED (every decoder layer reads both; dmemory also receives
  // the gradient through memory_pos, since pos is constant).
  void backward(const nn::Tensor<T>& dy, nn::Tensor<T>* dtgt, nn::Tensor<T>& dquery_pos, nn::Tensor<T>& dmemory);
  // After backward: the gradient w.r.t. memory_pos (the cross-attention's keys), already part of
  // dmemory; a learned positional embedding inside memory_pos takes it too (ACT's).
  const nn::Tensor<T>& memory_pos_grad() const { return g_mk_; }
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  void set_training(bool on);
  void seed_dropout(const nn::Rng& base);

  nn::MultiheadAttention<T> self_attn, cross_attn;
  FeedForward<T> ffn;
  nn::LayerNorm<T> norm1, norm2, norm3;
  nn::Dropout<T> dropout1, dropout2, dropout3;

 private:
  nn::Tensor<T> qk_, sa_, sad_, s1_, n1_, cq_, ca_, cad_, s2_, n2_, ff_, ffd_, s3_;
  nn::Tensor<T> g_s3_, g_ffd_, g_ff_, g_n2_, g_s2_, g_ca_, g_cq_, g_mk_, g_mv_, g_n1_, g_s1_, g_sa_, g_q_, g_k_,
      g_v_;
};

// The layer stacks, as AttnEnc and ActNet run them. `outs` holds one output per layer (the caller
// sizes it once); forward returns the stack's output (its input for an empty stack).
template <typename T>
const nn::Tensor<T>& encoder_stack_forward(std::vector<DetrEncoderLayer<T>>& layers, const nn::Tensor<T>& src,
                                           const nn::Tensor<T>& pos, std::vector<nn::Tensor<T>>& outs);
template <typename T>
const nn::Tensor<T>& decoder_stack_forward(std::vector<DetrDecoderLayer<T>>& layers, const nn::Tensor<T>& tgt,
                                           const nn::Tensor<T>& query_pos, const nn::Tensor<T>& memory,
                                           const nn::Tensor<T>& memory_pos, std::vector<nn::Tensor<T>>& outs);
// Backward, last layer first; `after_layer(i)` (optional) runs after layer i's backward, where a
// learned positional embedding reads its gradient (accumulate_pos_grad / memory_pos_grad).
// Encoder: dy is consumed; the gradient of the stack's input is returned, in dy or in spare.
template <typename T>
nn::Tensor<T>& encoder_stack_backward(std::vector<DetrEncoderLayer<T>>& layers, nn::Tensor<T>& dy, nn::Tensor<T>& spare,
                                      const std::function<void(size_t)>& after_layer = {});
// Decoder whose first tgt is a constant (the zero queries): no tgt gradient; dquery_pos and
// dmemory accumulated; a and b are scratch.
template <typename T>
void decoder_stack_backward(std::vector<DetrDecoderLayer<T>>& layers, const nn::Tensor<T>& dy, nn::Tensor<T>& a,
                            nn::Tensor<T>& b, nn::Tensor<T>& dquery_pos, nn::Tensor<T>& dmemory,
                            const std::function<void(size_t)>& after_layer = {});

}  // namespace dpga::policy
