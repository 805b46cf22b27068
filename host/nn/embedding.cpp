#include "nn/embedding.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace dpga::nn {

template <typename T>
void sinusoidal_step_embedding(const std::vector<double>& t, int dim, Tensor<T>& y) {
  require(dim >= 4 && dim % 2 == 0, "sinusoidal_step_embedding: dim must be even and >= 4");
  const int half = dim / 2, B = static_cast<int>(t.size());
  const double e = std::log(10000.0) / (half - 1);
  y.resize({B, dim});
  for (int b = 0; b < B; ++b)
    for (int i = 0; i < half; ++i) {
      const double a = t[b] * std::exp(-e * i);
      y[static_cast<size_t>(b) * dim + i] = static_cast<T>(std::sin(a));
      y[static_cast<size_t>(b) * dim + half + i] = static_cast<T>(std::cos(a));
    }
}

template <typename T>
void position_embedding_sine(int channels, int H, int W, Tensor<T>& y, double temperature) {
  require(channels > 0 && channels % 2 == 0 && H > 0 && W > 0, "position_embedding_sine: invalid size");
  const int npf = channels / 2;
  const double scale = 2.0 * M_PI, eps = 1e-6;
  y.resize({1, channels, H, W});
  for (int k = 0; k < channels; ++k) {
    const int kk = k % npf;
    const double dim_t = std::pow(temperature, 2.0 * (kk / 2) / npf);
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        const double e = k < npf ? (r + 1) / (H + eps) * scale : (c + 1) / (W + eps) * scale;
        const double v = e / dim_t;
        y[(static_cast<size_t>(k) * H + r) * W + c] = static_cast<T>(kk % 2 == 0 ? std::sin(v) : std::cos(v));
      }
  }
}

template <typename T>
SpatialSoftmax<T>::SpatialSoftmax(bool learnable_temperature, double temp) : learnable_(learnable_temperature) {
  require(temp > 0, "SpatialSoftmax: temperature must be > 0");
  temperature.init_shape({1}, learnable_ ? ParamKind::NoDecay : ParamKind::Buffer);
  temperature.value[0] = static_cast<T>(temp);
}

template <typename T>
void SpatialSoftmax<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "temperature"), temperature);
}

namespace {
inline double lin(int i, int n) { return n > 1 ? -1.0 + 2.0 * i / (n - 1) : 0.0; }
}  // namespace

template <typename T>
void SpatialSoftmax<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 4, "SpatialSoftmax input");
  require(&x != &y, "SpatialSoftmax: the output must not be the input");
  const int B = x.dim(0), C = x.dim(1), H = x.dim(2), W = x.dim(3), S = H * W;
  x_ = &x;
  a_.resize(x.shape);
  y.resize({B, C, 2});
  const T inv_t = T(1) / temperature.value[0];
#pragma omp parallel for schedule(static) if (x.size() > 32768)
  for (int bc = 0; bc < B * C; ++bc) {
    const T* p = x.ptr() + static_cast<size_t>(bc) * S;
    T* a = a_.ptr() + static_cast<size_t>(bc) * S;
    T m = p[0] * inv_t;
    for (int i = 0; i < S; ++i) m = std::max(m, p[i] * inv_t);
    T s = 0;
    for (int i = 0; i < S; ++i) {
      a[i] = std::exp(p[i] * inv_t - m);
      s += a[i];
    }
    T ex = 0, ey = 0;
    for (int i = 0; i < S; ++i) {
      a[i] /= s;
      ex += a[i] * static_cast<T>(lin(i % W, W));
      ey += a[i] * static_cast<T>(lin(i / W, H));
    }
    y[2 * bc] = ex;
    y[2 * bc + 1] = ey;
  }
  out_ = y;
}

// g_z[i] = a_i * (gx (px_i - ex) + gy (py_i - ey));  dx = g_z / tau;  dtau += sum g_z * (-x / tau^2)
template <typename T>
void SpatialSoftmax<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(x_ && dy.same_shape(out_), "SpatialSoftmax: dy shape " + shape_str(dy.shape));
  const Tensor<T>& x = *x_;
  const int B = x.dim(0), C = x.dim(1), H = x.dim(2), W = x.dim(3), S = H * W;
  dx.resize(x.shape);
  const T tau = temperature.value[0];
  std::vector<double> dtau(static_cast<size_t>(B) * C, 0.0);
#pragma omp parallel for schedule(static) if (x.size() > 32768)
  for (int bc = 0; bc < B * C; ++bc) {
    const T* a = a_.ptr() + static_cast<size_t>(bc) * S;
    const T* p = x.ptr() + static_cast<size_t>(bc) * S;
    T* d = dx.ptr() + static_cast<size_t>(bc) * S;
    const T gx = dy[2 * bc], gy = dy[2 * bc + 1], ex = out_[2 * bc], ey = out_[2 * bc + 1];
    double acc = 0;
    for (int i = 0; i < S; ++i) {
      const T gz = a[i] * (gx * (static_cast<T>(lin(i % W, W)) - ex) + gy * (static_cast<T>(lin(i / W, H)) - ey));
      d[i] = gz / tau;
      acc += gz * (-p[i] / (tau * tau));
    }
    dtau[bc] = acc;
  }
  if (learnable_) {
    double s = 0;
    for (double v : dtau) s += v;
    temperature.grad[0] += static_cast<T>(s);
  }
}

template void sinusoidal_step_embedding(const std::vector<double>&, int, Tensor<float>&);
template void sinusoidal_step_embedding(const std::vector<double>&, int, Tensor<double>&);
template void position_embedding_sine(int, int, int, Tensor<float>&, double);
template void position_embedding_sine(int, int, int, Tensor<double>&, double);
template class SpatialSoftmax<float>;
template class SpatialSoftmax<double>;

}  // namespace dpga::nn
