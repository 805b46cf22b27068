#include "policy/act_model.h"

#include <algorithm>
#include <cmath>

#include "nn/embedding.h"
#include "nn/ops.h"
#include "policy/stopwatch.h"
#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

namespace {
// ACT's get_sinusoid_encoding_table: [n, E], angle pos / 10000^(2 (j / 2) / E), sin at even j,
// cos at odd j.
template <typename T>
void sinusoid_table(int n, int E, Tensor<T>& y) {
  y.resize({n, E});
  for (int p = 0; p < n; ++p)
    for (int j = 0; j < E; ++j) {
      const double a = p / std::pow(10000.0, 2.0 * (j / 2) / E);
      y[static_cast<size_t>(p) * E + j] = static_cast<T>(j % 2 == 0 ? std::sin(a) : std::cos(a));
    }
}
// nn.Embedding's default init, N(0, 1).
template <typename T>
void init_embedding(nn::Parameter<T>& p, const std::vector<int>& shape, nn::Rng& rng) {
  p.init_shape(shape, nn::ParamKind::NoDecay);
  for (T& v : p.value.data) v = static_cast<T>(rng.normal());
}
// dx [n_first, E] += the first n_first rows of rows [B, n, E], summed over B (the gradient of a
// parameter broadcast over the batch).
template <typename T>
void sum_rows_into(const Tensor<T>& rows, int n_first, T* dx, int E) {
  const int B = rows.dim(0), n = rows.dim(1);
  for (int b = 0; b < B; ++b)
    for (int r = 0; r < n_first; ++r)
      for (int e = 0; e < E; ++e) dx[static_cast<size_t>(r) * E + e] += rows[(static_cast<size_t>(b) * n + r) * E + e];
}
}  // namespace

template <typename T>
ActNet<T>::ActNet(const PolicyConfig& cfg, uint64_t init_seed)
    : cfg_(cfg),
      C_(cfg.num_cameras()),
      E_(cfg.attention.d_model),
      L_(cfg.feature_rows() * cfg.feature_cols()),
      Z_(cfg.act.latent_dim),
      h_(cfg.feature_rows()),
      w_(cfg.feature_cols()) {
  const auto& a = cfg.attention;
  const int Ta = cfg.action_horizon, Da = cfg.action_dim, Ds = cfg.state_dim;
  require(a.decoder_layers > 0, "act: needs at least one decoder layer (the chunk queries)");
  require(a.encoder_layers > 0, "act: needs at least one encoder layer (its posterior reads the chunk through it)");
  dg_ = C_ * L_ * E_ + Ds;
  // One seeded stream in a fixed order (it fixes the initial weights).
  nn::Rng rng(init_seed, 0x5eed);
  backbone = nn::ResNetBackbone<T>(cfg.backbone.stage_widths, 3, rng, cfg.backbone.blocks_per_stage);
  input_proj = nn::Conv2d<T>({cfg.backbone.stage_widths.back(), E_, 1, 1, 0, true}, rng);
  input_proj_robot_state = nn::Linear<T>(Ds, E_, true, rng);
  latent_out_proj = nn::Linear<T>(Z_, E_, true, rng);
  init_embedding(additional_pos_embed, {2, E_}, rng);
  for (int i = 0; i < a.encoder_layers; ++i) encoder.emplace_back(E_, a.heads, a.ffn_dim, a.dropout, rng);
  for (int i = 0; i < a.decoder_layers; ++i) decoder.emplace_back(E_, a.heads, a.ffn_dim, a.dropout, rng);
  decoder_norm = nn::LayerNorm<T>(E_);
  init_embedding(query_embed, {Ta, E_}, rng);
  action_head = nn::Linear<T>(E_, Da, true, rng);
  init_embedding(cls_embed, {1, E_}, rng);
  encoder_joint_proj = nn::Linear<T>(Ds, E_, true, rng);
  encoder_action_proj = nn::Linear<T>(Da, E_, true, rng);
  for (int i = 0; i < a.encoder_layers; ++i) cvae_encoder.emplace_back(E_, a.heads, a.ffn_dim, a.dropout, rng);
  latent_proj = nn::Linear<T>(E_, 2 * Z_, true, rng);

  backbone.collect(params_, "backbone");
  input_proj.collect(params_, "input_proj");
  input_proj_robot_state.collect(params_, "input_proj_robot_state");
  latent_out_proj.collect(params_, "latent_out_proj");
  params_.add("additional_pos_embed", additional_pos_embed);
  for (size_t i = 0; i < encoder.size(); ++i) encoder[i].collect(params_, "encoder.layers." + std::to_string(i));
  for (size_t i = 0; i < decoder.size(); ++i) decoder[i].collect(params_, "decoder.layers." + std::to_string(i));
  decoder_norm.collect(params_, "decoder.norm");
  params_.add("query_embed", query_embed);
  action_head.collect(params_, "action_head");
  params_.add("cvae.cls_embed", cls_embed);
  encoder_joint_proj.collect(params_, "cvae.encoder_joint_proj");
  encoder_action_proj.collect(params_, "cvae.encoder_action_proj");
  for (size_t i = 0; i < cvae_encoder.size(); ++i)
    cvae_encoder[i].collect(params_, "cvae.encoder.layers." + std::to_string(i));
  latent_proj.collect(params_, "cvae.latent_proj");
  params_.check_unique_names();

  Tensor<T> pe;
  nn::position_embedding_sine(E_, h_, w_, pe);
  nn::nchw_to_tokens(pe, pos_img_);
  pos_img_.resize({L_, E_});
  sinusoid_table(2 + Ta, E_, pos_seq_);
  enc_out_.resize(encoder.size());
  dec_out_.resize(decoder.size());
  cvae_out_.resize(cvae_encoder.size());
}

template <typename T>
void ActNet<T>::set_training(bool on) {
  training_ = on;
  backbone.set_training(on);
  for (auto& l : encoder) l.set_training(on);
  for (auto& l : decoder) l.set_training(on);
  for (auto& l : cvae_encoder) l.set_training(on);
}

template <typename T>
void ActNet<T>::seed_dropout(uint64_t seed) {
  const nn::Rng base(seed, 0xac70);
  for (size_t i = 0; i < encoder.size(); ++i) encoder[i].seed_dropout(base.split(i));
  for (size_t i = 0; i < decoder.size(); ++i) decoder[i].seed_dropout(base.split(100 + i));
  for (size_t i = 0; i < cvae_encoder.size(); ++i) cvae_encoder[i].seed_dropout(base.split(200 + i));
}

// ---------------------------------------------------------------------------------------------
// Forward

template <typename T>
void ActNet<T>::policy_forward(int B) {
  const int S = 2 + C_ * L_, Ta = cfg_.action_horizon;
  latent_out_proj.forward(z_, zt_);
  input_proj_robot_state.forward(state_, st_);
  src_.resize({B, S, E_});
  pos_.resize({B, S, E_});
  for (int b = 0; b < B; ++b) {
    T* s = src_.ptr() + static_cast<size_t>(b) * S * E_;
    T* p = pos_.ptr() + static_cast<size_t>(b) * S * E_;
    std::copy(zt_.ptr() + static_cast<size_t>(b) * E_, zt_.ptr() + static_cast<size_t>(b + 1) * E_, s);
    std::copy(st_.ptr() + static_cast<size_t>(b) * E_, st_.ptr() + static_cast<size_t>(b + 1) * E_, s + E_);
    std::copy(additional_pos_embed.value.data.begin(), additional_pos_embed.value.data.end(), p);
    for (int c = 0; c < C_; ++c) {
      const T* t = tok_.ptr() + (static_cast<size_t>(b) * C_ + c) * L_ * E_;
      std::copy(t, t + static_cast<size_t>(L_) * E_, s + (2 + static_cast<size_t>(c) * L_) * E_);
      std::copy(pos_img_.data.begin(), pos_img_.data.end(), p + (2 + static_cast<size_t>(c) * L_) * E_);
    }
  }
  const Tensor<T>& memory = encoder_stack_forward(encoder, src_, pos_, enc_out_);
  nn::add(memory, pos_, mem_pos_);
  tgt0_.zeros({B, Ta, E_});
  qpos_.resize({B, Ta, E_});
  for (int b = 0; b < B; ++b)
    std::copy(query_embed.value.data.begin(), query_embed.value.data.end(), qpos_.ptr() + static_cast<size_t>(b) * Ta * E_);
  decoder_norm.forward(decoder_stack_forward(decoder, tgt0_, qpos_, memory, mem_pos_, dec_out_), hs_);
  action_head.forward(hs_, a_hat_);
}

template <typename T>
LossTerms ActNet<T>::run(const Batch& batch, const StepNoise& noise, bool backward) {
  check_batch(cfg_, batch, false);
  const int B = batch.B, To = cfg_.obs_horizon, H = cfg_.image_height, W = cfg_.image_width;
  const int Ta = cfg_.action_horizon, Da = cfg_.action_dim, Ds = cfg_.state_dim, o = To - 1;
  require(noise.latent.size() == static_cast<size_t>(B) * Z_, "step noise: 'latent' must be [B, act.latent_dim]");
  if (training_) seed_dropout(noise.dropout_seed);
  const size_t img_n = static_cast<size_t>(3) * H * W;
  const Stopwatch sw_bb;
  // The newest frame of every sample and camera, n = b C + c.
  img_.resize({B * C_, 3, H, W});
  for (int b = 0; b < B; ++b)
    for (int c = 0; c < C_; ++c) {
      const float* src = batch.images.data() + ((static_cast<size_t>(b) * To + o) * C_ + c) * img_n;
      std::copy(src, src + img_n, img_.ptr() + (static_cast<size_t>(b) * C_ + c) * img_n);
    }
  backbone.forward(img_, fmap_);
  times_.backbone_s += sw_bb.seconds();
  const Stopwatch sw_tf;
  input_proj.forward(fmap_, proj_);
  nn::nchw_to_tokens(proj_, tok_);
  state_.resize({B, Ds});
  for (int b = 0; b < B; ++b)
    for (int i = 0; i < Ds; ++i) state_[static_cast<size_t>(b) * Ds + i] = batch.state[(static_cast<size_t>(b) * To + o) * Ds + i];
  cond_.resize({B, dg_});
  for (int b = 0; b < B; ++b) {
    const size_t tl = static_cast<size_t>(C_) * L_ * E_;
    std::copy(tok_.ptr() + b * tl, tok_.ptr() + (b + 1) * tl, cond_.ptr() + static_cast<size_t>(b) * dg_);
    std::copy(state_.ptr() + static_cast<size_t>(b) * Ds, state_.ptr() + static_cast<size_t>(b + 1) * Ds,
              cond_.ptr() + static_cast<size_t>(b) * dg_ + tl);
  }
  // Posterior over z from the state and the demonstrated chunk.
  const int Sq = 2 + Ta;
  encoder_joint_proj.forward(state_, jt_);
  act_in_.resize({B, Ta, Da});
  for (size_t i = 0; i < act_in_.size(); ++i) act_in_[i] = static_cast<T>(batch.actions[i]);
  encoder_action_proj.forward(act_in_, at_);
  seq_.resize({B, Sq, E_});
  seq_pos_.resize({B, Sq, E_});
  for (int b = 0; b < B; ++b) {
    T* s = seq_.ptr() + static_cast<size_t>(b) * Sq * E_;
    std::copy(cls_embed.value.data.begin(), cls_embed.value.data.end(), s);
    std::copy(jt_.ptr() + static_cast<size_t>(b) * E_, jt_.ptr() + static_cast<size_t>(b + 1) * E_, s + E_);
    std::copy(at_.ptr() + static_cast<size_t>(b) * Ta * E_, at_.ptr() + static_cast<size_t>(b + 1) * Ta * E_, s + 2 * E_);
    std::copy(pos_seq_.data.begin(), pos_seq_.data.end(), seq_pos_.ptr() + static_cast<size_t>(b) * Sq * E_);
  }
  const Tensor<T>& seq_out = encoder_stack_forward(cvae_encoder, seq_, seq_pos_, cvae_out_);
  cls_out_.resize({B, E_});
  for (int b = 0; b < B; ++b)
    std::copy(seq_out.ptr() + static_cast<size_t>(b) * Sq * E_, seq_out.ptr() + (static_cast<size_t>(b) * Sq + 1) * E_,
              cls_out_.ptr() + static_cast<size_t>(b) * E_);
  latent_proj.forward(cls_out_, mulv_);
  z_.resize({B, Z_});
  double kl = 0;
  for (int b = 0; b < B; ++b)
    for (int j = 0; j < Z_; ++j) {
      const T mu = mulv_[static_cast<size_t>(b) * 2 * Z_ + j], lv = mulv_[static_cast<size_t>(b) * 2 * Z_ + Z_ + j];
      z_[static_cast<size_t>(b) * Z_ + j] = mu + std::exp(lv / 2) * static_cast<T>(noise.latent[static_cast<size_t>(b) * Z_ + j]);
      kl += -0.5 * (1.0 + double(lv) - double(mu) * double(mu) - std::exp(double(lv)));
    }
  policy_forward(B);
  LossTerms L;
  double l1 = 0;
  for (size_t i = 0; i < a_hat_.size(); ++i) l1 += std::fabs(double(a_hat_[i]) - batch.actions[i]);
  L.diff = l1 / a_hat_.size();
  L.kl = kl / B;
  L.total = L.diff + cfg_.act.kl_weight * L.kl;
  times_.transformer_s += sw_tf.seconds();
  if (!backward) return L;

  const Stopwatch sw_tb;
  g_ahat_.resize(a_hat_.shape);
  const double k = 1.0 / a_hat_.size();
  for (size_t i = 0; i < a_hat_.size(); ++i) {
    const double d = double(a_hat_[i]) - batch.actions[i];
    g_ahat_[i] = static_cast<T>(d > 0 ? k : (d < 0 ? -k : 0.0));  // PyTorch's sign: 0 at 0
  }
  policy_backward(g_ahat_);
  // z = mu + exp(lv / 2) eps;  KL_b = -1/2 sum (1 + lv - mu^2 - exp(lv)), averaged over B.
  const double w = cfg_.act.kl_weight / B;
  g_mulv_.resize({B, 2 * Z_});
  for (int b = 0; b < B; ++b)
    for (int j = 0; j < Z_; ++j) {
      const size_t im = static_cast<size_t>(b) * 2 * Z_ + j, il = im + Z_, iz = static_cast<size_t>(b) * Z_ + j;
      const double mu = mulv_[im], lv = mulv_[il], e = noise.latent[iz], gz = g_z_[iz];
      g_mulv_[im] = static_cast<T>(gz + w * mu);
      g_mulv_[il] = static_cast<T>(gz * e * 0.5 * std::exp(lv / 2) - w * 0.5 * (1.0 - std::exp(lv)));
    }
  latent_proj.backward(g_mulv_, &g_cls_);
  g_seq_.zeros({B, Sq, E_});
  for (int b = 0; b < B; ++b)
    std::copy(g_cls_.ptr() + static_cast<size_t>(b) * E_, g_cls_.ptr() + static_cast<size_t>(b + 1) * E_,
              g_seq_.ptr() + static_cast<size_t>(b) * Sq * E_);
  const Tensor<T>& g_in = encoder_stack_backward(cvae_encoder, g_seq_, g_seq2_);
  const Tensor<T>* g = &g_in;
  sum_rows_into(g_in, 1, cls_embed.grad.ptr(), E_);
  g_jt_.resize({B, E_});
  g_at_.resize({B, Ta, E_});
  for (int b = 0; b < B; ++b) {
    const T* s = g->ptr() + static_cast<size_t>(b) * Sq * E_;
    std::copy(s + E_, s + 2 * E_, g_jt_.ptr() + static_cast<size_t>(b) * E_);
    std::copy(s + 2 * E_, s + static_cast<size_t>(Sq) * E_, g_at_.ptr() + static_cast<size_t>(b) * Ta * E_);
  }
  encoder_joint_proj.backward(g_jt_, nullptr);
  encoder_action_proj.backward(g_at_, nullptr);
  const double tf_b = sw_tb.seconds();
  // policy_backward ran the backbone's backward too; its share is booked there.
  times_.transformer_s += tf_b;
  return L;
}

// ---------------------------------------------------------------------------------------------
// Backward of the policy half

template <typename T>
void ActNet<T>::policy_backward(const Tensor<T>& da_hat) {
  const int B = da_hat.dim(0), S = 2 + C_ * L_, Ta = cfg_.action_horizon;
  action_head.backward(da_hat, &g_hs_);
  decoder_norm.backward(g_hs_, g_dec_);
  const Tensor<T>& memory = encoder.empty() ? src_ : enc_out_.back();
  g_qpos_.zeros({B, Ta, E_});
  g_mem_.zeros_like(memory);
  g_pos_.zeros_like(memory);
  // The learned rows of pos meet the gradient in every layer: the decoders' cross-attention keys
  // (memory_pos) and the encoders' queries and keys.
  decoder_stack_backward(decoder, g_dec_, g_tgt_a_, g_tgt_b_, g_qpos_, g_mem_,
                         [&](size_t i) { nn::add_into(g_pos_, decoder[i].memory_pos_grad()); });
  sum_rows_into(g_qpos_, Ta, query_embed.grad.ptr(), E_);
  const Tensor<T>* gm = &encoder_stack_backward(encoder, g_mem_, g_mem2_,
                                                [&](size_t i) { encoder[i].accumulate_pos_grad(g_pos_); });
  sum_rows_into(g_pos_, 2, additional_pos_embed.grad.ptr(), E_);
  g_zt_.resize({B, E_});
  g_st_.resize({B, E_});
  g_tok_.resize({B * C_, L_, E_});
  for (int b = 0; b < B; ++b) {
    const T* s = gm->ptr() + static_cast<size_t>(b) * S * E_;
    std::copy(s, s + E_, g_zt_.ptr() + static_cast<size_t>(b) * E_);
    std::copy(s + E_, s + 2 * E_, g_st_.ptr() + static_cast<size_t>(b) * E_);
    std::copy(s + 2 * E_, s + static_cast<size_t>(S) * E_, g_tok_.ptr() + static_cast<size_t>(b) * C_ * L_ * E_);
  }
  latent_out_proj.backward(g_zt_, &g_z_);
  input_proj_robot_state.backward(g_st_, nullptr);
  nn::tokens_to_nchw(g_tok_, h_, w_, g_proj_);
  input_proj.backward(g_proj_, &g_fmap_);
  const Stopwatch sw;
  backbone.backward(g_fmap_);
  const double bb = sw.seconds();
  times_.backbone_s += bb;
  times_.transformer_s -= bb;  // run() books the whole backward as transformer time
}

// ---------------------------------------------------------------------------------------------
// Inference

template <typename T>
void ActNet<T>::encode_frame(const float* images, FrameEncoding& out) {
  const bool was_training = training_;
  set_training(false);
  const int H = cfg_.image_height, W = cfg_.image_width;
  const size_t img_n = static_cast<size_t>(3) * H * W;
  img_.resize({C_, 3, H, W});
  for (size_t i = 0; i < C_ * img_n; ++i) {
    const float v = images[i];
    if (!std::isfinite(v)) throw Error("encode_frame: image holds a non-finite value");
    img_[i] = v;
  }
  backbone.forward(img_, fmap_);
  input_proj.forward(fmap_, proj_);
  nn::nchw_to_tokens(proj_, tok_);
  out.features.resize(tok_.size());
  for (size_t i = 0; i < tok_.size(); ++i) out.features[i] = static_cast<float>(tok_[i]);
  out.keypoints.clear();
  set_training(was_training);
}

template <typename T>
void ActNet<T>::condition(const FrameEncoding* frames, const float* state, const FrameOverride*, float* cond) {
  const int o = cfg_.obs_horizon - 1, Ds = cfg_.state_dim;
  const size_t tl = static_cast<size_t>(C_) * L_ * E_;
  require(frames[o].features.size() == tl, "condition: frame encoding does not match the model");
  std::copy(frames[o].features.begin(), frames[o].features.end(), cond);
  std::copy(state + static_cast<size_t>(o) * Ds, state + static_cast<size_t>(o + 1) * Ds, cond + tl);
}

template <typename T>
void ActNet<T>::predict_eps(const float*, int, const float*, float*) {
  throw Error("act predicts its action chunk directly: it has no denoiser (predict_actions)");
}

template <typename T>
void ActNet<T>::predict_actions(const float* cond, float* actions) {
  const bool was_training = training_;
  set_training(false);
  const size_t tl = static_cast<size_t>(C_) * L_ * E_;
  const int Ds = cfg_.state_dim;
  tok_.resize({C_, L_, E_});
  for (size_t i = 0; i < tl; ++i) tok_[i] = static_cast<T>(cond[i]);
  state_.resize({1, Ds});
  for (int i = 0; i < Ds; ++i) state_[i] = static_cast<T>(cond[tl + i]);
  z_.zeros({1, Z_});  // the prior's mean, as ACT's inference
  policy_forward(1);
  // Clipped to the normalized range [-1, 1], as clip_sample bounds the diffusion variants' chunks:
  // the commands stay within the demonstrated limits.
  for (size_t i = 0; i < a_hat_.size(); ++i) actions[i] = std::clamp(static_cast<float>(a_hat_[i]), -1.0f, 1.0f);
  set_training(was_training);
}

template class ActNet<float>;
template class ActNet<double>;

}  // namespace dpga::policy
