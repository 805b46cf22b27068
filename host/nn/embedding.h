#pragma once
// Fixed (parameter-free) embeddings and the spatial softmax keypoint layer.
#include <vector>

#include "nn/layer.h"

namespace dpga::nn {

// Diffusion Policy's SinusoidalPosEmb(dim) of the diffusion step:
//   half = dim/2, f_i = exp(-i * ln(10000) / (half - 1)),  y[b] = [sin(t_b f_0..), cos(t_b f_0..)]
// Shapes:   t [B] (timesteps, any real) -> y [B, dim].  No backward (t is an index, not learned).
template <typename T>
void sinusoidal_step_embedding(const std::vector<double>& t, int dim, Tensor<T>& y);

// DETR's PositionEmbeddingSine(num_pos_feats = C/2, temperature 10000, normalize = True,
// scale = 2 pi), no mask:  ye = (row + 1) / (H + 1e-6) * scale,  xe = (col + 1) / (W + 1e-6) * scale,
//   dim_t[k] = temperature^(2 floor(k/2) / npf);  channel k < npf: y part, k >= npf: x part;
//   even k: sin(e / dim_t[k]), odd k: cos(e / dim_t[k]).
// Shapes:   -> y [1, C, H, W] (the same for every image; broadcast by the caller). Constant.
template <typename T>
void position_embedding_sine(int channels, int H, int W, Tensor<T>& y, double temperature = 10000.0);

// robomimic / Diffusion Policy SpatialSoftmax (without its optional 1x1 conv: use a Conv2d):
//   a = softmax over H*W of x[b, c] / temperature;  y[b, c] = (sum a * px, sum a * py)
//   px = linspace(-1, 1, W) along columns, py = linspace(-1, 1, H) along rows.
// Shapes:   x [B, C, H, W] -> y [B, C, 2];  temperature [1] (learnable or fixed at 1)
// Cache:    the softmax a (layer-owned) and a pointer to x.
// Backward: dx assigned; temperature.grad accumulated when learnable.
template <typename T>
class SpatialSoftmax {
 public:
  explicit SpatialSoftmax(bool learnable_temperature = false, double temperature = 1.0);
  void forward(const Tensor<T>& x, Tensor<T>& y);
  void backward(const Tensor<T>& dy, Tensor<T>& dx);
  void collect(ParamList<T>& list, const std::string& prefix);

  Parameter<T> temperature;

 private:
  bool learnable_;
  const Tensor<T>* x_ = nullptr;
  Tensor<T> a_, out_;
};

}  // namespace dpga::nn
