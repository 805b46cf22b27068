#pragma once
// The ODE world every task runs in: dWorld + one dSimpleSpace (fixed iteration order, so the
// same inputs give the same bits), contact generation with per-geom friction, a fixed physics
// step, and the list of visual shapes the renderer draws (sim::Scene).
//
// Units: metres, kilograms, seconds. World frame = robot base frame, z up, table top at z = 0.
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <ode/ode.h>

#include "sim/render.h"

namespace dpga::sim {

// Collision groups: geoms of the same chain group never collide with each other (the joints
// and the bending friction model the chain; self-contact is left out for speed).
struct GeomInfo {
  int group = 0;            // 0 = static environment, 1 = gripper / tool, >= 2 objects
  bool self_collide = true;  // false: skip pairs with the same group (chains)
  double mu = 0.8;          // Coulomb friction; a pair uses the larger of the two
};

// A shape drawn by the renderer, rigidly attached to a body (or static when body == nullptr).
struct Visual {
  dBodyID body = nullptr;
  Eigen::Isometry3d body_from_shape = Eigen::Isometry3d::Identity();  // world_from_shape if static
  Shape::Kind kind = Shape::Kind::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // as sim::Shape::size
  Eigen::Vector3f color = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  const Texture* texture = nullptr;
};

struct WorldOptions {
  double physics_dt = 0.002;  // s
  int solver_iterations = 40;
  bool exact_solver = false;  // dWorldStep (LCP, exact); false: dWorldQuickStep (iterative)
  double gravity = -9.81;
};

class World {
 public:
  explicit World(const WorldOptions& opt = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  dWorldID world() const { return world_; }
  dSpaceID space() const { return space_; }
  double dt() const { return opt_.physics_dt; }
  double time() const { return time_; }

  // One physics step: collisions, contact joints, dWorldQuickStep.
  void step();

  // Geometry helpers. Each returns the geom; shape visuals are registered at the same time.
  // `body` may be nullptr for static geometry. Poses are world poses at creation; for a body
  // the geom is attached with the offset from the body's current pose.
  dGeomID add_box(dBodyID body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& half,
                  const Eigen::Vector3f& color, const GeomInfo& info, bool visible = true);
  dGeomID add_sphere(dBodyID body, const Eigen::Isometry3d& pose, double radius, const Eigen::Vector3f& color,
                     const GeomInfo& info, bool visible = true);
  // Cylinder / capsule along the local z axis of `pose`; half_length of the straight part.
  dGeomID add_cylinder(dBodyID body, const Eigen::Isometry3d& pose, double radius, double half_length,
                       const Eigen::Vector3f& color, const GeomInfo& info, bool visible = true);
  dGeomID add_capsule(dBodyID body, const Eigen::Isometry3d& pose, double radius, double half_length,
                      const Eigen::Vector3f& color, const GeomInfo& info, bool visible = true);
  // A visual with no collision geometry (arm links).
  void add_visual(const Visual& v) { visuals_.push_back(v); }

  // A dynamic body at `pose` with the given mass spread as a box of half extents `half`.
  dBodyID add_body(const Eigen::Isometry3d& pose, double mass, const Eigen::Vector3d& half);

  // Builds the render scene from the current body poses.
  void build_scene(Scene& scene) const;

  const std::vector<Visual>& visuals() const { return visuals_; }
  std::vector<Visual>& visuals() { return visuals_; }
  int last_contact_count() const { return last_contacts_; }

 private:
  static void near_callback(void* data, dGeomID a, dGeomID b);
  void attach(dGeomID g, dBodyID body, const Eigen::Isometry3d& pose, const GeomInfo& info);
  void add_shape_visual(dBodyID body, const Eigen::Isometry3d& pose, Shape::Kind kind, const Eigen::Vector3d& size,
                        const Eigen::Vector3f& color);

  WorldOptions opt_;
  dWorldID world_ = nullptr;
  dSpaceID space_ = nullptr;
  dJointGroupID contact_group_ = nullptr;
  double time_ = 0;
  int last_contacts_ = 0;
  std::vector<Visual> visuals_;
  std::deque<GeomInfo> infos_;  // stable addresses for dGeomSetData
};

// Pose conversions between ODE bodies and Eigen.
Eigen::Isometry3d body_pose(dBodyID b);
void set_body_pose(dBodyID b, const Eigen::Isometry3d& T);
Eigen::Vector3d to_eigen(const dReal* v);

}  // namespace dpga::sim
