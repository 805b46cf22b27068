#include "sim/env.h"

#include <cmath>
#include <random>

#include "sim/texture.h"
#include "util/error.h"

namespace dpga::sim {

namespace {
// The table: top at z = 0, x in [-0.2, 0.9], y in [-0.55, 0.55].
const Eigen::Vector3d kTableCentre(0.35, 0.0, -0.025);
const Eigen::Vector3d kTableHalf(0.55, 0.55, 0.025);
constexpr int kTableTexels = 256;
}  // namespace

Camera make_camera(const std::string& name, int width, int height) {
  require(width >= 16 && width <= 4096 && height >= 16 && height <= 4096,
          "camera size " + std::to_string(width) + "x" + std::to_string(height) + " outside 16..4096");
  // Framed so that every task's objects (x 0.21..0.73, y -0.35..0.36 on the table) are in view.
  const Eigen::Vector3d look(0.45, 0.0, 0.0);
  if (name == "front") return Camera::look_at(name, width, height, 40.0, Eigen::Vector3d(1.00, 0.0, 0.62), look);
  if (name == "left") return Camera::look_at(name, width, height, 45.0, Eigen::Vector3d(0.80, 0.62, 0.55), look);
  if (name == "right") return Camera::look_at(name, width, height, 45.0, Eigen::Vector3d(0.80, -0.62, 0.55), look);
  throw Error("unknown camera '" + name + "' (expected front, left or right)");
}

JointVector Env::reference_configuration() {
  // Elbow up, wrist down, base turned towards +x.
  JointVector q;
  q << M_PI, -2.0, 1.9, -1.47, -1.5708, 0.0;
  return q;
}

bool Env::tcp_ik(const Eigen::Isometry3d& tcp, const JointVector& reference, JointVector& q) {
  return inverse_kinematics(tcp * Arm::flange_from_tcp().inverse(), reference, q);
}

Env::Env(const std::string& task, Condition condition, int world_idx, uint64_t seed, const EnvOptions& options)
    : task_name_(task), condition_(condition), world_idx_(world_idx), seed_(seed), options_(options) {
  task_spec(task);  // validates the name
  target_ = sim::target_position(task, condition, world_idx);
  require(options.target_jitter_m >= 0 && options.target_jitter_m <= kMaxTargetJitter,
          "target jitter must be in [0, " + std::to_string(kMaxTargetJitter) + "] m");
  if (options.target_jitter_m > 0) {
    // A stream of its own: the object placement and expert streams stay as without jitter.
    std::mt19937_64 rng(seed * 0xC2B2AE3D27D4EB4Full + static_cast<uint64_t>(world_idx) * 15485863 +
                        static_cast<uint64_t>(condition) * 32452843 + 7);
    std::uniform_real_distribution<double> u(-options.target_jitter_m, options.target_jitter_m);
    const double dx = u(rng), dy = u(rng);
    target_ += Eigen::Vector2d(dx, dy);
  }
  require(!options.cameras.empty(), "at least one camera is needed");
  for (const std::string& name : options.cameras) {
    cameras_.push_back(make_camera(name, options.width, options.height));
    renderers_.push_back(std::make_unique<Renderer>(cameras_.back()));
  }
  table_texture_ = std::make_unique<Texture>(
      make_table_texture(has_patches(condition), appearance_seed(seed, world_idx), kTableTexels, kTableTexels));
}

Env::~Env() {
  arm_.reset();
  task_.reset();
  world_.reset();
}

Observation Env::reset() {
  arm_.reset();
  task_.reset();
  world_ = std::make_unique<World>(options_.physics);
  steps_ = 0;
  {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = kTableCentre;
    GeomInfo table;
    table.mu = 0.6;
    world_->add_box(nullptr, T, kTableHalf, Eigen::Vector3f(1, 1, 1), table);
    world_->visuals().back().texture = table_texture_.get();
    // Robot pedestal (visual only; the arm base sits on it).
    Visual base;
    base.kind = Shape::Kind::Cylinder;
    base.body_from_shape.translation() = Eigen::Vector3d(0, 0, 0.02);
    base.size = Eigen::Vector3d(0.075, 0.02, 0);
    base.color = Eigen::Vector3f(0.3f, 0.3f, 0.33f);
    world_->add_visual(base);
  }
  task_ = make_task(task_name_);
  Eigen::Isometry3d home = Eigen::Isometry3d::Identity();
  home.linear() = tool_rotation(task_->home_yaw(), 0.0);
  home.translation() = task_->home_tcp();
  JointVector q_home;
  if (!tcp_ik(home, reference_configuration(), q_home)) throw Error("home pose unreachable (internal)");
  arm_ = std::make_unique<Arm>(*world_, q_home, task_name_ == "particle" ? 0.0 : 1.0);
  // Object placement variation: a stream of its own so that the expert's draws do not shift it.
  std::mt19937_64 rng(seed_ * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(world_idx_) * 7919 +
                      static_cast<uint64_t>(condition_) * 104729 + 1);
  task_->build(*world_, *arm_, target_, rng);
  arm_->set_target(arm_->q(), arm_->gripper() > 0.5 ? 1.0 : 0.0, kControlDt);
  const int settle = static_cast<int>(std::lround(options_.settle_s / world_->dt()));
  for (int s = 0; s < settle; ++s) {
    arm_->servo(1.0);
    task_->pre_step();
    world_->step();
    arm_->sense();
  }
  task_->start(cameras_[0]);
  return observe();
}

Observation Env::step(const Action& action) {
  require(world_ != nullptr, "Env::step before reset");
  for (int i = 0; i < kStateDim; ++i) require(std::isfinite(action[i]), "non-finite action");
  arm_->set_target(action.head<kArmDof>(), action[kArmDof], kControlDt);
  const int substeps = static_cast<int>(std::lround(kControlDt / world_->dt()));
  for (int s = 1; s <= substeps; ++s) {
    arm_->servo(static_cast<double>(s) / substeps);
    task_->pre_step();
    world_->step();
    arm_->sense();
  }
  ++steps_;
  return observe();
}

StateVector Env::state() const {
  StateVector s;
  s.head<kArmDof>() = arm_->q();
  s[kArmDof] = arm_->gripper();
  return s;
}

StateVector Env::velocity() const {
  StateVector v;
  v.head<kArmDof>() = arm_->qd();
  v[kArmDof] = arm_->gripper_vel();
  return v;
}

void Env::render(int c, std::vector<uint8_t>& rgb) {
  world_->build_scene(scene_);
  renderers_[c]->render(scene_, rgb);
}

Observation Env::observe() {
  Observation o;
  o.time = time();
  o.state = state();
  o.velocity = velocity();
  o.keypoints_world = task_->keypoints_world();
  if (options_.render) {
    world_->build_scene(scene_);
    o.rgb.resize(cameras_.size());
    for (size_t c = 0; c < cameras_.size(); ++c) renderers_[c]->render(scene_, o.rgb[c]);
  }
  return o;
}

}  // namespace dpga::sim
