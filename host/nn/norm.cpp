#include "nn/norm.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace dpga::nn {

// ============================== BatchNorm2d ===============================================
template <typename T>
BatchNorm2d<T>::BatchNorm2d(int channels, bool fused_relu, double momentum, double eps)
    : C_(channels), relu_(fused_relu), momentum_(momentum), eps_(eps) {
  require(channels > 0, "BatchNorm2d: channels must be > 0");
  weight.init_shape({C_}, ParamKind::NoDecay);
  weight.value.fill(T(1));
  bias.init_shape({C_}, ParamKind::NoDecay);
  running_mean.init_shape({C_}, ParamKind::Buffer);
  running_var.init_shape({C_}, ParamKind::Buffer);
  running_var.value.fill(T(1));
}

template <typename T>
void BatchNorm2d<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  list.add(join_name(prefix, "bias"), bias);
  list.add(join_name(prefix, "running_mean"), running_mean);
  list.add(join_name(prefix, "running_var"), running_var);
}

// x [B, C, H, W]: per channel c, over the B*H*W values
//   train: mu, var = batch mean / biased variance;  eval: running statistics
//   xhat = (x - mu) / sqrt(var + eps);  y = g * xhat + beta  (then max(0, .) when fused)
// Reductions: a float SIMD sum per (sample, channel) plane, planes summed in double in order.
template <typename T>
void BatchNorm2d<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 4, "BatchNorm2d input");
  require(&x != &y, "BatchNorm2d: the output must not be the input (backward reads x)");
  require(x.dim(1) == C_, "BatchNorm2d: input has " + std::to_string(x.dim(1)) + " channels, expected " +
                              std::to_string(C_));
  const int B = x.dim(0);
  const long S = static_cast<long>(x.dim(2)) * x.dim(3);
  const double N = static_cast<double>(B) * S;
  y.resize(x.shape);
  mean_.resize(C_);
  inv_std_.resize(C_);
  cached_training_ = training_;
  x_ = &x;
  y_ = &y;
#pragma omp parallel for schedule(static)
  for (int c = 0; c < C_; ++c) {
    double mean, var;
    if (training_) {
      double s = 0;
      for (int n = 0; n < B; ++n) {
        const T* p = x.ptr() + (static_cast<size_t>(n) * C_ + c) * S;
        T acc = 0;
#pragma omp simd reduction(+ : acc)
        for (long i = 0; i < S; ++i) acc += p[i];
        s += acc;
      }
      mean = s / N;
      double v = 0;
      const T m = static_cast<T>(mean);
      for (int n = 0; n < B; ++n) {
        const T* p = x.ptr() + (static_cast<size_t>(n) * C_ + c) * S;
        T acc = 0;
#pragma omp simd reduction(+ : acc)
        for (long i = 0; i < S; ++i) acc += (p[i] - m) * (p[i] - m);
        v += acc;
      }
      var = v / N;
      running_mean.value[c] = static_cast<T>((1 - momentum_) * running_mean.value[c] + momentum_ * mean);
      const double unbiased = N > 1 ? var * N / (N - 1) : var;
      running_var.value[c] = static_cast<T>((1 - momentum_) * running_var.value[c] + momentum_ * unbiased);
    } else {
      mean = running_mean.value[c];
      var = running_var.value[c];
    }
    const T is = static_cast<T>(1.0 / std::sqrt(var + eps_));
    mean_[c] = static_cast<T>(mean);
    inv_std_[c] = is;
    // y = x * a + b with a = g * is, b = beta - mu * a
    const T a = weight.value[c] * is, b = bias.value[c] - static_cast<T>(mean) * a;
    for (int n = 0; n < B; ++n) {
      const size_t off = (static_cast<size_t>(n) * C_ + c) * S;
      const T* p = x.ptr() + off;
      T* q = y.ptr() + off;
      if (relu_) {
#pragma omp simd
        for (long i = 0; i < S; ++i) q[i] = std::max(p[i] * a + b, T(0));
      } else {
#pragma omp simd
        for (long i = 0; i < S; ++i) q[i] = p[i] * a + b;
      }
    }
  }
}

// dyr = dy * [y > 0] (when fused);  xhat = (x - mu) * is;  dg += sum dyr * xhat;  dbeta += sum dyr
// train: dx = g * is * (dyr - mean(dyr) - xhat * mean(dyr * xhat))
// eval:  dx = g * is * dyr
template <typename T>
void BatchNorm2d<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(x_ && dy.same_shape(*x_), "BatchNorm2d: dy shape " + shape_str(dy.shape));
  const Tensor<T>& x = *x_;
  const int B = dy.dim(0);
  const long S = static_cast<long>(dy.dim(2)) * dy.dim(3);
  const double N = static_cast<double>(B) * S;
  dx.resize(dy.shape);
  const Tensor<T>& y = *y_;
#pragma omp parallel for schedule(static)
  for (int c = 0; c < C_; ++c) {
    const T m = mean_[c], is = inv_std_[c];
    double sdy = 0, sdyx = 0;
    for (int n = 0; n < B; ++n) {
      const size_t off = (static_cast<size_t>(n) * C_ + c) * S;
      const T* g = dy.ptr() + off;
      const T* p = x.ptr() + off;
      T a = 0, b = 0;
      if (relu_) {
        const T* q = y.ptr() + off;
#pragma omp simd reduction(+ : a, b)
        for (long i = 0; i < S; ++i) {
          const T d = q[i] > T(0) ? g[i] : T(0);
          a += d;
          b += d * (p[i] - m);
        }
      } else {
#pragma omp simd reduction(+ : a, b)
        for (long i = 0; i < S; ++i) {
          a += g[i];
          b += g[i] * (p[i] - m);
        }
      }
      sdy += a;
      sdyx += b;
    }
    sdyx *= is;  // sum(dyr * xhat)
    weight.grad[c] += static_cast<T>(sdyx);
    bias.grad[c] += static_cast<T>(sdy);
    const T k = weight.value[c] * is;
    // train: dx = k * dyr - k * mean(dyr) - k * is * mean(dyr * xhat) * (x - mu)
    const T c0 = cached_training_ ? static_cast<T>(sdy / N) : T(0);
    const T c1 = cached_training_ ? static_cast<T>(sdyx / N) * is : T(0);
    for (int n = 0; n < B; ++n) {
      const size_t off = (static_cast<size_t>(n) * C_ + c) * S;
      const T* g = dy.ptr() + off;
      const T* p = x.ptr() + off;
      const T* q = y.ptr() + off;
      T* d = dx.ptr() + off;
      if (relu_) {
#pragma omp simd
        for (long i = 0; i < S; ++i) d[i] = k * ((q[i] > T(0) ? g[i] : T(0)) - c0 - (p[i] - m) * c1);
      } else {
#pragma omp simd
        for (long i = 0; i < S; ++i) d[i] = k * (g[i] - c0 - (p[i] - m) * c1);
      }
    }
  }
}

template <typename T>
void fold_batchnorm(const Conv2d<T>& conv, const BatchNorm2d<T>& bn, Tensor<T>& weight_out, Tensor<T>& bias_out) {
  const int Co = conv.config().out_channels;
  require(bn.channels() == Co, "fold_batchnorm: BatchNorm channels do not match the conv's outputs");
  weight_out = conv.weight.value;
  bias_out.resize({Co});
  const size_t per = conv.weight.value.size() / Co;
  for (int o = 0; o < Co; ++o) {
    const double s = bn.weight.value[o] / std::sqrt(static_cast<double>(bn.running_var.value[o]) + bn.eps());
    for (size_t i = 0; i < per; ++i) weight_out[o * per + i] = static_cast<T>(weight_out[o * per + i] * s);
    const double b = conv.config().bias ? conv.bias.value[o] : 0.0;
    bias_out[o] = static_cast<T>((b - bn.running_mean.value[o]) * s + bn.bias.value[o]);
  }
}

// ============================== GroupNorm =================================================
template <typename T>
GroupNorm<T>::GroupNorm(int groups, int channels, double eps) : G_(groups), C_(channels), eps_(eps) {
  require(groups > 0 && channels > 0 && channels % groups == 0,
          "GroupNorm: channels (" + std::to_string(channels) + ") must be a multiple of groups (" +
              std::to_string(groups) + ")");
  weight.init_shape({C_}, ParamKind::NoDecay);
  weight.value.fill(T(1));
  bias.init_shape({C_}, ParamKind::NoDecay);
}

template <typename T>
void GroupNorm<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  list.add(join_name(prefix, "bias"), bias);
}

// per (b, group): mu, var over its C/G channels x S positions;  y = g_c * xhat + beta_c
template <typename T>
void GroupNorm<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require(x.rank() >= 2 && x.dim(1) == C_, "GroupNorm: input " + shape_str(x.shape) + ", expected [B, " +
                                               std::to_string(C_) + ", ...]");
  require(&x != &y, "GroupNorm: the output must not be the input");
  const int B = x.dim(0), cg = C_ / G_;
  const size_t S = x.size() / (static_cast<size_t>(B) * C_), n = cg * S;
  y.resize(x.shape);
  xhat_.resize(x.shape);
  inv_std_.resize(static_cast<size_t>(B) * G_);
#pragma omp parallel for schedule(static) if (x.size() > 32768)
  for (int bg = 0; bg < B * G_; ++bg) {
    const size_t off = static_cast<size_t>(bg) * n;  // a group's channels are contiguous
    const T* p = x.ptr() + off;
    double s = 0;
    for (size_t i = 0; i < n; ++i) s += p[i];
    const double mean = s / n;
    double v = 0;
    for (size_t i = 0; i < n; ++i) v += (p[i] - mean) * (p[i] - mean);
    const T is = static_cast<T>(1.0 / std::sqrt(v / n + eps_));
    inv_std_[bg] = is;
    const int c0 = (bg % G_) * cg;
    for (int c = 0; c < cg; ++c) {
      const T g = weight.value[c0 + c], b = bias.value[c0 + c];
      for (size_t i = c * S; i < (c + 1) * S; ++i) {
        const T h = static_cast<T>((p[i] - mean) * is);
        xhat_[off + i] = h;
        y[off + i] = g * h + b;
      }
    }
  }
}

// dxh = dy * g_c;  dx = is / n * (n * dxh - sum(dxh) - xhat * sum(dxh * xhat)) per (b, group)
template <typename T>
void GroupNorm<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(dy.same_shape(xhat_), "GroupNorm: dy shape " + shape_str(dy.shape));
  const int B = dy.dim(0), cg = C_ / G_;
  const size_t S = dy.size() / (static_cast<size_t>(B) * C_), n = cg * S;
  dx.resize(dy.shape);
  // Parameter gradients: per channel, summed over b in a fixed order.
  for (int c = 0; c < C_; ++c) {
    double sg = 0, sb = 0;
    for (int b = 0; b < B; ++b) {
      const size_t off = (static_cast<size_t>(b) * C_ + c) * S;
      for (size_t i = 0; i < S; ++i) {
        sg += dy[off + i] * xhat_[off + i];
        sb += dy[off + i];
      }
    }
    weight.grad[c] += static_cast<T>(sg);
    bias.grad[c] += static_cast<T>(sb);
  }
#pragma omp parallel for schedule(static) if (dy.size() > 32768)
  for (int bg = 0; bg < B * G_; ++bg) {
    const size_t off = static_cast<size_t>(bg) * n;
    const int c0 = (bg % G_) * cg;
    double s1 = 0, s2 = 0;
    for (int c = 0; c < cg; ++c) {
      const T g = weight.value[c0 + c];
      for (size_t i = c * S; i < (c + 1) * S; ++i) {
        const double d = dy[off + i] * g;
        s1 += d;
        s2 += d * xhat_[off + i];
      }
    }
    const double m1 = s1 / n, m2 = s2 / n, is = inv_std_[bg];
    for (int c = 0; c < cg; ++c) {
      const T g = weight.value[c0 + c];
      for (size_t i = c * S; i < (c + 1) * S; ++i)
        dx[off + i] = static_cast<T>(is * (dy[off + i] * g - m1 - xhat_[off + i] * m2));
    }
  }
}

// ============================== LayerNorm =================================================
template <typename T>
LayerNorm<T>::LayerNorm(int features, double eps) : E_(features), eps_(eps) {
  require(features > 0, "LayerNorm: features must be > 0");
  weight.init_shape({E_}, ParamKind::NoDecay);
  weight.value.fill(T(1));
  bias.init_shape({E_}, ParamKind::NoDecay);
}

template <typename T>
void LayerNorm<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  list.add(join_name(prefix, "bias"), bias);
}

// per row r of x [R, E]: xhat = (x - mu) / sqrt(var + eps);  y = g * xhat + beta
template <typename T>
void LayerNorm<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require(x.rank() >= 1 && x.dim(-1) == E_,
          "LayerNorm: input " + shape_str(x.shape) + ", expected last dim " + std::to_string(E_));
  require(&x != &y, "LayerNorm: the output must not be the input");
  const size_t R = x.size() / E_;
  y.resize(x.shape);
  xhat_.resize(x.shape);
  inv_std_.resize(R);
#pragma omp parallel for schedule(static) if (x.size() > 32768)
  for (long r = 0; r < static_cast<long>(R); ++r) {
    const T* p = x.ptr() + r * E_;
    double s = 0;
    for (int i = 0; i < E_; ++i) s += p[i];
    const double mean = s / E_;
    double v = 0;
    for (int i = 0; i < E_; ++i) v += (p[i] - mean) * (p[i] - mean);
    const T is = static_cast<T>(1.0 / std::sqrt(v / E_ + eps_));
    inv_std_[r] = is;
    T* xh = xhat_.ptr() + r * E_;
    T* q = y.ptr() + r * E_;
    for (int i = 0; i < E_; ++i) {
      xh[i] = static_cast<T>((p[i] - mean) * is);
      q[i] = weight.value[i] * xh[i] + bias.value[i];
    }
  }
}

// dxh = dy * g;  dx = is * (dxh - mean(dxh) - xhat * mean(dxh * xhat))
template <typename T>
void LayerNorm<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(dy.same_shape(xhat_), "LayerNorm: dy shape " + shape_str(dy.shape));
  const size_t R = dy.size() / E_;
  dx.resize(dy.shape);
  for (size_t r = 0; r < R; ++r)
    for (int i = 0; i < E_; ++i) {
      weight.grad[i] += dy[r * E_ + i] * xhat_[r * E_ + i];
      bias.grad[i] += dy[r * E_ + i];
    }
#pragma omp parallel for schedule(static) if (dy.size() > 32768)
  for (long r = 0; r < static_cast<long>(R); ++r) {
    const T* g = dy.ptr() + r * E_;
    const T* xh = xhat_.ptr() + r * E_;
    double s1 = 0, s2 = 0;
    for (int i = 0; i < E_; ++i) {
      const double d = g[i] * weight.value[i];
      s1 += d;
      s2 += d * xh[i];
    }
    const double m1 = s1 / E_, m2 = s2 / E_, is = inv_std_[r];
    T* d = dx.ptr() + r * E_;
    for (int i = 0; i < E_; ++i) d[i] = static_cast<T>(is * (g[i] * weight.value[i] - m1 - xh[i] * m2));
  }
}

template class BatchNorm2d<float>;
template class BatchNorm2d<double>;
template class GroupNorm<float>;
template class GroupNorm<double>;
template class LayerNorm<float>;
template class LayerNorm<double>;
template void fold_batchnorm(const Conv2d<float>&, const BatchNorm2d<float>&, Tensor<float>&, Tensor<float>&);
template void fold_batchnorm(const Conv2d<double>&, const BatchNorm2d<double>&, Tensor<double>&, Tensor<double>&);

}  // namespace dpga::nn
