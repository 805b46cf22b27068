#include "sim/world.h"

#include <algorithm>
#include <mutex>

namespace dpga::sim {

namespace {
void init_ode_once() {
  static std::once_flag flag;
  std::call_once(flag, [] { dInitODE2(0); });
}
constexpr int kMaxContactsPerPair = 4;
}  // namespace

Eigen::Vector3d to_eigen(const dReal* v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

Eigen::Isometry3d body_pose(dBodyID b) {
  const dReal* p = dBodyGetPosition(b);
  const dReal* R = dBodyGetRotation(b);  // 3x4 row-major
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R[r * 4 + c];
  T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return T;
}

void set_body_pose(dBodyID b, const Eigen::Isometry3d& T) {
  dMatrix3 R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R[r * 4 + c] = T.linear()(r, c);
    R[r * 4 + 3] = 0;
  }
  dBodySetRotation(b, R);
  dBodySetPosition(b, T.translation().x(), T.translation().y(), T.translation().z());
}

World::World(const WorldOptions& opt) : opt_(opt) {
  init_ode_once();
  // ODE's quickstep reorders constraints with its global PRNG: reseed for reproducibility.
  dRandSetSeed(12345);
  world_ = dWorldCreate();
  space_ = dSimpleSpaceCreate(nullptr);
  contact_group_ = dJointGroupCreate(0);
  dWorldSetGravity(world_, 0, 0, opt_.gravity);
  dWorldSetERP(world_, 0.2);
  dWorldSetCFM(world_, 1e-7);
  dWorldSetQuickStepNumIterations(world_, opt_.solver_iterations);
  dWorldSetContactSurfaceLayer(world_, 0.0005);
  dWorldSetContactMaxCorrectingVel(world_, 0.5);
  dWorldSetAutoDisableFlag(world_, 0);
}

World::~World() {
  dJointGroupDestroy(contact_group_);
  dSpaceDestroy(space_);  // destroys the geoms it holds (cleanup mode on by default)
  dWorldDestroy(world_);
}

void World::near_callback(void* data, dGeomID a, dGeomID b) {
  World* self = static_cast<World*>(data);
  dBodyID ba = dGeomGetBody(a), bb = dGeomGetBody(b);
  if (!ba && !bb) return;
  if (ba && bb && ba == bb) return;
  const GeomInfo* ia = static_cast<const GeomInfo*>(dGeomGetData(a));
  const GeomInfo* ib = static_cast<const GeomInfo*>(dGeomGetData(b));
  if (ia->group == ib->group && (!ia->self_collide || !ib->self_collide)) return;
  if (ia->group == 1 && ib->group == 1) return;  // gripper parts among themselves
  if (ba && bb && dAreConnectedExcluding(ba, bb, dJointTypeContact)) return;
  dContactGeom cg[kMaxContactsPerPair];
  const int n = dCollide(a, b, kMaxContactsPerPair, cg, sizeof(dContactGeom));
  for (int i = 0; i < n; ++i) {
    dContact c;
    c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    c.surface.mu = std::max(ia->mu, ib->mu);
    c.surface.soft_erp = 0.25;
    c.surface.soft_cfm = 1e-5;
    c.surface.bounce = 0;
    c.geom = cg[i];
    dJointID j = dJointCreateContact(self->world_, self->contact_group_, &c);
    dJointAttach(j, ba, bb);
  }
  self->last_contacts_ += n;
}

void World::step() {
  last_contacts_ = 0;
  dSpaceCollide(space_, this, &World::near_callback);
  if (opt_.exact_solver)
    dWorldStep(world_, opt_.physics_dt);
  else
    dWorldQuickStep(world_, opt_.physics_dt);
  dJointGroupEmpty(contact_group_);
  time_ += opt_.physics_dt;
}

dBodyID World::add_body(const Eigen::Isometry3d& pose, double mass, const Eigen::Vector3d& half) {
  dBodyID b = dBodyCreate(world_);
  dMass m;
  dMassSetBoxTotal(&m, mass, 2 * half.x(), 2 * half.y(), 2 * half.z());
  dBodySetMass(b, &m);
  set_body_pose(b, pose);
  return b;
}

void World::attach(dGeomID g, dBodyID body, const Eigen::Isometry3d& pose, const GeomInfo& info) {
  infos_.push_back(info);
  dGeomSetData(g, &infos_.back());
  if (body) {
    dGeomSetBody(g, body);
    const Eigen::Isometry3d off = body_pose(body).inverse() * pose;
    dMatrix3 R;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R[r * 4 + c] = off.linear()(r, c);
      R[r * 4 + 3] = 0;
    }
    dGeomSetOffsetRotation(g, R);
    dGeomSetOffsetPosition(g, off.translation().x(), off.translation().y(), off.translation().z());
  } else {
    dMatrix3 R;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R[r * 4 + c] = pose.linear()(r, c);
      R[r * 4 + 3] = 0;
    }
    dGeomSetRotation(g, R);
    dGeomSetPosition(g, pose.translation().x(), pose.translation().y(), pose.translation().z());
  }
}

void World::add_shape_visual(dBodyID body, const Eigen::Isometry3d& pose, Shape::Kind kind,
                             const Eigen::Vector3d& size, const Eigen::Vector3f& color) {
  Visual v;
  v.body = body;
  v.body_from_shape = body ? body_pose(body).inverse() * pose : pose;
  v.kind = kind;
  v.size = size;
  v.color = color;
  visuals_.push_back(v);
}

dGeomID World::add_box(dBodyID body, const Eigen::Isometry3d& pose, const Eigen::Vector3d& half,
                       const Eigen::Vector3f& color, const GeomInfo& info, bool visible) {
  dGeomID g = dCreateBox(space_, 2 * half.x(), 2 * half.y(), 2 * half.z());
  attach(g, body, pose, info);
  if (visible) add_shape_visual(body, pose, Shape::Kind::Box, half, color);
  return g;
}

dGeomID World::add_sphere(dBodyID body, const Eigen::Isometry3d& pose, double radius, const Eigen::Vector3f& color,
                          const GeomInfo& info, bool visible) {
  dGeomID g = dCreateSphere(space_, radius);
  attach(g, body, pose, info);
  if (visible) add_shape_visual(body, pose, Shape::Kind::Sphere, Eigen::Vector3d(radius, 0, 0), color);
  return g;
}

dGeomID World::add_cylinder(dBodyID body, const Eigen::Isometry3d& pose, double radius, double half_length,
                            const Eigen::Vector3f& color, const GeomInfo& info, bool visible) {
  dGeomID g = dCreateCylinder(space_, radius, 2 * half_length);
  attach(g, body, pose, info);
  if (visible) add_shape_visual(body, pose, Shape::Kind::Cylinder, Eigen::Vector3d(radius, half_length, 0), color);
  return g;
}

dGeomID World::add_capsule(dBodyID body, const Eigen::Isometry3d& pose, double radius, double half_length,
                           const Eigen::Vector3f& color, const GeomInfo& info, bool visible) {
  dGeomID g = dCreateCapsule(space_, radius, 2 * half_length);
  attach(g, body, pose, info);
  if (visible) add_shape_visual(body, pose, Shape::Kind::Capsule, Eigen::Vector3d(radius, half_length, 0), color);
  return g;
}

void World::build_scene(Scene& scene) const {
  scene.shapes.clear();
  scene.shapes.reserve(visuals_.size());
  for (const Visual& v : visuals_) {
    Shape s;
    s.kind = v.kind;
    s.world_from_shape = v.body ? body_pose(v.body) * v.body_from_shape : v.body_from_shape;
    s.size = v.size;
    s.color = v.color;
    s.texture = v.texture;
    scene.shapes.push_back(s);
  }
}

}  // namespace dpga::sim
