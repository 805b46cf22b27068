// A representative scene for the renderer's benchmark, tests and docs (see render.h).
#include <cmath>

#include "sim/mesh.h"
#include "sim/render.h"

namespace dpga::sim {
namespace {

constexpr double kPi = 3.141592653589793;

Shape box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half, const Eigen::Vector3f& color) {
  Shape s;
  s.kind = Shape::Kind::Box;
  s.world_from_shape.translation() = centre;
  s.size = half;
  s.color = color;
  return s;
}

// A cylinder or capsule whose axis runs from a to b.
Shape segment(Shape::Kind kind, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
              const Eigen::Vector3f& color) {
  Shape s;
  s.kind = kind;
  const Eigen::Vector3d d = b - a;
  s.world_from_shape.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
  s.world_from_shape.translation() = 0.5 * (a + b);
  s.size = Eigen::Vector3d(radius, 0.5 * d.norm(), 0);
  s.color = color;
  return s;
}

Shape sphere(const Eigen::Vector3d& c, double r, const Eigen::Vector3f& color) {
  Shape s;
  s.kind = Shape::Kind::Sphere;
  s.world_from_shape.translation() = c;
  s.size = Eigen::Vector3d(r, 0, 0);
  s.color = color;
  return s;
}

void open_box(Scene& sc, const Eigen::Vector3d& c, double half, double height, const Eigen::Vector3f& col) {
  const double wall = 0.005;
  sc.shapes.push_back(box(c + Eigen::Vector3d(0, 0, wall), {half, half, wall}, col));
  for (int side = 0; side < 2; ++side) {
    const double sgn = side ? 1 : -1;
    sc.shapes.push_back(box(c + Eigen::Vector3d(sgn * (half - wall), 0, 0.5 * height), {wall, half, 0.5 * height}, col));
    sc.shapes.push_back(box(c + Eigen::Vector3d(0, sgn * (half - wall), 0.5 * height), {half, wall, 0.5 * height}, col));
  }
}

}  // namespace

Scene make_benchmark_scene(const Texture* table, int particles, double phase) {
  Scene sc;
  Shape t = box({0.45, 0, -0.02}, {0.6, 0.45, 0.02}, {0.2f, 0.55f, 0.27f});
  t.texture = table;
  sc.shapes.push_back(t);

  // Arm: base, shoulder, upper arm, forearm, wrist, gripper (UR5e-like proportions).
  const Eigen::Vector3f grey(0.62f, 0.64f, 0.68f), blue(0.25f, 0.45f, 0.75f), dark(0.2f, 0.2f, 0.22f);
  const double sw = 0.15 * std::sin(phase);
  const Eigen::Vector3d shoulder(0, 0, 0.16), elbow(0.2, 0.12 + sw, 0.5), wrist(0.45, 0.05 + sw, 0.3);
  const Eigen::Vector3d flange = wrist + Eigen::Vector3d(0, 0, -0.1);
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, {0, 0, 0}, {0, 0, 0.16}, 0.075, grey));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, shoulder + Eigen::Vector3d(0, -0.07, 0),
                              shoulder + Eigen::Vector3d(0, 0.07, 0), 0.065, blue));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, shoulder, elbow, 0.055, grey));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, elbow + Eigen::Vector3d(0, -0.06, 0),
                              elbow + Eigen::Vector3d(0, 0.06, 0), 0.05, blue));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, elbow, wrist, 0.04, grey));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, wrist + Eigen::Vector3d(0, -0.05, 0),
                              wrist + Eigen::Vector3d(0, 0.05, 0), 0.04, blue));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, wrist, flange, 0.04, grey));
  sc.shapes.push_back(box(flange + Eigen::Vector3d(0, 0, -0.02), {0.02, 0.06, 0.02}, dark));
  for (int side = 0; side < 2; ++side)
    sc.shapes.push_back(box(flange + Eigen::Vector3d(0, side ? 0.03 : -0.03, -0.07), {0.012, 0.006, 0.035}, dark));

  // Ring of 20 capsules lying on the table, and two poles.
  const Eigen::Vector3f orange(0.95f, 0.55f, 0.15f), white(0.9f, 0.9f, 0.88f);
  const Eigen::Vector3d ring_c(0.55 + 0.05 * std::sin(phase), 0.18, 0.012);
  const int segs = 20;
  for (int i = 0; i < segs; ++i) {
    double s0, c0, s1, c1;
    det_sincos(2 * kPi * i / segs, s0, c0);
    det_sincos(2 * kPi * (i + 1) / segs, s1, c1);
    const double r = 0.06;
    sc.shapes.push_back(segment(Shape::Kind::Capsule, ring_c + Eigen::Vector3d(r * c0, r * s0, 0),
                                ring_c + Eigen::Vector3d(r * c1, r * s1, 0), 0.01, orange));
  }
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, {0.65, -0.05, 0}, {0.65, -0.05, 0.15}, 0.012, white));
  sc.shapes.push_back(segment(Shape::Kind::Cylinder, {0.65, 0.05, 0}, {0.65, 0.05, 0.15}, 0.012, white));

  // Source and target boxes with particles in the source box.
  const Eigen::Vector3d src(0.4, -0.25, 0), dst(0.7, -0.25, 0);
  open_box(sc, src, 0.07, 0.05, {0.75f, 0.7f, 0.55f});
  open_box(sc, dst, 0.07, 0.05, {0.55f, 0.6f, 0.75f});
  for (int i = 0; i < particles; ++i) {
    const int gx = i % 7, gy = (i / 7) % 7, gz = i / 49;
    const Eigen::Vector3d p = src + Eigen::Vector3d(-0.05 + 0.017 * gx, -0.05 + 0.017 * gy, 0.02 + 0.016 * gz);
    sc.shapes.push_back(sphere(p, 0.008, {0.85f, 0.2f, 0.2f}));
  }
  return sc;
}

Camera make_benchmark_camera(int width, int height) {
  return Camera::look_at("front", width, height, 45.0, {1.25, 0.0, 0.75}, {0.42, 0.0, 0.05});
}

}  // namespace dpga::sim
