#pragma once
// Parameter-free glue ops, each forward next to its backward. Input gradients are assigned,
// except add_into, which is the accumulation helper for an activation with several consumers.
// Element-wise ops (add, add_into, scale) may write in place; the others reject an output that
// is one of their inputs (dpga::Error).
#include <vector>

#include "nn/layer.h"

namespace dpga::nn {

// y = a + b (same shapes).  Backward: da = db = dy (the caller reuses dy).
template <typename T>
void add(const Tensor<T>& a, const Tensor<T>& b, Tensor<T>& y);
// dst += src (same shapes): sums the gradients of an activation used more than once.
template <typename T>
void add_into(Tensor<T>& dst, const Tensor<T>& src);
// y = s * x.  Backward: dx = s * dy (scale again).
template <typename T>
void scale(const Tensor<T>& x, T s, Tensor<T>& y);

// Concatenate along axis (all other dims equal).  [.., n_i, ..] -> [.., sum n_i, ..]
template <typename T>
void concat(const std::vector<const Tensor<T>*>& xs, int axis, Tensor<T>& y);
// Backward of concat = split: dxs[i] gets its slice of dy (sizes along axis given).
template <typename T>
void split(const Tensor<T>& dy, int axis, const std::vector<int>& sizes, const std::vector<Tensor<T>*>& dxs);

// Feature map to token sequence: [B, C, H, W] -> [B, H*W, C] (row-major over H, W).
template <typename T>
void nchw_to_tokens(const Tensor<T>& x, Tensor<T>& y);
// Its inverse (and its backward): [B, H*W, C] -> [B, C, H, W].
template <typename T>
void tokens_to_nchw(const Tensor<T>& x, int H, int W, Tensor<T>& y);

// Mean over one axis: [.., n, ..] -> [.., ..] (axis removed).
template <typename T>
void mean_axis(const Tensor<T>& x, int axis, Tensor<T>& y);
// Backward: dx[.., i, ..] = dy / n.
template <typename T>
void mean_axis_backward(const Tensor<T>& dy, const std::vector<int>& x_shape, int axis, Tensor<T>& dx);

// Reshape in place (flatten / unflatten): the element count must match.
template <typename T>
void reshape(Tensor<T>& t, const std::vector<int>& shape);

}  // namespace dpga::nn
