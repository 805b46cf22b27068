#pragma once
// Headless software renderer: rasterizes a list of primitive shapes into an RGB image through a
// pinhole Camera, with a z-buffer, Lambert + ambient shading and a soft shadow-free key light so
// that depth is readable. Deterministic byte for byte (single-threaded, no GPU, no display: the same Scene and
// Camera always give the same pixels).
//
// Shapes are what the simulation holds: boxes (the table, boxes of the Particle task, gripper
// fingers), cylinders (poles, arm links), spheres (particles), capsules (rope/ring segments).
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "sim/camera.h"

namespace dpga::sim {

// An RGB texture (row-major, 3 bytes per texel) mapped over the +z face of a box.
struct Texture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
};

struct Shape {
  enum class Kind { Box, Sphere, Cylinder, Capsule };
  Kind kind = Kind::Box;
  Eigen::Isometry3d world_from_shape = Eigen::Isometry3d::Identity();  // axis of cylinders/capsules = local z
  // Box: half extents (x, y, z). Sphere: (radius, -, -). Cylinder/Capsule: (radius, half length
  // of the straight part along z, -).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Vector3f color = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // albedo in [0,1]
  const Texture* texture = nullptr;  // Box only: replaces the albedo on the +z face
};

struct Scene {
  std::vector<Shape> shapes;
  Eigen::Vector3d light_dir = Eigen::Vector3d(-0.3, -0.4, -1.0);  // direction light travels (world)
  float ambient = 0.35f;
  Eigen::Vector3f background = Eigen::Vector3f(0.75f, 0.78f, 0.82f);
};

class Renderer {
 public:
  explicit Renderer(const Camera& camera);
  // Renders `scene` into rgb (height x width x 3, row-major), resized as needed.
  void render(const Scene& scene, std::vector<uint8_t>& rgb);
  const Camera& camera() const { return camera_; }

 private:
  Camera camera_;
  std::vector<float> depth_;  // z-buffer, reused between frames
};

}  // namespace dpga::sim
