#pragma once
// Closed-loop rollouts of an EvalPolicy in sim::Env (paper protocol): 10 Hz, the policy samples
// an action chunk of action_horizon steps on the newest two frames (the frame before is observed
// into the history), action_execute of them are executed, until the task's timeout or physical
// success. First-frame correction sets the chosen keypoints; from then on dynamic ones are tracked
// every frame and static ones stay (eval_policy.h).
//
//   eval::RolloutSpec s{...};
//   eval::RolloutResult r = eval::run_rollout(*policy, s, options);
//   std::vector<RolloutResult> all = eval::run_rollouts(paths, specs, options);  // threads
//
// Determinism: every number a rollout uses (env seed, click noise, sampler noise) derives from
// its spec, never from scheduling, so results do not depend on the thread count.
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "eval/eval_policy.h"
#include "sim/conditions.h"

namespace dpga::eval {

enum class Correction { kNone, kOracle, kInteractive };
Correction parse_correction(const std::string& s);  // none | oracle | interactive
std::string correction_name(Correction c);

// Which keypoints are corrected: (camera, keypoint) pairs; camera -1 = every camera.
struct OverrideSelection {
  std::vector<std::pair<int, int>> items;
  bool empty() const { return items.empty(); }
};
// "ring_low,pole_base@front" or "0,1" (names or indices, optional @camera); "all" = every
// keypoint; "dynamic" / "static" = those kinds. Throws dpga::Error naming an unknown keypoint.
OverrideSelection parse_override(const std::string& spec, const std::vector<std::string>& keypoint_names,
                                 const std::vector<uint8_t>& dynamic, const std::vector<std::string>& cameras);

struct RolloutSpec {
  int policy_index = 0;  // into the policy list
  std::string task;
  sim::Condition condition = sim::Condition::Id;
  int world_idx = 0;
  int rollout_index = 0;  // within (policy, condition)
  uint64_t seed = 0;      // base seed of the evaluation
};

// A manual click at the first frame (the --click option; the UI's clicks end up here too).
struct Click {
  int camera = 0, keypoint = 0;
  double u = 0, v = 0;
};

struct RolloutOptions {
  Correction correction = Correction::kNone;
  OverrideSelection selection;   // keypoints corrected (oracle / interactive)
  std::string override_spec = "all";  // the --override text of `selection`, for the CSV's
                                      // correction column (a subset is its own table row)
  std::vector<Click> clicks;     // explicit first-frame clicks (override oracle positions)
  double click_noise_px = 0;     // sigma of the Gaussian click noise (oracle)
  double track_noise_px = 0;     // sigma of noise on the keypoints fed to the model (float only)
  bool track_truth = false;      // study: overridden dynamic keypoints follow the projected truth
                                 // every frame instead of the LK tracker (float only)
  TrackLoss track_loss;          // lost dynamic overrides: hold (default) / release, template check
  FloatSampling sampling;        // float checkpoints: DDIM (default) / DDPM, DDIM step count
  std::string video_path;        // "" = no video; else an .avi with keypoints drawn (run_rollout)
  std::string video_dir;         // run_rollouts: a video of the first rollout per policy x condition
  std::string trace_path;        // "" = none; else a per-step CSV (step, chunk, state, executed action)
  std::string trace_dir;         // run_rollouts: a trace of the first rollout per policy x condition
  int video_scale = 4;
};

struct RolloutResult {
  RolloutSpec spec;
  std::string policy_path, kind, variant, correction;
  int64_t training_seed = -1;  // PolicyInfo::training_seed
  bool success = false;
  int steps = 0;
  int lost_track_frames = 0;
  // Diagnostics (docs/eval.md "Diagnostics"): the task's first stage was reached at some point;
  // the model's own predicted keypoints against their projected truth, mean px over keypoints
  // and cameras, at the first frame and over every policy call; the overrides in use (clicked /
  // tracked) against the truth, mean over the calls and overridden keypoints. NaN = not
  // applicable (no keypoints, no correction).
  bool subgoal = false;
  double kp_err0_px = NAN, kp_err_px = NAN, track_err_px = NAN;
  double wall_s = 0;
};

// Seeds a rollout uses (exposed for tests).
uint64_t env_seed(const RolloutSpec& s);
uint64_t click_seed(const RolloutSpec& s);

// First-frame overrides for a rollout: the selection's keypoints at their projected truth plus
// click noise (oracle), then any explicit clicks. Throws dpga::Error for a click outside the image.
Overrides first_frame_overrides(const PolicyInfo& info, const std::vector<std::vector<double>>& truth_px,
                                const std::vector<uint8_t>& dynamic, const RolloutOptions& o, uint64_t seed);

// Hook for the interactive correction: given the first frame and the predicted keypoints,
// returns the clicks; the default implementation is the OpenCV window (correction.cpp).
using ClickUi = std::function<std::vector<Click>(const PolicyInfo&, const std::vector<std::vector<uint8_t>>& rgb,
                                                 const std::vector<double>& predicted_px,
                                                 const std::vector<std::string>& keypoint_names)>;
std::vector<Click> interactive_clicks(const PolicyInfo& info, const std::vector<std::vector<uint8_t>>& rgb,
                                      const std::vector<double>& predicted_px,
                                      const std::vector<std::string>& keypoint_names);

// Checks a policy against the task (name if the policy knows it, keypoint count); throws.
void check_policy_for_task(const PolicyInfo& info, const std::string& task);

RolloutResult run_rollout(EvalPolicy& policy, const RolloutSpec& spec, const RolloutOptions& o);

// Runs every spec on `threads` worker threads (each loads its own copy of the policies); results
// in spec order. `on_done(done, successes)` is called after each rollout (under a lock).
std::vector<RolloutResult> run_rollouts(const std::vector<std::string>& policy_paths,
                                        const std::vector<RolloutSpec>& specs, const RolloutOptions& o, int threads,
                                        const std::function<void(int, int)>& on_done = {});

}  // namespace dpga::eval
