#include "policy/policy_net.h"

#include <cmath>
#include <string>

#include "policy/act_model.h"
#include "policy/dp_model.h"
#include "policy/dpga_model.h"
#include "util/error.h"

namespace dpga::policy {

using nn::Tensor;

namespace {
void check_size(size_t got, size_t want, const char* what) {
  require(got == want, std::string("batch: '") + what + "' has " + std::to_string(got) + " values, expected " +
                           std::to_string(want));
}
void check_finite(const std::vector<float>& v, const char* what) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))  // (no require(): its message would be built for every element)
      throw Error(std::string("batch: '") + what + "' holds a non-finite value at index " + std::to_string(i));
}
}  // namespace

void check_batch(const PolicyConfig& cfg, const Batch& b, bool needs_keypoints) {
  require(b.B > 0, "batch: empty batch");
  const size_t B = b.B, To = cfg.obs_horizon, C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera;
  check_size(b.images.size(), B * To * C * 3 * cfg.image_height * cfg.image_width, "images");
  check_size(b.state.size(), B * To * cfg.state_dim, "state");
  check_size(b.actions.size(), B * cfg.action_horizon * cfg.action_dim, "actions");
  check_finite(b.images, "images");
  check_finite(b.state, "state");
  check_finite(b.actions, "actions");
  if (needs_keypoints) {
    check_size(b.keypoints.size(), B * To * C * K * 2, "keypoints");
    check_size(b.kp_valid.size(), B * To * C * K, "kp_valid");
    check_finite(b.keypoints, "keypoints");
  }
}

void check_noise(const PolicyConfig& cfg, const Batch& b, const StepNoise& n, bool needs_routes) {
  require(static_cast<int>(n.timesteps.size()) == b.B, "step noise: needs one timestep per sample");
  for (int t : n.timesteps)
    require(t >= 0 && t < cfg.diffusion.train_steps, "step noise: timestep " + std::to_string(t) + " out of range");
  require(n.noise.size() == static_cast<size_t>(b.B) * cfg.action_horizon * cfg.action_dim,
          "step noise: 'noise' must be [B, Ta, Da]");
  const size_t routes = static_cast<size_t>(b.B) * cfg.obs_horizon * cfg.num_cameras() *
                        cfg.attention.keypoints_per_camera;
  require(n.route_override.size() == routes || (!needs_routes && n.route_override.empty()),
          "step noise: 'route_override' must be [B, To, C, K]");
}

// ============================== DiffusionHead ==============================================
template <typename T>
DiffusionHead<T>::DiffusionHead(const PolicyConfig& cfg, int cond_dim, nn::Rng& rng)
    : unet(cfg.unet, cfg.action_dim, cond_dim, rng),
      sched_(diffusion::NoiseSchedule::make(cfg.diffusion.train_steps, cfg.diffusion.beta_schedule)),
      ta_(cfg.action_horizon),
      da_(cfg.action_dim),
      dg_(cond_dim) {}

template <typename T>
double DiffusionHead<T>::forward(const Batch& batch, const StepNoise& noise, const Tensor<T>& cond) {
  const int B = batch.B, n = ta_ * da_;
  xt_.resize({B, ta_, da_});
  t_.resize(B);
  for (int b = 0; b < B; ++b) {
    const int t = noise.timesteps[b];
    t_[b] = t;
    // add_noise of diffusion/schedule.h, evaluated in T (double in the gradient check).
    const double sa = std::sqrt(sched_.alphas_cumprod[t]), sb = std::sqrt(1.0 - sched_.alphas_cumprod[t]);
    for (int i = 0; i < n; ++i)
      xt_[static_cast<size_t>(b) * n + i] =
          static_cast<T>(sa * batch.actions[static_cast<size_t>(b) * n + i] + sb * noise.noise[static_cast<size_t>(b) * n + i]);
  }
  unet.forward(xt_, t_, cond, eps_hat_);
  noise_ = noise.noise;
  double s = 0;
  for (size_t i = 0; i < eps_hat_.size(); ++i) {
    const double d = double(eps_hat_[i]) - noise_[i];
    s += d * d;
  }
  return s / eps_hat_.size();
}

template <typename T>
void DiffusionHead<T>::backward(double scale, Tensor<T>& dcond) {
  deps_.resize(eps_hat_.shape);
  const double k = 2.0 * scale / eps_hat_.size();
  for (size_t i = 0; i < eps_hat_.size(); ++i) deps_[i] = static_cast<T>(k * (double(eps_hat_[i]) - noise_[i]));
  unet.backward(deps_, &dcond);
}

template <typename T>
void DiffusionHead<T>::predict_eps(const float* x, int t, const float* cond, float* eps) {
  require(t >= 0 && t < sched_.train_steps, "predict_eps: timestep " + std::to_string(t) + " out of range");
  x1_.resize({1, ta_, da_});
  for (int i = 0; i < ta_ * da_; ++i) x1_[i] = x[i];
  c1_.resize({1, dg_});
  for (int i = 0; i < dg_; ++i) c1_[i] = cond[i];
  t1_.assign(1, static_cast<double>(t));
  unet.forward(x1_, t1_, c1_, e1_);
  for (int i = 0; i < ta_ * da_; ++i) eps[i] = static_cast<float>(e1_[i]);
}

template <typename T>
std::unique_ptr<PolicyNet<T>> make_policy_net(const PolicyConfig& cfg, Variant variant, uint64_t init_seed) {
  if (variant_uses_keypoints(variant)) return std::make_unique<DpgaNet<T>>(cfg, variant, init_seed);
  if (variant == Variant::kAct) return std::make_unique<ActNet<T>>(cfg, init_seed);
  return std::make_unique<DpNet<T>>(cfg, variant, init_seed);
}

template <typename T>
void PolicyNet<T>::predict_actions(const float*, float*) {
  throw Error("variant '" + variant_name(variant()) + "' is a diffusion policy: it has no predict_actions (sample with predict_eps)");
}

template class PolicyNet<float>;
template class PolicyNet<double>;
template class DiffusionHead<float>;
template class DiffusionHead<double>;
template std::unique_ptr<PolicyNet<float>> make_policy_net(const PolicyConfig&, Variant, uint64_t);
template std::unique_ptr<PolicyNet<double>> make_policy_net(const PolicyConfig&, Variant, uint64_t);

}  // namespace dpga::policy
