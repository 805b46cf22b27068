#pragma once
// Unit triangle meshes of the renderer's primitive shapes (box, sphere, cylinder, capsule) at a
// few levels of detail, and deterministic trigonometry used to build them.
//
// A unit mesh vertex `u` becomes the shape-frame point
//   p = (sx * u.x, sy * u.y, sz * u.z + cap * h)
// with (sx, sy, sz, h) = box (hx, hy, hz, 0), sphere (r, r, r, 0), cylinder (r, r, half_len, 0),
// capsule (r, r, r, half_len): one unit mesh per level serves every size. Normals are unaffected by
// these scalings for the four kinds (axis-aligned box faces, radial cylinder sides, spheres).
// Triangles wind counter-clockwise seen from outside.
#include <cstdint>
#include <vector>

namespace dpga::sim {

// sin and cos from +, *, / only (range reduction + Taylor series), so that tessellations and
// texture patches are identical on every machine whatever its libm. |error| < 2e-15 for
// |angle| < 1e5.
void det_sincos(double angle, double& s, double& c);

struct MeshVertex {
  float ux, uy, uz;  // unit position (see above)
  float cap;         // -1, 0 or +1: shift by the capsule half length along z
  float nx, ny, nz;  // unit normal in the shape frame
  float u, v;        // texture coordinates (box +z face only)
};

struct UnitMesh {
  std::vector<MeshVertex> vertices;
  std::vector<uint16_t> indices;  // 3 per triangle
  int textured_triangles = 0;     // the first this many triangles carry the texture (box +z face)
  int triangles() const { return static_cast<int>(indices.size() / 3); }
};

// Number of segments around the axis per level of detail (level 0 = coarsest).
constexpr int kMeshLevels = 7;
constexpr int kMeshSegments[kMeshLevels] = {6, 8, 12, 16, 24, 32, 48};

struct UnitMeshes {
  UnitMesh box;
  UnitMesh sphere[kMeshLevels];
  UnitMesh cylinder[kMeshLevels];
  UnitMesh capsule[kMeshLevels];
};

// Built once on first use (thread-safe static), immutable afterwards.
const UnitMeshes& unit_meshes();

// Level of detail for a round shape whose radius covers `radius_px` (super-sampled) pixels:
// the coarsest level whose chord error r * (1 - cos(pi / segments)) stays below ~0.3 px.
int mesh_level_for_radius(double radius_px);

}  // namespace dpga::sim
