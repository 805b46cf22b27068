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

namespace {
// Output rows per im2col chunk: keeps the column buffer (K x rows*Wo) within ~256 KiB, so that
// im2col writes it and the GEMM reads it in L2 (the stem's full buffer is 1.8 MB per image).
int rows_per_chunk(int K, int Ho, int Wo, size_t elem) {
  const size_t budget = (256u << 10) / elem;
  const size_t per_row = static_cast<size_t>(K) * Wo;
  return static_cast<int>(std::max<size_t>(1, std::min<size_t>(Ho, budget / std::max<size_t>(1, per_row))));
}

// cols[(c*k + i)*k + j][(oy - oy0)*Wo + ox] = x[c][oy*s - p + i][ox*s - p + j] (0 outside the
// image), for output rows oy0 <= oy < oy1.
template <typename T>
void im2col(const T* x, int C, int H, int W, int k, int s, int p, int Wo, int oy0, int oy1, T* cols) {
  const size_t Pc = static_cast<size_t>(oy1 - oy0) * Wo;
  for (int c = 0; c < C; ++c)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        T* row = cols + static_cast<size_t>((c * k + i) * k + j) * Pc;
        const T* xc = x + static_cast<size_t>(c) * H * W;
        // ox range with 0 <= ox*s - p + j < W
        int ox0 = 0;
        while (ox0 < Wo && ox0 * s - p + j < 0) ++ox0;
        int ox1 = Wo;
        while (ox1 > ox0 && (ox1 - 1) * s - p + j >= W) --ox1;
        for (int oy = oy0; oy < oy1; ++oy) {
          T* r = row + static_cast<size_t>(oy - oy0) * Wo;
          const int iy = oy * s - p + i;
          if (iy < 0 || iy >= H) {
            std::fill(r, r + Wo, T(0));
            continue;
          }
          const T* xr = xc + static_cast<size_t>(iy) * W + (j - p);
          for (int ox = 0; ox < ox0; ++ox) r[ox] = T(0);
          if (s == 1) {
            std::memcpy(r + ox0, xr + ox0, sizeof(T) * (ox1 - ox0));
          } else if (s == 2) {  // constant stride: vectorised gather (stem, downsampling convs)
#pragma omp simd
            for (int ox = ox0; ox < ox1; ++ox) r[ox] = xr[2 * ox];
          } else {
            for (int ox = ox0; ox < ox1; ++ox) r[ox] = xr[ox * s];
          }
          for (int ox = ox1; ox < Wo; ++ox) r[ox] = T(0);
        }
      }
}

// dx[c][iy][ix] += the cols entries (output rows oy0..oy1) that im2col copied from it.
template <typename T>
void col2im(const T* cols, int C, int H, int W, int k, int s, int p, int Wo, int oy0, int oy1, T* dx) {
  const size_t Pc = static_cast<size_t>(oy1 - oy0) * Wo;
  for (int c = 0; c < C; ++c)
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) {
        const T* row = cols + static_cast<size_t>((c * k + i) * k + j) * Pc;
        T* xc = dx + static_cast<size_t>(c) * H * W;
        int ox0 = 0;
        while (ox0 < Wo && ox0 * s - p + j < 0) ++ox0;
        int ox1 = Wo;
        while (ox1 > ox0 && (ox1 - 1) * s - p + j >= W) --ox1;
        for (int oy = oy0; oy < oy1; ++oy) {
          const int iy = oy * s - p + i;
          if (iy < 0 || iy >= H) continue;
          const T* r = row + static_cast<size_t>(oy - oy0) * Wo;
          T* xr = xc + static_cast<size_t>(iy) * W + (j - p);
          if (s == 1)
            for (int ox = ox0; ox < ox1; ++ox) xr[ox] += r[ox];
          else
            for (int ox = ox0; ox < ox1; ++ox) xr[ox * s] += r[ox];
        }
      }
}
}  // namespace

// ---- forward ------------------------------------------------------------------------------
// y_n [Cout, P] = W [Cout, K] * cols_n [K, P] + b,   K = Cin*k*k, P = Ho*Wo
// (cols built and multiplied in chunks of output rows; 1x1 stride-1 convs use x_n directly)
template <typename T>
void Conv2d<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 4, "Conv2d input");
  require(&x != &y, "Conv2d: the output must not be the input");
  require(x.dim(1) == cfg_.in_channels, "Conv2d: input has " + std::to_string(x.dim(1)) + " channels, expected " +
                                            std::to_string(cfg_.in_channels));
  const int B = x.dim(0), H = x.dim(2), W = x.dim(3);
  Ho_ = out_size(H);
  Wo_ = out_size(W);
  require(Ho_ > 0 && Wo_ > 0, "Conv2d: input " + shape_str(x.shape) + " smaller than the kernel");
  x_ = &x;
  const int Ci = cfg_.in_channels, Co = cfg_.out_channels, k = cfg_.kernel;
  const int K = Ci * k * k, P = Ho_ * Wo_;
  const int R = direct_1x1() ? Ho_ : rows_per_chunk(K, Ho_, Wo_, sizeof(T));
  y.resize({B, Co, Ho_, Wo_});
  const int nt = omp_get_max_threads();
  if (static_cast<int>(cols_.size()) < nt) cols_.resize(nt);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (int n = 0; n < B; ++n) {
    const T* xn = x.ptr() + static_cast<size_t>(n) * Ci * H * W;
    T* yn = y.ptr() + static_cast<size_t>(n) * Co * P;
    if (direct_1x1()) {
      gemm<T>(false, false, Co, P, K, weight.value.ptr(), K, xn, P, yn, P, false);
    } else {
      auto& ws = cols_[omp_get_thread_num()];
      ws.resize(static_cast<size_t>(K) * R * Wo_);
      for (int oy0 = 0; oy0 < Ho_; oy0 += R) {
        const int oy1 = std::min(Ho_, oy0 + R), Pc = (oy1 - oy0) * Wo_;
        im2col(xn, Ci, H, W, k, cfg_.stride, cfg_.padding, Wo_, oy0, oy1, ws.data());
        gemm<T>(false, false, Co, Pc, K, weight.value.ptr(), K, ws.data(), Pc, yn + oy0 * Wo_, P, false);
      }
    }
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
// dx_n: 1x1        dx_n = W^T dy_n
//       stride 1   dx_n = Wflip [Cin, Cout*k*k] * im2col(dy_n, padding k-1-p)   (no scatter)
//       otherwise  dcols_n [K, P] = W^T [K, Cout] * dy_n;  dx_n = col2im(dcols_n)
template <typename T>
void Conv2d<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  require(x_ != nullptr, "Conv2d: backward without forward");
  require(dx != &dy, "Conv2d: dx must not be dy");
  const Tensor<T>& x = *x_;
  const int B = x.dim(0), H = x.dim(2), W = x.dim(3);
  const int Ci = cfg_.in_channels, Co = cfg_.out_channels, k = cfg_.kernel;
  const int K = Ci * k * k, P = Ho_ * Wo_;
  const int R = direct_1x1() ? Ho_ : rows_per_chunk(K, Ho_, Wo_, sizeof(T));
  require(dy.shape == std::vector<int>({B, Co, Ho_, Wo_}), "Conv2d: dy shape " + shape_str(dy.shape));
  if (dx) dx->resize(x.shape);
  const bool flip = dx != nullptr && dx_by_flipped_conv();
  const bool scatter = dx != nullptr && !flip && !direct_1x1();
  if (flip) {
    // wflip[c][(o*k + i')*k + j'] = W[o][c][k-1-i'][k-1-j']
    wflip_.resize(static_cast<size_t>(Ci) * Co * k * k);
    for (int o = 0; o < Co; ++o)
      for (int c = 0; c < Ci; ++c)
        for (int i = 0; i < k; ++i)
          for (int j = 0; j < k; ++j)
            wflip_[(static_cast<size_t>(c) * Co + o) * k * k + i * k + j] =
                weight.value[((static_cast<size_t>(o) * Ci + c) * k + (k - 1 - i)) * k + (k - 1 - j)];
  }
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
      const T* xn = x.ptr() + static_cast<size_t>(n) * Ci * H * W;
      const T* dyn = dy.ptr() + static_cast<size_t>(n) * Co * P;
      T* dxn = dx ? dx->ptr() + static_cast<size_t>(n) * Ci * H * W : nullptr;
      if (direct_1x1()) {
        gemm<T>(false, true, Co, K, P, dyn, P, xn, P, dw.data(), K, true);
        if (dx) gemm<T>(true, false, K, P, Co, weight.value.ptr(), K, dyn, P, dxn, P, false);
      } else {
        auto& ws = cols_[t];
        auto& dc = dcols_[t];
        ws.resize(static_cast<size_t>(K) * R * Wo_);
        if (scatter) {
          dc.resize(static_cast<size_t>(K) * R * Wo_);
          std::fill(dxn, dxn + static_cast<size_t>(Ci) * H * W, T(0));
        }
        for (int oy0 = 0; oy0 < Ho_; oy0 += R) {
          const int oy1 = std::min(Ho_, oy0 + R), Pc = (oy1 - oy0) * Wo_;
          im2col(xn, Ci, H, W, k, cfg_.stride, cfg_.padding, Wo_, oy0, oy1, ws.data());
          gemm<T>(false, true, Co, K, Pc, dyn + oy0 * Wo_, P, ws.data(), Pc, dw.data(), K, true);
          if (scatter) {
            gemm<T>(true, false, K, Pc, Co, weight.value.ptr(), K, dyn + oy0 * Wo_, P, dc.data(), Pc, false);
            col2im(dc.data(), Ci, H, W, k, cfg_.stride, cfg_.padding, Wo_, oy0, oy1, dxn);
          }
        }
        if (flip) {
          // dx_n [Cin, H*W] = Wflip [Cin, Cout*k*k] * im2col(dy_n, pad k-1-p) [Cout*k*k, H*W]
          dc.resize(static_cast<size_t>(Co) * k * k * H * W);
          im2col(dyn, Co, Ho_, Wo_, k, 1, k - 1 - cfg_.padding, W, 0, H, dc.data());
          gemm<T>(false, false, Ci, H * W, Co * k * k, wflip_.data(), Co * k * k, dc.data(), H * W, dxn, H * W, false);
        }
      }
      if (cfg_.bias)
        for (int o = 0; o < Co; ++o) {
          const T* r = dyn + static_cast<size_t>(o) * P;
          T s = 0;
          for (int q = 0; q < P; ++q) s += r[q];
          db[o] += s;
        }
    }
  }
  // Fixed-order reduction of the per-thread partial sums.
  T* gw = weight.grad.ptr();
  const long nw = static_cast<long>(Co) * K;
  for (int t = 0; t < used; ++t) {
    const T* dw = dw_[t].data();
#pragma omp parallel for simd schedule(static) if (nw > 65536)
    for (long i = 0; i < nw; ++i) gw[i] += dw[i];
    if (cfg_.bias)
      for (int o = 0; o < Co; ++o) bias.grad[o] += db_[t][o];
  }
}

template class Conv2d<float>;
template class Conv2d<double>;

}  // namespace dpga::nn
