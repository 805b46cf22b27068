#include "policy/unet1d.h"

#include "nn/embedding.h"
#include "nn/ops.h"
#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

// ============================== Conv1dBlock ================================================
template <typename T>
Conv1dBlock<T>::Conv1dBlock(int in, int out, int kernel, int groups, nn::Rng& rng)
    : conv(in, out, kernel, 1, kernel / 2, true, rng), norm(groups, out), in_(in), out_(out), k_(kernel) {}

template <typename T>
void Conv1dBlock<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  conv.collect(list, nn::join_name(prefix, "block.0"));
  norm.collect(list, nn::join_name(prefix, "block.1"));
}

template <typename T>
void Conv1dBlock<T>::forward(const Tensor<T>& x, Tensor<T>& y) {
  conv.forward(x, c_);
  norm.forward(c_, n_);
  mish_.forward(n_, y);
}

template <typename T>
void Conv1dBlock<T>::backward(const Tensor<T>& dy, Tensor<T>* dx) {
  mish_.backward(dy, g_n_);
  norm.backward(g_n_, g_c_);
  conv.backward(g_c_, dx);
}

// ============================== ConditionalResidualBlock1D ================================
template <typename T>
ConditionalResidualBlock1D<T>::ConditionalResidualBlock1D(int in, int out, int cond_dim, int kernel, int groups,
                                                          nn::Rng& rng)
    : block0(in, out, kernel, groups, rng),
      block1(out, out, kernel, groups, rng),
      cond_encoder(cond_dim, 2 * out, true, rng),
      in_(in),
      out_(out),
      has_res_(in != out) {
  if (has_res_) residual_conv = nn::Conv1d<T>(in, out, 1, 1, 0, true, rng);
}

template <typename T>
void ConditionalResidualBlock1D<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  block0.collect(list, nn::join_name(prefix, "blocks.0"));
  block1.collect(list, nn::join_name(prefix, "blocks.1"));
  cond_encoder.collect(list, nn::join_name(prefix, "cond_encoder.1"));
  if (has_res_) residual_conv.collect(list, nn::join_name(prefix, "residual_conv"));
}

template <typename T>
int64_t ConditionalResidualBlock1D<T>::macs(int L) const {
  return block0.macs(L) + block1.macs(L) + int64_t(cond_encoder.in_features()) * cond_encoder.out_features() +
         (has_res_ ? int64_t(in_) * out_ * L : 0);
}

template <typename T>
void ConditionalResidualBlock1D<T>::forward(const Tensor<T>& x, const Tensor<T>& mish_cond, Tensor<T>& y) {
  x_ = &x;
  block0.forward(x, h0_);
  cond_encoder.forward(mish_cond, emb_);
  const int B = h0_.dim(0), C = out_, L = h0_.dim(2);
  film_.resize(h0_.shape);
  for (int b = 0; b < B; ++b)
    for (int c = 0; c < C; ++c) {
      const T s = emb_[static_cast<size_t>(b) * 2 * C + c], o = emb_[static_cast<size_t>(b) * 2 * C + C + c];
      const size_t off = (static_cast<size_t>(b) * C + c) * L;
      for (int l = 0; l < L; ++l) film_[off + l] = s * h0_[off + l] + o;
    }
  block1.forward(film_, h1_);
  if (has_res_) {
    residual_conv.forward(x, r_);
    nn::add(h1_, r_, y);
  } else {
    nn::add(h1_, x, y);
  }
}

template <typename T>
void ConditionalResidualBlock1D<T>::backward(const Tensor<T>& dy, Tensor<T>* dx, Tensor<T>& dmish_cond) {
  block1.backward(dy, &g_film_);
  const int B = h0_.dim(0), C = out_, L = h0_.dim(2);
  g_emb_.resize(emb_.shape);
  g_h0_.resize(h0_.shape);
  for (int b = 0; b < B; ++b)
    for (int c = 0; c < C; ++c) {
      const T s = emb_[static_cast<size_t>(b) * 2 * C + c];
      const size_t off = (static_cast<size_t>(b) * C + c) * L;
      T ds = 0, db = 0;
      for (int l = 0; l < L; ++l) {
        const T g = g_film_[off + l];
        ds += g * h0_[off + l];
        db += g;
        g_h0_[off + l] = g * s;
      }
      g_emb_[static_cast<size_t>(b) * 2 * C + c] = ds;
      g_emb_[static_cast<size_t>(b) * 2 * C + C + c] = db;
    }
  cond_encoder.backward(g_emb_, &g_x_);
  nn::add_into(dmish_cond, g_x_);
  block0.backward(g_h0_, dx);
  if (has_res_) {
    residual_conv.backward(dy, dx ? &g_r_ : nullptr);
    if (dx) nn::add_into(*dx, g_r_);
  } else if (dx) {
    nn::add_into(*dx, dy);
  }
}

// ============================== ConditionalUnet1D ==========================================
template <typename T>
ConditionalUnet1D<T>::ConditionalUnet1D(const UnetConfig& cfg, int input_dim, int global_cond_dim, nn::Rng& rng)
    : step_lin1(cfg.step_embed_dim, 4 * cfg.step_embed_dim, true, rng),
      step_lin2(4 * cfg.step_embed_dim, cfg.step_embed_dim, true, rng),
      da_(input_dim),
      dg_(global_cond_dim),
      dsed_(cfg.step_embed_dim),
      levels_(static_cast<int>(cfg.down_dims.size())),
      dims_(cfg.down_dims) {
  require(levels_ >= 2, "ConditionalUnet1D: needs at least 2 levels");
  const int cond_dim = dsed_ + dg_, k = cfg.kernel_size, g = cfg.groups;
  int in = input_dim;
  for (int i = 0; i < levels_; ++i) {
    down_res.emplace_back(in, dims_[i], cond_dim, k, g, rng);
    down_res.emplace_back(dims_[i], dims_[i], cond_dim, k, g, rng);
    if (i + 1 < levels_) downsample.emplace_back(dims_[i], dims_[i], 3, 2, 1, true, rng);
    in = dims_[i];
  }
  for (int i = 0; i < 2; ++i) mid.emplace_back(dims_.back(), dims_.back(), cond_dim, k, g, rng);
  for (int j = 0; j + 1 < levels_; ++j) {
    const int d = dims_[levels_ - 1 - j], dn = dims_[levels_ - 2 - j];
    up_res.emplace_back(2 * d, dn, cond_dim, k, g, rng);
    up_res.emplace_back(dn, dn, cond_dim, k, g, rng);
    upsample.emplace_back(dn, dn, 4, 2, 1, true, rng);
  }
  final_block = Conv1dBlock<T>(dims_[0], dims_[0], k, g, rng);
  final_conv = nn::Conv1d<T>(dims_[0], da_, 1, 1, 0, true, rng);
  down_a_.resize(levels_);
  down_b_.resize(levels_);
  down_s_.resize(levels_);
  mid_a_.resize(2);
  up_cat_.resize(levels_);
  up_a_.resize(levels_);
  up_b_.resize(levels_);
  up_s_.resize(levels_);
  g_skip_.resize(levels_);
}

template <typename T>
void ConditionalUnet1D<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  using nn::join_name;
  step_lin1.collect(list, join_name(prefix, "diffusion_step_encoder.1"));
  step_lin2.collect(list, join_name(prefix, "diffusion_step_encoder.3"));
  for (int i = 0; i < levels_; ++i) {
    const std::string p = join_name(prefix, "down_modules." + std::to_string(i));
    down_res[2 * i].collect(list, p + ".0");
    down_res[2 * i + 1].collect(list, p + ".1");
    if (i + 1 < levels_) downsample[i].collect(list, p + ".2.conv");
  }
  for (int i = 0; i < 2; ++i) mid[i].collect(list, join_name(prefix, "mid_modules." + std::to_string(i)));
  for (int j = 0; j + 1 < levels_; ++j) {
    const std::string p = join_name(prefix, "up_modules." + std::to_string(j));
    up_res[2 * j].collect(list, p + ".0");
    up_res[2 * j + 1].collect(list, p + ".1");
    upsample[j].collect(list, p + ".2.conv");
  }
  final_block.collect(list, join_name(prefix, "final_conv.0"));
  final_conv.collect(list, join_name(prefix, "final_conv.1"));
}

template <typename T>
int64_t ConditionalUnet1D<T>::macs(int Ta) const {
  int64_t m = int64_t(dsed_) * 4 * dsed_ * 2;
  int L = Ta;
  for (int i = 0; i < levels_; ++i) {
    m += down_res[2 * i].macs(L) + down_res[2 * i + 1].macs(L);
    if (i + 1 < levels_) {
      L /= 2;
      m += int64_t(dims_[i]) * dims_[i] * 3 * L;
    }
  }
  m += mid[0].macs(L) + mid[1].macs(L);
  for (int j = 0; j + 1 < levels_; ++j) {
    const int dn = dims_[levels_ - 2 - j];
    m += up_res[2 * j].macs(L) + up_res[2 * j + 1].macs(L);
    m += int64_t(dn) * dn * 4 * L;  // ConvTranspose1d: every input position times the kernel
    L *= 2;
  }
  m += final_block.macs(L) + int64_t(dims_[0]) * da_ * L;
  return m;
}

namespace {
// [B, A, C] <-> [B, C, A]
template <typename T>
void transpose12(const Tensor<T>& x, Tensor<T>& y) {
  const int B = x.dim(0), A = x.dim(1), C = x.dim(2);
  y.resize({B, C, A});
  for (int b = 0; b < B; ++b)
    for (int a = 0; a < A; ++a)
      for (int c = 0; c < C; ++c)
        y[(static_cast<size_t>(b) * C + c) * A + a] = x[(static_cast<size_t>(b) * A + a) * C + c];
}
}  // namespace

template <typename T>
void ConditionalUnet1D<T>::forward(const Tensor<T>& sample, const std::vector<double>& timesteps,
                                   const Tensor<T>& global_cond, Tensor<T>& eps) {
  require(sample.rank() == 3 && sample.dim(2) == da_, "ConditionalUnet1D: sample " + nn::shape_str(sample.shape) +
                                                          " is not [B, Ta, " + std::to_string(da_) + "]");
  const int B = sample.dim(0);
  require(global_cond.rank() == 2 && global_cond.dim(0) == B && global_cond.dim(1) == dg_,
          "ConditionalUnet1D: global_cond " + nn::shape_str(global_cond.shape) + ", expected [" +
              std::to_string(B) + ", " + std::to_string(dg_) + "]");
  require(static_cast<int>(timesteps.size()) == B, "ConditionalUnet1D: one timestep per sample");
  require(sample.dim(1) % (1 << (levels_ - 1)) == 0, "ConditionalUnet1D: Ta must be divisible by 2^(levels-1)");
  transpose12(sample, x0_);
  nn::sinusoidal_step_embedding(timesteps, dsed_, temb_);
  step_lin1.forward(temb_, s1_);
  step_mish_.forward(s1_, s1m_);
  step_lin2.forward(s1m_, s2_);
  nn::concat<T>({&s2_, &global_cond}, 1, cond_);
  cond_mish_.forward(cond_, mcond_);

  const Tensor<T>* x = &x0_;
  for (int i = 0; i < levels_; ++i) {
    down_res[2 * i].forward(*x, mcond_, down_a_[i]);
    down_res[2 * i + 1].forward(down_a_[i], mcond_, down_b_[i]);
    if (i + 1 < levels_) {
      downsample[i].forward(down_b_[i], down_s_[i]);
      x = &down_s_[i];
    } else {
      x = &down_b_[i];
    }
  }
  mid[0].forward(*x, mcond_, mid_a_[0]);
  mid[1].forward(mid_a_[0], mcond_, mid_a_[1]);
  x = &mid_a_[1];
  for (int j = 0; j + 1 < levels_; ++j) {
    nn::concat<T>({x, &down_b_[levels_ - 1 - j]}, 1, up_cat_[j]);
    up_res[2 * j].forward(up_cat_[j], mcond_, up_a_[j]);
    up_res[2 * j + 1].forward(up_a_[j], mcond_, up_b_[j]);
    upsample[j].forward(up_b_[j], up_s_[j]);
    x = &up_s_[j];
  }
  final_block.forward(*x, fb_);
  final_conv.forward(fb_, out_);
  transpose12(out_, eps);
}

template <typename T>
void ConditionalUnet1D<T>::backward(const Tensor<T>& deps, Tensor<T>* d_global_cond) {
  transpose12(deps, g_out_);
  final_conv.backward(g_out_, &g_fb_);
  final_block.backward(g_fb_, &g_x_);
  g_mcond_.zeros_like(mcond_);
  for (int j = levels_ - 2; j >= 0; --j) {
    upsample[j].backward(g_x_, &g_t1_);
    up_res[2 * j + 1].backward(g_t1_, &g_t2_, g_mcond_);
    up_res[2 * j].backward(g_t2_, &g_t1_, g_mcond_);
    const int cx = up_cat_[j].dim(1) - down_b_[levels_ - 1 - j].dim(1);
    nn::split<T>(g_t1_, 1, {cx, down_b_[levels_ - 1 - j].dim(1)}, {&g_x_, &g_skip_[levels_ - 1 - j]});
  }
  mid[1].backward(g_x_, &g_t1_, g_mcond_);
  mid[0].backward(g_t1_, &g_x_, g_mcond_);
  // g_x_ now holds dL/d(input of mid) = dL/d(down_b_[last]) from the mid path.
  for (int i = levels_ - 1; i >= 0; --i) {
    Tensor<T>* gb = &g_x_;
    if (i + 1 < levels_) {
      downsample[i].backward(g_x_, &g_t1_);
      gb = &g_t1_;
    }
    if (i >= 1) nn::add_into(*gb, g_skip_[i]);  // h_0 is never consumed (see header)
    down_res[2 * i + 1].backward(*gb, &g_t2_, g_mcond_);
    down_res[2 * i].backward(g_t2_, i > 0 ? &g_x_ : nullptr, g_mcond_);
  }
  cond_mish_.backward(g_mcond_, g_cond_);
  Tensor<T> unused;
  nn::split<T>(g_cond_, 1, {dsed_, dg_}, {&g_s2_, d_global_cond ? d_global_cond : &unused});
  step_lin2.backward(g_s2_, &g_s1m_);
  step_mish_.backward(g_s1m_, g_s1_);
  step_lin1.backward(g_s1_, nullptr);
}

template class Conv1dBlock<float>;
template class Conv1dBlock<double>;
template class ConditionalResidualBlock1D<float>;
template class ConditionalResidualBlock1D<double>;
template class ConditionalUnet1D<float>;
template class ConditionalUnet1D<double>;

}  // namespace dpga::policy
