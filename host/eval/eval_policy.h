#pragma once
// The policy that closed-loop evaluation drives, behind one interface with two implementations:
//   - FloatEvalPolicy: a float checkpoint (policy::FloatPolicy); overridden dynamic keypoints are
//     tracked by the TARGET library's fixed-point LK tracker (dpga::tracker_*), static ones stay;
//   - TargetEvalPolicy: a `.dpga` blob run through the target library built for the host
//     (dpga::model_init / policy_reset / policy_step), the same code that is cross-compiled.
//
//   auto p = eval::load_policy("runs/x/final.ckpt");   // or "model.dpga"
//   p->reset(first_frame_overrides);                   // once per rollout
//   p->observe(frame_t_minus_1);                       // history frame (no sampling)
//   StepResult r = p->act(frame_t, seed);              // action chunk + keypoints
//   p->track(frame);                                   // frames between policy calls
//
// A lost track keeps the keypoint at its last tracked position and is tracked on from there, in
// both implementations (the target library's default rule, mirrored by the float one); with
// TrackLoss::release the override ends instead (the prediction path), and TrackLoss::min_ncc adds
// the target's template (occlusion) check. Each lost keypoint-frame is counted in
// lost_track_frames() (a released keypoint once).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dpga {
struct TrackLossRule;
}

namespace dpga::eval {

struct PolicyInfo {
  std::string path, kind;  // kind: "float" or "target"
  std::string variant;     // policy::variant_name
  std::string task;        // "" when the file does not say (a float checkpoint without a dataset)
  std::vector<std::string> cameras;
  int width = 0, height = 0, keypoints = 0;
  int obs_horizon = 0, action_horizon = 0, action_execute = 0, state_dim = 0, action_dim = 0;
  bool predicts_keypoints = false;  // default / coord / ablations (not dp, mop-*)
  bool uses_overrides = false;      // keypoint variants and mop-* (markers)
  int64_t training_seed = -1;  // -1: not known (a .dpga does not store its training seed)
};

// One frame: per camera an H x W x 3 RGB image, and the raw state (joints [rad], gripper).
struct Frame {
  std::vector<const uint8_t*> rgb;
  std::vector<double> state;
  // Study only (`dpga eval --track truth`, float models): the projected truth [C*K*2] of this
  // frame; overridden dynamic keypoints then follow it instead of the LK tracker. Empty = track.
  std::vector<double> truth_px;
};

// First-frame keypoints that replace the model's (pixels), per camera and keypoint [C*K].
struct Overrides {
  std::vector<double> px;       // [C*K*2] (u, v)
  std::vector<uint8_t> mask;    // [C*K] 1 = overridden
  std::vector<uint8_t> dynamic; // [K] 1 = tracked from frame to frame, 0 = stays where clicked
};

// What a lost track of an overridden dynamic keypoint does: the target's TrackLossRule
// (docs/fixed-point.md 6.1) with the NCC threshold as a fraction.
struct TrackLoss {
  bool release = false;   // false: hold at the last position; true: end the override
  int template_side = 11; // template check patch side, odd, 3..15
  double min_ncc = 0;     // template check threshold in [0, 1]; 0 = no check
  bool is_default() const { return !release && min_ncc == 0; }
};

struct StepResult {
  std::vector<double> actions;       // [Ta*Da] raw absolute targets
  std::vector<double> keypoints_px;  // [C*K*2] predicted for this frame (empty when none)
  std::vector<double> override_px;   // [C*K*2] overrides in use for this frame
  std::vector<uint8_t> override_on;  // [C*K]
};

class EvalPolicy {
 public:
  virtual ~EvalPolicy() = default;
  virtual const PolicyInfo& info() const = 0;
  // Start of a rollout with the first-frame overrides (mask all zero = no correction).
  virtual void reset(const Overrides& overrides) = 0;
  // A frame the policy does not act on: tracks the overridden dynamic keypoints.
  virtual void track(const Frame& frame) = 0;
  // Tracks, encodes into the observation history, no sampling (the frame before an action call).
  virtual void observe(const Frame& frame) = 0;
  // Tracks, encodes and samples an action chunk from the noise seed.
  virtual StepResult act(const Frame& frame, uint64_t noise_seed) = 0;
  // Predicted keypoints of a frame (for the correction UI); forgets the history, so call it
  // before reset().
  virtual std::vector<double> predict_keypoints(const Frame& frame) = 0;
  // Frames on which an overridden dynamic keypoint was lost since reset (one per keypoint-frame).
  virtual int lost_track_frames() const = 0;
  // The rule for lost tracks from the next reset() on (throws dpga::Error out of range).
  virtual void set_track_loss(const TrackLoss& rule) = 0;
  // Study aid: Gaussian noise (sigma px, seeded) added to the overridden keypoints fed to the
  // model at every observe/act (the tracker's own state stays clean). Call after reset(). The
  // target library does not expose its override positions, so it throws there.
  virtual void set_keypoint_noise(double sigma_px, uint64_t seed) = 0;
};

// How a float checkpoint samples its chunks (a study knob: the target always runs the blob's DDIM).
struct FloatSampling {
  bool ddpm = false;   // true: the full DDPM chain of the training schedule instead of DDIM
  int ddim_steps = 0;  // 0 = the config's diffusion.ddim_steps
  double ddim_eta = -1;  // < 0 = the config's diffusion.ddim_eta
  // true: the target library's noise stream for the same seed (policy::NoiseSource::kTarget), so
  // float and target rollouts of one seed are paired by their noise as well as their worlds.
  bool target_noise = false;
  bool is_default() const { return !ddpm && ddim_steps == 0 && ddim_eta < 0 && !target_noise; }
};

// The target's rule for a TrackLoss (both implementations use it); throws dpga::Error with the
// flag's name when a field is out of range.
TrackLossRule to_target_rule(const TrackLoss& rule);

// `.dpga` -> target library, anything else -> float checkpoint. Throws dpga::Error (also for a
// non-default `sampling` with a .dpga, which has its DDIM coefficients baked in).
std::unique_ptr<EvalPolicy> load_policy(const std::string& path, const FloatSampling& sampling = {});
std::unique_ptr<EvalPolicy> load_float_policy(const std::string& path, const FloatSampling& sampling = {});
std::unique_ptr<EvalPolicy> load_target_policy(const std::string& path);

}  // namespace dpga::eval
