#include "nn/pool.h"

#include <algorithm>

#include "util/error.h"

namespace dpga::nn {

template <typename T>
MaxPool2d<T>::MaxPool2d(int kernel, int stride, int padding) : k_(kernel), s_(stride), p_(padding) {
  require(kernel > 0 && stride > 0 && padding >= 0 && 2 * padding <= kernel, "MaxPool2d: invalid configuration");
}

// y[b,c,oy,ox] = max over the k x k window at (oy*s - p, ox*s - p), first maximum wins
template <typename T>
void MaxPool2d<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 4, "MaxPool2d input");
  require(&x != &y, "MaxPool2d: the output must not be the input");
  const int B = x.dim(0), C = x.dim(1), H = x.dim(2), W = x.dim(3);
  const int Ho = (H + 2 * p_ - k_) / s_ + 1, Wo = (W + 2 * p_ - k_) / s_ + 1;
  require(Ho > 0 && Wo > 0, "MaxPool2d: input " + shape_str(x.shape) + " smaller than the kernel");
  in_shape_ = x.shape;
  y.resize({B, C, Ho, Wo});
  argmax_.resize(y.size());
#pragma omp parallel for schedule(static)
  for (int bc = 0; bc < B * C; ++bc) {
    const T* xp = x.ptr() + static_cast<size_t>(bc) * H * W;
    // interior outputs (window fully inside) take the unchecked path
    const int lo_x = (p_ + s_ - 1) / s_, hi_x = std::min(Wo, (W - k_ + p_) / s_ + 1);
    for (int oy = 0; oy < Ho; ++oy) {
      const int iy0 = oy * s_ - p_;
      const bool rows_in = iy0 >= 0 && iy0 + k_ <= H;
      for (int ox = 0; ox < Wo; ++ox) {
        if (rows_in && ox >= lo_x && ox < hi_x) {
          const int ix0 = ox * s_ - p_;
          int best = iy0 * W + ix0;
          T bv = xp[best];
          for (int i = 0; i < k_; ++i) {
            const T* r = xp + (iy0 + i) * W + ix0;
            for (int j = 0; j < k_; ++j)
              if (r[j] > bv) {
                bv = r[j];
                best = (iy0 + i) * W + ix0 + j;
              }
          }
          const size_t o = (static_cast<size_t>(bc) * Ho + oy) * Wo + ox;
          y[o] = bv;
          argmax_[o] = best;
          continue;
        }
        int best = -1;
        T bv = T(0);
        for (int i = 0; i < k_; ++i) {
          const int iy = oy * s_ - p_ + i;
          if (iy < 0 || iy >= H) continue;
          for (int j = 0; j < k_; ++j) {
            const int ix = ox * s_ - p_ + j;
            if (ix < 0 || ix >= W) continue;
            const T v = xp[iy * W + ix];
            if (best < 0 || v > bv) {
              bv = v;
              best = iy * W + ix;
            }
          }
        }
        const size_t o = (static_cast<size_t>(bc) * Ho + oy) * Wo + ox;
        y[o] = bv;
        argmax_[o] = best;
      }
    }
  }
}

template <typename T>
void MaxPool2d<T>::backward(const Tensor<T>& dy, Tensor<T>& dx) {
  require(dy.size() == argmax_.size(), "MaxPool2d: dy shape " + shape_str(dy.shape));
  require(&dx != &dy, "MaxPool2d: dx must not be dy");
  dx.resize(in_shape_);
  const int BC = in_shape_[0] * in_shape_[1], HW = in_shape_[2] * in_shape_[3];
  const int per = static_cast<int>(dy.size()) / BC;
#pragma omp parallel for schedule(static)
  for (int bc = 0; bc < BC; ++bc) {
    T* d = dx.ptr() + static_cast<size_t>(bc) * HW;
    for (int i = 0; i < HW; ++i) d[i] = T(0);
    for (int o = bc * per; o < (bc + 1) * per; ++o) d[argmax_[o]] += dy[o];
  }
}

template class MaxPool2d<float>;
template class MaxPool2d<double>;

}  // namespace dpga::nn
