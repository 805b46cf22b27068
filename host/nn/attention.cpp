#include "nn/attention.h"

#include <algorithm>
#include <cmath>

#include "nn/gemm.h"
#include "nn/init.h"
#include "util/error.h"

namespace dpga::nn {

template <typename T>
MultiheadAttention<T>::MultiheadAttention(int embed_dim, int heads, Rng& rng)
    : q_proj(embed_dim, embed_dim, true, rng),
      k_proj(embed_dim, embed_dim, true, rng),
      v_proj(embed_dim, embed_dim, true, rng),
      out_proj(embed_dim, embed_dim, true, rng),
      E_(embed_dim),
      H_(heads) {
  require(heads > 0 && embed_dim % heads == 0, "MultiheadAttention: embed_dim must be a multiple of heads");
  D_ = E_ / H_;
  for (Linear<T>* l : {&q_proj, &k_proj, &v_proj}) {
    init_xavier_uniform(l->weight, E_, 3 * E_, rng);
    l->bias.value.fill(T(0));
  }
  out_proj.bias.value.fill(T(0));
}

template <typename T>
void MultiheadAttention<T>::collect(ParamList<T>& list, const std::string& prefix) {
  q_proj.collect(list, join_name(prefix, "q_proj"));
  k_proj.collect(list, join_name(prefix, "k_proj"));
  v_proj.collect(list, join_name(prefix, "v_proj"));
  out_proj.collect(list, join_name(prefix, "out_proj"));
}

template <typename T>
void MultiheadAttention<T>::forward(const Tensor<T>& q_in, const Tensor<T>& k_in, const Tensor<T>& v_in,
                                    Tensor<T>& y) {
  require_rank(q_in, 3, "MultiheadAttention query");
  require_rank(k_in, 3, "MultiheadAttention key");
  require(q_in.dim(2) == E_ && k_in.dim(2) == E_ && v_in.same_shape(k_in) && q_in.dim(0) == k_in.dim(0),
          "MultiheadAttention: query " + shape_str(q_in.shape) + ", key " + shape_str(k_in.shape) + ", value " +
              shape_str(v_in.shape) + " do not fit embed_dim " + std::to_string(E_));
  require(&y != &q_in && &y != &k_in && &y != &v_in, "MultiheadAttention: the output must not be an input");
  const int B = q_in.dim(0), Lq = q_in.dim(1), Lk = k_in.dim(1);
  q_proj.forward(q_in, Q_);
  k_proj.forward(k_in, K_);
  v_proj.forward(v_in, V_);
  P_.resize({B, H_, Lq, Lk});
  O_.resize({B, Lq, E_});
  const T scale = static_cast<T>(1.0 / std::sqrt(static_cast<double>(D_)));
#pragma omp parallel for schedule(static)
  for (int bh = 0; bh < B * H_; ++bh) {
    const int b = bh / H_, h = bh % H_;
    const T* q = Q_.ptr() + static_cast<size_t>(b) * Lq * E_ + h * D_;
    const T* k = K_.ptr() + static_cast<size_t>(b) * Lk * E_ + h * D_;
    const T* v = V_.ptr() + static_cast<size_t>(b) * Lk * E_ + h * D_;
    T* p = P_.ptr() + static_cast<size_t>(bh) * Lq * Lk;
    gemm<T>(false, true, Lq, Lk, D_, q, E_, k, E_, p, Lk, false);
    for (int i = 0; i < Lq; ++i) {
      T* row = p + static_cast<size_t>(i) * Lk;
      T m = row[0] * scale;
      for (int j = 0; j < Lk; ++j) m = std::max(m, row[j] * scale);
      T s = 0;
      for (int j = 0; j < Lk; ++j) {
        row[j] = std::exp(row[j] * scale - m);
        s += row[j];
      }
      const T inv = T(1) / s;
      for (int j = 0; j < Lk; ++j) row[j] *= inv;
    }
    gemm<T>(false, false, Lq, D_, Lk, p, Lk, v, E_, O_.ptr() + static_cast<size_t>(b) * Lq * E_ + h * D_, E_, false);
  }
  out_proj.forward(O_, y);
}

// dO = out_proj^T(dy);  per (b, h):  dV_h = P^T dO_h;  dP = dO_h V_h^T;
// dS = P * (dP - rowsum(dP * P));  dQ_h = dS K_h / sqrt(D);  dK_h = dS^T Q_h / sqrt(D)
template <typename T>
void MultiheadAttention<T>::backward(const Tensor<T>& dy, Tensor<T>* dq, Tensor<T>* dk, Tensor<T>* dv) {
  require(dy.same_shape(O_), "MultiheadAttention: dy shape " + shape_str(dy.shape));
  const int B = O_.dim(0), Lq = O_.dim(1), Lk = K_.dim(1);
  out_proj.backward(dy, &dO_);
  dQ_.resize(Q_.shape);
  dK_.resize(K_.shape);
  dV_.resize(V_.shape);
  dP_.resize(P_.shape);
  const T scale = static_cast<T>(1.0 / std::sqrt(static_cast<double>(D_)));
#pragma omp parallel for schedule(static)
  for (int bh = 0; bh < B * H_; ++bh) {
    const int b = bh / H_, h = bh % H_;
    const size_t qo = static_cast<size_t>(b) * Lq * E_ + h * D_, ko = static_cast<size_t>(b) * Lk * E_ + h * D_;
    const T* p = P_.ptr() + static_cast<size_t>(bh) * Lq * Lk;
    T* dp = dP_.ptr() + static_cast<size_t>(bh) * Lq * Lk;
    const T* dO = dO_.ptr() + qo;
    gemm<T>(true, false, Lk, D_, Lq, p, Lk, dO, E_, dV_.ptr() + ko, E_, false);
    gemm<T>(false, true, Lq, Lk, D_, dO, E_, V_.ptr() + ko, E_, dp, Lk, false);
    for (int i = 0; i < Lq; ++i) {
      const T* pr = p + static_cast<size_t>(i) * Lk;
      T* dr = dp + static_cast<size_t>(i) * Lk;
      T s = 0;
      for (int j = 0; j < Lk; ++j) s += dr[j] * pr[j];
      for (int j = 0; j < Lk; ++j) dr[j] = pr[j] * (dr[j] - s) * scale;
    }
    gemm<T>(false, false, Lq, D_, Lk, dp, Lk, K_.ptr() + ko, E_, dQ_.ptr() + qo, E_, false);
    gemm<T>(true, false, Lk, D_, Lq, dp, Lk, Q_.ptr() + qo, E_, dK_.ptr() + ko, E_, false);
  }
  q_proj.backward(dQ_, dq);
  k_proj.backward(dK_, dk);
  v_proj.backward(dV_, dv);
}

template class MultiheadAttention<float>;
template class MultiheadAttention<double>;

}  // namespace dpga::nn
