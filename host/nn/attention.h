#pragma once
// Multi-head attention as PyTorch nn.MultiheadAttention(E, heads, batch_first=True), with
// separate q/k/v/out projections (PyTorch's packed in_proj split in three), no masks, no
// attention dropout. Self-attention: pass the same tensor (or x + pos for q, k) and sum the
// input gradients of the uses (contract: input gradients are assigned per input).
//
// Shapes:   q_in [B, Lq, E], k_in [B, Lk, E], v_in [B, Lk, E] -> y [B, Lq, E]
//           heads H, head dim D = E / H;  weights [E, E], biases [E]
//   Q = q_in Wq^T + bq, K = k_in Wk^T + bk, V = v_in Wv^T + bv
//   P[b,h] = softmax(Q_h K_h^T / sqrt(D)) [Lq, Lk];  O_h = P V_h;  y = O Wo^T + bo
// Cache:    Q, K, V, P, O (layer-owned); the projections cache pointers to q_in, k_in, v_in.
// Backward: dq, dk, dv assigned (each may be nullptr); all projection grads accumulated.
// Init:     q/k/v weights xavier_uniform with PyTorch's packed fan (E, 3E), biases 0;
//           out_proj kaiming_uniform(a = sqrt(5)) weight, bias 0.
#include "nn/layer.h"
#include "nn/linear.h"
#include "nn/rng.h"

namespace dpga::nn {

template <typename T>
class MultiheadAttention {
 public:
  MultiheadAttention() = default;
  MultiheadAttention(int embed_dim, int heads, Rng& rng);

  void forward(const Tensor<T>& q_in, const Tensor<T>& k_in, const Tensor<T>& v_in, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>* dq, Tensor<T>* dk, Tensor<T>* dv);
  void collect(ParamList<T>& list, const std::string& prefix);
  // Attention probabilities of the last forward, [B, H, Lq, Lk].
  const Tensor<T>& probabilities() const { return P_; }

  Linear<T> q_proj, k_proj, v_proj, out_proj;

 private:
  int E_ = 0, H_ = 0, D_ = 0;
  Tensor<T> Q_, K_, V_, P_, O_, dO_, dQ_, dK_, dV_, dP_;
};

}  // namespace dpga::nn
