#pragma once
// The ACT baseline `act` (Zhao et al., RSS 2023: action chunking with transformers; the paper's
// Table I): a conditional VAE whose decoder is a DETR transformer over the newest frame's image
// tokens, its state and the latent z, with one learned query per chunk row. It predicts the chunk
// in one pass (no diffusion) and exists in float only: the target library runs the diffusion
// variants. Sizes: the backbone of `backbone`, the transformers of `attention` (d_model, heads,
// ffn, layers, dropout), the latent of `act`.
//
// Shapes (B batch, C cameras, L = h*w tokens per camera, E = d_model, Z = act.latent_dim,
// Ta / Da action horizon / dim, Ds state dim; "newest" = observation step To - 1):
//   posterior (training only; ACT's CVAE encoder):
//     seq [B, 2 + Ta, E] = [cls_embed, encoder_joint_proj(state), encoder_action_proj(actions)]
//         + fixed 1D sine table [2 + Ta, E]  -> encoder_layers x DetrEncoderLayer -> row 0 [B, E]
//     -> latent_proj -> (mu, logvar) [B, 2Z];  z = mu + exp(logvar / 2) * noise.latent
//   policy (z = 0, the prior's mean, at inference):
//     images [B C, 3, H, W] -> ResNetBackbone (one, shared by the cameras, as ACT's) -> input_proj
//         (1x1 Conv2d) -> tokens [B C, L, E]
//     src [B, 2 + C L, E] = [latent_out_proj(z), input_proj_robot_state(state), tokens of each camera]
//     pos [B, 2 + C L, E] = [additional_pos_embed [2, E] (learned), 2D sine embedding per camera]
//     -> encoder_layers x DetrEncoderLayer -> memory
//     -> decoder_layers x DetrDecoderLayer on Ta queries (query_embed [Ta, E] = query_pos, tgt 0)
//     -> decoder_norm -> action_head Linear(E, Da) -> a_hat [B, Ta, Da]
//   L = mean |a_hat - a|  +  kl_weight * mean_b sum_z KL(N(mu, exp(logvar)) || N(0, 1))
//   predict_actions clips a_hat to [-1, 1] (the normalized limits), as clip_sample does for DDIM.
// The chunk is the window every variant predicts (it starts at the oldest observation frame, the
// executor takes rows from To - 1 on), so act runs under the same rollout protocol. Differences
// from ACT's released code, each for a reason:
// - the last decoder layer feeds the head, as ACT's paper describes (the code's
//   return_intermediate_dec takes layer 0's output, so its later layers train nothing);
// - the training recipe is every variant's here (lr 1e-4, cosine with warmup, weight decay 1e-6,
//   gradient clipping at 1, EMA weights deployed; ACT: AdamW at a constant 1e-5, weight decay
//   1e-4, no clipping, no EMA), the paper's "identical ... protocols";
// - the backbone starts from scratch with BatchNorm trained (ACT: ImageNet-pretrained, frozen
//   BatchNorm): nothing is downloaded here, and every baseline's backbone is the same;
// - chunk rows past an episode's end repeat its last action and are supervised, as for every
//   variant (ACT masks them, is_pad).
#include <vector>

#include "nn/conv2d.h"
#include "nn/linear.h"
#include "nn/norm.h"
#include "nn/resnet.h"
#include "policy/detr.h"
#include "policy/policy_net.h"

namespace dpga::policy {

template <typename T>
class ActNet : public PolicyNet<T> {
 public:
  ActNet(const PolicyConfig& cfg, uint64_t init_seed);

  const PolicyConfig& config() const override { return cfg_; }
  Variant variant() const override { return Variant::kAct; }
  nn::ParamList<T>& params() override { return params_; }
  void set_training(bool on) override;
  bool training() const override { return training_; }
  LossTerms run(const Batch& batch, const StepNoise& noise, bool backward) override;
  // features = the newest frame's tokens [C, L, E]; keypoints empty.
  void encode_frame(const float* images, FrameEncoding& out) override;
  // cond [Dg = C L E + Ds] = the newest frame's tokens, then its state; overrides ignored.
  void condition(const FrameEncoding* frames, const float* state, const FrameOverride* overrides,
                 float* cond) override;
  int cond_dim() const override { return dg_; }
  void predict_eps(const float* x, int t, const float* cond, float* eps) override;  // throws: no denoiser
  bool predicts_actions() const override { return true; }
  void predict_actions(const float* cond, float* actions) override;
  const nn::Tensor<T>& last_cond() const override { return cond_; }
  int64_t unet_macs() const override { return 0; }
  StageTimes stage_times() const override { return times_; }
  void reset_stage_times() override { times_ = StageTimes(); }
  // (mu, logvar) [B, 2Z] of the last run().
  const nn::Tensor<T>& last_posterior() const { return mulv_; }

  // Policy
  nn::ResNetBackbone<T> backbone;
  nn::Conv2d<T> input_proj;
  nn::Linear<T> input_proj_robot_state, latent_out_proj;
  nn::Parameter<T> additional_pos_embed;  // [2, E]: the latent and state tokens' positions
  std::vector<DetrEncoderLayer<T>> encoder;
  std::vector<DetrDecoderLayer<T>> decoder;
  nn::LayerNorm<T> decoder_norm;
  nn::Parameter<T> query_embed;  // [Ta, E]
  nn::Linear<T> action_head;
  // Posterior
  nn::Parameter<T> cls_embed;  // [1, E]
  nn::Linear<T> encoder_joint_proj, encoder_action_proj;
  std::vector<DetrEncoderLayer<T>> cvae_encoder;
  nn::Linear<T> latent_proj;

 private:
  // tok_ [B C, L, E], state_ [B, Ds], z_ [B, Z] -> a_hat_ [B, Ta, Da] (the policy half).
  void policy_forward(int B);
  // da_hat [B, Ta, Da] -> parameter gradients of the policy half; dz_ [B, Z] assigned.
  void policy_backward(const nn::Tensor<T>& da_hat);
  void seed_dropout(uint64_t seed);

  PolicyConfig cfg_;
  StageTimes times_;
  bool training_ = true;
  int C_ = 0, E_ = 0, L_ = 0, Z_ = 0, h_ = 0, w_ = 0, dg_ = 0;
  nn::ParamList<T> params_;
  nn::Tensor<T> pos_img_;   // [L, E] 2D sine, the same for every camera
  nn::Tensor<T> pos_seq_;   // [2 + Ta, E] the posterior's 1D sine table
  nn::Tensor<T> cond_;      // [B, Dg] as condition() builds it (consistency tests)
  // Forward activations.
  nn::Tensor<T> img_, fmap_, proj_, tok_, state_, z_, zt_, st_, src_, pos_, mem_pos_, tgt0_, qpos_, hs_, a_hat_;
  std::vector<nn::Tensor<T>> enc_out_, dec_out_;
  nn::Tensor<T> act_in_, jt_, at_, seq_, seq_pos_, cls_out_, mulv_;
  std::vector<nn::Tensor<T>> cvae_out_;
  // Gradients.
  nn::Tensor<T> g_hs_, g_dec_, g_tgt_a_, g_tgt_b_, g_qpos_, g_mem_, g_mem2_, g_pos_, g_zt_, g_st_, g_z_, g_tok_,
      g_proj_, g_fmap_, g_mulv_, g_cls_, g_seq_, g_seq2_, g_jt_, g_at_, g_ahat_;
};

}  // namespace dpga::policy
