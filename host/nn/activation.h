#pragma once
// Element-wise layers: ReLU, Mish, Dropout. Shapes: x [any] -> y same shape.
#include <vector>

#include "nn/layer.h"
#include "nn/rng.h"

namespace dpga::nn {

// ReLU: y = max(0, x).  Cache: pointer to x.  Backward: dx = dy * [x > 0] (assigned).
template <typename T>
class ReLU {
 public:
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);

 private:
  const Tensor<T>* x_ = nullptr;
};

// Mish: y = x * tanh(softplus(x)).  Cache: pointer to x.
// Backward: dx = dy * (tanh(sp) + x * sigmoid(x) * (1 - tanh(sp)^2)) (assigned).
template <typename T>
class Mish {
 public:
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);

 private:
  const Tensor<T>* x_ = nullptr;
};

// Dropout(p): train: y = x * m, m = 0 with probability p else 1/(1-p) (drop when a 32-bit
// draw < p * 2^32, elements in order), drawn from the layer's
// own Rng (seeded at construction; each forward advances it, so a run is reproducible);
// eval or p == 0: identity.  Cache: the mask (layer-owned).  Backward: dx = dy * m (assigned).
template <typename T>
class Dropout {
 public:
  Dropout() = default;
  Dropout(double p, uint64_t seed);
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);
  void set_training(bool on) { training_ = on; }
  // Rng state is part of a resumable training state.
  Rng& rng() { return rng_; }

 private:
  double p_ = 0.0;
  bool training_ = true, active_ = false;
  Rng rng_;
  std::vector<T> mask_;
};

}  // namespace dpga::nn
