#include "policy/detr.h"

#include "nn/ops.h"
#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

// ============================== FeedForward ================================================
template <typename T>
FeedForward<T>::FeedForward(int d_model, int ffn_dim, double p, nn::Rng& rng)
    : linear1(d_model, ffn_dim, true, rng), linear2(ffn_dim, d_model, true, rng), dropout(p, 0) {}

template <typename T>
void FeedForward<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  linear1.collect(list, nn::join_name(prefix, "linear1"));
  linear2.collect(list, nn::join_name(prefix, "linear2"));
}

// x -> linear1 -> h1 -> relu -> h1r -> dropout -> h1d -> linear2 -> y
template <typename T>
void FeedForward<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  linear1.forward(x, h1_);
  relu_.forward(h1_, h1r_);
  dropout.forward(h1r_, h1d_);
  linear2.forward(h1d_, y);
}

template <typename T>
void FeedForward<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  linear2.backward(dy, &g_h1d_);
  dropout.backward(g_h1d_, g_h1r_);
  relu_.backward(g_h1r_, g_h1_);
  linear1.backward(g_h1_, &dx);
}

// ============================== DetrEncoderLayer ===========================================
template <typename T>
DetrEncoderLayer<T>::DetrEncoderLayer(int d_model, int heads, int ffn_dim, double p, nn::Rng& rng)
    : self_attn(d_model, heads, rng),
      ffn(d_model, ffn_dim, p, rng),
      norm1(d_model),
      norm2(d_model),
      dropout1(p, 0),
      dropout2(p, 0) {}

template <typename T>
void DetrEncoderLayer<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  self_attn.collect(list, nn::join_name(prefix, "self_attn"));
  ffn.collect(list, prefix);  // DETR names linear1/linear2 directly under the layer
  norm1.collect(list, nn::join_name(prefix, "norm1"));
  norm2.collect(list, nn::join_name(prefix, "norm2"));
}

template <typename T>
void DetrEncoderLayer<T>::set_training(bool on) {
  ffn.set_training(on);
  dropout1.set_training(on);
  dropout2.set_training(on);
}

template <typename T>
void DetrEncoderLayer<T>::seed_dropout(const nn::Rng& base) {
  dropout1.rng() = base.split(1);
  dropout2.rng() = base.split(2);
  ffn.dropout.rng() = base.split(3);
}

template <typename T>
void DetrEncoderLayer<T>::forward(const Tensor<T>& src, const Tensor<T>& pos, Tensor<T>& y) {
  nn::add(src, pos, qk_);
  self_attn.forward(qk_, qk_, src, sa_);
  dropout1.forward(sa_, sad_);
  nn::add(src, sad_, s1_);
  norm1.forward(s1_, n1_);
  ffn.forward(n1_, ff_);
  dropout2.forward(ff_, ffd_);
  nn::add(n1_, ffd_, s2_);
  norm2.forward(s2_, y);
}

template <typename T>
void DetrEncoderLayer<T>::backward(const Tensor<T>& dy, Tensor<T>& dsrc) {
  norm2.backward(dy, g_s2_);
  dropout2.backward(g_s2_, g_ffd_);
  ffn.backward(g_ffd_, g_n1_);
  nn::add_into(g_n1_, g_s2_);  // residual
  norm1.backward(g_n1_, g_s1_);
  dropout1.backward(g_s1_, g_sa_);
  self_attn.backward(g_sa_, &g_q_, &g_k_, &g_v_);
  dsrc.resize(g_s1_.shape);
  const size_t n = dsrc.size();
  for (size_t i = 0; i < n; ++i) dsrc[i] = g_s1_[i] + g_q_[i] + g_k_[i] + g_v_[i];
}

template <typename T>
void DetrEncoderLayer<T>::accumulate_pos_grad(Tensor<T>& dpos) const {
  require(dpos.size() == g_q_.size(), "DetrEncoderLayer: dpos " + nn::shape_str(dpos.shape) + " does not match the layer");
  for (size_t i = 0; i < g_q_.size(); ++i) dpos[i] += g_q_[i] + g_k_[i];
}

// ============================== DetrDecoderLayer ===========================================
template <typename T>
DetrDecoderLayer<T>::DetrDecoderLayer(int d_model, int heads, int ffn_dim, double p, nn::Rng& rng)
    : self_attn(d_model, heads, rng),
      cross_attn(d_model, heads, rng),
      ffn(d_model, ffn_dim, p, rng),
      norm1(d_model),
      norm2(d_model),
      norm3(d_model),
      dropout1(p, 0),
      dropout2(p, 0),
      dropout3(p, 0) {}

template <typename T>
void DetrDecoderLayer<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  self_attn.collect(list, nn::join_name(prefix, "self_attn"));
  cross_attn.collect(list, nn::join_name(prefix, "multihead_attn"));
  ffn.collect(list, prefix);
  norm1.collect(list, nn::join_name(prefix, "norm1"));
  norm2.collect(list, nn::join_name(prefix, "norm2"));
  norm3.collect(list, nn::join_name(prefix, "norm3"));
}

template <typename T>
void DetrDecoderLayer<T>::set_training(bool on) {
  ffn.set_training(on);
  dropout1.set_training(on);
  dropout2.set_training(on);
  dropout3.set_training(on);
}

template <typename T>
void DetrDecoderLayer<T>::seed_dropout(const nn::Rng& base) {
  dropout1.rng() = base.split(1);
  dropout2.rng() = base.split(2);
  dropout3.rng() = base.split(3);
  ffn.dropout.rng() = base.split(4);
}

template <typename T>
void DetrDecoderLayer<T>::forward(const Tensor<T>& tgt, const Tensor<T>& query_pos, const Tensor<T>& memory,
                                  const Tensor<T>& memory_pos, Tensor<T>& y) {
  nn::add(tgt, query_pos, qk_);
  self_attn.forward(qk_, qk_, tgt, sa_);
  dropout1.forward(sa_, sad_);
  nn::add(tgt, sad_, s1_);
  norm1.forward(s1_, n1_);
  nn::add(n1_, query_pos, cq_);
  cross_attn.forward(cq_, memory_pos, memory, ca_);
  dropout2.forward(ca_, cad_);
  nn::add(n1_, cad_, s2_);
  norm2.forward(s2_, n2_);
  ffn.forward(n2_, ff_);
  dropout3.forward(ff_, ffd_);
  nn::add(n2_, ffd_, s3_);
  norm3.forward(s3_, y);
}

template <typename T>
void DetrDecoderLayer<T>::backward(const Tensor<T>& dy, Tensor<T>* dtgt, Tensor<T>& dquery_pos, Tensor<T>& dmemory) {
  norm3.backward(dy, g_s3_);
  dropout3.backward(g_s3_, g_ffd_);
  ffn.backward(g_ffd_, g_n2_);
  nn::add_into(g_n2_, g_s3_);
  norm2.backward(g_n2_, g_s2_);
  dropout2.backward(g_s2_, g_ca_);
  cross_attn.backward(g_ca_, &g_cq_, &g_mk_, &g_mv_);
  nn::add_into(dmemory, g_mk_);
  nn::add_into(dmemory, g_mv_);
  nn::add_into(dquery_pos, g_cq_);
  nn::add(g_s2_, g_cq_, g_n1_);  // residual + cross-attention query
  norm1.backward(g_n1_, g_s1_);
  dropout1.backward(g_s1_, g_sa_);
  // The self-attention's query and key are tgt + query_pos: both receive dq + dk.
  self_attn.backward(g_sa_, &g_q_, &g_k_, dtgt ? &g_v_ : nullptr);
  const size_t n = g_q_.size();
  for (size_t i = 0; i < n; ++i) dquery_pos[i] += g_q_[i] + g_k_[i];
  if (dtgt) {
    dtgt->resize(g_s1_.shape);
    for (size_t i = 0; i < n; ++i) (*dtgt)[i] = g_s1_[i] + g_q_[i] + g_k_[i] + g_v_[i];
  }
}

// ============================== Stacks =====================================================
template <typename T>
const Tensor<T>& encoder_stack_forward(std::vector<DetrEncoderLayer<T>>& layers, const Tensor<T>& src,
                                       const Tensor<T>& pos, std::vector<Tensor<T>>& outs) {
  const Tensor<T>* x = &src;
  for (size_t i = 0; i < layers.size(); ++i) {
    layers[i].forward(*x, pos, outs[i]);
    x = &outs[i];
  }
  return *x;
}

template <typename T>
const Tensor<T>& decoder_stack_forward(std::vector<DetrDecoderLayer<T>>& layers, const Tensor<T>& tgt,
                                       const Tensor<T>& query_pos, const Tensor<T>& memory, const Tensor<T>& memory_pos,
                                       std::vector<Tensor<T>>& outs) {
  const Tensor<T>* t = &tgt;
  for (size_t i = 0; i < layers.size(); ++i) {
    layers[i].forward(*t, query_pos, memory, memory_pos, outs[i]);
    t = &outs[i];
  }
  return *t;
}

template <typename T>
Tensor<T>& encoder_stack_backward(std::vector<DetrEncoderLayer<T>>& layers, Tensor<T>& dy, Tensor<T>& spare,
                                  const std::function<void(size_t)>& after_layer) {
  Tensor<T>* g = &dy;
  for (size_t i = layers.size(); i-- > 0;) {
    Tensor<T>* next = (g == &dy) ? &spare : &dy;
    layers[i].backward(*g, *next);
    if (after_layer) after_layer(i);
    g = next;
  }
  return *g;
}

template <typename T>
void decoder_stack_backward(std::vector<DetrDecoderLayer<T>>& layers, const Tensor<T>& dy, Tensor<T>& a, Tensor<T>& b,
                            Tensor<T>& dquery_pos, Tensor<T>& dmemory, const std::function<void(size_t)>& after_layer) {
  const Tensor<T>* g = &dy;
  for (size_t i = layers.size(); i-- > 0;) {
    Tensor<T>* next = (g == &a) ? &b : &a;
    layers[i].backward(*g, i > 0 ? next : nullptr, dquery_pos, dmemory);
    if (after_layer) after_layer(i);
    g = next;
  }
}

#define DPGA_DETR_STACKS(T)                                                                                          \
  template const Tensor<T>& encoder_stack_forward(std::vector<DetrEncoderLayer<T>>&, const Tensor<T>&,               \
                                                  const Tensor<T>&, std::vector<Tensor<T>>&);                      \
  template const Tensor<T>& decoder_stack_forward(std::vector<DetrDecoderLayer<T>>&, const Tensor<T>&,               \
                                                  const Tensor<T>&, const Tensor<T>&, const Tensor<T>&,            \
                                                  std::vector<Tensor<T>>&);                                        \
  template Tensor<T>& encoder_stack_backward(std::vector<DetrEncoderLayer<T>>&, Tensor<T>&, Tensor<T>&,              \
                                             const std::function<void(size_t)>&);                                  \
  template void decoder_stack_backward(std::vector<DetrDecoderLayer<T>>&, const Tensor<T>&, Tensor<T>&, Tensor<T>&, \
                                       Tensor<T>&, Tensor<T>&, const std::function<void(size_t)>&);
DPGA_DETR_STACKS(float)
DPGA_DETR_STACKS(double)
#undef DPGA_DETR_STACKS

template class FeedForward<float>;
template class FeedForward<double>;
template class DetrEncoderLayer<float>;
template class DetrEncoderLayer<double>;
template class DetrDecoderLayer<float>;
template class DetrDecoderLayer<double>;

}  // namespace dpga::policy
