#include "sim/task.h"

#include "util/error.h"

namespace dpga::sim {

const std::vector<std::string>& task_names() {
  static const std::vector<std::string> names = {"ring", "cable", "particle"};
  return names;
}

const TaskSpec& task_spec(const std::string& name) {
  static const TaskSpec specs[] = {{"ring", 0.52, 15.0}, {"cable", 0.50, 16.0}, {"particle", 0.56, 18.0}};
  for (const TaskSpec& s : specs)
    if (s.name == name) return s;
  throw Error("unknown task '" + name + "' (expected ring, cable or particle)");
}

std::unique_ptr<Task> make_task(const std::string& name) {
  task_spec(name);  // validates
  if (name == "ring") return make_ring_task();
  if (name == "cable") return make_cable_task();
  return make_particle_task();
}

Eigen::Matrix3d tool_rotation(double yaw, double pitch) {
  Eigen::Matrix3d R;
  const Eigen::Vector3d x(std::cos(yaw), std::sin(yaw), 0.0), z(0, 0, -1);
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix();  // +pitch lifts the flange-x end
}

double ExpertStyle::noise() const {
  std::normal_distribution<double> n(0.0, jitter);
  return n(*rng);
}

double ExpertStyle::uniform(double lo, double hi) const {
  std::uniform_real_distribution<double> u(lo, hi);
  return u(*rng);
}

void Chain::build(World& world, const std::vector<Eigen::Vector3d>& points, const ChainOptions& opt, int group) {
  opt_ = opt;
  const int n = static_cast<int>(points.size()) - (opt.closed ? 0 : 1);
  GeomInfo info;
  info.group = group;
  info.self_collide = false;
  info.mu = opt.mu;
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d a = points[j], b = points[(j + 1) % points.size()];
    half_length_ = 0.5 * (b - a).norm();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = 0.5 * (a + b);
    T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), (b - a).normalized()).toRotationMatrix();
    dBodyID body = dBodyCreate(world.world());
    dMass m;
    dMassSetCapsuleTotal(&m, opt.segment_mass, 3, opt.radius, 2 * half_length_);
    for (int k = 0; k < 3; ++k) m.I[k * 4 + k] += opt.armature;
    dBodySetMass(body, &m);
    set_body_pose(body, T);
    dBodySetAngularDamping(body, 0.002);
    world.add_capsule(body, T, opt.radius, half_length_, opt.color, info);
    bodies_.push_back(body);
  }
  const int joints = opt.closed ? n : n - 1;
  for (int j = 0; j < joints; ++j) {
    dBodyID b1 = bodies_[j], b2 = bodies_[(j + 1) % n];
    const Eigen::Vector3d p = points[(j + 1) % points.size()];
    dJointID ball = dJointCreateBall(world.world(), nullptr);
    dJointAttach(ball, b1, b2);
    dJointSetBallAnchor(ball, p.x(), p.y(), p.z());
    const Eigen::Quaterniond q1(body_pose(b1).linear()), q2(body_pose(b2).linear());
    rest_rel_.push_back(q1.conjugate() * q2);
  }
}

void Chain::apply_springs() {
  const int n = size();
  for (size_t j = 0; j < rest_rel_.size(); ++j) {
    dBodyID b1 = bodies_[j], b2 = bodies_[(j + 1) % n];
    const Eigen::Matrix3d R1 = body_pose(b1).linear(), R2 = body_pose(b2).linear();
    const Eigen::Quaterniond rel(R1.transpose() * R2);
    const Eigen::AngleAxisd err(rest_rel_[j].conjugate() * rel);  // in body-2 coordinates
    const Eigen::Vector3d rotvec = R2 * (err.axis() * err.angle());
    const Eigen::Vector3d dw = to_eigen(dBodyGetAngularVel(b2)) - to_eigen(dBodyGetAngularVel(b1));
    const Eigen::Vector3d tau = -opt_.bend_stiffness * rotvec - opt_.bend_damping * dw;
    dBodyAddTorque(b2, tau.x(), tau.y(), tau.z());
    dBodyAddTorque(b1, -tau.x(), -tau.y(), -tau.z());
  }
}

Eigen::Vector3d Chain::center(int j) const { return to_eigen(dBodyGetPosition(bodies_[j])); }
Eigen::Vector3d Chain::axis(int j) const { return body_pose(bodies_[j]).linear().col(2); }
Eigen::Vector3d Chain::segment_start(int j) const { return center(j) - half_length_ * axis(j); }
Eigen::Vector3d Chain::segment_end(int j) const { return center(j) + half_length_ * axis(j); }

}  // namespace dpga::sim
