#pragma once
// Tensor<T>: a dense row-major array with a shape (rank 1..5). It owns its storage; resize()
// keeps the capacity, so a layer that writes into the same output tensor every step allocates
// only on the first step (no per-step heap churn). Layouts used by the layers:
//   images / feature maps  NCHW    [B, C, H, W]
//   1D sequences           NCL     [B, C, L]
//   token sequences        NLE     [B, L, E]   (batch_first, as PyTorch's batch_first=True)
//   vectors                NF      [B, F]
#include <cstddef>
#include <initializer_list>
#include <string>
#include <vector>

namespace dpga::nn {

template <typename T>
struct Tensor {
  std::vector<T> data;
  std::vector<int> shape;

  Tensor() = default;
  explicit Tensor(std::initializer_list<int> dims) { resize(dims); }
  explicit Tensor(const std::vector<int>& dims) { resize(dims); }

  // Sets the shape; element values are unspecified until written (capacity is kept).
  void resize(std::initializer_list<int> dims) {
    shape.assign(dims.begin(), dims.end());
    data.resize(count(shape));
  }
  void resize(const std::vector<int>& dims) {
    if (&dims != &shape) shape.assign(dims.begin(), dims.end());
    data.resize(count(shape));
  }
  void resize_like(const Tensor& o) { resize(o.shape); }
  // resize + fill with zeros.
  void zeros(std::initializer_list<int> dims) { resize(dims); fill(T(0)); }
  void zeros_like(const Tensor& o) { resize(o.shape); fill(T(0)); }
  void fill(T v) {
    for (T& x : data) x = v;
  }

  size_t size() const { return data.size(); }
  int rank() const { return static_cast<int>(shape.size()); }
  int dim(int i) const { return shape[i < 0 ? shape.size() + i : i]; }
  T* ptr() { return data.data(); }
  const T* ptr() const { return data.data(); }
  T& operator[](size_t i) { return data[i]; }
  const T& operator[](size_t i) const { return data[i]; }
  bool same_shape(const Tensor& o) const { return shape == o.shape; }

  static size_t count(const std::vector<int>& s) {
    size_t n = 1;
    for (int d : s) n *= static_cast<size_t>(d);
    return n;
  }
};

// "[2, 3, 4]" for error messages.
std::string shape_str(const std::vector<int>& shape);

// Throws dpga::Error("<what>: expected rank R, got [..]") when t does not have rank r.
template <typename T>
void require_rank(const Tensor<T>& t, int r, const char* what);

// Converts between scalar types (double copies of float models for finite-difference checks).
template <typename To, typename From>
void convert(const Tensor<From>& src, Tensor<To>& dst) {
  dst.resize(src.shape);
  for (size_t i = 0; i < src.size(); ++i) dst.data[i] = static_cast<To>(src.data[i]);
}

}  // namespace dpga::nn
