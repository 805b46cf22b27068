#include "policy/attn_enc.h"

#include "nn/embedding.h"
#include "nn/ops.h"
#include "policy/stopwatch.h"
#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

template <typename T>
AttnEnc<T>::AttnEnc(const PolicyConfig& cfg, nn::Rng& rng)
    : backbone(cfg.backbone.stage_widths, 3, rng, cfg.backbone.blocks_per_stage),
      input_proj({cfg.backbone.stage_widths.back(), cfg.attention.d_model, 1, 1, 0, true}, rng),
      decoder_norm(cfg.attention.d_model),
      head(cfg.attention.d_model, 2, true, rng),
      K_(cfg.attention.keypoints_per_camera),
      E_(cfg.attention.d_model),
      h_(cfg.feature_rows()),
      w_(cfg.feature_cols()) {
  const auto& a = cfg.attention;
  require(E_ >= 2, "AttnEnc: d_model must be >= 2 for the coordinate head's pseudoinverse");
  for (int i = 0; i < a.encoder_layers; ++i) encoder.emplace_back(E_, a.heads, a.ffn_dim, a.dropout, rng);
  for (int i = 0; i < a.decoder_layers; ++i) decoder.emplace_back(E_, a.heads, a.ffn_dim, a.dropout, rng);
  require(!decoder.empty(), "AttnEnc: needs at least one decoder layer (the keypoint queries)");
  // nn.Embedding's default init: N(0, 1).
  query_embed.init_shape({K_, E_}, nn::ParamKind::NoDecay);
  for (T& v : query_embed.value.data) v = static_cast<T>(rng.normal());
  // The positional embedding is the same for every image: [1, E, h, w] -> tokens [L, E].
  Tensor<T> pe, pt;
  nn::position_embedding_sine(E_, h_, w_, pe);
  nn::nchw_to_tokens(pe, pt);
  pos_one_ = pt;
  pos_one_.resize({h_ * w_, E_});
  enc_out_.resize(encoder.size());
  dec_out_.resize(decoder.size());
}

template <typename T>
void AttnEnc<T>::collect(nn::ParamList<T>& list, const std::string& prefix) {
  backbone.collect(list, nn::join_name(prefix, "backbone"));
  input_proj.collect(list, nn::join_name(prefix, "input_proj"));
  for (size_t i = 0; i < encoder.size(); ++i)
    encoder[i].collect(list, nn::join_name(prefix, "encoder.layers." + std::to_string(i)));
  for (size_t i = 0; i < decoder.size(); ++i)
    decoder[i].collect(list, nn::join_name(prefix, "decoder.layers." + std::to_string(i)));
  decoder_norm.collect(list, nn::join_name(prefix, "decoder.norm"));
  list.add(nn::join_name(prefix, "query_embed"), query_embed);
  head.collect(list, nn::join_name(prefix, "head"));
}

template <typename T>
void AttnEnc<T>::set_training(bool on) {
  backbone.set_training(on);
  for (auto& l : encoder) l.set_training(on);
  for (auto& l : decoder) l.set_training(on);
}

template <typename T>
void AttnEnc<T>::seed_dropout(uint64_t seed, uint64_t stream) {
  const nn::Rng base(seed, 0xa7e0 + stream);
  for (size_t i = 0; i < encoder.size(); ++i) encoder[i].seed_dropout(base.split(i));
  for (size_t i = 0; i < decoder.size(); ++i) decoder[i].seed_dropout(base.split(100 + i));
}

namespace {
// y [N, rows, E] = x [rows, E] repeated N times.
template <typename T>
void broadcast_rows(const Tensor<T>& x, int N, Tensor<T>& y) {
  const size_t n = x.size();
  y.resize({N, x.dim(0), x.dim(1)});
  for (int i = 0; i < N; ++i) std::copy(x.data.begin(), x.data.end(), y.data.begin() + i * n);
}
}  // namespace

template <typename T>
void AttnEnc<T>::forward(const Tensor<T>& images, Tensor<T>& f, Tensor<T>& p) {
  require(images.rank() == 4 && images.dim(1) == 3, "AttnEnc: images " + nn::shape_str(images.shape) +
                                                        " are not [N, 3, H, W]");
  const int N = images.dim(0);
  const Stopwatch sw;
  backbone.forward(images, fmap_);
  backbone_seconds += sw.seconds();
  require(fmap_.dim(2) == h_ && fmap_.dim(3) == w_, "AttnEnc: feature map " + nn::shape_str(fmap_.shape) +
                                                        " does not match the config's image size");
  input_proj.forward(fmap_, proj_);
  nn::nchw_to_tokens(proj_, src_);
  if (pos_.rank() != 3 || pos_.dim(0) != N) {
    broadcast_rows(pos_one_, N, pos_);
    tgt0_.zeros({N, K_, E_});
  }
  broadcast_rows(query_embed.value, N, qpos_);
  const Tensor<T>& memory = encoder_stack_forward(encoder, src_, pos_, enc_out_);
  nn::add(memory, pos_, mem_pos_);
  decoder_norm.forward(decoder_stack_forward(decoder, tgt0_, qpos_, memory, mem_pos_, dec_out_), f);
  head.forward(f, p);
}

template <typename T>
void AttnEnc<T>::backward(const Tensor<T>* df, const Tensor<T>* dp) {
  const int N = tgt0_.dim(0);
  // f feeds the head and the caller's losses / conditioning.
  if (dp) {
    head.backward(*dp, &g_f_);
    if (df) nn::add_into(g_f_, *df);
  } else {
    require(df != nullptr, "AttnEnc: backward needs df or dp");
    g_f_ = *df;
  }
  decoder_norm.backward(g_f_, g_dec_);
  g_qpos_.zeros({N, K_, E_});
  const Tensor<T>& memory = encoder.empty() ? src_ : enc_out_.back();
  g_mem_.zeros_like(memory);
  decoder_stack_backward(decoder, g_dec_, g_tgt_a_, g_tgt_b_, g_qpos_, g_mem_);
  // query_embed is broadcast over the N images: sum.
  T* gq = query_embed.grad.ptr();
  const size_t ke = static_cast<size_t>(K_) * E_;
  for (int n = 0; n < N; ++n)
    for (size_t i = 0; i < ke; ++i) gq[i] += g_qpos_[n * ke + i];
  const Tensor<T>& g_src = encoder_stack_backward(encoder, g_mem_, g_mem2_);
  nn::tokens_to_nchw(g_src, h_, w_, g_proj_);
  input_proj.backward(g_proj_, &g_fmap_);
  const Stopwatch sw;
  backbone.backward(g_fmap_);
  backbone_seconds += sw.seconds();
}

template class AttnEnc<float>;
template class AttnEnc<double>;

}  // namespace dpga::policy
