#pragma once
// The stepping API shared by `dpga record` (scripted expert) and closed-loop policy evaluation:
//
//   sim::Env env("ring", sim::Condition::Id, world_idx, seed, sim::EnvOptions{});
//   sim::Observation obs = env.reset();
//   while (!env.done()) obs = env.step(action);   // 10 Hz, action = 6 joint targets + gripper
//   env.success();
//
// Observation = RGB image per camera + measured state (6 joints [rad], gripper opening [0,1])
// + the keypoints' 3D truth. Physics runs at WorldOptions::physics_dt with the joint servo
// interpolating the target over the 0.1 s control period. Same (task, condition, world_idx,
// seed, options, actions) -> same bits.
#include <memory>
#include <string>
#include <vector>

#include "sim/camera.h"
#include "sim/conditions.h"
#include "sim/render.h"
#include "sim/task.h"
#include "sim/world.h"

namespace dpga::sim {

constexpr int kStateDim = 7;
using StateVector = Eigen::Matrix<double, kStateDim, 1>;
using Action = Eigen::Matrix<double, kStateDim, 1>;  // absolute targets: 6 joints [rad], gripper [0,1]
constexpr double kControlDt = 0.1;  // s (10 Hz)

constexpr double kMaxTargetJitter = 0.05;  // [m]

struct EnvOptions {
  int width = 128, height = 96;
  std::vector<std::string> cameras = {"front"};  // any of front, left, right
  bool render = true;                            // false: observations carry no images
  WorldOptions physics;
  double settle_s = 0.5;  // physics time before t = 0 so the objects come to rest
  // Uniform +-target_jitter_m [m] on the target object's x and y (drawn from the seed, world and
  // condition), as a person re-placing the object at "position A" never puts it exactly there.
  // 0 (default) = the exact position of the condition's world (the paper's protocol).
  double target_jitter_m = 0;
};

struct Observation {
  double time = 0;  // s since reset
  StateVector state = StateVector::Zero();
  StateVector velocity = StateVector::Zero();
  std::vector<std::vector<uint8_t>> rgb;        // per camera, H*W*3 row-major
  std::vector<Eigen::Vector3d> keypoints_world;  // per keypoint (task order)
};

// Fixed cameras: "front" (diagonal overhead, facing the robot), "left", "right".
// Throws dpga::Error for an unknown name or a size outside 16..4096.
Camera make_camera(const std::string& name, int width, int height);

class Env {
 public:
  Env(const std::string& task, Condition condition, int world_idx, uint64_t seed, const EnvOptions& options = {});
  ~Env();
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  // Rebuilds the world (deterministically from the constructor arguments) and returns t = 0.
  Observation reset();
  // Applies one 10 Hz action and returns the observation at the end of the control period.
  Observation step(const Action& action);

  bool success() const { return task_->success(); }
  bool done() const { return time() >= task_->spec().timeout_s - 1e-9; }
  double time() const { return steps_ * kControlDt; }
  int steps() const { return steps_; }

  const std::string& task_name() const { return task_name_; }
  Condition condition() const { return condition_; }
  int world_idx() const { return world_idx_; }
  uint64_t seed() const { return seed_; }
  Eigen::Vector2d target_position() const { return target_; }
  const std::vector<Camera>& cameras() const { return cameras_; }
  std::vector<KeypointSpec> keypoints() const { return task_->keypoints(); }
  std::vector<Eigen::Vector3d> keypoints_world() const { return task_->keypoints_world(); }
  StateVector state() const;
  StateVector velocity() const;

  // Privileged access for the scripted expert and tests.
  const Task& task() const { return *task_; }
  const Arm& arm() const { return *arm_; }
  const World& world() const { return *world_; }
  // Renders camera c of the current state into rgb (H*W*3).
  void render(int c, std::vector<uint8_t>& rgb);
  // Joint configuration for a TCP pose (tool down at `yaw`) near `reference`; false if unreachable.
  static bool tcp_ik(const Eigen::Isometry3d& tcp, const JointVector& reference, JointVector& q);
  static JointVector reference_configuration();

 private:
  Observation observe();

  std::string task_name_;
  Condition condition_;
  int world_idx_;
  uint64_t seed_;
  EnvOptions options_;
  Eigen::Vector2d target_;
  std::vector<Camera> cameras_;
  std::vector<std::unique_ptr<Renderer>> renderers_;
  std::unique_ptr<Texture> table_texture_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Task> task_;
  std::unique_ptr<Arm> arm_;
  Scene scene_;
  int steps_ = 0;
};

}  // namespace dpga::sim
