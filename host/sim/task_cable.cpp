// Cable: a flexible cable (open chain of capsules) is anchored at one end on the table; the
// robot grasps the free end and passes it through the narrow gap between two poles.
// Keypoints: cable_end (dynamic: the free tip) and pole_base (static: base of the -y pole).
#include <cmath>

#include "sim/task.h"

namespace dpga::sim {
namespace {

constexpr int kSegments = 20;
constexpr double kSegmentLength = 0.03;
constexpr double kRadius = 0.007;
constexpr double kPoleRadius = 0.012;
constexpr double kPoleHeight = 0.14;
constexpr double kGap = 0.060;  // free space between the pole surfaces [m]
const Eigen::Vector2d kAnchor(0.26, -0.26);
constexpr double kPlugRadius = 0.0085, kPlugHalfStraight = 0.003;  // end plug visual [m]

class CableTask : public Task {
 public:
  const TaskSpec& spec() const override { return task_spec("cable"); }

  void build(World& world, Arm&, const Eigen::Vector2d& target, std::mt19937_64& rng) override {
    gap_ = target;
    std::uniform_real_distribution<double> u(-0.008, 0.008);
    // Laid along +y from the anchor, with a slight random bow.
    const double bow = u(rng);
    std::vector<Eigen::Vector3d> pts;
    for (int j = 0; j <= kSegments; ++j) {
      const double s = static_cast<double>(j) / kSegments;
      pts.emplace_back(kAnchor.x() + bow * 4 * s * (1 - s), kAnchor.y() + j * kSegmentLength, kRadius + 0.0005);
    }
    ChainOptions opt;
    opt.radius = kRadius;
    opt.segment_mass = 0.006;
    opt.armature = 1e-6;
    opt.bend_stiffness = 0.01;
    opt.bend_damping = 1e-4;
    opt.mu = 0.5;
    opt.color = Eigen::Vector3f(0.15f, 0.35f, 0.95f);
    cable_.build(world, pts, opt, 2);
    // A white end plug (visual only, a little thicker than the cable) on the free end, so the
    // tracked tip has contrast in every direction.
    {
      const int last = cable_.size() - 1;
      Visual plug;
      plug.body = cable_.body(last);
      plug.kind = Shape::Kind::Capsule;
      plug.size = Eigen::Vector3d(kPlugRadius, kPlugHalfStraight, 0);
      plug.body_from_shape.translation() = Eigen::Vector3d(0, 0, cable_.half_length() - kPlugRadius - kPlugHalfStraight);
      plug.color = Eigen::Vector3f(0.97f, 0.96f, 0.92f);
      world.add_visual(plug);
    }
    // The anchored end: a ball joint to the world under a small static block.
    dJointID anchor = dJointCreateBall(world.world(), nullptr);
    dJointAttach(anchor, cable_.body(0), nullptr);
    dJointSetBallAnchor(anchor, pts[0].x(), pts[0].y(), pts[0].z());
    GeomInfo stat;
    Eigen::Isometry3d block = Eigen::Isometry3d::Identity();
    block.translation() = Eigen::Vector3d(pts[0].x(), pts[0].y() - 0.012 - kRadius - 0.002, 0.012);  // clear of the cable
    world.add_box(nullptr, block, Eigen::Vector3d(0.02, 0.012, 0.012), Eigen::Vector3f(0.3f, 0.3f, 0.32f), stat, true);
    for (int side : {-1, 1}) {
      Eigen::Isometry3d pole = Eigen::Isometry3d::Identity();
      pole.translation() = Eigen::Vector3d(gap_.x(), gap_.y() + side * (kGap / 2 + kPoleRadius), kPoleHeight / 2);
      world.add_cylinder(nullptr, pole, kPoleRadius, kPoleHeight / 2, Eigen::Vector3f(0.95f, 0.85f, 0.25f), stat);
    }
  }

  void pre_step() override { cable_.apply_springs(); }

  Eigen::Vector3d tip() const { return cable_.segment_end(cable_.size() - 1); }
  Eigen::Vector2d pole_center(int side) const {
    return Eigen::Vector2d(gap_.x(), gap_.y() + side * (kGap / 2 + kPoleRadius));
  }

  std::vector<KeypointSpec> keypoints() const override { return {{"cable_end", true}, {"pole_base", false}}; }
  std::vector<Eigen::Vector3d> keypoints_world() const override {
    const Eigen::Vector2d p = pole_center(-1);
    return {tip(), Eigen::Vector3d(p.x(), p.y(), 0.0)};
  }

  bool subgoal() const override { return tip().z() > 0.025; }  // free end lifted (carried at >= 0.035)

  // The cable passes between the poles: its centre line crosses the segment joining the pole
  // centres, and the free end lies beyond the gap (on the camera side, +x).
  bool success() const override {
    const Eigen::Vector2d a = pole_center(-1), b = pole_center(1);
    bool crosses = false;
    for (int j = 0; j < cable_.size(); ++j) {
      const Eigen::Vector2d p = cable_.segment_start(j).head<2>(), q = cable_.segment_end(j).head<2>();
      auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
      const double d1 = cross(b - a, p - a), d2 = cross(b - a, q - a);
      const double d3 = cross(q - p, a - p), d4 = cross(q - p, b - p);
      if (d1 * d2 < 0 && d3 * d4 < 0) crosses = true;
    }
    return crosses && tip().x() > gap_.x() + 0.03;
  }

  std::vector<Waypoint> expert_plan(const Arm&, const ExpertStyle& st) const override {
    const int last = cable_.size() - 1;
    // Grasping the second segment from the end (tip visible beyond the fingers) was tried: it
    // dropped cable / app-ood to 26/30, so the grasp stays on the last segment (docs/sim.md).
    const Eigen::Vector3d grasp = cable_.center(last) - 0.25 * cable_.half_length() * cable_.axis(last);
    const Eigen::Vector3d ax = cable_.axis(last);
    // Fingers close across the segment.
    const double yaw = std::atan2(ax.y(), ax.x()) + M_PI / 2 + st.noise() * 5;
    const double carry_z = 0.035 + st.uniform(0.0, 0.01);
    const double v = 1.0 / st.speed;
    std::vector<Waypoint> w;
    auto add = [&](const Eigen::Vector3d& p, double yaw_w, double grip, double dur, const std::string& label) {
      Waypoint wp;
      wp.pos = p;
      wp.yaw = yaw_w;
      wp.gripper = grip;
      wp.duration = dur * v * st.uniform(0.9, 1.1);
      wp.label = label;
      w.push_back(wp);
    };
    const double grasp_z = 0.008 + std::abs(st.noise()) * 0.5;
    add(grasp + Eigen::Vector3d(st.noise(), st.noise(), 0.10), yaw, 1.0, 1.6, "above_end");
    add(Eigen::Vector3d(grasp.x(), grasp.y(), grasp_z), yaw, 1.0, 1.0, "descend");
    add(Eigen::Vector3d(grasp.x(), grasp.y(), grasp_z), yaw, 0.0, 0.7, "close");
    add(Eigen::Vector3d(grasp.x(), grasp.y(), carry_z), yaw, 0.0, 0.6, "lift");
    // Line up in front of the gap (robot side), fingers closing along the pass direction so the
    // gripper is narrow across the gap, then pass through and beyond.
    const double pass_yaw = 0.0 + st.noise() * 5;
    const double lane = gap_.y() + st.noise();
    add(Eigen::Vector3d(gap_.x() - 0.11 + st.noise(), lane, carry_z), pass_yaw, 0.0, 1.8, "before_gap");
    add(Eigen::Vector3d(gap_.x() + 0.10 + st.noise(), lane, carry_z), pass_yaw, 0.0, 1.6, "through_gap");
    add(Eigen::Vector3d(gap_.x() + 0.10, lane, 0.012), pass_yaw, 0.0, 0.6, "lower");
    w.back().refine = [](Waypoint& wp, const Eigen::Isometry3d& tcp) { wp.pos.head<2>() = tcp.translation().head<2>(); };
    add(Eigen::Vector3d::Zero(), pass_yaw, 1.0, 0.5, "release");
    w.back().refine = [](Waypoint& wp, const Eigen::Isometry3d& tcp) { wp.pos = tcp.translation(); };
    add(Eigen::Vector3d::Zero(), pass_yaw, 1.0, 0.8, "retreat");
    w.back().refine = [](Waypoint& wp, const Eigen::Isometry3d& tcp) {
      wp.pos = tcp.translation() + Eigen::Vector3d(0, 0, 0.15);
    };
    return w;
  }

 private:
  Chain cable_;
  Eigen::Vector2d gap_ = Eigen::Vector2d::Zero();
};

}  // namespace

std::unique_ptr<Task> make_cable_task() { return std::make_unique<CableTask>(); }

}  // namespace dpga::sim
