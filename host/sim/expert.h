#pragma once
// Scripted expert: privileged state (object poses) + the task's waypoint plan + IK. Variation
// between episodes, as between a person's demonstrations, comes from the seed: overall speed,
// per-segment timing, waypoint jitter and occasional short pauses.
#include <random>

#include "sim/env.h"

namespace dpga::sim {

// Wider variation than a careful person's, for task-design studies (`dpga record --grasp-jitter`).
struct ExpertOptions {
  // Ring: the grasp point moves uniformly within +-grasp_jitter_deg around the ring from the far
  // side (drawn from its own stream, so the other draws of an episode stay as without it).
  double grasp_jitter_deg = 0;
};
constexpr double kMaxGraspJitterDeg = 60;

class Expert {
 public:
  // Plans from the environment's current (just reset) state.
  Expert(const Env& env, uint64_t seed, const ExpertOptions& options = {});
  // The next 10 Hz action (absolute joint targets + gripper).
  Action act(const Env& env);
  // True once the plan (plus a short settle) has been executed.
  bool finished() const { return t_ >= total_ + 0.3; }
  double plan_duration() const { return total_; }
  const ExpertStyle& style() const { return style_; }
  const std::vector<Waypoint>& plan() const { return plan_; }

 private:
  std::mt19937_64 rng_;
  ExpertStyle style_;
  std::vector<Waypoint> plan_;
  std::vector<bool> started_;
  std::vector<double> seg_start_;
  Waypoint origin_;          // the TCP at reset
  double total_ = 0, t_ = 0;
  JointVector q_cmd_;
};

}  // namespace dpga::sim
