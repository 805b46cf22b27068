#pragma once
// Offline evaluation of a trained checkpoint on recorded episodes (acceptance 3 of issue 3):
//   * keypoint RMSE [px]: predicted p_i of every evaluated frame vs the annotated keypoints
//     (valid ones: clicked / tracked / static), Euclidean, in the config's image pixels;
//   * action MSE of the float DDIM sampler's chunk vs the demonstrated chunk (the same windows
//     and padding as training, normalised to [-1, 1]), against a constant baseline that
//     predicts the training set's mean action for every step.
// For mop-* the markers are drawn at the annotated keypoints (as in training); with
// override_annotated, keypoint variants take their annotated keypoints through the override path.
// Frames are fed in order through FloatPolicy::observe, so the observation history is the
// rollout's (first frame padded after reset).
#include <cmath>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/episode.h"
#include "policy/float_policy.h"

namespace dpga::policy {

struct OfflineEvalOptions {
  int stride = 1;          // evaluate every stride-th window (keypoints: every stride-th frame)
  uint64_t seed = 0;       // sampler noise: seed of window (e, t) = hash(seed, e, t)
  bool progress = true;
  // Keypoint variants: condition every frame through the override path at the annotated
  // keypoints (what a correction feeds the policy), instead of the predicted features.
  bool override_annotated = false;
};

struct OfflineEvalResult {
  int episodes = 0, windows = 0;
  int64_t keypoints = 0;            // annotated keypoints compared
  double kp_rmse_px = NAN;          // over all compared keypoints
  std::vector<double> kp_rmse_px_per_keypoint;  // [K] (over cameras)
  double action_mse = 0;            // normalised units, mean over windows, steps, dims
  std::vector<double> action_mse_per_dim;  // [Da] the same per action dimension (joints, gripper)
  double baseline_mse = 0;          // constant mean action, same units
  double action_mse_raw = 0, baseline_mse_raw = 0;  // raw units (rad, gripper)
  nlohmann::json to_json() const;
};

// `episodes` are evaluated as given (pick the held-out ones with held_out_episodes()).
OfflineEvalResult offline_eval(FloatPolicy& policy, const std::vector<const data::Episode*>& episodes,
                               const OfflineEvalOptions& options);

// The dataset indices the checkpoint's training held out (meta "val_episodes").
std::vector<int> held_out_episodes(const nlohmann::json& meta);

}  // namespace dpga::policy
