#pragma once
// Linear (PyTorch nn.Linear) on the last dimension.
// Shapes:   x [..., in] -> y [..., out];  weight [out, in], bias [out] (optional)
// Cache:    pointer to x.
// Backward: dx assigned (skipped when dx == nullptr); weight.grad, bias.grad accumulated.
#include <vector>

#include "nn/layer.h"
#include "nn/rng.h"

namespace dpga::nn {

template <typename T>
class Linear {
 public:
  Linear() = default;
  Linear(int in_features, int out_features, bool bias, Rng& rng);  // PyTorch default init

  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>* dx);
  void collect(ParamList<T>& list, const std::string& prefix);
  int in_features() const { return in_; }
  int out_features() const { return out_; }
  bool has_bias() const { return has_bias_; }

  Parameter<T> weight, bias;

 private:
  int in_ = 0, out_ = 0;
  bool has_bias_ = true;
  const Tensor<T>* x_ = nullptr;
  std::vector<T> acc_;
};

}  // namespace dpga::nn
