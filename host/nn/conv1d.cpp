#include "nn/conv1d.h"

#include <omp.h>

#include <algorithm>

#include "nn/gemm.h"
#include "nn/init.h"
#include "util/error.h"

namespace dpga::nn {
namespace {

template <typename T>
void ensure_threads(std::vector<std::vector<T>>& v, int nt) {
  if (static_cast<int>(v.size()) < nt) v.resize(nt);
}

// Reduces per-thread partial gradients into g in thread order (deterministic).
template <typename T>
void reduce_into(std::vector<std::vector<T>>& parts, int used, T* g, size_t n) {
  for (int t = 0; t < used; ++t)
    for (size_t i = 0; i < n; ++i) g[i] += parts[t][i];
}

}  // namespace

// ============================== Conv1d ====================================================
template <typename T>
Conv1d<T>::Conv1d(int in_channels, int out_channels, int kernel, int stride, int padding, bool bias, Rng& rng)
    : ci_(in_channels), co_(out_channels), k_(kernel), s_(stride), p_(padding), has_bias_(bias) {
  require(ci_ > 0 && co_ > 0 && k_ > 0 && s_ > 0 && p_ >= 0, "Conv1d: invalid configuration");
  weight.init_shape({co_, ci_, k_}, ParamKind::Weight);
  init_kaiming_uniform(weight, ci_ * k_, rng);
  if (has_bias_) {
    this->bias.init_shape({co_}, ParamKind::NoDecay);
    init_kaiming_uniform(this->bias, ci_ * k_, rng);
  }
}

template <typename T>
void Conv1d<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  if (has_bias_) list.add(join_name(prefix, "bias"), bias);
}

// cols [Cin*k, Lo]: cols[c*k + j][t] = x[c][t*s - p + j];  y_n [Cout, Lo] = W [Cout, Cin*k] cols + b
template <typename T>
void Conv1d<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 3, "Conv1d input");
  require(&x != &y, "Conv1d: the output must not be the input");
  require(x.dim(1) == ci_, "Conv1d: input has " + std::to_string(x.dim(1)) + " channels, expected " +
                               std::to_string(ci_));
  const int B = x.dim(0), L = x.dim(2), K = ci_ * k_;
  Lo_ = (L + 2 * p_ - k_) / s_ + 1;
  require(Lo_ > 0, "Conv1d: input " + shape_str(x.shape) + " shorter than the kernel");
  x_ = &x;
  y.resize({B, co_, Lo_});
  const int nt = omp_get_max_threads();
  ensure_threads(cols_, nt);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (int n = 0; n < B; ++n) {
    auto& cols = cols_[omp_get_thread_num()];
    cols.resize(static_cast<size_t>(K) * Lo_);
    const T* xn = x.ptr() + static_cast<size_t>(n) * ci_ * L;
    for (int c = 0; c < ci_; ++c)
      for (int j = 0; j < k_; ++j) {
        T* r = cols.data() + static_cast<size_t>(c * k_ + j) * Lo_;
        for (int t = 0; t < Lo_; ++t) {
          const int i = t * s_ - p_ + j;
          r[t] = (i >= 0 && i < L) ? xn[c * L + i] : T(0);
        }
      }
    T* yn = y.ptr() + static_cast<size_t>(n) * co_ * Lo_;
    gemm<T>(false, false, co_, Lo_, K, weight.value.ptr(), K, cols.data(), Lo_, yn, Lo_, false);
    if (has_bias_)
      for (int o = 0; o < co_; ++o)
        for (int t = 0; t < Lo_; ++t) yn[o * Lo_ + t] += bias.value[o];
  }
}

// dW += dy_n cols_n^T;  db += sum dy_n;  dcols = W^T dy_n;  dx_n[c][t*s - p + j] += dcols[c*k + j][t]
template <typename T>
void Conv1d<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  require(x_ != nullptr, "Conv1d: backward without forward");
  require(dx != &dy, "Conv1d: dx must not be dy");
  const Tensor<T>& x = *x_;
  const int B = x.dim(0), L = x.dim(2), K = ci_ * k_;
  require(dy.shape == std::vector<int>({B, co_, Lo_}), "Conv1d: dy shape " + shape_str(dy.shape));
  if (dx) dx->resize(x.shape);
  const int nt = omp_get_max_threads();
  ensure_threads(cols_, nt);
  ensure_threads(dw_, nt);
  ensure_threads(db_, nt);
  int used = 1;
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    used = omp_get_num_threads();
    auto& cols = cols_[t];
    dw_[t].assign(static_cast<size_t>(co_) * K, T(0));
    db_[t].assign(co_, T(0));
    // cols holds im2col(x_n) [K, Lo] followed by dcols [K, Lo].
#pragma omp for schedule(static)
    for (int n = 0; n < B; ++n) {
      cols.resize(static_cast<size_t>(K) * Lo_ * 2);
      T* im = cols.data();
      T* dc = cols.data() + static_cast<size_t>(K) * Lo_;
      const T* xn = x.ptr() + static_cast<size_t>(n) * ci_ * L;
      for (int c = 0; c < ci_; ++c)
        for (int j = 0; j < k_; ++j) {
          T* r = im + static_cast<size_t>(c * k_ + j) * Lo_;
          for (int tt = 0; tt < Lo_; ++tt) {
            const int i = tt * s_ - p_ + j;
            r[tt] = (i >= 0 && i < L) ? xn[c * L + i] : T(0);
          }
        }
      const T* dyn = dy.ptr() + static_cast<size_t>(n) * co_ * Lo_;
      gemm<T>(false, true, co_, K, Lo_, dyn, Lo_, im, Lo_, dw_[t].data(), K, true);
      if (has_bias_)
        for (int o = 0; o < co_; ++o)
          for (int tt = 0; tt < Lo_; ++tt) db_[t][o] += dyn[o * Lo_ + tt];
      if (dx) {
        gemm<T>(true, false, K, Lo_, co_, weight.value.ptr(), K, dyn, Lo_, dc, Lo_, false);
        T* dxn = dx->ptr() + static_cast<size_t>(n) * ci_ * L;
        std::fill(dxn, dxn + static_cast<size_t>(ci_) * L, T(0));
        for (int c = 0; c < ci_; ++c)
          for (int j = 0; j < k_; ++j) {
            const T* r = dc + static_cast<size_t>(c * k_ + j) * Lo_;
            for (int tt = 0; tt < Lo_; ++tt) {
              const int i = tt * s_ - p_ + j;
              if (i >= 0 && i < L) dxn[c * L + i] += r[tt];
            }
          }
      }
    }
  }
  reduce_into(dw_, used, weight.grad.ptr(), static_cast<size_t>(co_) * K);
  if (has_bias_) reduce_into(db_, used, bias.grad.ptr(), co_);
}

// ============================== ConvTranspose1d ===========================================
template <typename T>
ConvTranspose1d<T>::ConvTranspose1d(int in_channels, int out_channels, int kernel, int stride, int padding,
                                    bool bias, Rng& rng)
    : ci_(in_channels), co_(out_channels), k_(kernel), s_(stride), p_(padding), has_bias_(bias) {
  require(ci_ > 0 && co_ > 0 && k_ > 0 && s_ > 0 && p_ >= 0, "ConvTranspose1d: invalid configuration");
  weight.init_shape({ci_, co_, k_}, ParamKind::Weight);
  init_kaiming_uniform(weight, co_ * k_, rng);
  if (has_bias_) {
    this->bias.init_shape({co_}, ParamKind::NoDecay);
    init_kaiming_uniform(this->bias, co_ * k_, rng);
  }
}

template <typename T>
void ConvTranspose1d<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  if (has_bias_) list.add(join_name(prefix, "bias"), bias);
}

// cols [Cout*k, L] = W^T [Cout*k, Cin] x_n [Cin, L];  y[o][i*s - p + j] += cols[o*k + j][i];  + b
template <typename T>
void ConvTranspose1d<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 3, "ConvTranspose1d input");
  require(&x != &y, "ConvTranspose1d: the output must not be the input");
  require(x.dim(1) == ci_, "ConvTranspose1d: input has " + std::to_string(x.dim(1)) + " channels, expected " +
                               std::to_string(ci_));
  const int B = x.dim(0), L = x.dim(2), N = co_ * k_;
  Lo_ = (L - 1) * s_ - 2 * p_ + k_;
  require(Lo_ > 0, "ConvTranspose1d: empty output for input " + shape_str(x.shape));
  x_ = &x;
  y.resize({B, co_, Lo_});
  const int nt = omp_get_max_threads();
  ensure_threads(cols_, nt);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (int n = 0; n < B; ++n) {
    auto& cols = cols_[omp_get_thread_num()];
    cols.resize(static_cast<size_t>(N) * L);
    const T* xn = x.ptr() + static_cast<size_t>(n) * ci_ * L;
    gemm<T>(true, false, N, L, ci_, weight.value.ptr(), N, xn, L, cols.data(), L, false);
    T* yn = y.ptr() + static_cast<size_t>(n) * co_ * Lo_;
    for (int o = 0; o < co_; ++o) {
      T* yr = yn + static_cast<size_t>(o) * Lo_;
      const T b = has_bias_ ? bias.value[o] : T(0);
      for (int t = 0; t < Lo_; ++t) yr[t] = b;
      for (int j = 0; j < k_; ++j) {
        const T* r = cols.data() + static_cast<size_t>(o * k_ + j) * L;
        for (int i = 0; i < L; ++i) {
          const int t = i * s_ - p_ + j;
          if (t >= 0 && t < Lo_) yr[t] += r[i];
        }
      }
    }
  }
}

// dcols[o*k + j][i] = dy[o][i*s - p + j] (0 outside);  dW [Cin, Cout*k] += x_n dcols^T;
// dx_n [Cin, L] = W [Cin, Cout*k] dcols;  db += sum dy
template <typename T>
void ConvTranspose1d<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  require(x_ != nullptr, "ConvTranspose1d: backward without forward");
  require(dx != &dy, "ConvTranspose1d: dx must not be dy");
  const Tensor<T>& x = *x_;
  const int B = x.dim(0), L = x.dim(2), N = co_ * k_;
  require(dy.shape == std::vector<int>({B, co_, Lo_}), "ConvTranspose1d: dy shape " + shape_str(dy.shape));
  if (dx) dx->resize(x.shape);
  const int nt = omp_get_max_threads();
  ensure_threads(cols_, nt);
  ensure_threads(dw_, nt);
  ensure_threads(db_, nt);
  int used = 1;
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    used = omp_get_num_threads();
    auto& cols = cols_[t];
    dw_[t].assign(static_cast<size_t>(ci_) * N, T(0));
    db_[t].assign(co_, T(0));
#pragma omp for schedule(static)
    for (int n = 0; n < B; ++n) {
      cols.resize(static_cast<size_t>(N) * L);
      const T* dyn = dy.ptr() + static_cast<size_t>(n) * co_ * Lo_;
      for (int o = 0; o < co_; ++o)
        for (int j = 0; j < k_; ++j) {
          T* r = cols.data() + static_cast<size_t>(o * k_ + j) * L;
          for (int i = 0; i < L; ++i) {
            const int tt = i * s_ - p_ + j;
            r[i] = (tt >= 0 && tt < Lo_) ? dyn[o * Lo_ + tt] : T(0);
          }
        }
      const T* xn = x.ptr() + static_cast<size_t>(n) * ci_ * L;
      gemm<T>(false, true, ci_, N, L, xn, L, cols.data(), L, dw_[t].data(), N, true);
      if (has_bias_)
        for (int o = 0; o < co_; ++o)
          for (int tt = 0; tt < Lo_; ++tt) db_[t][o] += dyn[o * Lo_ + tt];
      if (dx)
        gemm<T>(false, false, ci_, L, N, weight.value.ptr(), N, cols.data(), L,
                dx->ptr() + static_cast<size_t>(n) * ci_ * L, L, false);
    }
  }
  reduce_into(dw_, used, weight.grad.ptr(), static_cast<size_t>(ci_) * N);
  if (has_bias_) reduce_into(db_, used, bias.grad.ptr(), co_);
}

template class Conv1d<float>;
template class Conv1d<double>;
template class ConvTranspose1d<float>;
template class ConvTranspose1d<double>;

}  // namespace dpga::nn
