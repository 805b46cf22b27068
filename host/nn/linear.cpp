#include "nn/linear.h"

#include "nn/gemm.h"
#include "nn/init.h"
#include "util/error.h"

namespace dpga::nn {

template <typename T>
Linear<T>::Linear(int in_features, int out_features, bool with_bias, Rng& rng)
    : in_(in_features), out_(out_features), has_bias_(with_bias) {
  require(in_features > 0 && out_features > 0, "Linear: feature counts must be > 0");
  weight.init_shape({out_, in_}, ParamKind::Weight);
  init_kaiming_uniform(weight, in_, rng);
  if (has_bias_) {
    bias.init_shape({out_}, ParamKind::NoDecay);
    init_kaiming_uniform(bias, in_, rng);
  }
}

template <typename T>
void Linear<T>::collect(ParamList<T>& list, const std::string& prefix) {
  list.add(join_name(prefix, "weight"), weight);
  if (has_bias_) list.add(join_name(prefix, "bias"), bias);
}

// y [R, out] = x [R, in] * W^T + b,  R = product of the leading dims
template <typename T>
void Linear<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  require(x.rank() >= 1 && x.dim(-1) == in_,
          "Linear: input " + shape_str(x.shape) + ", expected last dim " + std::to_string(in_));
  require(&x != &y, "Linear: the output must not be the input");
  x_ = &x;
  const int R = static_cast<int>(x.size() / in_);
  std::vector<int> s = x.shape;
  s.back() = out_;
  y.resize(s);
  gemm_rows<T>(false, true, R, out_, in_, x.ptr(), in_, weight.value.ptr(), in_, y.ptr(), out_, false);
  if (has_bias_)
    for (int r = 0; r < R; ++r)
      for (int o = 0; o < out_; ++o) y[static_cast<size_t>(r) * out_ + o] += bias.value[o];
}

// dW [out, in] += dy^T [out, R] * x [R, in];  db += sum_r dy;  dx [R, in] = dy [R, out] * W
template <typename T>
void Linear<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  require(x_ != nullptr, "Linear: backward without forward");
  require(dx != &dy, "Linear: dx must not be dy");
  const Tensor<T>& x = *x_;
  const int R = static_cast<int>(x.size() / in_);
  require(dy.size() == static_cast<size_t>(R) * out_ && dy.dim(-1) == out_, "Linear: dy shape " + shape_str(dy.shape));
  gemm_rows<T>(true, false, out_, in_, R, dy.ptr(), out_, x.ptr(), in_, weight.grad.ptr(), in_, true);
  if (has_bias_) {
    // row by row (contiguous, vectorised over o); rows summed in order
    acc_.assign(out_, T(0));
    T* acc = acc_.data();
    for (int r = 0; r < R; ++r) {
      const T* g = dy.ptr() + static_cast<size_t>(r) * out_;
#pragma omp simd
      for (int o = 0; o < out_; ++o) acc[o] += g[o];
    }
    for (int o = 0; o < out_; ++o) bias.grad[o] += acc[o];
  }
  if (dx) {
    dx->resize(x.shape);
    gemm_rows<T>(false, false, R, in_, out_, dy.ptr(), out_, weight.value.ptr(), in_, dx->ptr(), in_, false);
  }
}

template class Linear<float>;
template class Linear<double>;

}  // namespace dpga::nn
