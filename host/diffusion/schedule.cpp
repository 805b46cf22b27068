#include "diffusion/schedule.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace dpga::diffusion {

NoiseSchedule NoiseSchedule::make(int train_steps, const std::string& beta_schedule) {
  require(train_steps >= 2, "diffusion train_steps must be >= 2");
  NoiseSchedule s;
  s.train_steps = train_steps;
  s.betas.resize(train_steps);
  if (beta_schedule == "squaredcos_cap_v2") {
    // betas_for_alpha_bar with alpha_bar(t) = cos((t + 0.008) / 1.008 * pi / 2)^2, max_beta 0.999.
    auto alpha_bar = [](double t) {
      double c = std::cos((t + 0.008) / 1.008 * M_PI / 2);
      return c * c;
    };
    for (int i = 0; i < train_steps; ++i) {
      double t1 = double(i) / train_steps, t2 = double(i + 1) / train_steps;
      s.betas[i] = std::min(1.0 - alpha_bar(t2) / alpha_bar(t1), 0.999);
    }
  } else if (beta_schedule == "linear") {
    for (int i = 0; i < train_steps; ++i) s.betas[i] = 1e-4 + (0.02 - 1e-4) * i / (train_steps - 1);
  } else {
    throw Error("unknown beta_schedule '" + beta_schedule + "' (squaredcos_cap_v2, linear)");
  }
  s.alphas_cumprod.resize(train_steps);
  double acc = 1.0;
  for (int i = 0; i < train_steps; ++i) {
    acc *= 1.0 - s.betas[i];
    s.alphas_cumprod[i] = acc;
  }
  return s;
}

void add_noise(const NoiseSchedule& s, int t, const float* x0, const float* eps, float* xt, int n) {
  const float a = static_cast<float>(std::sqrt(s.alphas_cumprod[t]));
  const float b = static_cast<float>(std::sqrt(1.0 - s.alphas_cumprod[t]));
  for (int i = 0; i < n; ++i) xt[i] = a * x0[i] + b * eps[i];
}

DdimSampler::DdimSampler(const NoiseSchedule& s, int steps, bool clip, double eta) : clip_(clip), eta_(eta) {
  require(steps >= 1 && steps <= s.train_steps, "ddim steps must be in [1, train_steps]");
  require(eta >= 0 && eta <= 1, "ddim eta must be in [0, 1]");
  const int ratio = s.train_steps / steps;
  for (int k = steps - 1; k >= 0; --k) timesteps_.push_back(k * ratio);
  for (int t : timesteps_) {
    DdimStepCoeffs c;
    c.t = t;
    c.prev_t = t - ratio;
    const double ab = s.alphas_cumprod[t];
    const double ab_prev = c.prev_t >= 0 ? s.alphas_cumprod[c.prev_t] : 1.0;  // set_alpha_to_one
    c.inv_sqrt_ab = 1.0 / std::sqrt(ab);
    c.sqrt_1mab_over_sab = std::sqrt(1.0 - ab) / std::sqrt(ab);
    c.sqrt_ab_prev = std::sqrt(ab_prev);
    c.sigma = eta * std::sqrt((1.0 - ab_prev) / (1.0 - ab)) * std::sqrt(1.0 - ab / ab_prev);
    c.dir_eps = std::sqrt(std::max(0.0, 1.0 - ab_prev - c.sigma * c.sigma));
    coeffs_.push_back(c);
  }
}

void DdimSampler::step(int k, const float* eps, float* x, int n, const float* z) const {
  const DdimStepCoeffs& c = coeffs_.at(k);
  require(c.sigma == 0 || z != nullptr, "DDIM step with eta > 0 needs noise");
  for (int i = 0; i < n; ++i) {
    double x0 = c.inv_sqrt_ab * x[i] - c.sqrt_1mab_over_sab * eps[i];
    if (clip_) x0 = std::clamp(x0, -1.0, 1.0);
    double next = c.sqrt_ab_prev * x0 + c.dir_eps * eps[i];
    if (c.sigma > 0) next += c.sigma * z[i];
    x[i] = static_cast<float>(next);
  }
}

DdpmSampler::DdpmSampler(const NoiseSchedule& s, bool clip) : s_(&s), clip_(clip) {}

void DdpmSampler::step(int t, const float* eps, const float* z, float* x, int n) const {
  const NoiseSchedule& s = *s_;
  const double ab = s.alphas_cumprod[t];
  const double ab_prev = t > 0 ? s.alphas_cumprod[t - 1] : 1.0;
  const double beta = 1.0 - ab / ab_prev;  // current beta_t
  // Posterior mean coefficients (DDPM eq. 7) and fixed_small variance.
  const double c0 = std::sqrt(ab_prev) * beta / (1.0 - ab);
  const double ct = std::sqrt(1.0 - beta) * (1.0 - ab_prev) / (1.0 - ab);
  const double var = std::max((1.0 - ab_prev) / (1.0 - ab) * beta, 1e-20);
  for (int i = 0; i < n; ++i) {
    double x0 = (x[i] - std::sqrt(1.0 - ab) * eps[i]) / std::sqrt(ab);
    if (clip_) x0 = std::clamp(x0, -1.0, 1.0);
    double mean = c0 * x0 + ct * x[i];
    x[i] = static_cast<float>(t > 0 ? mean + std::sqrt(var) * z[i] : mean);
  }
}

}  // namespace dpga::diffusion
