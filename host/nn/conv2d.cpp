#include "nn/conv2d.h"

#include <omp.h>

#include <algorithm>
#include <cstring>

#include "nn/gemm.h"
#include "nn/init.h"
#include "util/error.h"

namespace dpga::nn {

template <typename T>
Conv2d<T>::Conv2d(const Conv2dConfig& cfg, Rng& rng) : cfg_(cfg) {
  require(cfg.in_channels > 0 && cfg.out_channels > 0 && cfg.kernel > 0 && cfg.stride > 0 && cfg.padding >= 0,
          "Conv2d: invalid configuration");
  weight.init_shape({cfg.out_channels, cfg.in_channels, cfg.kernel, cfg.kernel}, ParamKind::Weight);
  const int fan_in = cfg.in_channels * cfg.kernel * cfg.kernel;
  init_kaiming_uniform(weight, fan_in, rng);
  if (cfg.bias) {
    bias.init_shape({cfg.out_channels}, ParamKind::NoDecay);
    init_kaiming_uniform(bias, fan_in, rng);
  }
}

template <typename T>
void Conv2d<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  if (cfg_.bias) list.add(join_name(prefix, "bias"), bias);
}

// cols[(c*k + i)*k + j][oy*Wo + ox] = x[c][oy*s - p + i][ox*s - p + j] (0 outside the image)
template <typename T>
void Conv2d<T>::im2col(const T* x, int H, int W, T* cols) const {
  const int k = cfg_.kernel, s = cfg_.stride, p = cfg_.padding, P = Ho_ * Wo_;
  for (int c = 0; c < cfg_.in_channels; ++c)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        T* row = cols + static_cast<size_t>((c * k + i) * k + j) * P;
        const T* xc = x + static_cast<size_t>(c) * H * W;
        // ox range with 0 <= ox*s - p + j < W
        int ox0 = 0;
        while (ox0 < Wo_ && ox0 * s - p + j < 0) ++ox0;
        int ox1 = Wo_;
        while (ox1 > ox0 && (ox1 - 1) * s - p + j >= W) --ox1;
        for (int oy = 0; oy < Ho_; ++oy) {
          T* r = row + oy * Wo_;
          const int iy = oy * s - p + i;
          if (iy < 0 || iy >= H) {
            std::fill(r, r + Wo_, T(0));
            continue;
          }
          const T* xr = xc + static_cast<size_t>(iy) * W + (j - p);
          for (int ox = 0; ox < ox0; ++ox) r[ox] = T(0);
          if (s == 1)
            std::memcpy(r + ox0, xr + ox0, sizeof(T) * (ox1 - ox0));
          else
            for (int ox = ox0; ox < ox1; ++ox) r[ox] = xr[ox * s];
          for (int ox = ox1; ox < Wo_; ++ox) r[ox] = T(0);
        }
      }
}

// dx[c][iy][ix] = sum of the cols entries that im2col copied from it (dx zeroed here).
template <typename T>
void Conv2d<T>::col2im(const T* cols, int H, int W, T* dx) const {
  const int k = cfg_.kernel, s = cfg_.stride, p = cfg_.padding, P = Ho_ * Wo_;
  std::fill(dx, dx + static_cast<size_t>(cfg_.in_channels) * H * W, T(0));
  for (int c = 0; c < cfg_.in_channels; ++c)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        const T* row = cols + static_cast<size_t>((c * k + i) * k + j) * P;
        T* xc = dx + static_cast<size_t>(c) * H * W;
        int ox0 = 0;
        while (ox0 < Wo_ && ox0 * s - p + j < 0) ++ox0;
        int ox1 = Wo_;
        while (ox1 > ox0 && (ox1 - 1) * s - p + j >= W) --ox1;
        for (int oy = 0; oy < Ho_; ++oy) {
          const int iy = oy * s - p + i;
          if (iy < 0 || iy >= H) continue;
          const T* r = row + oy * Wo_;
          T* xr = xc + static_cast<size_t>(iy) * W + (j - p);
          if (s == 1)
            for (int ox = ox0; ox < ox1; ++ox) xr[ox] += r[ox];
          else
            for (int ox = ox0; ox < ox1; ++ox) xr[ox * s] += r[ox];
        }
      }
}

// ---- forward ------------------------------------------------------------------------------
// y_n [Cout, P] = W [Cout, K] * cols_n [K, P] + b,   K = Cin*k*k, P = Ho*Wo
template <typename T>
void Conv2d<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 4, "Conv2d input");
  require(x.dim(1) == cfg_.in_channels, "Conv2d: input has " + std::to_string(x.dim(1)) + " channels, expected " +
                                            std::to_string(cfg_.in_channels));
  const int B = x.dim(0), H = x.dim(2), W = x.dim(3);
  Ho_ = out_size(H);
  Wo_ = out_size(W);
  require(Ho_ > 0 && Wo_ > 0, "Conv2d: input " + shape_str(x.shape) + " smaller than the kernel");
  x_ = &x;
  const int Co = cfg_.out_channels, K = cfg_.in_channels * cfg_.kernel * cfg_.kernel, P = Ho_ * Wo_;
  y.resize({B, Co, Ho_, Wo_});
  const int nt = omp_get_max_threads();
  if (static_cast<int>(cols_.size()) < nt) cols_.resize(nt);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (int n = 0; n < B; ++n) {
    const T* xn = x.ptr() + static_cast<size_t>(n) * cfg_.in_channels * H * W;
    T* yn = y.ptr() + static_cast<size_t>(n) * Co * P;
    const T* cols = xn;
    if (!direct_1x1()) {
      auto& ws = cols_[omp_get_thread_num()];
      ws.resize(static_cast<size_t>(K) * P);
      im2col(xn, H, W, ws.data());
      cols = ws.data();
    }
    gemm<T>(false, false, Co, P, K, weight.value.ptr(), K, cols, P, yn, P, false);
    if (cfg_.bias)
      for (int o = 0; o < Co; ++o) {
        const T b = bias.value[o];
        T* r = yn + static_cast<size_t>(o) * P;
        for (int q = 0; q < P; ++q) r[q] += b;
      }
  }
}

// ---- backward -----------------------------------------------------------------------------
// dW += sum_n dy_n [Cout, P] * cols_n^T [P, K];  db += sum_n,p dy_n
// dcols_n [K, P] = W^T [K, Cout] * dy_n;  dx_n = col2im(dcols_n)
template <typename T>
void Conv2d<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  require(x_ != nullptr, "Conv2d: backward without forward");
  const Tensor<T>& x = *x_;
  const int B = x.dim(0), H = x.dim(2), W = x.dim(3);
  const int Co = cfg_.out_channels, K = cfg_.in_channels * cfg_.kernel * cfg_.kernel, P = Ho_ * Wo_;
  require(dy.shape == std::vector<int>({B, Co, Ho_, Wo_}), "Conv2d: dy shape " + shape_str(dy.shape));
  if (dx) dx->resize(x.shape);
  const int nt = omp_get_max_threads();
  if (static_cast<int>(cols_.size()) < nt) cols_.resize(nt);
  dcols_.resize(std::max<size_t>(dcols_.size(), nt));
  dw_.resize(std::max<size_t>(dw_.size(), nt));
  db_.resize(std::max<size_t>(db_.size(), nt));
  int used = 1;
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
#pragma omp single
    used = omp_get_num_threads();
    auto& dw = dw_[t];
    auto& db = db_[t];
    dw.assign(static_cast<size_t>(Co) * K, T(0));
    db.assign(Co, T(0));
#pragma omp for schedule(static)
    for (int n = 0; n < B; ++n) {
      const T* xn = x.ptr() + static_cast<size_t>(n) * cfg_.in_channels * H * W;
      const T* dyn = dy.ptr() + static_cast<size_t>(n) * Co * P;
      const T* cols = xn;
      if (!direct_1x1()) {
        auto& ws = cols_[t];
        ws.resize(static_cast<size_t>(K) * P);
        im2col(xn, H, W, ws.data());
        cols = ws.data();
      }
      gemm<T>(false, true, Co, K, P, dyn, P, cols, P, dw.data(), K, true);
      if (cfg_.bias)
        for (int o = 0; o < Co; ++o) {
          const T* r = dyn + static_cast<size_t>(o) * P;
          T s = 0;
          for (int q = 0; q < P; ++q) s += r[q];
          db[o] += s;
        }
      if (dx) {
        T* dxn = dx->ptr() + static_cast<size_t>(n) * cfg_.in_channels * H * W;
        if (direct_1x1()) {
          gemm<T>(true, false, K, P, Co, weight.value.ptr(), K, dyn, P, dxn, P, false);
        } else {
          auto& dc = dcols_[t];
          dc.resize(static_cast<size_t>(K) * P);
          gemm<T>(true, false, K, P, Co, weight.value.ptr(), K, dyn, P, dc.data(), P, false);
          col2im(dc.data(), H, W, dxn);
        }
      }
    }
  }
  // Fixed-order reduction of the per-thread partial sums.
  T* gw = weight.grad.ptr();
  for (int t = 0; t < used; ++t) {
    const T* dw = dw_[t].data();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < static_cast<long>(Co) * K; ++i) gw[i] += dw[i];
    if (cfg_.bias)
      for (int o = 0; o < Co; ++o) bias.grad[o] += db_[t][o];
  }
}

template class Conv2d<float>;
template class Conv2d<double>;

}  // namespace dpga::nn
