#pragma once
// Task interface: what a task builds in the world, its two attention keypoints (one dynamic on
// the manipulated object or tool, one static on the target object), its physical success
// check, and the scripted expert's waypoint plan from privileged state.
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sim/camera.h"
#include "sim/ur5e_ode.h"
#include "sim/world.h"

namespace dpga::sim {

struct KeypointSpec {
  std::string name;
  bool dynamic = false;
};

// Static facts of a task (also what target_position() needs).
struct TaskSpec {
  std::string name;
  double target_x = 0.5;   // x of the demo axis [m]
  double timeout_s = 15;   // episode timeout
};

// Names: "ring", "cable", "particle". task_spec throws dpga::Error for an unknown name.
const std::vector<std::string>& task_names();
const TaskSpec& task_spec(const std::string& name);

// One expert waypoint for the tool centre point (TCP). The tool points down; `yaw` turns the
// finger closing axis (flange x) about the world z axis, `pitch` tilts the tool about its y
// axis (positive = the flange x end rises). The gripper ramps to `gripper` over the segment.
struct Waypoint {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  double yaw = 0, pitch = 0;
  double gripper = 1.0;
  double duration = 1.0;  // s to get here from the previous waypoint
  // Optional correction from privileged state when the segment starts (e.g. place the ring's
  // current centre over the pole); receives the planned waypoint and the current TCP pose.
  std::function<void(Waypoint&, const Eigen::Isometry3d& tcp)> refine;
  std::string label;
};

// Orientation of the TCP for (yaw, pitch), see Waypoint.
Eigen::Matrix3d tool_rotation(double yaw, double pitch);

// Per-episode human-like variation drawn by the expert and passed to the task's plan.
struct ExpertStyle {
  double speed = 1.0;      // durations are divided by this
  double jitter = 0.002;   // std of waypoint position noise [m]
  // Ring: the grasp's angle about the ring centre, added to the far side from the pole [rad]
  // (Expert draws it within +-grasp_jitter_deg; 0 = the far side exactly).
  double grasp_offset_rad = 0;
  std::mt19937_64* rng = nullptr;
  double noise() const;    // one N(0, jitter) draw
  double uniform(double lo, double hi) const;
};

class Task {
 public:
  virtual ~Task() = default;
  virtual const TaskSpec& spec() const = 0;
  // Builds the task's objects around target position `target` (x, y); `rng` draws the small
  // per-episode placement variation of the manipulated object.
  virtual void build(World& world, Arm& arm, const Eigen::Vector2d& target, std::mt19937_64& rng) = 0;
  // Called once after the settle phase, with the front camera (the ring picks its lowest point).
  virtual void start(const Camera& /*front*/) {}
  // Called before every physics step (chain bending springs).
  virtual void pre_step() {}
  virtual std::vector<KeypointSpec> keypoints() const = 0;
  virtual std::vector<Eigen::Vector3d> keypoints_world() const = 0;
  virtual bool success() const = 0;
  // A scalar summary of progress for logs (e.g. fraction of particles in the target box).
  virtual double progress() const { return success() ? 1.0 : 0.0; }
  // The task's first stage holds now (ring / cable: the held object is off the table; particle:
  // a particle is carried above the source box). Evaluation records whether a rollout ever got
  // there, which splits failures into "never got the object" and "got it, failed to place it".
  virtual bool subgoal() const = 0;
  virtual std::vector<Waypoint> expert_plan(const Arm& arm, const ExpertStyle& style) const = 0;
  // Home TCP position of the episode start (above the workspace).
  virtual Eigen::Vector3d home_tcp() const { return Eigen::Vector3d(0.40, 0.0, 0.28); }
  virtual double home_yaw() const { return 0.0; }
};

std::unique_ptr<Task> make_task(const std::string& name);
std::unique_ptr<Task> make_ring_task();
std::unique_ptr<Task> make_cable_task();
std::unique_ptr<Task> make_particle_task();

// A chain of capsule segments joined by ball joints. Bending resists with explicit spring-
// damper torques towards the rest shape. ODE's iterative solver cannot converge stiff joint
// friction along a chain, and explicit springs are stable only while k dt^2 / I stays small,
// so each segment gets extra rotational inertia ("armature", as in MuJoCo): that allows a ring
// stiff enough to stay nearly flat when held at one point. Used by the ring (closed) and the
// cable (open).
struct ChainOptions {
  double radius = 0.008;
  double segment_mass = 0.005;
  double armature = 0.0;         // kg m^2 added to each principal moment of inertia
  double bend_stiffness = 0.01;  // N m / rad
  double bend_damping = 1e-4;    // N m s / rad
  double mu = 0.6;
  bool closed = false;
  Eigen::Vector3f color = Eigen::Vector3f(0.9f, 0.2f, 0.2f);
};

class Chain {
 public:
  // Segment j spans points[j] -> points[j+1] (closed: the last one points[N-1] -> points[0]).
  void build(World& world, const std::vector<Eigen::Vector3d>& points, const ChainOptions& opt, int group);
  void apply_springs();
  int size() const { return static_cast<int>(bodies_.size()); }
  dBodyID body(int j) const { return bodies_[j]; }
  Eigen::Vector3d center(int j) const;
  // Ends of segment j in the world (start, end).
  Eigen::Vector3d segment_start(int j) const;
  Eigen::Vector3d segment_end(int j) const;
  Eigen::Vector3d axis(int j) const;  // unit direction start -> end
  double half_length() const { return half_length_; }
  double radius() const { return opt_.radius; }

 private:
  std::vector<dBodyID> bodies_;
  std::vector<Eigen::Quaterniond> rest_rel_;  // rest relative rotation body j -> body j+1
  ChainOptions opt_;
  double half_length_ = 0;
};

}  // namespace dpga::sim
