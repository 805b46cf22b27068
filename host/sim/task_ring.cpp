// Ring: a flexible ring (closed chain of capsules) lies on the table; the robot grasps it and
// places it over a standing pole so that it encircles the pole and rests on the table.
// Keypoints: ring_low (dynamic: the ring segment lowest in the front image at the start,
// followed as that material point) and pole_base (static).
#include <cmath>

#include "sim/task.h"

namespace dpga::sim {
namespace {

constexpr int kSegments = 16;
constexpr double kRingRadius = 0.06;   // centre line [m]
constexpr double kTube = 0.008;        // capsule radius [m]
constexpr double kPoleRadius = 0.015;
constexpr double kPoleHeight = 0.10;
const Eigen::Vector2d kRingStart(0.33, 0.0);

class RingTask : public Task {
 public:
  const TaskSpec& spec() const override { return task_spec("ring"); }

  void build(World& world, Arm&, const Eigen::Vector2d& target, std::mt19937_64& rng) override {
    pole_ = target;
    std::uniform_real_distribution<double> u(-0.01, 0.01);
    const Eigen::Vector2d c = kRingStart + Eigen::Vector2d(u(rng), u(rng));
    std::vector<Eigen::Vector3d> pts;
    for (int j = 0; j < kSegments; ++j) {
      const double a = 2 * M_PI * j / kSegments;
      pts.emplace_back(c.x() + kRingRadius * std::cos(a), c.y() + kRingRadius * std::sin(a), kTube + 0.0005);
    }
    ChainOptions opt;
    opt.radius = kTube;
    opt.segment_mass = 0.005;
    opt.armature = 4e-6;
    opt.bend_stiffness = 0.25;
    opt.bend_damping = 4e-4;
    opt.closed = true;
    opt.mu = 0.6;
    opt.color = Eigen::Vector3f(0.92f, 0.22f, 0.18f);
    const size_t first_visual = world.visuals().size();
    ring_.build(world, pts, opt, 2);
    // Alternating red / white segments, as a lab would tape a ring: a 1-2 px thin plain ring
    // gives LK no gradient along it, and its shadow looks the same once lifted (docs/tracker.md).
    for (size_t i = first_visual; i < world.visuals().size(); ++i)
      if ((i - first_visual) % 2 == 1) world.visuals()[i].color = Eigen::Vector3f(0.96f, 0.95f, 0.90f);
    GeomInfo pole_info;
    Eigen::Isometry3d pole = Eigen::Isometry3d::Identity();
    pole.translation() = Eigen::Vector3d(pole_.x(), pole_.y(), kPoleHeight / 2);
    world.add_cylinder(nullptr, pole, kPoleRadius, kPoleHeight / 2, Eigen::Vector3f(0.95f, 0.85f, 0.25f), pole_info);
  }

  void start(const Camera& front) override {
    double best = -1e9;
    for (int j = 0; j < ring_.size(); ++j) {
      Eigen::Vector2d uv;
      if (front.project(ring_.center(j), uv) && uv.y() > best) {
        best = uv.y();
        low_segment_ = j;
      }
    }
  }

  void pre_step() override { ring_.apply_springs(); }

  std::vector<KeypointSpec> keypoints() const override { return {{"ring_low", true}, {"pole_base", false}}; }
  std::vector<Eigen::Vector3d> keypoints_world() const override {
    return {ring_.center(low_segment_), Eigen::Vector3d(pole_.x(), pole_.y(), 0.0)};
  }

  Eigen::Vector3d ring_center() const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int j = 0; j < ring_.size(); ++j) c += ring_.center(j);
    return c / ring_.size();
  }

  // Winding number of the ring's centre line around the pole axis (in the table plane).
  int winding() const {
    double total = 0;
    for (int j = 0; j < ring_.size(); ++j) {
      const Eigen::Vector2d a = ring_.center(j).head<2>() - pole_;
      const Eigen::Vector2d b = ring_.center((j + 1) % ring_.size()).head<2>() - pole_;
      total += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    }
    return static_cast<int>(std::lround(total / (2 * M_PI)));
  }

  bool resting_on_table() const {
    for (int j = 0; j < ring_.size(); ++j)
      if (ring_.center(j).z() > kTube + 0.012) return false;
    return true;
  }

  bool success() const override { return std::abs(winding()) == 1 && resting_on_table(); }
  bool subgoal() const override { return ring_center().z() > 0.03; }  // lifted (carried at >= 0.20)

  std::vector<Waypoint> expert_plan(const Arm&, const ExpertStyle& st) const override {
    // Grasp the segment on the far side of the ring from the pole (turned by the style's grasp
    // offset, if any), fingers closing radially.
    const Eigen::Vector3d c = ring_center();
    const Eigen::Vector2d to_pole = (pole_ - c.head<2>()).normalized();
    const Eigen::Vector2d away = Eigen::Rotation2Dd(st.grasp_offset_rad) * Eigen::Vector2d(-to_pole);
    int g = 0;
    double best = -1e9;
    for (int j = 0; j < ring_.size(); ++j) {
      const double s = (ring_.center(j).head<2>() - c.head<2>()).dot(away);
      if (s > best) best = s, g = j;
    }
    const Eigen::Vector3d grasp = ring_.center(g);
    const Eigen::Vector2d radial = (grasp.head<2>() - c.head<2>()).normalized();
    const double yaw = std::atan2(radial.y(), radial.x()) + st.noise() * 5;  // ~0.6 deg jitter
    const double grasp_z = 0.009 + std::abs(st.noise()) * 0.5;
    const double lift_z = 0.20 + st.uniform(0.0, 0.03);
    const double v = 1.0 / st.speed;
    std::vector<Waypoint> w;
    auto add = [&](Eigen::Vector3d p, double grip, double dur, const std::string& label) {
      Waypoint wp;
      wp.pos = p;
      wp.yaw = yaw;
      wp.gripper = grip;
      wp.duration = dur * v * st.uniform(0.9, 1.1);
      wp.label = label;
      w.push_back(wp);
      return &w.back();
    };
    const Eigen::Vector3d jitter(st.noise(), st.noise(), 0);
    add(grasp + Eigen::Vector3d(0, 0, 0.10) + jitter, 1.0, 1.6, "above_ring");
    add(Eigen::Vector3d(grasp.x(), grasp.y(), grasp_z), 1.0, 1.0, "descend");
    add(Eigen::Vector3d(grasp.x(), grasp.y(), grasp_z), 0.0, 0.7, "close");
    add(Eigen::Vector3d(grasp.x(), grasp.y(), lift_z), 0.0, 1.2, "lift");
    // Over the pole: the ring's current centre goes above the pole (privileged correction).
    const Eigen::Vector2d pole = pole_;
    const Eigen::Vector3d offset_j(st.noise(), st.noise(), 0);
    Waypoint* over = add(Eigen::Vector3d::Zero(), 0.0, 1.6, "over_pole");
    w.back().pos = Eigen::Vector3d(pole.x() - radial.x() * kRingRadius, pole.y() - radial.y() * kRingRadius, lift_z);
    (void)over;
    auto centre_over_pole = [this, pole, offset_j](Waypoint& wp, const Eigen::Isometry3d& tcp) {
      const Eigen::Vector3d rc = ring_center();
      const Eigen::Vector2d off = tcp.translation().head<2>() - rc.head<2>();
      wp.pos.head<2>() = pole + off + offset_j.head<2>();
    };
    w.back().refine = centre_over_pole;
    add(w.back().pos, 0.0, 0.3 * st.speed, "settle");
    w.back().refine = [centre_over_pole](Waypoint& wp, const Eigen::Isometry3d& tcp) {
      centre_over_pole(wp, tcp);
    };
    add(Eigen::Vector3d::Zero(), 0.0, 1.4, "lower");
    w.back().refine = [this, pole](Waypoint& wp, const Eigen::Isometry3d& tcp) {
      const Eigen::Vector3d rc = ring_center();
      wp.pos.head<2>() = pole + (tcp.translation().head<2>() - rc.head<2>());
      wp.pos.z() = tcp.translation().z() - (rc.z() - kTube) + 0.004;  // ring on the table
    };
    add(Eigen::Vector3d::Zero(), 1.0, 0.6, "release");
    w.back().refine = [](Waypoint& wp, const Eigen::Isometry3d& tcp) { wp.pos = tcp.translation(); };
    add(Eigen::Vector3d::Zero(), 1.0, 0.8, "retreat");
    w.back().refine = [](Waypoint& wp, const Eigen::Isometry3d& tcp) {
      wp.pos = tcp.translation() + Eigen::Vector3d(0, 0, 0.12);
    };
    return w;
  }

 private:
  Chain ring_;
  Eigen::Vector2d pole_ = Eigen::Vector2d::Zero();
  int low_segment_ = 0;
};

}  // namespace

std::unique_ptr<Task> make_ring_task() { return std::make_unique<RingTask>(); }

}  // namespace dpga::sim
