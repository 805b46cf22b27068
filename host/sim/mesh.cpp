// Tessellation of the renderer's primitive shapes into unit meshes (see mesh.h).
#include "sim/mesh.h"

#include <array>
#include <cmath>

namespace dpga::sim {

void det_sincos(double angle, double& s, double& c) {
  // Reduce to r in [-pi/4, pi/4] around a multiple k of pi/2 (floor is exact; pi/2 split in two
  // parts, Cody-Waite, so that k * hi is exact), then Taylor.
  const double half_pi = 1.5707963267948966;
  const double half_pi_hi = 1.57079632673412561417e+00, half_pi_lo = 6.07710050650619224932e-11;
  const double k = std::floor(angle / half_pi + 0.5);
  const double r = (angle - k * half_pi_hi) - k * half_pi_lo;
  const double r2 = r * r;
  const double sr =
      r * (1 - r2 / 6 * (1 - r2 / 20 * (1 - r2 / 42 * (1 - r2 / 72 * (1 - r2 / 110 * (1 - r2 / 156 * (1 - r2 / 210)))))));
  const double cr =
      1 - r2 / 2 * (1 - r2 / 12 * (1 - r2 / 30 * (1 - r2 / 56 * (1 - r2 / 90 * (1 - r2 / 132 * (1 - r2 / 182))))));
  const long long q = static_cast<long long>(k) & 3;
  switch (q) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

namespace {

constexpr double kPi = 3.141592653589793;

MeshVertex vertex(double x, double y, double z, double cap, double nx, double ny, double nz, double u = 0,
                  double v = 0) {
  return MeshVertex{static_cast<float>(x),  static_cast<float>(y),  static_cast<float>(z),
                    static_cast<float>(cap), static_cast<float>(nx), static_cast<float>(ny),
                    static_cast<float>(nz), static_cast<float>(u),  static_cast<float>(v)};
}

// Adds triangle (a, b, c), flipped if needed so that it winds counter-clockwise seen from
// outside (every shape is convex and centred on the origin, so "outside" = away from it).
// Degenerate triangles (pole rows) are dropped.
void add_triangle(UnitMesh& m, int a, int b, int c) {
  auto pos = [&](int i) {
    const MeshVertex& v = m.vertices[i];
    return std::array<double, 3>{v.ux, v.uy, v.uz + v.cap};
  };
  const auto pa = pos(a), pb = pos(b), pc = pos(c);
  const double e1[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
  const double e2[3] = {pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]};
  const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  if (nn < 1e-18) return;
  const double centre[3] = {pa[0] + pb[0] + pc[0], pa[1] + pb[1] + pc[1], pa[2] + pb[2] + pc[2]};
  const bool outward = n[0] * centre[0] + n[1] * centre[1] + n[2] * centre[2] > 0;
  m.indices.push_back(static_cast<uint16_t>(a));
  m.indices.push_back(static_cast<uint16_t>(outward ? b : c));
  m.indices.push_back(static_cast<uint16_t>(outward ? c : b));
}

UnitMesh make_box() {
  UnitMesh m;
  // Each face: normal axis, sign; +z first so that its two triangles are the textured ones.
  struct Face { int axis; double sign; };
  const Face faces[6] = {{2, 1}, {2, -1}, {0, 1}, {0, -1}, {1, 1}, {1, -1}};
  for (const Face& f : faces) {
    const int a1 = (f.axis + 1) % 3, a2 = (f.axis + 2) % 3;
    const int base = static_cast<int>(m.vertices.size());
    const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (const auto& c : corners) {
      double p[3], n[3] = {0, 0, 0};
      p[f.axis] = f.sign;
      p[a1] = c[0];
      p[a2] = c[1];
      n[f.axis] = f.sign;
      // Texture: column along +x, row 0 at the +y edge (an image seen from above).
      m.vertices.push_back(vertex(p[0], p[1], p[2], 0, n[0], n[1], n[2], 0.5 * (p[0] + 1), 0.5 * (1 - p[1])));
    }
    add_triangle(m, base, base + 1, base + 2);
    add_triangle(m, base, base + 2, base + 3);
  }
  m.textured_triangles = 2;
  return m;
}

// A surface of revolution given as rows from the top pole to the bottom pole: each row has a
// polar angle theta (normal = (sin t cos p, sin t sin p, cos t)) and a capsule shift. Rows at the
// poles are single vertices.
struct Row { double theta; double cap; };

UnitMesh make_revolution(const std::vector<Row>& rows, int segments) {
  UnitMesh m;
  std::vector<double> cp(segments), sp(segments);
  for (int j = 0; j < segments; ++j) det_sincos(2 * kPi * j / segments, sp[j], cp[j]);
  std::vector<int> first(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    double st, ct;
    det_sincos(rows[r].theta, st, ct);
    first[r] = static_cast<int>(m.vertices.size());
    const bool pole = (r == 0 || r + 1 == rows.size());
    if (pole) {
      const double z = (r == 0) ? 1.0 : -1.0;
      m.vertices.push_back(vertex(0, 0, z, rows[r].cap, 0, 0, z));
      continue;
    }
    for (int j = 0; j < segments; ++j)
      m.vertices.push_back(vertex(st * cp[j], st * sp[j], ct, rows[r].cap, st * cp[j], st * sp[j], ct));
  }
  for (size_t r = 0; r + 1 < rows.size(); ++r) {
    const bool top_pole = (r == 0), bottom_pole = (r + 2 == rows.size());
    for (int j = 0; j < segments; ++j) {
      const int jn = (j + 1) % segments;
      const int a = top_pole ? first[r] : first[r] + j, b = top_pole ? first[r] : first[r] + jn;
      const int c = bottom_pole ? first[r + 1] : first[r + 1] + j;
      const int d = bottom_pole ? first[r + 1] : first[r + 1] + jn;
      add_triangle(m, a, c, d);
      add_triangle(m, a, d, b);
    }
  }
  return m;
}

UnitMesh make_sphere(int segments) {
  const int rings = segments / 2;
  std::vector<Row> rows;
  for (int k = 0; k <= rings; ++k) rows.push_back({kPi * k / rings, 0});
  return make_revolution(rows, segments);
}

UnitMesh make_capsule(int segments) {
  const int q = segments / 4 < 2 ? 2 : segments / 4;  // rows per hemisphere
  std::vector<Row> rows;
  for (int k = 0; k <= q; ++k) rows.push_back({0.5 * kPi * k / q, 1});
  for (int k = 0; k <= q; ++k) rows.push_back({0.5 * kPi + 0.5 * kPi * k / q, -1});
  return make_revolution(rows, segments);
}

UnitMesh make_cylinder(int segments) {
  UnitMesh m;
  std::vector<double> cp(segments), sp(segments);
  for (int j = 0; j < segments; ++j) det_sincos(2 * kPi * j / segments, sp[j], cp[j]);
  // Side: two rings with radial normals (smooth shading).
  for (double z : {1.0, -1.0})
    for (int j = 0; j < segments; ++j) m.vertices.push_back(vertex(cp[j], sp[j], z, 0, cp[j], sp[j], 0));
  for (int j = 0; j < segments; ++j) {
    const int jn = (j + 1) % segments;
    add_triangle(m, j, segments + j, segments + jn);
    add_triangle(m, j, segments + jn, jn);
  }
  // Caps: fans with flat normals.
  for (double z : {1.0, -1.0}) {
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.push_back(vertex(0, 0, z, 0, 0, 0, z));
    for (int j = 0; j < segments; ++j) m.vertices.push_back(vertex(cp[j], sp[j], z, 0, 0, 0, z));
    for (int j = 0; j < segments; ++j) add_triangle(m, centre, centre + 1 + j, centre + 1 + (j + 1) % segments);
  }
  return m;
}

}  // namespace

const UnitMeshes& unit_meshes() {
  static const UnitMeshes meshes = [] {
    UnitMeshes m;
    m.box = make_box();
    for (int l = 0; l < kMeshLevels; ++l) {
      m.sphere[l] = make_sphere(kMeshSegments[l]);
      m.cylinder[l] = make_cylinder(kMeshSegments[l]);
      m.capsule[l] = make_capsule(kMeshSegments[l]);
    }
    return m;
  }();
  return meshes;
}

int mesh_level_for_radius(double radius_px) {
  // r (1 - cos(pi/n)) ~ r pi^2 / (2 n^2) <= 0.3  <=>  n >= pi sqrt(r / 0.6)  <=>  n^2 >= pi^2 r / 0.6
  const double need_sq = kPi * kPi * radius_px / 0.6;
  for (int l = 0; l < kMeshLevels; ++l)
    if (static_cast<double>(kMeshSegments[l]) * kMeshSegments[l] >= need_sq) return l;
  return kMeshLevels - 1;
}

}  // namespace dpga::sim
