#pragma once
// Noise schedules and samplers of the diffusion policy, with diffusers' semantics (the
// reference implementation Diffusion Policy and DP-GA use):
//   DDPMScheduler(num_train_timesteps=100, beta_schedule="squaredcos_cap_v2",
//                 variance_type="fixed_small", clip_sample=True, prediction_type="epsilon")
//   DDIMScheduler(same betas, set_alpha_to_one=True, steps_offset=0, eta), 8 inference steps.
// eta = 0 is the deterministic DDIM of the spec; eta = 1 adds the DDPM-sized posterior
// noise at each of the 8 steps — our under-trained m7 models need it (docs/training.md, "DDIM eta").
//
// Shapes: a sample x is a flat vector (action chunk H x D, row-major), eps has the same size.
// The target library uses the same DDIM coefficients, exported by the quantizer (ddim_step_coeffs).
#include <cstdint>
#include <string>
#include <vector>

namespace dpga::diffusion {

struct NoiseSchedule {
  int train_steps = 100;
  std::vector<double> betas;           // [train_steps]
  std::vector<double> alphas_cumprod;  // [train_steps], prod_{s<=t} (1 - beta_s)

  // "squaredcos_cap_v2" (Nichol & Dhariwal cosine, betas capped at 0.999) or "linear".
  static NoiseSchedule make(int train_steps, const std::string& beta_schedule);
};

// Forward process q(x_t | x_0): x_t = sqrt(ab_t) x0 + sqrt(1 - ab_t) eps.
void add_noise(const NoiseSchedule& s, int t, const float* x0, const float* eps, float* xt, int n);

// Coefficients of one DDIM step from timestep t to prev_t (prev_t < 0 -> alpha_prev = 1):
//   x0_hat = clip((x_t - sqrt(1-ab_t) * eps) / sqrt(ab_t), -1, 1)      (clip only if clip_sample)
//   sigma  = eta * sqrt((1 - ab_prev) / (1 - ab_t)) * sqrt(1 - ab_t / ab_prev)   (DDIM eq. 16)
//   x_prev = sqrt(ab_prev) * x0_hat + sqrt(1 - ab_prev - sigma^2) * eps + sigma * z,  z ~ N(0, I)
// (sigma = 0 on the last step, where ab_prev = 1.)
struct DdimStepCoeffs {
  int t = 0, prev_t = 0;
  double inv_sqrt_ab;        // 1 / sqrt(ab_t)
  double sqrt_1mab_over_sab; // sqrt(1 - ab_t) / sqrt(ab_t)
  double sqrt_ab_prev;       // sqrt(ab_prev)
  double dir_eps;            // sqrt(1 - ab_prev - sigma^2) (= sqrt(1 - ab_prev) for eta = 0)
  double sigma;              // the noise's standard deviation (0 for eta = 0)
};

class DdimSampler {
 public:
  DdimSampler(const NoiseSchedule& s, int inference_steps, bool clip_sample = true, double eta = 0);
  // diffusers' "leading" spacing: t_k = (k * (T / steps)) for k = steps-1 .. 0.
  const std::vector<int>& timesteps() const { return timesteps_; }
  const std::vector<DdimStepCoeffs>& steps() const { return coeffs_; }
  // One update in place: x <- x_prev(x, eps, z) for step index k (0 = first, noisiest); z is unit
  // Gaussian noise [n], needed when steps()[k].sigma > 0 (needs_noise(k)), else may be null.
  void step(int k, const float* eps, float* x, int n, const float* z = nullptr) const;
  bool needs_noise(int k) const { return coeffs_.at(k).sigma > 0; }
  double eta() const { return eta_; }

 private:
  std::vector<int> timesteps_;
  std::vector<DdimStepCoeffs> coeffs_;
  bool clip_;
  double eta_;
};

class DdpmSampler {
 public:
  DdpmSampler(const NoiseSchedule& s, bool clip_sample = true);
  // One ancestral step at timestep t (T-1 .. 0): needs unit Gaussian noise `z` (ignored at t = 0).
  void step(int t, const float* eps, const float* z, float* x, int n) const;

 private:
  const NoiseSchedule* s_;
  bool clip_;
};

}  // namespace dpga::diffusion
