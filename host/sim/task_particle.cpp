// Particle: a scoop tool (rigidly attached to the flange, held in the closed gripper) carries
// particles (small spheres) from a source box to a target box.
// Keypoints: scoop_tip (dynamic: the front edge of the scoop) and box_edge (static: the top of
// the source box's front wall, the camera side).
#include <cmath>

#include "sim/task.h"

namespace dpga::sim {
namespace {

constexpr int kRows = 5, kCols = 4;      // particles: rows along x, columns along y
constexpr double kParticleRadius = 0.007;
constexpr double kParticleMass = 0.002;
// Source box: a trough, long along x so the scoop can reach the floor behind the particles.
const Eigen::Vector2d kSourceInnerHalf(0.10, 0.05);
const Eigen::Vector2d kTargetInnerHalf(0.06, 0.06);
constexpr double kWallHeight = 0.04;
constexpr double kWall = 0.006;          // wall thickness
const Eigen::Vector2d kTargetBox(0.28, -0.28);
// Scoop in the TCP frame (x forward = flange x, z = flange z, pointing down into the table).
constexpr double kPlateLength = 0.09, kPlateHalfWidth = 0.036, kPlateThickness = 0.004;
const Eigen::Vector2d kMarkerHalf(0.008, 0.012);  // tip marker half extents (x along the plate, y)
constexpr double kScoopWall = 0.022;     // side and back wall height above the plate
constexpr double kSuccessFraction = 0.5;  // half of the particles in the target box

void add_box_walls(World& world, const Eigen::Vector2d& c, const Eigen::Vector2d& inner_half,
                   const Eigen::Vector3f& color) {
  GeomInfo stat;
  stat.mu = 0.4;
  const double h = kWallHeight / 2;
  for (int k = 0; k < 4; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    Eigen::Vector3d half;
    if (k < 2) {  // walls across x (front / back)
      T.translation() = Eigen::Vector3d(c.x() + (k == 0 ? 1 : -1) * (inner_half.x() + kWall / 2), c.y(), h);
      half = Eigen::Vector3d(kWall / 2, inner_half.y() + kWall, h);
    } else {
      T.translation() = Eigen::Vector3d(c.x(), c.y() + (k == 2 ? 1 : -1) * (inner_half.y() + kWall / 2), h);
      half = Eigen::Vector3d(inner_half.x(), kWall / 2, h);
    }
    world.add_box(nullptr, T, half, color, stat);
  }
}

class ParticleTask : public Task {
 public:
  const TaskSpec& spec() const override { return task_spec("particle"); }

  void build(World& world, Arm& arm, const Eigen::Vector2d& target, std::mt19937_64& rng) override {
    source_ = target;
    add_box_walls(world, source_, kSourceInnerHalf, Eigen::Vector3f(0.55f, 0.35f, 0.20f));
    add_box_walls(world, kTargetBox, kTargetInnerHalf, Eigen::Vector3f(0.30f, 0.30f, 0.60f));
    GeomInfo pinfo;
    pinfo.group = 3;
    pinfo.mu = 0.3;
    std::uniform_real_distribution<double> u(-0.002, 0.002);
    // In the front half of the trough (camera side).
    const double spacing = 0.019;
    for (int i = 0; i < kRows; ++i) {
      for (int j = 0; j < kCols; ++j) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.translation() = Eigen::Vector3d(source_.x() + 0.012 + i * spacing + u(rng),
                                          source_.y() + (j - 1.5) * spacing + u(rng), kParticleRadius + 0.001);
        dBodyID b = dBodyCreate(world.world());
        dMass m;
        dMassSetSphereTotal(&m, kParticleMass, kParticleRadius);
        dBodySetMass(b, &m);
        set_body_pose(b, T);
        dBodySetAngularDamping(b, 0.05);
        dBodySetLinearDamping(b, 0.01);
        const float shade = 0.1f * static_cast<float>((i + j) % 3);
        world.add_sphere(b, T, kParticleRadius, Eigen::Vector3f(0.95f - shade, 0.55f + shade, 0.1f), pinfo);
        particles_.push_back(b);
      }
    }
    // The scoop on the flange: plate, two side walls, back wall and a handle between the fingers.
    flange_ = arm.flange();
    const Eigen::Isometry3d tcp = arm.tcp_pose();
    GeomInfo tool;
    tool.group = 1;
    tool.mu = 0.5;
    const Eigen::Vector3f col(0.80f, 0.80f, 0.85f);
    auto part = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
      Eigen::Isometry3d T = tcp;
      T.translation() = tcp * centre;
      world.add_box(flange_, T, half, col, tool);
    };
    // Plate: top surface at the TCP; the tip at x = kPlateLength - 0.005.
    part(Eigen::Vector3d(kPlateLength / 2 - 0.005, 0, kPlateThickness / 2),
         Eigen::Vector3d(kPlateLength / 2, kPlateHalfWidth, kPlateThickness / 2));
    for (int s : {-1, 1})
      part(Eigen::Vector3d(kPlateLength / 2 - 0.005, s * (kPlateHalfWidth + 0.002), -kScoopWall / 2),
           Eigen::Vector3d(kPlateLength / 2, 0.002, kScoopWall / 2));
    part(Eigen::Vector3d(-0.007, 0, -kScoopWall / 2), Eigen::Vector3d(0.002, kPlateHalfWidth + 0.004, kScoopWall / 2));
    part(Eigen::Vector3d(0, 0, -kScoopWall - 0.02), Eigen::Vector3d(0.005, 0.009, 0.02));
    // A red tip marker flush with the plate's front edge (visual only, a little thicker than the
    // plate so it shows from above and below): the plain white edge gives LK nothing to hold.
    {
      Visual marker;
      marker.body = flange_;
      marker.kind = Shape::Kind::Box;
      marker.size = Eigen::Vector3d(kMarkerHalf.x(), kMarkerHalf.y(), kPlateThickness / 2 + 0.0008);
      Eigen::Isometry3d T = tcp;
      T.translation() = tcp * Eigen::Vector3d(kPlateLength - 0.005 - kMarkerHalf.x(), 0, kPlateThickness / 2);
      marker.body_from_shape = body_pose(flange_).inverse() * T;
      marker.color = Eigen::Vector3f(0.85f, 0.10f, 0.12f);
      world.add_visual(marker);
    }
    arm.add_flange_mass(0.12);
    tcp_from_tip_ = Eigen::Vector3d(kPlateLength - 0.005, 0, 0);
    flange_from_tcp_ = arm.flange_pose().inverse() * tcp;
    frame_from_body_ = body_pose(flange_).inverse() * arm.flange_pose();
  }

  Eigen::Isometry3d tcp_now() const { return body_pose(flange_) * frame_from_body_ * flange_from_tcp_; }

  std::vector<KeypointSpec> keypoints() const override { return {{"scoop_tip", true}, {"box_edge", false}}; }
  std::vector<Eigen::Vector3d> keypoints_world() const override {
    return {tcp_now() * tcp_from_tip_,
            Eigen::Vector3d(source_.x() + kSourceInnerHalf.x() + kWall / 2, source_.y(), kWallHeight)};
  }

  double progress() const override {
    int inside = 0;
    for (dBodyID b : particles_) {
      const Eigen::Vector3d p = to_eigen(dBodyGetPosition(b));
      if (std::abs(p.x() - kTargetBox.x()) < kTargetInnerHalf.x() && std::abs(p.y() - kTargetBox.y()) < kTargetInnerHalf.y() &&
          p.z() < kWallHeight)
        ++inside;
    }
    return static_cast<double>(inside) / particles_.size();
  }
  bool success() const override { return progress() >= kSuccessFraction; }
  // A particle above the source box's walls: scooped and lifted.
  bool subgoal() const override {
    for (dBodyID b : particles_)
      if (dBodyGetPosition(b)[2] > kWallHeight + 2 * kParticleRadius) return true;
    return false;
  }

  Eigen::Vector3d home_tcp() const override { return Eigen::Vector3d(0.38, 0.0, 0.22); }

  std::vector<Waypoint> expert_plan(const Arm&, const ExpertStyle& st) const override {
    const double v = 1.0 / st.speed;
    std::vector<Waypoint> w;
    auto add = [&](const Eigen::Vector3d& p, double pitch, double dur, const std::string& label) {
      Waypoint wp;
      wp.pos = p;
      wp.yaw = 0.0;
      wp.pitch = pitch;
      wp.gripper = 0.0;
      wp.duration = dur * v * st.uniform(0.9, 1.1);
      wp.label = label;
      w.push_back(wp);
    };
    const double lane = source_.y() + st.noise();
    const double x_back = source_.x() - kSourceInnerHalf.x() + 0.010;  // plate's back end near the back wall
    const double floor_z = kPlateThickness + 0.0015;
    add(Eigen::Vector3d(x_back, lane, 0.12), 0.0, 1.6, "above_box");
    add(Eigen::Vector3d(x_back, lane, floor_z + 0.002), -0.02, 1.2, "dip");
    // Push forward along the floor under the particles until the tip reaches the front wall.
    const double x_push = source_.x() + kSourceInnerHalf.x() - (kPlateLength - 0.005) - 0.006 + st.noise();
    add(Eigen::Vector3d(x_push, lane, floor_z), -0.02, 1.6, "scoop");
    add(Eigen::Vector3d(x_push - 0.004, lane, floor_z + 0.006), 0.30, 0.8, "tilt_up");
    add(Eigen::Vector3d(x_push - 0.01, lane, 0.14), 0.30, 1.2, "lift");
    // Above the target box with the tip over its centre, then pour forward.
    const Eigen::Vector3d pour(kTargetBox.x() - 0.04 + st.noise(), kTargetBox.y() + st.noise(), 0.12);
    add(pour, 0.30, 2.0, "carry");
    add(pour, -1.2, 1.2, "pour");
    add(pour + Eigen::Vector3d(0, 0, 0.01), -1.4, 0.8, "shake");
    add(pour, 0.0, 1.0, "return");
    return w;
  }

 private:
  std::vector<dBodyID> particles_;
  Eigen::Vector2d source_ = Eigen::Vector2d::Zero();
  dBodyID flange_ = nullptr;
  Eigen::Vector3d tcp_from_tip_ = Eigen::Vector3d::Zero();
  Eigen::Isometry3d flange_from_tcp_ = Eigen::Isometry3d::Identity(), frame_from_body_ = Eigen::Isometry3d::Identity();
};

}  // namespace

std::unique_ptr<Task> make_particle_task() { return std::make_unique<ParticleTask>(); }

}  // namespace dpga::sim
