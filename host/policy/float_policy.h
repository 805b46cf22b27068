#pragma once
// The float policy that evaluation drives: a trained checkpoint behind reset() / act().
//
//   FloatPolicy p("runs/x/final.ckpt");          // EMA weights, DDIM (config.diffusion.ddim_steps)
//   p.reset();
//   KeypointOverridePx first = corrected_clicks; // optional, per camera [K] (u, v) px + mask
//   auto out = p.act(obs, &first, seed);          // out.actions [Ta, Da] raw, out.keypoints_px
//   ... each further step: p.act(obs_t, &tracked_t, seed_t) ...
//
// Observation history: the model conditions on the last obs_horizon frames; each act()/observe()
// encodes the new frame once and keeps the previous encodings. Right after reset() the history
// is padded with the first frame (and its override), as the training windows are.
// act conditions on the newest frame only (ACT) and predicts the chunk without a sampler.
// For mop-* the markers are drawn on (a copy of) the images at the override keypoints before
// encoding, as in training; without an override no marker is drawn.
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "diffusion/schedule.h"
#include "policy/checkpoint.h"
#include "policy/model.h"

namespace dpga::policy {

struct Observation {
  std::vector<const uint8_t*> images;  // per config camera: H x W x 3 uint8 RGB (row-major HWC)
  std::vector<double> state;           // raw state [Ds] (6 joints [rad], gripper [0, 1])
};

// Keypoints that replace the prediction for one frame, in pixels of the config's image size.
struct KeypointOverridePx {
  std::vector<double> pixels;  // [C, K, 2] (u, v)
  std::vector<uint8_t> mask;   // [C, K] 1 = use this keypoint
};

struct PolicyAction {
  int horizon = 0, dim = 0;
  std::vector<double> actions;       // [Ta, Da] raw (unnormalised) absolute targets
  std::vector<double> keypoints_px;  // [C, K, 2] predicted for the newest frame; empty for dp / mop-*
};

enum class SamplerKind { kDdim, kDdpm };
// Where the sampler's Gaussian noise comes from. kHost: the trainer's RNG (nn::Rng). kTarget: the
// target library's stream for the same seed (gaussian_fill_q12 / 4096: x_T at index 0, the z of
// sampler step k at (k + 1) * Ta * Da, shared/include/dpga_shared/model_format.h), so that a float
// and a target rollout with the same seed draw the same noise (common random numbers: their paired
// outcomes differ by what quantization changes, not by the draw).
enum class NoiseSource { kHost, kTarget };

struct FloatPolicyOptions {
  bool use_ema = true;              // false: the raw (non-averaged) weights
  SamplerKind sampler = SamplerKind::kDdim;
  int ddim_steps = 0;               // 0 = config.diffusion.ddim_steps
  double ddim_eta = -1;             // < 0 = config.diffusion.ddim_eta
  NoiseSource noise = NoiseSource::kHost;
};

// The target's noise as floats: out[i] = gaussian_q12(seed, kNoiseStream, first + i) / 4096.
void target_noise(uint64_t seed, uint64_t first, float* out, size_t count);

class FloatPolicy {
 public:
  explicit FloatPolicy(const std::string& checkpoint_path, const FloatPolicyOptions& options = {});
  FloatPolicy(const Checkpoint& checkpoint, const FloatPolicyOptions& options = {});
  ~FloatPolicy();

  const PolicyConfig& config() const;
  Variant variant() const;
  const Normalizer& state_normalizer() const { return state_norm_; }
  const Normalizer& action_normalizer() const { return action_norm_; }
  const nlohmann::json& meta() const { return meta_; }
  Model& model() { return *model_; }

  // Forgets the observation history (start of a rollout).
  void reset();
  // Encodes one frame into the history; returns the predicted keypoints of that frame [C, K, 2]
  // in pixels (empty for dp / mop-*). Throws dpga::Error on a wrong camera count / state size.
  std::vector<double> observe(const Observation& obs, const KeypointOverridePx* override = nullptr);
  // Samples an action chunk conditioned on the history; the initial noise (and DDPM's per-step
  // noise) come from noise_seed, so a rollout is reproducible. act predicts it in one pass (the
  // seed unused).
  PolicyAction sample(uint64_t noise_seed);
  // observe() + sample().
  PolicyAction act(const Observation& obs, const KeypointOverridePx* override, uint64_t noise_seed);

 private:
  void init(const Checkpoint& ckpt);
  void sample_chunk(uint64_t noise_seed);
  struct Frame {
    FrameEncoding enc;
    FrameOverride ovr;
    std::vector<float> state;  // normalised [Ds]
    std::vector<double> kp_px;
  };
  FloatPolicyOptions opt_;
  nlohmann::json meta_;
  std::unique_ptr<Model> model_;
  Normalizer state_norm_, action_norm_;
  diffusion::NoiseSchedule schedule_;
  std::unique_ptr<diffusion::DdimSampler> ddim_;
  std::unique_ptr<diffusion::DdpmSampler> ddpm_;
  std::deque<Frame> history_;
  std::vector<float> images_, cond_, x_, eps_, z_;
  std::vector<uint8_t> marked_;
};

}  // namespace dpga::policy
