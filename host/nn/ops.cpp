#include "nn/ops.h"

#include <cstring>

#include "util/error.h"

namespace dpga::nn {
namespace {
// outer = product of dims before axis, inner = product after.
void outer_inner(const std::vector<int>& s, int axis, size_t& outer, size_t& inner) {
  outer = inner = 1;
  for (int i = 0; i < axis; ++i) outer *= s[i];
  for (size_t i = axis + 1; i < s.size(); ++i) inner *= s[i];
}
int norm_axis(int axis, int rank) { return axis < 0 ? axis + rank : axis; }
}  // namespace

template <typename T>
void add(const Tensor<T>& a, const Tensor<T>& b, Tensor<T>& y) {
  require(a.same_shape(b), "add: shapes " + shape_str(a.shape) + " and " + shape_str(b.shape) + " differ");
  y.resize(a.shape);
  const long n = static_cast<long>(a.size());
  const T* pa = a.ptr();
  const T* pb = b.ptr();
  T* py = y.ptr();
#pragma omp parallel for simd schedule(static) if (n > 65536)
  for (long i = 0; i < n; ++i) py[i] = pa[i] + pb[i];
}

template <typename T>
void add_into(Tensor<T>& dst, const Tensor<T>& src) {
  require(dst.same_shape(src), "add_into: shapes " + shape_str(dst.shape) + " and " + shape_str(src.shape) + " differ");
  const long n = static_cast<long>(src.size());
  const T* ps = src.ptr();
  T* pd = dst.ptr();
#pragma omp parallel for simd schedule(static) if (n > 65536)
  for (long i = 0; i < n; ++i) pd[i] += ps[i];
}

template <typename T>
void scale(const Tensor<T>& x, T s, Tensor<T>& y) {
  y.resize(x.shape);
  for (size_t i = 0; i < x.size(); ++i) y[i] = s * x[i];
}

template <typename T>
void concat(const std::vector<const Tensor<T>*>& xs, int axis, Tensor<T>& y) {
  require(!xs.empty(), "concat: no inputs");
  const int r = xs[0]->rank();
  axis = norm_axis(axis, r);
  require(axis >= 0 && axis < r, "concat: axis out of range");
  std::vector<int> s = xs[0]->shape;
  int total = 0;
  for (const Tensor<T>* x : xs) {
    require(x != &y, "concat: the output must not be one of the inputs");
    bool ok = x->rank() == r;
    for (int i = 0; ok && i < r; ++i) ok = (i == axis) || x->shape[i] == s[i];
    require(ok, "concat: shape " + shape_str(x->shape) + " does not fit " + shape_str(s));
    total += x->shape[axis];
  }
  s[axis] = total;
  y.resize(s);
  size_t outer, inner;
  outer_inner(s, axis, outer, inner);
  size_t off = 0;
  for (const Tensor<T>* x : xs) {
    const size_t n = static_cast<size_t>(x->shape[axis]) * inner;
    for (size_t o = 0; o < outer; ++o)
      std::memcpy(y.ptr() + o * total * inner + off, x->ptr() + o * n, sizeof(T) * n);
    off += n;
  }
}

template <typename T>
void split(const Tensor<T>& dy, int axis, const std::vector<int>& sizes, const std::vector<Tensor<T>*>& dxs) {
  axis = norm_axis(axis, dy.rank());
  require(sizes.size() == dxs.size(), "split: sizes and outputs differ in number");
  for (const Tensor<T>* d : dxs) require(d != &dy, "split: an output must not be the input");
  int total = 0;
  for (int n : sizes) total += n;
  require(axis >= 0 && axis < dy.rank() && total == dy.shape[axis], "split: sizes do not add up to " + shape_str(dy.shape));
  size_t outer, inner;
  outer_inner(dy.shape, axis, outer, inner);
  size_t off = 0;
  for (size_t i = 0; i < dxs.size(); ++i) {
    std::vector<int> s = dy.shape;
    s[axis] = sizes[i];
    dxs[i]->resize(s);
    const size_t n = static_cast<size_t>(sizes[i]) * inner;
    for (size_t o = 0; o < outer; ++o)
      std::memcpy(dxs[i]->ptr() + o * n, dy.ptr() + o * total * inner + off, sizeof(T) * n);
    off += n;
  }
}

template <typename T>
void nchw_to_tokens(const Tensor<T>& x, Tensor<T>& y) {
  require_rank(x, 4, "nchw_to_tokens input");
  require(&x != &y, "nchw_to_tokens: the output must not be the input");
  const int B = x.dim(0), C = x.dim(1), S = x.dim(2) * x.dim(3);
  y.resize({B, S, C});
  for (int b = 0; b < B; ++b)
    for (int c = 0; c < C; ++c)
      for (int s = 0; s < S; ++s) y[(static_cast<size_t>(b) * S + s) * C + c] = x[(static_cast<size_t>(b) * C + c) * S + s];
}

template <typename T>
void tokens_to_nchw(const Tensor<T>& x, int H, int W, Tensor<T>& y) {
  require(x.rank() == 3 && x.dim(1) == H * W, "tokens_to_nchw: input " + shape_str(x.shape) + " is not [B, H*W, C]");
  require(&x != &y, "tokens_to_nchw: the output must not be the input");
  const int B = x.dim(0), C = x.dim(2), S = H * W;
  y.resize({B, C, H, W});
  for (int b = 0; b < B; ++b)
    for (int s = 0; s < S; ++s)
      for (int c = 0; c < C; ++c) y[(static_cast<size_t>(b) * C + c) * S + s] = x[(static_cast<size_t>(b) * S + s) * C + c];
}

template <typename T>
void mean_axis(const Tensor<T>& x, int axis, Tensor<T>& y) {
  axis = norm_axis(axis, x.rank());
  require(axis >= 0 && axis < x.rank(), "mean_axis: axis out of range");
  require(&x != &y, "mean_axis: the output must not be the input");
  size_t outer, inner;
  outer_inner(x.shape, axis, outer, inner);
  const int n = x.shape[axis];
  std::vector<int> s = x.shape;
  s.erase(s.begin() + axis);
  y.resize(s);
  for (size_t o = 0; o < outer; ++o)
    for (size_t i = 0; i < inner; ++i) {
      T acc = 0;
      for (int k = 0; k < n; ++k) acc += x[(o * n + k) * inner + i];
      y[o * inner + i] = acc / static_cast<T>(n);
    }
}

template <typename T>
void mean_axis_backward(const Tensor<T>& dy, const std::vector<int>& x_shape, int axis, Tensor<T>& dx) {
  axis = norm_axis(axis, static_cast<int>(x_shape.size()));
  size_t outer, inner;
  outer_inner(x_shape, axis, outer, inner);
  const int n = x_shape[axis];
  require(dy.size() == outer * inner, "mean_axis_backward: dy shape " + shape_str(dy.shape));
  dx.resize(x_shape);
  for (size_t o = 0; o < outer; ++o)
    for (int k = 0; k < n; ++k)
      for (size_t i = 0; i < inner; ++i) dx[(o * n + k) * inner + i] = dy[o * inner + i] / static_cast<T>(n);
}

template <typename T>
void reshape(Tensor<T>& t, const std::vector<int>& shape) {
  require(Tensor<T>::count(shape) == t.size(), "reshape: " + shape_str(t.shape) + " -> " + shape_str(shape));
  t.shape = shape;
}

#define DPGA_INST(T)                                                                                  \
  template void add(const Tensor<T>&, const Tensor<T>&, Tensor<T>&);                                  \
  template void add_into(Tensor<T>&, const Tensor<T>&);                                               \
  template void scale(const Tensor<T>&, T, Tensor<T>&);                                               \
  template void concat(const std::vector<const Tensor<T>*>&, int, Tensor<T>&);                        \
  template void split(const Tensor<T>&, int, const std::vector<int>&, const std::vector<Tensor<T>*>&); \
  template void nchw_to_tokens(const Tensor<T>&, Tensor<T>&);                                         \
  template void tokens_to_nchw(const Tensor<T>&, int, int, Tensor<T>&);                               \
  template void mean_axis(const Tensor<T>&, int, Tensor<T>&);                                         \
  template void mean_axis_backward(const Tensor<T>&, const std::vector<int>&, int, Tensor<T>&);       \
  template void reshape(Tensor<T>&, const std::vector<int>&);
DPGA_INST(float)
DPGA_INST(double)
#undef DPGA_INST

}  // namespace dpga::nn
