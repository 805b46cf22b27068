#pragma once
// The host integer reference of the target's control loop (target/include/dpga/dpga.h:
// policy_reset / policy_track / policy_observe / policy_step), built from the independent
// references of the network (IntReference) and the tracker (IntTracker). It keeps, like the
// target, the encodings of the last obs_horizon frames together with the state and the override
// positions each frame was encoded with, so a golden episode can be replayed call by call.
//
// Shapes (C cameras, K keypoints per camera, E d_model, Ta x Da action chunk, Ds state dim):
//   clicks        {camera, keypoint, x_q16, y_q16} pixels Q16, clamped to the image at reset
//   tracked_px    [C*K][2] Q16 pixels of the overrides in use (0 where none)
//   track_status  [C*K] TrackStatus of the latest tracked frame (0 where never tracked)
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "quant/int_reference.h"
#include "quant/int_tracker.h"

namespace dpga::quant {

struct IntClick {
  int32_t camera = 0, keypoint = 0, x_q16 = 0, y_q16 = 0;
};

// The target's TrackLossRule (docs/fixed-point.md 6.1): release a lost override, template check.
struct IntTrackLossRule {
  int release = 0;         // 0 hold, 1 release
  int template_side = 11;  // odd, 3..15
  int min_ncc_q15 = 0;     // 0 = no template check, up to 32768
};

struct IntStepTrace {
  std::vector<int32_t> tracked_px;      // [C*K][2]
  std::vector<uint8_t> track_status;    // [C*K]
  std::vector<int32_t> lost_count;      // [C*K]
  // observe / step only:
  std::vector<int32_t> keypoints_unit;  // [C*K][2]
  std::vector<int32_t> keypoints_px;    // [C*K][2]
  std::vector<int8_t> features;         // [C*K][E]
  // step only:
  std::vector<int8_t> mish_cond;        // [Dg]
  SampleTrace sample;                   // eps / x per DDIM step, actions
};

class IntPolicy {
 public:
  explicit IntPolicy(const QuantizedModel& m);

  // The rule the next reset takes for its episode (throws dpga::Error when out of range).
  void set_track_loss_rule(const IntTrackLossRule& rule);
  void reset(const std::vector<IntClick>& clicks);
  IntStepTrace track(const std::vector<const uint8_t*>& rgb);
  IntStepTrace observe(const std::vector<const uint8_t*>& rgb, const int32_t* state_q16);
  IntStepTrace step(const std::vector<const uint8_t*>& rgb, const int32_t* state_q16, uint64_t seed);

 private:
  struct Encoded {
    FrameTrace frame;
    std::vector<int32_t> state;
    KeypointOverride overrides;
  };
  void track_frame(const std::vector<const uint8_t*>& rgb);
  void encode(const std::vector<const uint8_t*>& rgb, const int32_t* state_q16, IntStepTrace* t);
  void report(IntStepTrace* t) const;
  bool dynamic(int c, int k) const;

  const QuantizedModel& m_;
  IntReference ref_;
  std::vector<IntTracker> trackers_;     // one per camera
  std::vector<uint8_t> overridden_;      // [C*K]
  std::vector<int32_t> override_px_;     // [C*K][2]
  std::vector<uint8_t> status_;          // [C*K]
  std::vector<int32_t> lost_;            // [C*K]
  std::deque<Encoded> history_;          // oldest first, at most obs_horizon
  IntTrackLossRule next_rule_, rule_;    // set / of this episode
  std::vector<std::vector<uint8_t>> templates_;  // [C*K] frame-0 patches (template check)
  int tracked_frames_ = 0;
};

}  // namespace dpga::quant
