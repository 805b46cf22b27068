#pragma once
// Training samples from recorded + annotated episodes, as Diffusion Policy's SequenceSampler:
// a window of `action_horizon` steps starting at the first observation step, padded by repeating
// the first/last frame (pad_before = obs_horizon - 1, pad_after = action_execute - 1), so every
// frame of every episode can be the current observation.
//
// Shapes (B = batch, To = obs horizon, Ta = action horizon, C = cameras, K = keypoints per
// camera, H x W image):
//   images    [B, To, C, 3, H, W]  float in [-1, 1)  ((x - 128) / 128: exactly int8 q = x - 128 at
//                                   scale 1/128, zero point 0, so the quantized input needs no offset)
//   state     [B, To, Ds]           normalized to [-1, 1] by the dataset's per-dimension limits
//   actions   [B, Ta, Da]           normalized the same way
//   keypoints [B, To, C, K, 2]      pixel coordinates mapped to [-1, 1]: u' = 2u/(W-1) - 1
//   kp_valid  [B, To, C, K]         1 where the annotation is valid (clicked/tracked/static)
#include <cstdint>
#include <string>
#include <vector>

#include "data/episode.h"
#include "policy/config.h"

namespace dpga::policy {

// Per-dimension affine map of DP's LinearNormalizer(mode="limits"): [min, max] -> [-1, 1].
// Dimensions with max - min < 1e-4 map to 0 (constant in the data).
struct Normalizer {
  std::vector<double> min, max;
  static Normalizer fit(const std::vector<const data::RowMatrixXd*>& mats);
  double scale(int i) const;  // 2 / (max - min) or 0
  float normalize(int i, double x) const;
  double unnormalize(int i, float y) const;
  nlohmann::json to_json() const;
  static Normalizer from_json(const nlohmann::json& j);
};

// uint8 HWC frame -> float CHW in [-1, 1) ((x - 128) / 128), the network's image input.
void image_to_network(const uint8_t* hwc, int height, int width, float* chw);

// Normalised pixel coordinates (see the legend above).
inline float pixel_to_unit(double u, int size) { return static_cast<float>(2.0 * u / (size - 1) - 1.0); }
inline double unit_to_pixel(float v, int size) { return (static_cast<double>(v) + 1.0) * 0.5 * (size - 1); }

struct Batch {
  int B = 0;
  std::vector<float> images, state, actions, keypoints, kp_valid;
};

class TrainingData {
 public:
  // Keeps pointers into `episodes` (which must outlive this object). Throws dpga::Error when the
  // data do not fit the config (camera names / image size / dims) or, for keypoint variants,
  // when an episode has no annotation.
  TrainingData(const std::vector<data::Episode>& episodes, const PolicyConfig& cfg, bool needs_keypoints);

  int num_samples() const { return static_cast<int>(index_.size()); }
  const Normalizer& state_normalizer() const { return state_norm_; }
  const Normalizer& action_normalizer() const { return action_norm_; }
  void set_normalizers(const Normalizer& state, const Normalizer& action);  // e.g. from a checkpoint
  uint64_t data_hash() const { return hash_; }  // FNV-1a over every array used for training

  // Fills `out` with the samples `ids` (each in [0, num_samples())). Reuses out's storage.
  void fill(const int* ids, int n, Batch& out) const;

 private:
  struct Window {
    int episode, t;  // current observation step t (the last of the To observations)
  };
  const std::vector<data::Episode>* eps_;
  PolicyConfig cfg_;
  std::vector<int> cam_index_;  // config camera i -> episode camera index
  bool keypoints_;
  std::vector<Window> index_;
  Normalizer state_norm_, action_norm_;
  uint64_t hash_ = 0;
};

}  // namespace dpga::policy
