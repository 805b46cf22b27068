#include "policy/float_policy.h"

#include <cmath>

#include "dpga_shared/gaussian.h"
#include "dpga_shared/model_format.h"
#include "nn/rng.h"
#include "policy/markers.h"
#include "policy/trainer.h"
#include "util/error.h"

namespace dpga::policy {

void target_noise(uint64_t seed, uint64_t first, float* out, size_t count) {
  int16_t q[64];
  for (size_t i0 = 0; i0 < count; i0 += 64) {
    const size_t len = count - i0 < 64 ? count - i0 : 64;
    gaussian_fill_q12(q, len, seed, fmt::kNoiseStream, first + i0);
    for (size_t i = 0; i < len; ++i) out[i0 + i] = static_cast<float>(q[i]) / 4096.0f;
  }
}

FloatPolicy::FloatPolicy(const std::string& path, const FloatPolicyOptions& o) : opt_(o) { init(load_checkpoint(path)); }
FloatPolicy::FloatPolicy(const Checkpoint& ckpt, const FloatPolicyOptions& o) : opt_(o) { init(ckpt); }
FloatPolicy::~FloatPolicy() = default;

void FloatPolicy::init(const Checkpoint& ckpt) {
  meta_ = ckpt.meta;
  PolicyConfig cfg;
  Variant variant;
  try {
    cfg = PolicyConfig::from_json(meta_.at("config"));
    variant = parse_variant(meta_.at("variant").get<std::string>());
    state_norm_ = Normalizer::from_json(meta_.at("state_normalizer"));
    action_norm_ = Normalizer::from_json(meta_.at("action_normalizer"));
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("checkpoint metadata is malformed: ") + e.what());
  }
  require(static_cast<int>(state_norm_.min.size()) == cfg.state_dim &&
              static_cast<int>(action_norm_.min.size()) == cfg.action_dim,
          "checkpoint normalizers do not match its config");
  // The one check of sampler options against act: dpga eval and offline-eval meet it here.
  require(variant_is_diffusion(variant) ||
              (opt_.sampler == SamplerKind::kDdim && opt_.ddim_steps == 0 && opt_.ddim_eta < 0 && opt_.noise == NoiseSource::kHost),
          "sampler options apply to the diffusion variants: act predicts its chunk in one pass");
  model_ = Model::create(cfg, variant, 0);
  load_weights(ckpt, opt_.use_ema ? "ema/" : "param/", model_->params());
  model_->set_training(false);
  schedule_ = diffusion::NoiseSchedule::make(cfg.diffusion.train_steps, cfg.diffusion.beta_schedule);
  const int steps = opt_.ddim_steps > 0 ? opt_.ddim_steps : cfg.diffusion.ddim_steps;
  const double eta = opt_.ddim_eta >= 0 ? opt_.ddim_eta : cfg.diffusion.ddim_eta;
  ddim_ = std::make_unique<diffusion::DdimSampler>(schedule_, steps, cfg.diffusion.clip_sample, eta);
  ddpm_ = std::make_unique<diffusion::DdpmSampler>(schedule_, cfg.diffusion.clip_sample);
  cond_.resize(model_->cond_dim());
}

const PolicyConfig& FloatPolicy::config() const { return model_->config(); }
Variant FloatPolicy::variant() const { return model_->variant(); }

void FloatPolicy::reset() { history_.clear(); }

std::vector<double> FloatPolicy::observe(const Observation& obs, const KeypointOverridePx* ovr) {
  const PolicyConfig& cfg = config();
  const int C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera, H = cfg.image_height, W = cfg.image_width;
  require(static_cast<int>(obs.images.size()) == C,
          "policy observation has " + std::to_string(obs.images.size()) + " images, the model " + std::to_string(C) + " cameras");
  require(static_cast<int>(obs.state.size()) == cfg.state_dim,
          "policy observation state has " + std::to_string(obs.state.size()) + " values, expected " + std::to_string(cfg.state_dim));
  if (ovr) {
    require(ovr->pixels.size() == static_cast<size_t>(C) * K * 2 && ovr->mask.size() == static_cast<size_t>(C) * K,
            "keypoint override must hold [C, K, 2] pixels and a [C, K] mask");
  }
  Frame f;
  if (ovr) {
    f.ovr.keypoints.resize(ovr->pixels.size());
    f.ovr.mask = ovr->mask;
    for (size_t i = 0; i < ovr->pixels.size(); i += 2) {
      const double u = ovr->pixels[i], v = ovr->pixels[i + 1];
      f.ovr.keypoints[i] = pixel_to_unit(u, W);
      f.ovr.keypoints[i + 1] = pixel_to_unit(v, H);
    }
  }
  const size_t img = static_cast<size_t>(3) * H * W;
  images_.resize(C * img);
  for (int c = 0; c < C; ++c) {
    const uint8_t* src = obs.images[c];
    require(src != nullptr, "policy observation has a null image");
    image_to_network(src, H, W, &images_[c * img]);
  }
  // mop-*: markers at the override keypoints, drawn on the network input as in training.
  if (ovr && (variant() == Variant::kMopBox || variant() == Variant::kMopPoint))
    for (int c = 0; c < C; ++c)
      draw_markers_chw(&images_[c * img], W, H, &ovr->pixels[static_cast<size_t>(c) * K * 2], &ovr->mask[static_cast<size_t>(c) * K],
                       K, marker_kind(variant()), default_marker_style(W));
  model_->encode_frame(images_.data(), f.enc);
  f.state.resize(cfg.state_dim);
  for (int i = 0; i < cfg.state_dim; ++i) {
    require(std::isfinite(obs.state[i]), "policy observation state is not finite");
    f.state[i] = state_norm_.normalize(i, obs.state[i]);
  }
  for (size_t i = 0; i + 1 < f.enc.keypoints.size(); i += 2) {
    f.kp_px.push_back(unit_to_pixel(f.enc.keypoints[i], W));
    f.kp_px.push_back(unit_to_pixel(f.enc.keypoints[i + 1], H));
  }
  // Pad with the first frame after reset (as the dataset windows repeat their first frame).
  if (history_.empty())
    for (int o = 0; o + 1 < cfg.obs_horizon; ++o) history_.push_back(f);
  history_.push_back(std::move(f));
  while (static_cast<int>(history_.size()) > cfg.obs_horizon) history_.pop_front();
  return history_.back().kp_px;
}

PolicyAction FloatPolicy::sample(uint64_t noise_seed) {
  require(!history_.empty(), "policy: sample() before any observe()");
  const PolicyConfig& cfg = config();
  const int Ta = cfg.action_horizon, Da = cfg.action_dim;
  std::vector<FrameEncoding> encs;
  std::vector<FrameOverride> ovrs;
  std::vector<float> state;
  bool any_override = false;
  for (const Frame& f : history_) {
    encs.push_back(f.enc);
    ovrs.push_back(f.ovr);
    any_override |= !f.ovr.mask.empty();
    state.insert(state.end(), f.state.begin(), f.state.end());
  }
  model_->condition(encs.data(), state.data(), any_override ? ovrs.data() : nullptr, cond_.data());
  const int n = Ta * Da;
  x_.resize(n);
  if (model_->predicts_actions()) {
    model_->predict_actions(cond_.data(), x_.data());  // act: one pass, no noise
  } else {
    sample_chunk(noise_seed);
  }
  PolicyAction out;
  out.horizon = Ta;
  out.dim = Da;
  out.actions.resize(n);
  for (int a = 0; a < Ta; ++a)
    for (int i = 0; i < Da; ++i) out.actions[a * Da + i] = action_norm_.unnormalize(i, x_[a * Da + i]);
  out.keypoints_px = history_.back().kp_px;
  return out;
}

// The sampler (DDIM or DDPM) over the denoiser, from cond_: x_ [Ta, Da] normalized.
void FloatPolicy::sample_chunk(uint64_t noise_seed) {
  const PolicyConfig& cfg = config();
  const int n = cfg.action_horizon * cfg.action_dim;
  eps_.resize(n), z_.resize(n);
  nn::Rng rng(noise_seed);
  // draw(v, k): v <- the noise of sampler step k (-1: x_T), from the chosen source.
  auto draw = [&](std::vector<float>& v, int64_t k) {
    if (opt_.noise == NoiseSource::kTarget) {
      target_noise(noise_seed, static_cast<uint64_t>(k + 1) * static_cast<uint64_t>(n), v.data(), v.size());
    } else {
      for (float& e : v) e = static_cast<float>(rng.normal());
    }
  };
  draw(x_, -1);
  if (opt_.sampler == SamplerKind::kDdim) {
    const auto& ts = ddim_->timesteps();
    for (size_t k = 0; k < ts.size(); ++k) {
      model_->predict_eps(x_.data(), ts[k], cond_.data(), eps_.data());
      const bool noisy = ddim_->needs_noise(static_cast<int>(k));
      if (noisy) draw(z_, static_cast<int64_t>(k));
      ddim_->step(static_cast<int>(k), eps_.data(), x_.data(), n, noisy ? z_.data() : nullptr);
    }
  } else {
    for (int t = cfg.diffusion.train_steps - 1; t >= 0; --t) {
      model_->predict_eps(x_.data(), t, cond_.data(), eps_.data());
      draw(z_, cfg.diffusion.train_steps - 1 - t);
      ddpm_->step(t, eps_.data(), z_.data(), x_.data(), n);
    }
  }
}

PolicyAction FloatPolicy::act(const Observation& obs, const KeypointOverridePx* ovr, uint64_t noise_seed) {
  observe(obs, ovr);
  return sample(noise_seed);
}

}  // namespace dpga::policy
