#include "sim/expert.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "util/error.h"

namespace dpga::sim {

namespace {
// Minimum-jerk time scaling.
double smooth(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}
double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }
}  // namespace

Expert::Expert(const Env& env, uint64_t seed, const ExpertOptions& options)
    : rng_(seed * 0xD1B54A32D192ED03ull + 0xE7) {
  require(options.grasp_jitter_deg >= 0 && options.grasp_jitter_deg <= kMaxGraspJitterDeg,
          "grasp jitter must be in [0, " + std::to_string(static_cast<int>(kMaxGraspJitterDeg)) + "] degrees");
  style_.rng = &rng_;
  style_.speed = style_.uniform(0.85, 1.2);
  style_.jitter = 0.002;
  if (options.grasp_jitter_deg > 0) {
    std::mt19937_64 grasp_rng(seed * 0x9E3779B97F4A7C15ull + 0x6A5B);
    const double j = options.grasp_jitter_deg * M_PI / 180.0;
    style_.grasp_offset_rad = std::uniform_real_distribution<double>(-j, j)(grasp_rng);
  }
  std::vector<Waypoint> plan = env.task().expert_plan(env.arm(), style_);
  // Occasional hesitations.
  for (Waypoint& w : plan) {
    plan_.push_back(w);
    if (style_.uniform(0, 1) < 0.2) {
      Waypoint pause;
      pause.label = "pause";
      pause.duration = style_.uniform(0.1, 0.5);
      pause.refine = [](Waypoint&, const Eigen::Isometry3d&) {};  // replaced below
      pause.gripper = -1;  // marker: copy the previous waypoint when the segment starts
      plan_.push_back(pause);
    }
  }
  const Eigen::Isometry3d tcp = env.arm().tcp_pose();
  origin_.pos = tcp.translation();
  origin_.yaw = yaw_of(tcp.linear());
  origin_.pitch = 0;
  origin_.gripper = env.state()[kArmDof];
  double t = 0;
  for (const Waypoint& w : plan_) {
    seg_start_.push_back(t);
    t += w.duration;
  }
  total_ = t;
  started_.assign(plan_.size(), false);
  q_cmd_ = env.arm().q();
}

Action Expert::act(const Env& env) {
  t_ += kControlDt;  // the command is where the tool should be at the end of this period
  size_t i = 0;
  while (i + 1 < plan_.size() && t_ > seg_start_[i] + plan_[i].duration) ++i;
  // Start every segment up to i (refinements see the state when their segment begins).
  for (size_t k = 0; k <= i; ++k) {
    if (started_[k]) continue;
    started_[k] = true;
    Waypoint& w = plan_[k];
    const Waypoint& prev = k == 0 ? origin_ : plan_[k - 1];
    if (w.gripper < 0) {  // pause: hold the previous waypoint
      const double d = w.duration;
      w = prev;
      w.duration = d;
      w.refine = nullptr;
      w.label = "pause";
    } else if (w.refine) {
      w.refine(w, env.arm().tcp_pose());
    }
  }
  const Waypoint& w = plan_[i];
  const Waypoint& prev = i == 0 ? origin_ : plan_[i - 1];
  const double s = smooth((t_ - seg_start_[i]) / std::max(w.duration, 1e-6));
  const Eigen::Vector3d p = prev.pos + s * (w.pos - prev.pos);
  const double yaw = prev.yaw + s * std::remainder(w.yaw - prev.yaw, 2 * M_PI);
  const double pitch = prev.pitch + s * (w.pitch - prev.pitch);
  const double grip = prev.gripper + s * (w.gripper - prev.gripper);
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
  tcp.linear() = tool_rotation(yaw, pitch);
  tcp.translation() = p;
  JointVector q;
  if (Env::tcp_ik(tcp, q_cmd_, q)) q_cmd_ = q;  // unreachable: hold the last command
  Action a;
  a.head<kArmDof>() = q_cmd_;
  a[kArmDof] = std::clamp(grip, 0.0, 1.0);
  return a;
}

}  // namespace dpga::sim
