#pragma once
// Diffusion Policy's ConditionalUnet1D (Chi et al., diffusion_policy/model/diffusion/
// conditional_unet1d.py) with cond_predict_scale=True, on host/nn layers and their contract.
//
//   step encoder:  SinusoidalPosEmb(dsed) -> Linear(dsed, 4 dsed) -> Mish -> Linear(4 dsed, dsed)
//   cond        =  concat(step feature, global_cond)            [B, cond_dim = dsed + Dg]
//   sample [B, Ta, Da] -> transpose -> x [B, Da, Ta]
//   down level i (dims d_i):  Res(in, d_i), Res(d_i, d_i) -> skip h_i -> Downsample1d (Conv1d
//                             k3 s2 p1) except at the last level
//   mid:                      Res(d_last, d_last) x 2
//   up j = 0 .. levels-2:     concat(x, h_{levels-1-j}) -> Res(2 d, d') -> Res(d', d') ->
//                             Upsample1d (ConvTranspose1d k4 s2 p1)
//   final:                    Conv1dBlock(d0, d0, k) -> Conv1d(d0, Da, 1) -> transpose back
// As in DP's code, every up level upsamples (its `is_last` test never fires for the up path)
// and the first level's skip h_0 is never consumed: with L levels the sample is halved L-1
// times and doubled L-1 times.
//
// Res = ConditionalResidualBlock1D(in, out):
//   h = Conv1dBlock(in, out)(x);  [scale, bias] = Linear(cond_dim, 2 out)(Mish(cond));
//   h = scale * h + bias;  y = Conv1dBlock(out, out)(h) + (in != out ? Conv1d(in, out, 1)(x) : x)
// Conv1dBlock(in, out, k) = Conv1d(in, out, k, padding k/2) -> GroupNorm(groups, out) -> Mish.
// Mish(cond) is the same for every block, so it is computed once and its gradient summed.
#include <cstdint>
#include <vector>

#include "nn/activation.h"
#include "nn/conv1d.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "policy/config.h"

namespace dpga::policy {

// Shapes: x [B, in, L] -> y [B, out, L].
template <typename T>
class Conv1dBlock {
 public:
  Conv1dBlock() = default;
  Conv1dBlock(int in, int out, int kernel, int groups, nn::Rng& rng);
  void forward(const nn::Tensor<T>& x, nn::Tensor<T>& y);
  void backward(const nn::Tensor<T>& dy, nn::Tensor<T>* dx);
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  int64_t macs(int L) const { return int64_t(out_) * in_ * k_ * L; }

  nn::Conv1d<T> conv;
  nn::GroupNorm<T> norm;

 private:
  int in_ = 0, out_ = 0, k_ = 0;
  nn::Mish<T> mish_;
  nn::Tensor<T> c_, n_, g_n_, g_c_;
};

// Shapes: x [B, in, L], mish_cond [B, cond_dim] -> y [B, out, L].
template <typename T>
class ConditionalResidualBlock1D {
 public:
  ConditionalResidualBlock1D() = default;
  ConditionalResidualBlock1D(int in, int out, int cond_dim, int kernel, int groups, nn::Rng& rng);
  void forward(const nn::Tensor<T>& x, const nn::Tensor<T>& mish_cond, nn::Tensor<T>& y);
  // dx assigned (nullptr skips); dmish_cond ACCUMULATED (shared by every block).
  void backward(const nn::Tensor<T>& dy, nn::Tensor<T>* dx, nn::Tensor<T>& dmish_cond);
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  int64_t macs(int L) const;

  Conv1dBlock<T> block0, block1;
  nn::Linear<T> cond_encoder;  // Linear(cond_dim, 2 * out): [scale, bias]
  nn::Conv1d<T> residual_conv;  // only when in != out

 private:
  int in_ = 0, out_ = 0;
  bool has_res_ = false;
  const nn::Tensor<T>* x_ = nullptr;
  nn::Tensor<T> h0_, emb_, film_, h1_, r_, g_film_, g_h0_, g_emb_, g_x_, g_r_;
};

template <typename T>
class ConditionalUnet1D {
 public:
  ConditionalUnet1D() = default;
  // input_dim = Da, global_cond_dim = Dg.
  ConditionalUnet1D(const UnetConfig& cfg, int input_dim, int global_cond_dim, nn::Rng& rng);

  // sample [B, Ta, Da], timesteps [B], global_cond [B, Dg] -> eps [B, Ta, Da]
  void forward(const nn::Tensor<T>& sample, const std::vector<double>& timesteps, const nn::Tensor<T>& global_cond,
               nn::Tensor<T>& eps);
  // d_global_cond assigned (nullptr skips it); no gradient for the sample.
  void backward(const nn::Tensor<T>& deps, nn::Tensor<T>* d_global_cond);
  void collect(nn::ParamList<T>& list, const std::string& prefix);
  int global_cond_dim() const { return dg_; }
  // Multiply-accumulates of one forward for a chunk of length Ta (convolutions, transposed
  // convolutions and linear layers; norms and activations excluded).
  int64_t macs(int Ta) const;

  nn::Linear<T> step_lin1, step_lin2;
  std::vector<ConditionalResidualBlock1D<T>> down_res;  // 2 per level
  std::vector<nn::Conv1d<T>> downsample;                // levels - 1
  std::vector<ConditionalResidualBlock1D<T>> mid;       // 2
  std::vector<ConditionalResidualBlock1D<T>> up_res;    // 2 per up level
  std::vector<nn::ConvTranspose1d<T>> upsample;         // levels - 1
  Conv1dBlock<T> final_block;
  nn::Conv1d<T> final_conv;

 private:
  int da_ = 0, dg_ = 0, dsed_ = 0, levels_ = 0;
  std::vector<int> dims_;
  nn::Mish<T> step_mish_, cond_mish_;
  // forward activations
  nn::Tensor<T> temb_, s1_, s1m_, s2_, cond_, mcond_, x0_, fb_, out_;
  std::vector<nn::Tensor<T>> down_a_, down_b_, down_s_, mid_a_, up_cat_, up_a_, up_b_, up_s_;
  // backward
  nn::Tensor<T> g_out_, g_fb_, g_x_, g_y_, g_t1_, g_t2_, g_mcond_, g_cond_, g_s2_, g_s1m_, g_s1_;
  std::vector<nn::Tensor<T>> g_skip_;
};

}  // namespace dpga::policy
