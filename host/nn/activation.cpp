#include "nn/activation.h"

#include <cmath>

#include "util/error.h"

namespace dpga::nn {

// ---- ReLU ---------------------------------------------------------------------------------
template <typename T>
void ReLU<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require(&x != &y, "ReLU: the output must not be the input (backward reads x)");
  x_ = &x;
  y.resize(x.shape);
  const long n = static_cast<long>(x.size());
#pragma omp parallel for schedule(static) if (n > 65536)
  for (long i = 0; i < n; ++i) y[i] = x[i] > T(0) ? x[i] : T(0);
}

template <typename T>
void ReLU<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(x_ && dy.same_shape(*x_), "ReLU: dy shape " + shape_str(dy.shape));
  const Tensor<T>& x = *x_;
  dx.resize(dy.shape);
  const long n = static_cast<long>(dy.size());
#pragma omp parallel for schedule(static) if (n > 65536)
  for (long i = 0; i < n; ++i) dx[i] = x[i] > T(0) ? dy[i] : T(0);
}

// ---- Mish ---------------------------------------------------------------------------------
namespace {
template <typename T>
inline T softplus(T x) {
  // PyTorch's softplus threshold (20): log1p(exp(x)) == x in float beyond it.
  return x > T(20) ? x : std::log1p(std::exp(x));
}
}  // namespace

template <typename T>
void Mish<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require(&x != &y, "Mish: the output must not be the input (backward reads x)");
  x_ = &x;
  y.resize(x.shape);
  const long n = static_cast<long>(x.size());
#pragma omp parallel for schedule(static) if (n > 65536)
  for (long i = 0; i < n; ++i) y[i] = x[i] * std::tanh(softplus(x[i]));
}

template <typename T>
void Mish<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(x_ && dy.same_shape(*x_), "Mish: dy shape " + shape_str(dy.shape));
  const Tensor<T>& x = *x_;
  dx.resize(dy.shape);
  const long n = static_cast<long>(dy.size());
#pragma omp parallel for schedule(static) if (n > 65536)
  for (long i = 0; i < n; ++i) {
    const T t = std::tanh(softplus(x[i]));
    const T sig = T(1) / (T(1) + std::exp(-x[i]));
    dx[i] = dy[i] * (t + x[i] * sig * (T(1) - t * t));
  }
}

// ---- Dropout ------------------------------------------------------------------------------
template <typename T>
Dropout<T>::Dropout(double p, uint64_t seed) : p_(p), rng_(seed, 0x0d) {
  require(p >= 0.0 && p < 1.0, "Dropout: p must be in [0, 1)");
}

template <typename T>
void Dropout<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  y.resize(x.shape);
  active_ = training_ && p_ > 0.0;
  if (!active_) {
    y.data = x.data;
    return;
  }
  mask_.resize(x.size());
  const T keep = static_cast<T>(1.0 / (1.0 - p_));
  // drop when a 32-bit draw falls below p * 2^32 (one integer compare per element)
  const uint64_t threshold = static_cast<uint64_t>(p_ * 4294967296.0);
  for (size_t i = 0; i < x.size(); ++i) {
    mask_[i] = rng_.next_u32() < threshold ? T(0) : keep;
    y[i] = x[i] * mask_[i];
  }
}

template <typename T>
void Dropout<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  dx.resize(dy.shape);
  if (!active_) {
    dx.data = dy.data;
    return;
  }
  require(mask_.size() == dy.size(), "Dropout: dy shape " + shape_str(dy.shape));
  for (size_t i = 0; i < dy.size(); ++i) dx[i] = dy[i] * mask_[i];
}

template class ReLU<float>;
template class ReLU<double>;
template class Mish<float>;
template class Mish<double>;
template class Dropout<float>;
template class Dropout<double>;

}  // namespace dpga::nn
