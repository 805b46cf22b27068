#pragma once
// Headless software renderer: rasterizes a list of primitive shapes into an RGB image through a
// pinhole Camera, with a z-buffer, Lambert shading (directional key light + weak fill light +
// ambient, smooth normals on curved shapes), drop shadows of every shape onto the table and
// super-sampled anti-aliasing, so that depth is readable and edges are smooth enough for
// sub-pixel tracking. Deterministic byte for byte (single-threaded, no GPU, no display, no libm in
// pixel decisions, compiled with -ffp-contract=off: the same Scene and Camera always give the same
// pixels). How it works and measured speed: docs/rendering.md.
//
// Shapes are what the simulation holds: boxes (the table, boxes of the Particle task, gripper
// fingers), cylinders (poles, arm links), spheres (particles), capsules (rope/ring segments).
//
// Shadows: every Box with a texture (the table) receives, on its +z face, the shadow that every
// other shape casts along light_dir (a planar projected shadow; shapes do not shadow each other).
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "sim/camera.h"

namespace dpga::sim {

// An RGB texture (row-major, 3 bytes per texel) mapped over the +z face of a box: column 0 at the
// box's -x edge, row 0 at its +y edge (an image of the face seen from above). Sampled bilinearly.
// Tables for the appearance conditions: make_table_texture() in sim/texture.h.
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
  float key_light = 0.65f;                                            // strength of light_dir
  Eigen::Vector3d fill_dir = Eigen::Vector3d(0.5, 0.6, -0.4);         // weak fill from the other side
  float fill_light = 0.15f;
  bool shadows = true;          // drop shadows onto textured boxes' +z faces
  float shadow_strength = 0.7f;  // fraction of the key light a shadow removes
};

struct RenderOptions {
  int supersample = 2;       // S x S samples per pixel, box-filtered (1..4); see docs/rendering.md
  double near_clip = 0.01;   // near plane [m] in front of the camera
};

// What the last render() did (for benchmarks and tests).
struct RenderStats {
  int shapes_drawn = 0, shapes_culled = 0;
  long triangles_rasterized = 0;  // front-facing triangles that reached the rasterizer
  long shadow_triangles = 0;
};

class Renderer {
 public:
  // Throws dpga::Error on a camera without a positive size and focal lengths, or bad options.
  explicit Renderer(const Camera& camera, const RenderOptions& options = {});
  // Renders `scene` into rgb (height x width x 3, row-major), resized as needed. Throws
  // dpga::Error on a shape with a non-finite pose, colour or size, a negative size, a texture whose
  // byte count does not match its size, or non-finite light strengths.
  void render(const Scene& scene, std::vector<uint8_t>& rgb);
  const Camera& camera() const { return camera_; }
  const RenderOptions& options() const { return options_; }
  const RenderStats& stats() const { return stats_; }

 private:
  Camera camera_;
  RenderOptions options_;
  RenderStats stats_;
  std::vector<float> depth_;      // z-buffer (1/z, larger = nearer) per sample, reused between frames
  std::vector<float> color_;      // RGB in [0, 1] per sample
  std::vector<uint8_t> receiver_;  // per sample: 1 + index of the shadow receiver seen there, or 0
  std::vector<uint8_t> shadow_;    // per sample: 1 where a shadow falls on the receiver
  // Textures repacked as one 32-bit word per texel (fast bilinear fetch), rebuilt whenever the
  // source's texels differ from the copy taken when it was packed.
  struct PackedTexture {
    const Texture* source = nullptr;
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;     // copy of the source's texels when packed
    std::vector<uint32_t> rgbx;   // r | g << 8 | b << 16
  };
  std::vector<PackedTexture> textures_;
  const PackedTexture& packed(const Texture& t);
};

// A representative scene for the benchmark, tests and docs (not the simulation's world): a
// 1.2 m table (top at z = 0, textured when `table` is given), an arm of cylinders with a box
// gripper, a ring of 20 capsules, two poles, two open boxes and `particles` small spheres;
// `phase` moves the arm and the ring a little (for frame sequences). About 40 + particles shapes.
Scene make_benchmark_scene(const Texture* table, int particles = 40, double phase = 0.0);
// The diagonal overhead front camera that looks at it (vertical field of view 45 degrees).
Camera make_benchmark_camera(int width, int height);

}  // namespace dpga::sim
